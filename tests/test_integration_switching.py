"""The switching control end to end, every node in its own process, the fake Arduino on a real pty.

    ara-replay (sample bag) -> surface_assessor -> switching_controller -> robot_mode
    ara-fake-arduino (pty) <-> arduino_bridge -> magnet_state / set_magnet_mode -> switching_controller

Only the wheel tracker and the arm (track_path / inchworm_jump action servers) are fakes in the
test process, so that the test controls when a path ends and how long a jump takes; odom comes
from the test process too (a standing robot).
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest
from ara_msgs.msg import MagnetState, SurfaceAssessment
from ara_msgs.srv import SetMagnetMode
from std_srvs.srv import Trigger

from ara_harness import NodeProcess, repo_root, stop_process, wait_until

ROOT = repo_root()
sys.path.insert(0, str(ROOT / "ara_switching" / "test"))
from fake_robot import FakeRobot  # noqa: E402

SAMPLE = ROOT / "ara_bringup" / "data" / "sample_bag"
CLOUD_TOPIC = "/camera/depth_registered/points"
CONFIG = {
    "arduino_bridge": ROOT / "ara_magnet" / "config" / "arduino_bridge.yaml",
    "surface_assessor": ROOT / "ara_perception" / "config" / "surface_assessor.yaml",
    "switching_controller": ROOT / "ara_switching" / "config" / "switching_controller.yaml",
}


@pytest.fixture(scope="module")
def assessor(ros):
    """surface_assessor, shared by the tests of this module (it keeps no state between clouds)."""
    proc = NodeProcess("surface_assessor", params_file=CONFIG["surface_assessor"])
    try:
        ros.wait_for_node("surface_assessor", timeout=30)
        yield proc
    finally:
        proc.stop()


@pytest.fixture
def fake_arduino(assessor, ros, launch_node, tmp_path):
    """Start ``ara-fake-arduino`` on a pty and an arduino_bridge on it (each test its own: a bridge
    is the one owner of its link); returns (fake Arduino process, collector of magnet_state) once
    the bridge streams the firmware's telemetry."""
    procs = []

    def start(*extra):
        link = tmp_path / "arduino"
        exe = Path(sys.executable).parent / "ara-fake-arduino"
        with open(tmp_path / "fake_arduino.log", "wb") as log:  # the child keeps its own descriptor
            p = subprocess.Popen(
                [str(exe), "--link", str(link), *extra],
                stdout=log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                start_new_session=True,
            )
        procs.append(p)
        wait_until(lambda: link.exists() or p.poll() is not None, 15, message="fake Arduino never served")
        magnets = ros.collector(MagnetState, "/magnet_state", 50)
        bridge = launch_node("arduino_bridge", params_file=CONFIG["arduino_bridge"], params={"port": str(link)})
        try:
            wait_until(lambda: p.poll() is None and len(magnets.messages) > 10, 20)
        except TimeoutError:
            fake_log = (tmp_path / "fake_arduino.log").read_text(errors="replace")[-2000:]
            raise TimeoutError(
                f"no telemetry through the bridge from the fake Arduino ({len(magnets.messages)} magnet_state; "
                f"fake Arduino {'running' if p.poll() is None else f'exited {p.returncode}'}; test client "
                f"spinning: {ros.spinning()}, callback errors {ros.spin_errors!r})\n"
                f"--- fake Arduino log ---\n{fake_log}\n{bridge.describe()}"
            ) from None
        return p, magnets

    yield start
    for p in procs:
        stop_process(p)


@pytest.fixture
def robot(ros):
    fake = FakeRobot(ros, magnets=False, perception=False)
    try:
        yield fake
    finally:
        fake.close()


def bring_up(launch_node, **controller_params):
    params = {"server_wait_s": 5.0}
    params.update(controller_params)
    launch_node("switching_controller", params_file=CONFIG["switching_controller"], params=params)


def replay(launch_node, bag=SAMPLE, *extra, listeners=()):
    for collector in listeners:  # matched before the first cloud, so no assessment is missed
        collector.wait_for_publishers(1, timeout=15)
    return launch_node(
        "ara-replay", args=[str(bag), "--remap", f"{CLOUD_TOPIC}:=points", "--quiet", *extra], wait=False
    )


def trigger(ros, name):
    return ros.call(ros.client(Trigger, name), Trigger.Request(), timeout=10)


