"""switching_controller over DDS: the node in its own process, fake servers in the test process."""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import pytest
from ara_msgs.msg import MagnetState, SurfaceAssessment
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from std_srvs.srv import Trigger

from ara_harness import wait_until

sys.path.insert(0, str(Path(__file__).parent))
from fake_robot import FakeRobot  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / "config" / "switching_controller.yaml"
FAST = {"debounce": 3, "server_wait_s": 3.0}


@pytest.fixture
def robot(ros):
    fake = FakeRobot(ros)
    try:
        yield fake
    finally:
        fake.close()


def call(ros, name: str):
    return ros.call(ros.client(Trigger, name), Trigger.Request(), timeout=10)


def start(ros, robot) -> None:
    # The node must have discovered the fake track_path server: start is refused until then.
    wait_until(lambda: call(ros, "start_mission").success, 15, interval=0.2, message="start refused")
    robot.wait_state("MOBILE")


def test_mission_cycle_mobile_assess_inchworm_mobile_done(ros, launch_node, robot):
    launch_node("switching_controller", params_file=CONFIG, params=FAST)
    robot.wait_state("IDLE")  # latched initial state
    start(ros, robot)
    wait_until(lambda: robot.path_goals, 10, message="no track_path goal")
    goal = robot.path_goals[0]
    assert len(goal.path.poses) > 10 and goal.path.header.frame_id == "odom"
    assert goal.speed == pytest.approx(0.05)

    robot.assessment_mode = SurfaceAssessment.INCHWORM  # an edge ahead with a foothold below
    robot.wait_state("ASSESS")
    assert robot.path_cancelled.wait(5), "the path goal was not cancelled when the robot stopped"
    robot.wait_state("INCHWORM")
    wait_until(lambda: len(robot.jump_goals) >= 2, 10, message="the two jump steps never came")
    front, rear = robot.jump_goals[:2]
    assert front.moving_foot == 0 and front.target_foot_pose.header.frame_id == "base_link"
    assert front.target_foot_pose.pose.position.x == pytest.approx(0.35)
    assert rear.moving_foot == 1 and rear.target_foot_pose.header.frame_id == "foot_front"

    robot.assessment_mode = SurfaceAssessment.MOBILE
    robot.wait_state("MOBILE", timeout=10)  # after the jump: magnets released, new coverage path
    wait_until(lambda: len(robot.path_goals) >= 2, 10, message="no path after the jump")
    # both feet were TOUCHED by the jump: released one after the other before driving
    assert robot.magnet_requests[-2:] == [(0, MagnetState.UNTOUCHED), (1, MagnetState.UNTOUCHED)]
    robot.path_outcome.set()
    done = robot.wait_state("DONE")
    assert done.event == "path_done"
    names = robot.states()
    assert names[names.index("MOBILE") :] == ["MOBILE", "ASSESS", "INCHWORM", "MOBILE", "DONE"]


def test_stale_perception_holds_and_resume_needs_fresh_input(ros, launch_node, robot):
    launch_node("switching_controller", params_file=CONFIG, params=FAST)
    start(ros, robot)
    robot.assessment_mode = None  # the camera stops
    hold = robot.wait_state("HOLD", timeout=5)
    assert hold.event == "stale_input" and "surface_assessment" in hold.reason
    assert robot.path_cancelled.wait(5)
    # magnets held: TOUCHED on both feet (the fake's feet start UNTOUCHED; only a TOUCHED command
    # changes them -- checked on the state, not on a request list cleared at some instant, which
    # raced a HOLD that a stalled test process can bring earlier)
    wait_until(
        lambda: [robot.feet[f][0] for f in (0, 1)] == [MagnetState.TOUCHED] * 2,
        5,
        message=f"feet {robot.feet}, requests {robot.magnet_requests}",
    )
    assert set(robot.magnet_requests) == {(0, MagnetState.TOUCHED), (1, MagnetState.TOUCHED)}
    res = call(ros, "resume_mission")
    assert not res.success and "stale" in res.message
    robot.assessment_mode = SurfaceAssessment.MOBILE
    wait_until(lambda: call(ros, "resume_mission").success, 5, interval=0.1)
    robot.wait_state("ASSESS")
    robot.wait_state("MOBILE", timeout=5)
    assert call(ros, "abort_mission").success
    assert robot.wait_state("IDLE").event == "abort"


def test_refused_release_holds_with_nothing_released(ros, launch_node, robot):
    robot.feet[0][0] = robot.feet[1][0] = MagnetState.TOUCHED
    robot.refuse_release = True
    launch_node("switching_controller", params_file=CONFIG, params=FAST)
    wait_until(lambda: call(ros, "start_mission").success, 15, interval=0.2)
    hold = robot.wait_state("HOLD", timeout=5)
    assert hold.event == "magnet_refused" and "interlock" in hold.reason
    # exactly one release was tried (refused) and no second foot was ever asked to release
    assert [r for r in robot.magnet_requests if r[1] == MagnetState.UNTOUCHED] == [(0, MagnetState.UNTOUCHED)]
    assert all(f[0] == MagnetState.TOUCHED for f in robot.feet.values())
    assert not robot.path_goals  # never drove


