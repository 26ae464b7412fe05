"""The mobile chain over DDS, three processes: plant (test/nodes/diff_drive_plant.py) ->
wheel_joint_states + imu -> odometry -> odom -> mobile_tracker -> cmd_vel -> plant."""

import math
from pathlib import Path as FsPath

from action_msgs.msg import GoalStatus
from ara_msgs.action import TrackPath
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg

from ara_harness import wait_until
from ara_harness.plant import PlantProcess

CONFIG = FsPath(__file__).resolve().parents[1] / "config"
NS = "/mobile_chain_test"


def test_drive_an_l_path_through_odometry_and_tracker(ros, launch_node):
    launch_node("odometry", namespace=NS, params_file=CONFIG / "odometry.yaml")
    launch_node("mobile_tracker", namespace=NS, params_file=CONFIG / "mobile_tracker.yaml")
    odom = ros.collector(Odometry, f"{NS}/odom")
    # the config's geometry (0.05 m wheels, 0.30 m track); 1 % slip the odometry cannot see; the
    # firmware's command watchdog (ara_magnet): wheels stop when cmd_vel stops for 0.5 s
    plant = PlantProcess(
        ros,
        launch_node,
        NS,
        output="wheels",
        seed=4,
        slip_mean=0.01,
        slip_std=0.005,
        lateral_creep_std=0.0005,
        watchdog_s=0.5,
    )
    odom.wait_for(timeout=10)
    client = ros.action_client(TrackPath, f"{NS}/track_path")
    # readiness: the tracker must receive the odometry (its discovery of the odometry node can
    # take seconds on a loaded machine); a 3 mm goal succeeds at once when it does, and is
    # aborted as "odometry stale" after 2 s when it does not yet
    probe = TrackPath.Goal()
    probe.path = PathMsg()
    probe.path.header.frame_id = "odom"
    for x in (0.0, 0.003):
        ps = PoseStamped()
        ps.pose.position.x = x
        probe.path.poses.append(ps)
    probe.speed = 0.1
    wait_until(
        lambda: ros.send_goal(client, probe, timeout=10)[1].result.success,
        30,
        interval=0.0,
        message="tracker receives odometry",
    )
    goal = TrackPath.Goal()
    goal.path = PathMsg()
    goal.path.header.frame_id = "odom"
    for x, y in ((0.0, 0.0), (0.4, 0.0), (0.4, 0.25)):
        ps = PoseStamped()
        ps.pose.position.x, ps.pose.position.y = x, y
        goal.path.poses.append(ps)
    goal.speed = 0.2
    ok, res = ros.send_goal(client, goal, timeout=40)
    assert ok and res.status == GoalStatus.STATUS_SUCCEEDED, res.result.message
    # as the odometry sees it; three processes on a loaded 2-core machine add latency to the
    # loop: 0.15 s of it gives ~13 mm rms, 0.3 s ~37 mm (the tracker still arrives); the
    # simulator benchmarks give the tracker's own accuracy without latency: ~1 mm
    assert res.result.rms_cross_track_error < 0.04
    x, y, _ = plant.settled_pose()
    # the truth: the gyro kept the heading; 1 % slip the odometry cannot see shortens each leg
    # a little (no marker fixes in this chain), the corner counts as reached 8 mm before it
    assert math.hypot(x - 0.4, y - 0.25) < 0.025
    assert abs(x - 0.4) < 0.02