def feet_modes(magnets) -> dict:
    last = {}
    for m in magnets.messages[-20:]:
        last[m.foot] = m
    return last


def test_replayed_clouds_drive_the_mode_sequence(ros, launch_node, fake_arduino, robot, tmp_path):
    from ara_bringup.sample_bag import make_sample_bag

    # the shipped sample's generator with longer parts (8 s level, 6 s stepped, instead of 3 + 4 s):
    # on a loaded 2-core box the start, the magnet release and the jump must fit in each part
    bag = make_sample_bag(tmp_path / "bag", mobile_s=8.0, step_s=6.0)
    _, magnets = fake_arduino()
    # a loaded 2-core CI box can delay one cloud (or odometry from this process's plant) past
    # 0.5 s: the staleness rules themselves are tested below and in ara_switching with the defaults
    bring_up(launch_node, perception_timeout_s=1.0, odom_timeout_s=1.0, magnet_timeout_s=1.0)
    assessments = ros.collector(SurfaceAssessment, "/surface_assessment", 50)
    robot.wait_state("IDLE")
    replay(launch_node, bag, listeners=(assessments, magnets, robot.modes))
    assessments.wait_for(1, lambda a: a.mode == SurfaceAssessment.MOBILE, timeout=20)
    res = wait_until(lambda: (r := trigger(ros, "start_mission")).success and r, 3, interval=0.1)
    assert res.success, res.message
    robot.wait_state("MOBILE")
    # the mission released both magnets through the bridge and the firmware before driving
    wait_until(lambda: robot.path_goals, 10, message="no track_path goal")
    # (the 1 mm gap is a PID setpoint: the firmware reports MOVING while it corrects a drift, so
    # the check is the requested mode, and that each foot did reach UNTOUCHED)
    assert {f: m.requested_mode for f, m in feet_modes(magnets).items()} == {
        0: MagnetState.UNTOUCHED,
        1: MagnetState.UNTOUCHED,
    }
    # (the last foot's UNTOUCHED state can reach this process after the path goal does: two topics,
    # no order between them)
    wait_until(
        lambda: {m.foot for m in magnets.messages if m.mode == MagnetState.UNTOUCHED} == {0, 1},
        10,
        message="a foot never reported UNTOUCHED",
    )
    # the bag's second part: the plate ahead is 7 cm lower -> stop, assess, worm onto it
    robot.wait_state("ASSESS", timeout=20)
    robot.wait_state("INCHWORM", timeout=10)
    wait_until(lambda: len(robot.jump_goals) >= 2, 10, message="jump steps missing")
    target = robot.jump_goals[0].target_foot_pose
    assert target.header.frame_id == "base_link"
    assert target.pose.position.z == pytest.approx(-0.07, abs=0.015)  # perception's foothold, 7 cm down
    inch = [a for a in assessments.messages if a.mode == SurfaceAssessment.INCHWORM]
    assert inch and all(a.plane_available and a.area_available and not a.height_available for a in inch)
    # the lead goal's free yaw keeps the turned foot rectangle (0.28 x 0.24 m) within the clearance
    # perception measured around the deciding foothold; the follow step leaves it to the planner (0)
    half_diagonal = 0.5 * math.hypot(0.28, 0.24)
    lead = robot.jump_goals[0].yaw_tolerance
    assert lead > 0 and any(lead == pytest.approx(a.foot_clearance / half_diagonal, rel=1e-6) for a in inch)
    assert robot.jump_goals[1].yaw_tolerance == 0.0
    # the jump done, the controller drives on the new surface; then the bag ends: stale -> HOLD
    hold = robot.wait_state("HOLD", timeout=20)
    names = robot.states()
    assert names[:5] == ["IDLE", "MOBILE", "ASSESS", "INCHWORM", "MOBILE"], names
    assert hold.event == "stale_input" and "surface_assessment" in hold.reason
    # HOLD holds: both arrays back to TOUCHED, confirmed by the firmware's telemetry
    wait_until(
        lambda: {f: m.mode for f, m in feet_modes(magnets).items()} == {0: MagnetState.TOUCHED, 1: MagnetState.TOUCHED},
        10,
        message="magnets not held",
    )


