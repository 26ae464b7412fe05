"""mobile_tracker over DDS: a closed loop with a simulated plant in its own process.

The plant (test/nodes/diff_drive_plant.py) publishes ``odom`` from a DiffDriveSim driven by the
node's ``cmd_vel``; the test sends
``track_path`` goals, and checks success, the stale-odometry stop, cancel, enable/disable,
invalid goals and parameter refusal.
"""

import itertools
import math
import time
from pathlib import Path as FsPath

import pytest
from action_msgs.msg import GoalStatus
from ara_msgs.action import TrackPath
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as PathMsg
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from std_srvs.srv import SetBool

from ara_harness import wait_until
from ara_harness.plant import PlantProcess

CONFIG = FsPath(__file__).resolve().parents[1] / "config" / "mobile_tracker.yaml"


def _path_msg(points):
    msg = PathMsg()
    msg.header.frame_id = "odom"
    for x, y in points:
        ps = PoseStamped()
        ps.header.frame_id = "odom"
        ps.pose.position.x, ps.pose.position.y = float(x), float(y)
        ps.pose.orientation.w = 1.0
        msg.poses.append(ps)
    return msg


def _goal(points, speed=0.1):
    g = TrackPath.Goal()
    g.path = _path_msg(points)
    g.speed = speed
    return g


_COUNT = itertools.count()


@pytest.fixture
def setup(ros, launch_node):
    ns = f"/mobile_tracker_test{next(_COUNT)}"
    node = launch_node("mobile_tracker", namespace=ns, params_file=CONFIG)
    plant = PlantProcess(ros, launch_node, ns, output="odom", seed=2, slip_std=0.005, lateral_creep_std=0.0005)
    client = ros.action_client(TrackPath, f"{ns}/track_path")
    yield ns, node, plant, client


def test_tracks_a_path_with_a_corner_over_dds(ros, setup):
    ns, node, plant, client = setup
    feedback = []
    ok, res = ros.send_goal(
        client,
        _goal([[0, 0], [0.3, 0], [0.3, 0.2]], speed=0.2),
        feedback_cb=lambda fb: feedback.append(fb.feedback),
        timeout=40,
    )
    assert ok and res.status == GoalStatus.STATUS_SUCCEEDED, res.result.message
    r = res.result
    assert r.success and r.message == "arrived"
    # Accuracy is not this test's business: DDS latency on a loaded 2-core machine is in this loop
    # (on this path 0.15 s of it gives 14 mm rms, 0.3 s 30 mm, and a clean-clone run under load once
    # 103 mm rms, 246 mm max, still arriving). The tracker's own accuracy (~1 mm) is measured by the
    # simulator benchmarks and test_tracker.py; here: the goal is tracked and reached over
    # DDS, the cross-track figures are reported, and the robot never runs away from the path.
    assert 0.0 <= r.rms_cross_track_error <= r.max_cross_track_error < 0.4
    assert r.final_error < 0.01
    x, y, _ = plant.settled_pose()
    assert math.hypot(x - 0.3, y - 0.2) < 0.012  # the plant really went there
    assert len(feedback) > 10 and feedback[-1].progress > 0.8
    # wheels stopped at the end (the zero twist may arrive just after the result)
    wait_until(lambda: plant.last_cmd()[1:] == (0.0, 0.0), 2, message="zero twist at the end")


