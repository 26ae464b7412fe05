"""inchworm_planner + arm_driver as separate processes over DDS, with a fake set_magnet_mode here."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest
from ara_harness import wait_until
from ara_msgs.action import InchwormJump
from ara_msgs.msg import MagnetState
from ara_msgs.srv import SetMagnetMode
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import MarkerArray

from ara_inchworm.configurations import MOBILE
from ara_inchworm.dynamixel_protocol import load_model
from ara_inchworm.fake_dynamixel import FakeDynamixelProcess
from ara_inchworm.robot_model import default_model, swap_base

PKG = Path(__file__).resolve().parent.parent
PLANNER_CFG = PKG / "config" / "inchworm_planner.yaml"
DRIVER_CFG = PKG / "config" / "arm_driver.yaml"
M = default_model()
FRONT, REAR = MagnetState.FRONT, MagnetState.REAR


class FakeMagnets:
    """set_magnet_mode + magnet_state: every command is reached at once unless scripted to fail."""

    def __init__(self, ros):
        self.ros = ros
        self.mode = {FRONT: MagnetState.UNTOUCHED, REAR: MagnetState.UNTOUCHED}
        self.calls: list[tuple[int, int]] = []
        self.fail: set[tuple[int, int]] = set()
        self.lock = threading.Lock()
        self.srv = ros.node.create_service(SetMagnetMode, "set_magnet_mode", self._serve)
        self.pub = ros.node.create_publisher(MagnetState, "magnet_state", 10)
        self.timer = ros.node.create_timer(0.05, self._publish)

    def _state(self, foot):
        return MagnetState(foot=foot, mode=self.mode[foot], requested_mode=self.mode[foot], on_surface=True)

    def _serve(self, req, resp):
        with self.lock:
            self.calls.append((req.foot, req.mode))
            if (req.foot, req.mode) in self.fail:
                resp.success, resp.message = False, "scripted: sensor out of range"
            else:
                self.mode[req.foot] = req.mode
                resp.success, resp.message = True, "reached"
            resp.state = self._state(req.foot)
        return resp

    def _publish(self):
        with self.lock:
            for f in (FRONT, REAR):
                self.pub.publish(self._state(f))

    def close(self):
        self.ros.destroy(self.timer, self.srv, self.pub)


@pytest.fixture
def magnets(ros):
    fm = FakeMagnets(ros)
    yield fm
    fm.close()


@pytest.fixture
def stack(launch_node):
    launch_node("arm_driver", params_file=DRIVER_CFG, params={"sim_speed": 8.0})
    launch_node("inchworm_planner", params_file=PLANNER_CFG)


def target(frame, x, y=0.0, z=0.0):
    p = PoseStamped()
    p.header.frame_id = frame
    p.pose.position.x, p.pose.position.y, p.pose.position.z = x, y, z
    p.pose.orientation.w = 1.0  # flat, z = the surface normal
    return p


def _joints(m):
    return np.array([m.position[list(m.name).index(n)] for n in M.joint_names])


def latest_joints(js):
    return _joints(js.wait_for(1)[-1])


def settled_joints(js, still: int = 5, timeout: float = 5.0):
    """The joints once the arm is at rest: the newest ``still`` joint_states agree.

    An action's result and joint_states are two streams with no order between them: at the result,
    the newest joint_states received can still be one from before the last motion (seen under load).
    An arm that never comes to rest fails here.
    """
    deadline = time.monotonic() + timeout
    while True:
        qs = [_joints(m) for m in js.messages[-still:]]
        if len(qs) == still and all(np.allclose(q, qs[-1], rtol=0.0, atol=1e-9) for q in qs):
            return qs[-1]
        if time.monotonic() > deadline:
            raise AssertionError(f"the arm did not come to rest within {timeout} s: last joints {qs}")
        time.sleep(0.02)


def test_arm_driver_follows_rejects_and_refuses_parameters(ros, launch_node):
    launch_node("arm_driver", params_file=DRIVER_CFG, params={"sim_speed": 4.0})
    js = ros.collector(JointState, "joint_states")
    status = ros.collector(DiagnosticStatus, "arm_status")
    q0 = latest_joints(js)
    np.testing.assert_allclose(q0, MOBILE, atol=1e-9)
    pub = ros.publisher(JointTrajectory, "arm_trajectory")
    ros.wait_for_subscribers(pub)
    msg = JointTrajectory(joint_names=list(M.joint_names))
    goal = q0.copy()
    goal[1] += 0.3
    for t, q in ((0.0, q0), (1.0, goal)):
        pt = JointTrajectoryPoint(positions=[float(v) for v in q])
        pt.time_from_start.sec, pt.time_from_start.nanosec = int(t), 0
        msg.points.append(pt)
    pub.publish(msg)
    status.wait_for(1, lambda s: s.message == "done", timeout=10)
    js.wait_for(1, lambda m: np.max(np.abs(np.array(m.position) - goal)) <= 0.0101, timeout=5)
    # Garbage: unknown joints, then a jump away from the arm: rejected, nothing moves, still alive.
    bad = JointTrajectory(joint_names=["a", "b", "c", "d", "e", "f"], points=msg.points)
    pub.publish(bad)
    status.wait_for(1, lambda s: s.message.startswith("rejected") and "names" in s.message)
    far = JointTrajectory(joint_names=list(M.joint_names), points=[msg.points[0]])
    pub.publish(far)
    status.wait_for(1, lambda s: "current position" in s.message)
    js.clear()
    np.testing.assert_allclose(latest_joints(js), goal, atol=0.0101)
    client = ros.client(SetParameters, "/arm_driver/set_parameters")
    req = SetParameters.Request(
        parameters=[
            Parameter(name="sim_speed", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=500.0))
        ]
    )
    res = ros.call(client, req).results[0]
    assert not res.successful and "sim_speed" in res.reason


def test_plan_only_returns_a_trajectory_and_markers(ros, stack, magnets):
    js = ros.collector(JointState, "joint_states")
    markers = ros.collector(MarkerArray, "planned_path_markers")
    q0 = latest_joints(js)
    client = ros.action_client(InchwormJump, "inchworm_jump")
    goal = InchwormJump.Goal(moving_foot=FRONT, plan_only=True, target_foot_pose=target("foot_rear", 0.35, 0, -0.07))
    accepted, res = ros.send_goal(client, goal, timeout=30)
    assert accepted
    r = res.result
    assert r.success, r.message
    pts = r.executed_trajectory.points
    assert len(pts) > 2 and r.planning_time_s > 0
    np.testing.assert_allclose(pts[0].positions, q0, atol=1e-9)
    # The last point puts the front foot flat at 0.35 m ahead, 7 cm down (rear foot's URDF: x backwards).
    tip = M.fk(np.array(pts[-1].positions))
    np.testing.assert_allclose(tip[:3, 3], [-0.35, 0, -0.07], atol=0.01)
    assert tip[2, 2] < -0.999
    m = markers.wait_for(1, lambda a: a.markers and len(a.markers[0].points) == len(pts))[-1]
    assert m.markers[0].header.frame_id == "foot_rear"
    assert m.markers[0].points[-1].x == pytest.approx(0.35, abs=0.01)
    assert not magnets.calls  # plan_only moves nothing, commands nothing
    # A target in a frame the planner does not know is refused with the reason.
    bad = InchwormJump.Goal(moving_foot=FRONT, target_foot_pose=target("camera_link", 0.3))
    accepted, res = ros.send_goal(client, bad)
    assert accepted and not res.result.success and "camera_link" in res.result.message
    accepted, _ = ros.send_goal(client, InchwormJump.Goal(moving_foot=7, target_foot_pose=target("foot_rear", 0.3)))
    assert not accepted
    # A goal's free-yaw bound must be >= 0 (0: the parameter)
    bad = InchwormJump.Goal(
        moving_foot=FRONT, target_foot_pose=target("foot_rear", 0.3), plan_only=True, yaw_tolerance=-0.2
    )
    accepted, res = ros.send_goal(client, bad)
    assert accepted and not res.result.success and "yaw_tolerance" in res.result.message
    # Parameter updates are checked: a bogus sequence and an out-of-range offset are refused.
    params = ros.client(SetParameters, "/inchworm_planner/set_parameters")
    req = SetParameters.Request(
        parameters=[
            Parameter(name="sequence", value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="bogus"))
        ]
    )
    r1 = ros.call(params, req).results[0]
    assert not r1.successful and "sequence" in r1.reason
    seven = ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=[1.0] * 7)
    req = SetParameters.Request(parameters=[Parameter(name="obstacles", value=seven)])
    r2 = ros.call(params, req).results[0]
    assert not r2.successful and "10 numbers" in r2.reason
    req = SetParameters.Request(
        parameters=[
            Parameter(
                name="ik_clock", value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="sundial")
            )
        ]
    )
    r3 = ros.call(params, req).results[0]
    assert not r3.successful and "ik_clock" in r3.reason
    req = SetParameters.Request(
        parameters=[
            Parameter(name="attempt_time", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=1.0))
        ]
    )
    assert ros.call(params, req).results[0].successful
    req = SetParameters.Request(
        parameters=[
            Parameter(name="ik_clock", value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="wall"))
        ]
    )
    assert ros.call(params, req).results[0].successful


def test_lead_and_follow_steps_move_the_feet_and_sequence_the_magnets(ros, stack, magnets):
    js = ros.collector(JointState, "joint_states")
    client = ros.action_client(InchwormJump, "inchworm_jump")
    feedback = []
    lead = InchwormJump.Goal(moving_foot=FRONT, target_foot_pose=target("base_link", -0.11 + 0.38))
    accepted, res = ros.send_goal(client, lead, feedback_cb=lambda f: feedback.append(f.feedback.phase), timeout=60)
    assert accepted and res.result.success, res.result.message
    assert magnets.calls == [(REAR, MagnetState.TOUCHED), (FRONT, MagnetState.TOUCHED)]
    assert {"touch_standing", "p_conv", "to_target", "touch_moving"} <= set(feedback)
    tip = M.fk(settled_joints(js))
    np.testing.assert_allclose(tip[:3, 3], [-0.38, 0, 0], atol=0.01)
    # The follow step: the rear foot (TOUCHED now) comes to 0.22 m behind the front foot.
    wait_until(lambda: magnets.mode[FRONT] == MagnetState.TOUCHED, 2)
    magnets.calls.clear()
    follow = InchwormJump.Goal(moving_foot=REAR, target_foot_pose=target("foot_front", -0.22))
    accepted, res = ros.send_goal(client, follow, timeout=60)
    assert accepted and res.result.success, res.result.message
    assert magnets.calls == [
        (FRONT, MagnetState.TOUCHED),
        (REAR, MagnetState.UNTOUCHED),
        (REAR, MagnetState.UNTOUCHED),
        (FRONT, MagnetState.UNTOUCHED),
    ]
    q_front_base = swap_base(M, settled_joints(js))
    np.testing.assert_allclose(M.fk(q_front_base)[:3, 3], [-0.22, 0, 0], atol=0.01)


def test_failed_touch_never_releases_the_standing_foot(ros, stack, magnets):
    magnets.fail.add((FRONT, MagnetState.TOUCHED))
    client = ros.action_client(InchwormJump, "inchworm_jump")
    goal = InchwormJump.Goal(moving_foot=FRONT, target_foot_pose=target("foot_rear", 0.33))
    accepted, res = ros.send_goal(client, goal, timeout=60)
    assert accepted and not res.result.success
    assert "stopped safely" in res.result.message and "REAR" in res.result.message
    assert (REAR, MagnetState.UNTOUCHED) not in magnets.calls
    assert magnets.mode[REAR] == MagnetState.TOUCHED


def full_jump_ends_in_the_mobile_configuration(ros, magnets, js, timeout: float) -> None:
    """One ``sequence: full`` goal: the magnets in the interlock's order, the rear foot landed beside the
    front one (the mobile configuration with the front foot as the base)."""
    client = ros.action_client(InchwormJump, "inchworm_jump")
    goal = InchwormJump.Goal(moving_foot=FRONT, target_foot_pose=target("foot_rear", 0.36))
    accepted, res = ros.send_goal(client, goal, timeout=timeout)
    assert accepted and res.result.success, res.result.message
    assert magnets.calls == [
        (REAR, MagnetState.TOUCHED),
        (FRONT, MagnetState.TOUCHED),
        (REAR, MagnetState.UNTOUCHED),
        (REAR, MagnetState.UNTOUCHED),
        (FRONT, MagnetState.UNTOUCHED),
    ]
    q_front_base = swap_base(M, settled_joints(js))
    np.testing.assert_allclose(M.fk(q_front_base)[:3, 3], M.fk(np.array(MOBILE))[:3, 3], atol=0.01)


def test_full_sequence_in_one_goal_ends_in_the_mobile_configuration(ros, launch_node, magnets):
    launch_node("arm_driver", params_file=DRIVER_CFG, params={"sim_speed": 8.0})
    launch_node("inchworm_planner", params_file=PLANNER_CFG, params={"sequence": "full"})
    full_jump_ends_in_the_mobile_configuration(ros, magnets, ros.collector(JointState, "joint_states"), 90)


def test_cancel_mid_motion_stops_the_arm_and_releases_nothing(ros, launch_node, magnets):
    launch_node("arm_driver", params_file=DRIVER_CFG, params={"sim_speed": 1.0})
    launch_node("inchworm_planner", params_file=PLANNER_CFG)
    js = ros.collector(JointState, "joint_states")
    client = ros.action_client(InchwormJump, "inchworm_jump")
    phases = []
    goal = InchwormJump.Goal(moving_foot=FRONT, target_foot_pose=target("foot_rear", 0.36))
    handle = ros.send_goal_handle(client, goal, feedback_cb=lambda f: phases.append(f.feedback.phase))
    assert handle.accepted
    wait_until(lambda: "p_conv" in phases, 20)
    js.clear()
    js.wait_for(5)  # moving
    ros.wait(handle.cancel_goal_async(), 10)
    res = ros.wait(handle.get_result_async(), 20)
    assert not res.result.success and "cancel" in res.result.message
    assert magnets.calls == [(REAR, MagnetState.TOUCHED)]
    # The arm holds still after the cancel (once the joint_states in flight at the result are in).
    q1 = settled_joints(js)
    js.clear()
    js.wait_for(10)
    np.testing.assert_allclose(latest_joints(js), q1, atol=1e-6)


# ---- backend: dynamixel, on ara-fake-dynamixel (a pty) ------------------------------------------------------
# The jump end to end on the servo bus, and every servo fault ending with the arm held and the jump
# failed safely (the standing foot's magnet is never released).
PRO = load_model("pro_plus")
SPEED = 8.0
# Servo time per wall time in the fault tests: the move to P_conv lasts about 1 s of wall time, several
# comm_timeout_s (a dropped servo shows only after that), so the fault lands in the motion it must stop.
FAULT_SPEED = 2.0


def _bus(tmp_path, speed):
    b = FakeDynamixelProcess(
        tmp_path / "ttyDXL", speed=speed, initial_ticks=[round(v * PRO.position_ticks_per_rad) for v in MOBILE]
    )
    b.speed = speed  # the driver's sim_speed must match the bus's
    return b


@pytest.fixture
def bus(tmp_path):
    b = _bus(tmp_path, SPEED)
    yield b
    b.stop()


@pytest.fixture
def fault_bus(tmp_path):
    b = _bus(tmp_path, FAULT_SPEED)
    yield b
    b.stop()


def driver(launch_node, bus, sequence="two_step", **params):
    # goal_tolerance 0.002 rad: "done" once the servos are at the end (they lag the streamed goals by up
    # to a cycle); with 0.01 rad the next phase planned from joints up to 4 mm off at the foot, and the
    # swing's lying foot then dug past the 2 mm contact slack ("start configuration in collision")
    p = {
        "backend": "dynamixel",
        "port": bus.link,
        "sim_speed": bus.speed,
        "comm_timeout_s": 0.3,
        "reconnect_interval_s": 0.2,
        "goal_tolerance": 0.002,
    }
    p.update(params)
    launch_node("arm_driver", params_file=DRIVER_CFG, params=p)
    launch_node("inchworm_planner", params_file=PLANNER_CFG, params={"sequence": sequence})


def test_full_jump_on_the_dynamixel_bus(ros, launch_node, bus, magnets):
    driver(launch_node, bus, sequence="full")
    js = ros.collector(JointState, "joint_states")
    m = js.wait_for(1)[-1]
    assert len(m.velocity) == 6 and len(m.effort) == 6 and all(e > 0 for e in m.effort)  # currents [A]
    full_jump_ends_in_the_mobile_configuration(ros, magnets, js, 120)


def _jump_with_fault(ros, bus, magnets, command, expect, before_hold=None):
    """A lead step; ``command`` goes to the fake bus once joint_states show the arm moving to P_conv. The
    jump must fail with ``expect`` in its message, the standing (rear) foot stays TOUCHED, and the arm holds
    (checked after ``before_hold()``, if given)."""
    js = ros.collector(JointState, "joint_states")
    status = ros.collector(DiagnosticStatus, "arm_status")
    client = ros.action_client(InchwormJump, "inchworm_jump")
    phases = []
    goal = InchwormJump.Goal(moving_foot=FRONT, target_foot_pose=target("base_link", -0.11 + 0.38))
    handle = ros.send_goal_handle(client, goal, feedback_cb=lambda f: phases.append(f.feedback.phase))
    assert handle.accepted
    wait_until(lambda: "p_conv" in phases, 30)
    status.wait_for(1, lambda s: s.message == "executing", timeout=30)
    q_rest = _joints(js.wait_for(1)[0])
    js.wait_for(1, lambda m: np.max(np.abs(_joints(m) - q_rest)) > 0.01, timeout=30)  # moving
    bus.send(command)
    res = ros.wait(handle.get_result_async(), 60)
    msg = res.result.message
    assert not res.result.success
    # Mid-motion the driver reports ``fault: <cause>``. Should the move end before the fault shows (a
    # dropped servo is a fault comm_timeout_s after its last answer; a starved machine can finish the
    # move first), the next trajectory is refused with the same cause: either way the jump stops on it.
    assert expect in msg and ("arm_driver: fault" in msg or "arm_driver: rejected: servo fault" in msg), msg
    assert (REAR, MagnetState.UNTOUCHED) not in magnets.calls and magnets.mode[REAR] == MagnetState.TOUCHED
    assert (FRONT, MagnetState.TOUCHED) not in magnets.calls
    if before_hold is not None:
        before_hold()
    q1 = settled_joints(js)
    js.clear()
    js.wait_for(15)  # nothing moves without a new goal
    for m in js.messages:
        np.testing.assert_allclose([m.position[list(m.name).index(n)] for n in M.joint_names], q1, atol=2e-4)
    return js, status, q1


def _trajectory(q0, dq, duration=1.0):
    msg = JointTrajectory(joint_names=list(M.joint_names))
    for t, q in ((0.0, q0), (duration, q0 + dq)):
        pt = JointTrajectoryPoint(positions=[float(v) for v in q])
        pt.time_from_start.sec, pt.time_from_start.nanosec = int(t), int((t % 1) * 1e9)
        msg.points.append(pt)
    return msg


def test_hardware_error_fails_the_jump_and_blocks_motion_until_cleared(ros, launch_node, fault_bus, magnets):
    bus = fault_bus
    driver(launch_node, bus)
    diag = ros.collector(DiagnosticArray, "diagnostics")
    js, status, q1 = _jump_with_fault(
        ros, bus, magnets, "error 3 overheating", "servo id 3 (link_02__link_03) hardware error overheating"
    )
    d = diag.wait_for(1, lambda a: a.status and a.status[0].level == DiagnosticStatus.ERROR, timeout=10)[-1]
    assert "overheating" in d.status[0].message
    assert any(kv.key.startswith("id 3") and "0x04" in kv.value for kv in d.status[0].values)
    pub = ros.publisher(JointTrajectory, "arm_trajectory")
    ros.wait_for_subscribers(pub)
    dq = np.array([0.0, 0.1, 0.0, 0.0, 0.0, 0.0])
    pub.publish(_trajectory(q1, dq))
    status.wait_for(1, lambda s: s.message.startswith("rejected: servo fault") and "overheating" in s.message)
    status.clear()
    bus.send("clear 3")  # the servo rebooted: the next goal re-arms the bus
    wait_until(
        lambda: (
            pub.publish(_trajectory(q1, dq)),
            status.messages and status.messages[-1].message in ("executing", "done"),
        )[1],
        15,
        interval=0.3,
    )
    status.wait_for(1, lambda s: s.message == "done", timeout=15)
    m = js.messages[-1]
    np.testing.assert_allclose([m.position[list(m.name).index(n)] for n in M.joint_names], q1 + dq, atol=0.011)


@pytest.mark.parametrize(
    ("command", "expect"),
    [
        ("drop 5", "servo id 5 (link_04__link_05) not answering"),
        (f"move 4 {round((M.lower[3] - 0.1) * PRO.position_ticks_per_rad)}", "outside its limits"),
    ],
    ids=["servo_dropping_off", "position_outside_the_limits"],
)
def test_servo_fault_fails_the_jump(ros, launch_node, fault_bus, magnets, command, expect):
    driver(launch_node, fault_bus)
    _jump_with_fault(ros, fault_bus, magnets, command, expect)


def test_lost_port_fails_the_jump_and_the_driver_reconnects(ros, launch_node, fault_bus, magnets):
    bus = fault_bus
    driver(launch_node, bus)
    diag = ros.collector(DiagnosticArray, "diagnostics")

    def reconnected(a):
        vals = {kv.key: kv.value for kv in a.status[0].values}
        return vals.get("connected") == "True" and int(vals.get("reconnects", "0")) >= 1 and vals.get("fault")

    # while the port is away, joint_states keep the last reading and the servos finish their last goal
    # (one control cycle ahead): the hold is checked once the port is back, still faulted
    _jump_with_fault(
        ros, bus, magnets, "close 1.5", "lost", before_hold=lambda: diag.wait_for(1, reconnected, timeout=20)
    )
    # a new jump goal re-arms the bus and runs
    magnets.calls.clear()
    client = ros.action_client(InchwormJump, "inchworm_jump")
    goal = InchwormJump.Goal(moving_foot=FRONT, target_foot_pose=target("base_link", -0.11 + 0.38))
    accepted, res = ros.send_goal(client, goal, timeout=90)
    assert accepted and res.result.success, res.result.message