def test_stale_cloud_stream_holds(ros, launch_node, fake_arduino, robot, tmp_path):
    from ara_bringup.sample_bag import make_sample_bag

    flat = make_sample_bag(tmp_path / "flat", mobile_s=2.0, step_s=0.0)
    fake_arduino()
    # the default 0.5 s perception timeout is what this test checks; odometry comes from this
    # (loaded) test process, whose stalls must not be the stale input that stops the robot first
    bring_up(launch_node, odom_timeout_s=1.0, magnet_timeout_s=1.0)
    assessments = ros.collector(SurfaceAssessment, "/surface_assessment", 50)
    live = replay(launch_node, flat, "--loop", listeners=(assessments,))
    assessments.wait_for(2, timeout=20)
    wait_until(lambda: trigger(ros, "start_mission").success, 5, interval=0.1)
    robot.wait_state("MOBILE")
    live.stop()
    # the camera keeps streaming, but its frames carry their old capture stamps
    assessments.clear()
    replay(launch_node, flat, "--loop", "--keep-stamps")
    hold = robot.wait_state("HOLD", timeout=10)
    assert hold.event == "stale_input" and "surface_assessment stale" in hold.reason
    assessments.wait_for(3, timeout=10)  # the stream is alive: only its content is stale
    res = trigger(ros, "resume_mission")
    assert not res.success and "stale" in res.message


def test_refused_magnet_release_holds_with_nothing_released(ros, launch_node, fake_arduino, robot, tmp_path):
    from ara_bringup.sample_bag import make_sample_bag

    flat = make_sample_bag(tmp_path / "flat", mobile_s=2.0, step_s=0.0)
    _, magnets = fake_arduino("--off-surface", "1")  # the rear foot hangs over nothing
    bring_up(launch_node)
    assessments = ros.collector(SurfaceAssessment, "/surface_assessment", 50)
    replay(launch_node, flat, "--loop", listeners=(assessments, magnets))
    assessments.wait_for(2, timeout=20)
    magnets.wait_for(10, timeout=10)
    # (until the controller itself has fresh perception, start is refused with "cannot start: ...")
    res = wait_until(lambda: "cannot start" not in (r := trigger(ros, "start_mission")).message and r, 10, interval=0.1)
    assert not res.success and "not confirmed on a surface" in res.message
    hold = robot.wait_state("HOLD")
    assert hold.event == "magnet_refused"
    # the bridge's and the firmware's interlocks refuse it too, when asked directly
    req = SetMagnetMode.Request(foot=MagnetState.FRONT, mode=MagnetState.UNTOUCHED, setpoint_mm=-1.0, timeout_s=2.0)
    ans = ros.call(ros.client(SetMagnetMode, "/set_magnet_mode"), req, timeout=10)
    assert not ans.success and "interlock" in ans.message
    # nothing was released, ever: both arrays TOUCHED, never asked for anything else
    magnets.clear()
    magnets.wait_for(20, timeout=5)
    assert all(m.mode == MagnetState.TOUCHED and m.requested_mode == MagnetState.TOUCHED for m in magnets.messages)
    assert not robot.path_goals


def test_serial_link_dropped_mid_jump_holds(ros, launch_node, fake_arduino, robot, tmp_path):
    from ara_bringup.sample_bag import make_sample_bag

    # longer parts than the shipped sample's 3 + 4 s, as in the first test: the start, the release
    # and the drive to the step must fit in the level part on a loaded machine
    bag = make_sample_bag(tmp_path / "bag", mobile_s=8.0, step_s=6.0)
    ard, _ = fake_arduino()
    bring_up(launch_node, perception_timeout_s=1.0, odom_timeout_s=1.0)
    robot.jump_delay_s = 60.0  # the arm is still moving when the link goes
    assessments = ros.collector(SurfaceAssessment, "/surface_assessment", 50)
    replay(launch_node, bag, listeners=(assessments, robot.modes))
    assessments.wait_for(1, lambda a: a.mode == SurfaceAssessment.MOBILE, timeout=20)
    wait_until(lambda: trigger(ros, "start_mission").success, 3, interval=0.1)
    robot.wait_state("INCHWORM", timeout=20)
    wait_until(lambda: robot.jump_goals, 5)
    ard.kill()  # the USB cable comes out
    hold = robot.wait_state("HOLD", timeout=5)
    assert hold.previous_state == 3 and hold.event in ("stale_input", "magnet_fault"), hold
    assert "magnet" in hold.reason
    # the jump goal was cancelled, not left running
    assert robot.jump_cancelled.wait(5) and len(robot.jump_goals) == 1
    res = trigger(ros, "resume_mission")
    assert not res.success and "magnet" in res.message