def test_failed_jump_fault_and_parameters(ros, launch_node, robot):
    launch_node("switching_controller", params_file=CONFIG, params=FAST)
    robot.jump_success = False
    start(ros, robot)
    robot.assessment_mode = SurfaceAssessment.INCHWORM
    hold = robot.wait_state("HOLD", timeout=10)
    assert hold.event == "jump_failed" and "no IK solution" in hold.reason
    # a fault report while held keeps HOLD; resume is refused while it lasts
    robot.feet[1][2] = "stalled motor"
    wait_until(lambda: "stalled motor" in call(ros, "resume_mission").message, 5, interval=0.1)
    # parameters: a bad update is refused with the reason, a good one taken
    client = ros.client(SetParameters, "/switching_controller/set_parameters")

    def set_param(name, kind, **value):
        req = SetParameters.Request()
        req.parameters = [Parameter(name=name, value=ParameterValue(type=kind, **value))]
        return ros.call(client, req).results[0]

    bad = set_param("coverage.step", ParameterType.PARAMETER_DOUBLE, double_value=5.0)  # > length 1.0
    assert not bad.successful and "step" in bad.reason
    assert not set_param("tick_rate_hz", ParameterType.PARAMETER_DOUBLE, double_value=5.0).successful
    assert not set_param("debounce", ParameterType.PARAMETER_INTEGER, integer_value=0).successful
    assert set_param("debounce", ParameterType.PARAMETER_INTEGER, integer_value=2).successful


APPROACH = {**FAST, "approach.stall_s": 1.5}


def test_approach_drives_straight_then_assesses_afresh_and_jumps(ros, launch_node, robot):
    launch_node("switching_controller", params_file=CONFIG, params=APPROACH)
    start(ros, robot)
    robot.odom_x = 0.2
    robot.approach_distance, robot.standing_edge = 0.12, 0.5  # room 0.5 - 0.17 - 0.01 = 0.32 m
    robot.assessment_mode = SurfaceAssessment.INCHWORM
    mode = robot.wait_state("APPROACH")
    assert "approaching 0.120 m" in mode.reason
    wait_until(lambda: len(robot.path_goals) >= 2, 10, message="no approach goal")
    goal = robot.path_goals[-1]
    xs = [p.pose.position.x for p in goal.path.poses]
    ys = [p.pose.position.y for p in goal.path.poses]
    assert xs[0] == pytest.approx(0.2, abs=1e-6) and xs[-1] == pytest.approx(0.32, abs=1e-6)
    assert max(abs(y) for y in ys) < 1e-9  # straight along the heading
    assert goal.speed == pytest.approx(0.02)
    robot.drive_paths = True
    wait_until(lambda: robot.odom_x > 0.25, 10, message="the fake never drove")
    robot.approach_distance = 0.0  # from where it stopped, the foothold is in reach
    done = robot.modes.wait_for(1, lambda m: m.state_name == "ASSESS" and m.event.startswith("approach"), 10)[-1]
    assert done.event in ("approach_done", "approach_reached")
    robot.wait_state("INCHWORM", timeout=10)
    wait_until(lambda: robot.jump_goals, 10, message="no jump after the approach")
    assert robot.odom_x <= 0.32 + 1e-6  # never beyond the approach


def test_a_blocked_approach_holds_with_both_feet_held(ros, launch_node, robot):
    launch_node("switching_controller", params_file=CONFIG, params=APPROACH)
    start(ros, robot)
    robot.approach_distance, robot.standing_edge = 0.12, 0.5
    robot.assessment_mode = SurfaceAssessment.INCHWORM
    robot.wait_state("APPROACH")
    # the wheels never move (drive_paths off): no odometry progress
    hold = robot.wait_state("HOLD", timeout=10)
    assert hold.event == "approach_stalled" and "no odometry progress" in hold.reason
    assert robot.path_cancelled.wait(5)
    wait_until(lambda: [robot.feet[f][0] for f in (0, 1)] == [MagnetState.TOUCHED] * 2, 5, message=f"feet {robot.feet}")
    assert not robot.jump_goals


def test_a_measured_edge_bounds_the_lane_and_a_hold_with_room_keeps_driving(ros, launch_node, robot):
    launch_node("switching_controller", params_file=CONFIG, params=FAST)
    start(ros, robot)
    wait_until(lambda: robot.path_goals, 10, message="no track_path goal")
    assert robot.path_goals[0].path.poses[-1].pose.position.x == pytest.approx(3.0, abs=1e-6)
    # no foothold in view yet, the standing surface's edge 0.6 m ahead: drive on, shortened
    robot.standing_edge = 0.6
    robot.assessment_mode = SurfaceAssessment.HOLD
    wait_until(lambda: len(robot.path_goals) >= 2, 10, message="the path was not shortened")
    end = robot.path_goals[-1].path.poses[-1].pose.position.x
    assert end == pytest.approx(0.6 - 0.17 - 0.01, abs=1e-3)  # the front wheels stop 1 cm short
    assert robot.states()[-1] == "MOBILE"
    robot.path_outcome.set()  # the shortened lane ends at the edge: judged there
    assert robot.wait_state("ASSESS", timeout=10).event == "path_done"


def test_an_edge_measured_before_perception_lost_the_standing_surface_allows_the_approach(ros, launch_node, robot):
    launch_node("switching_controller", params_file=CONFIG, params=APPROACH)
    start(ros, robot)
    robot.odom_x = 0.1
    robot.approach_distance, robot.standing_edge = 0.12, 0.5  # the edge at odom x = 0.6
    robot.assessment_mode = SurfaceAssessment.INCHWORM
    robot.wait_state("ASSESS")
    robot.odom_x = 0.15  # (the stop took 5 cm)
    robot.standing_edge = math.nan  # now too close: perception no longer sees the standing surface
    mode = robot.wait_state("APPROACH", timeout=10)  # without the remembered edge: HOLD (not measured)
    # the remembered edge, 0.45 m ahead of where it stands: room 0.45 - 0.17 - 0.01 = 0.27 m, less if the
    # edge was placed from the odometry before x = 0.1 arrived (a capture's pose is never taken ahead)
    room = float(re.search(r"room ([0-9.]+) m", mode.reason).group(1))
    assert 0.12 <= room <= 0.27 + 1e-3, mode.reason