def test_stale_odometry_stops_then_cancel(ros, setup):
    ns, node, plant, client = setup
    handle = ros.send_goal_handle(client, _goal([[0, 0], [2.0, 0]]))
    assert handle.accepted
    wait_until(lambda: plant.last_cmd() is not None and plant.last_cmd()[1] > 0.05, 10, message="moving")
    t_stop = plant.set_publishing(False)  # the plant's clock: CLOCK_MONOTONIC, as this process's
    wait_until(lambda: plant.last_cmd()[1] == 0.0 and plant.last_cmd()[0] > t_stop, 2, message="stopped")
    with plant.lock:
        first_zero = min(c[0] for c in plant.cmds if c[0] > t_stop and c[1] == 0.0)
    # the 200 ms timeout, + a control tick and scheduling slack on a loaded 2-core machine (the
    # order is the property: no stop before the timeout would mean a stale-odometry bug elsewhere)
    assert first_zero - t_stop < 0.2 + 0.4
    t_seen = time.monotonic()
    time.sleep(0.3)  # observe that no motion command follows while odometry is stale
    with plant.lock:
        assert all(c[1] == 0.0 for c in plant.cmds if c[0] > t_seen)
    plant.set_publishing(True)
    wait_until(lambda: plant.last_cmd()[1] > 0.05, 5, message="resumed")
    cancel = ros.wait(handle.cancel_goal_async(), 10, "cancel")
    assert len(cancel.goals_canceling) == 1
    res = ros.wait(handle.get_result_async(), 10, "result")
    assert res.status == GoalStatus.STATUS_CANCELED and not res.result.success
    wait_until(lambda: plant.last_cmd()[1:] == (0.0, 0.0), 2, message="stopped after cancel")
    x, _, _ = plant.settled_pose()
    assert 0.0 < x < 1.0


def test_enable_disable_invalid_goals_and_parameters(ros, setup):
    ns, node, plant, client = setup
    enable = ros.client(SetBool, f"{ns}/enable")
    first = ros.send_goal_handle(client, _goal([[0, 0], [2.0, 0]]))
    wait_until(lambda: plant.last_cmd() is not None and plant.last_cmd()[1] > 0.05, 10, message="moving")
    handle = ros.send_goal_handle(client, _goal([[0, 0], [2.0, 0]]))  # preempts the first
    res = ros.wait(first.get_result_async(), 10, "preempted result")
    assert res.status == GoalStatus.STATUS_ABORTED and "preempted" in res.result.message
    wait_until(lambda: plant.last_cmd()[1] > 0.05, 10, message="moving on the second goal")
    assert ros.call(enable, SetBool.Request(data=False)).success
    res = ros.wait(handle.get_result_async(), 10, "result")
    assert res.status == GoalStatus.STATUS_ABORTED and "disabled" in res.result.message
    wait_until(lambda: plant.last_cmd()[1:] == (0.0, 0.0), 2, message="zero twist after disable")
    ok, _ = ros.send_goal(client, _goal([[0, 0], [1, 0]]))
    assert not ok  # rejected while disabled
    assert ros.call(enable, SetBool.Request(data=True)).success
    ok, res = ros.send_goal(client, _goal([[0.5, 0.5]]))
    assert ok and res.status == GoalStatus.STATUS_ABORTED and "at least 2" in res.result.message
    ok, res = ros.send_goal(client, _goal([[0, 0], [float("nan"), 1.0], [1, 0]]))
    assert ok and not res.result.success and "not finite" in res.result.message
    ok, res = ros.send_goal(client, _goal([[0, 0], [1, 0]], speed=3.0))
    assert ok and not res.result.success and "speed" in res.result.message
    bad = _goal([[0, 0], [1, 0]])
    bad.path.header.frame_id = "map"
    ok, res = ros.send_goal(client, bad)
    assert ok and not res.result.success and "frame" in res.result.message

    setp = ros.client(SetParameters, f"{ns}/mobile_tracker/set_parameters")

    def set_param(name, value):
        v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
        return ros.call(setp, SetParameters.Request(parameters=[Parameter(name=name, value=v)])).results[0]

    r = set_param("odom_timeout", -1.0)
    assert not r.successful and "odom_timeout" in r.reason
    r = set_param("turn_exit_angle", 1.2)  # above turn_in_place_angle: the core refuses it
    assert not r.successful and "turn_exit_angle" in r.reason
    assert set_param("heading_kp", 5.0).successful
    assert node.alive()
