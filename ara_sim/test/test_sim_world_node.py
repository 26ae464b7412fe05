"""sim_world over DDS, as its own process: the organized cloud, image, camera_info, ground truth,
driving on cmd_vel, teleporting with set_base_pose, refused parameters, bad worlds and jump following."""

import math
from pathlib import Path

import numpy as np
import pytest
from ara_msgs.msg import MagnetState, RobotMode, SurfaceAssessment
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud2, PointField
from std_srvs.srv import Trigger

from ara_harness import wait_until
from ara_sim.geometry import extrinsic_transform, make_transform, quat_to_matrix
from ara_sim.sim_world_node import unpack_pointcloud2
from ara_sim.sim_world_params import SimWorldParams

CONFIG = Path(__file__).resolve().parents[1] / "config" / "sim_world.yaml"


def pose_T(msg: PoseStamped) -> np.ndarray:
    p, q = msg.pose.position, msg.pose.orientation
    return make_transform(quat_to_matrix([q.x, q.y, q.z, q.w]), [p.x, p.y, p.z])


def test_publishes_an_organized_cloud_consistent_with_the_world(ros, launch_node):
    clouds = ros.collector(PointCloud2, "points", 2)
    images = ros.collector(Image, "image", 2)
    infos = ros.collector(CameraInfo, "camera_info")
    poses = ros.collector(PoseStamped, "ground_truth_pose")
    launch_node("sim_world", params_file=CONFIG, params={"camera.seed": 1})
    cloud = clouds.wait_for(1, timeout=20)[0]
    assert (cloud.height, cloud.width) == (480, 640)
    assert cloud.header.frame_id == "camera_depth_optical_frame"
    assert [(f.name, f.offset, f.datatype) for f in cloud.fields] == [
        ("x", 0, PointField.FLOAT32),
        ("y", 4, PointField.FLOAT32),
        ("z", 8, PointField.FLOAT32),
    ]
    assert cloud.row_step == cloud.point_step * 640 and not cloud.is_dense
    xyz = unpack_pointcloud2(cloud)
    finite = np.isfinite(xyz).all(axis=2)
    assert 0.5 < finite.mean() < 0.999  # mostly steel, some dropouts / sky
    img = images.wait_for(1, predicate=lambda m: m.header.stamp == cloud.header.stamp, timeout=10)[0]
    assert (img.height, img.width, img.encoding, img.step) == (480, 640, "rgb8", 1920)
    rgb = np.frombuffer(bytes(img.data), np.uint8).reshape(480, 640, 3)
    assert rgb[finite].mean(axis=0)[0] > rgb[finite].mean(axis=0)[2]  # yellow / rusty steel, not grey
    info = infos.wait_for(1)[0]
    assert info.k[0] == pytest.approx(570.3) and info.k[2] == pytest.approx(319.5) and info.width == 640
    # Into the world through the ground truth and the extrinsic: every point lies on the floor
    # (z = 0) or the wall (x = 1.30) within the depth noise.
    T_world_base = pose_T(poses.wait_for(1)[0])
    assert poses.messages[0].header.frame_id == "world"
    p = SimWorldParams()
    T = T_world_base @ extrinsic_transform(p.camera_to_base__translation, p.camera_to_base__rotation)
    pts = xyz[finite].astype(float)
    world = pts @ T[:3, :3].T + T[:3, 3]
    off = np.minimum(np.abs(world[:, 2]), np.abs(world[:, 0] - 1.30))
    sigma = 1.425e-3 * pts[:, 2] ** 2
    assert np.mean(off < 5 * sigma + 1e-4) > 0.999
    assert np.sum(np.abs(world[:, 0] - 1.30) < 5 * sigma) > 1000  # the wall is in view


def test_drives_on_cmd_vel_teleports_and_refuses_bad_updates(ros, launch_node):
    poses = ros.collector(PoseStamped, "ground_truth_pose")
    diags = ros.collector(DiagnosticArray, "diagnostics")
    node = launch_node(
        "sim_world",
        params_file=CONFIG,
        params={"world_file": "step_down", "camera.rate_hz": 1.0, "base.motor_time_constant": 0.0},
    )
    poses.wait_for(1, timeout=10)
    cmd = ros.publisher(Twist, "cmd_vel")
    ros.wait_for_subscribers(cmd)
    twist = Twist()
    twist.linear.x = 0.5

    def x_now():
        return poses.messages[-1].pose.position.x

    # Drive forward: the base moves along +x, then stalls at the step's edge (front wheels at 0.90 m).
    def drive_until(pred, timeout):
        def step():
            cmd.publish(twist)
            return pred()

        wait_until(step, timeout, interval=0.05)

    drive_until(lambda: x_now() > 0.15, 10)
    drive_until(
        lambda: any(
            s.values and "edge" in dict((v.key, v.value) for v in s.values)["blocked"]
            for d in diags.messages
            for s in d.status
        ),
        15,
    )
    assert 0.70 < x_now() <= 0.731 and abs(poses.messages[-1].pose.position.z) < 1e-9
    # A stale command stops the wheels (cmd_timeout 0.5 s): the pose settles.
    x_stop = x_now()
    twist.linear.x = -0.2
    cmd.publish(twist)
    wait_until(lambda: x_now() < x_stop - 0.01, 5)
    poses.clear()
    wait_until(lambda: len(poses.messages) >= 20, 5)  # 1 s: well past the 0.5 s timeout
    settled = poses.messages[-1].pose.position.x
    wait_until(lambda: len(poses.messages) >= 30, 5)
    assert poses.messages[-1].pose.position.x == pytest.approx(settled, abs=1e-9)
    assert x_stop - settled == pytest.approx(0.2 * 0.5, abs=0.03)  # one command drives for cmd_timeout

    # Jump outcome: put the base on the lower slab (7 cm down), 2 cm off the plane: snapped.
    setp = ros.publisher(PoseStamped, "set_base_pose")
    ros.wait_for_subscribers(setp)
    target = PoseStamped()
    target.header.frame_id = "world"
    target.pose.position.x, target.pose.position.z = 1.3, -0.05
    target.pose.orientation.w = 1.0
    setp.publish(target)
    wait_until(lambda: abs(poses.messages[-1].pose.position.z + 0.07) < 1e-9, 5)
    assert poses.messages[-1].pose.position.x == pytest.approx(1.3)
    # In the air: refused, the pose stays.
    target.pose.position.z = 0.5
    setp.publish(target)
    wait_until(lambda: "set_base_pose refused" in node.output(), 5)
    assert poses.messages[-1].pose.position.z == pytest.approx(-0.07)
    reset = ros.call(ros.client(Trigger, "reset_base"), Trigger.Request())
    assert reset.success and "upper" in reset.message
    wait_until(lambda: abs(poses.messages[-1].pose.position.x) < 1e-9 and poses.messages[-1].pose.position.z == 0.0, 5)

    # Parameters: a bad extrinsic and a bad rate are refused with a reason, a good one taken.
    setter = ros.client(SetParameters, "/sim_world/set_parameters")

    def set_param(name, value):
        req = SetParameters.Request()
        req.parameters = [Parameter(name, value=value).to_parameter_msg()]
        return ros.call(setter, req).results[0]

    r = set_param("camera_to_base.rotation", [0.0, 0.0, 0.0, 2.0])
    assert not r.successful and "norm" in r.reason
    r = set_param("drive.cmd_timeout", -1.0)
    assert not r.successful
    r = set_param("world_file", "ibeam")
    assert not r.successful  # read-only: a world change needs a restart
    r = set_param("camera.noise.dropout_probability", 0.1)
    assert r.successful
    # The camera rate changes on the running timer (the demo's stale-clouds fault): frames go on.
    infos = ros.collector(CameraInfo, "camera_info")
    for rate in (0.2, 5.0, 0.2, 3.0):
        assert set_param("camera.rate_hz", rate).successful
    infos.wait_for(3, timeout=20)
    assert node.alive() and "Destroyable" not in node.output()

    # The arm away from its folded pose (one foot lifted) locks the wheels; folded again, they drive.
    assert set_param("arm.home_positions", [0.0, 0.0]).successful
    joints = ros.publisher(JointState, "joint_states")
    ros.wait_for_subscribers(joints)
    joints.publish(JointState(name=["j1", "j2"], position=[0.6, 0.0]))
    twist.linear.x = 0.2
    drive_until(lambda: any("arm" in s.message for d in diags.messages[-2:] for s in d.status), 10)
    x_locked = x_now()
    poses.clear()
    drive_until(lambda: len(poses.messages) >= 10, 5)  # commanding forward all the while
    assert x_now() == pytest.approx(x_locked, abs=1e-9)
    joints.publish(JointState(name=["j1", "j2"], position=[0.01, 0.0]))
    drive_until(lambda: x_now() > x_locked + 0.02, 10)
    assert node.alive()


def test_bad_world_exits_with_a_clear_message(ros, launch_node, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "surfaces: [{name: s, vertices: [[0, 0, 0], [1, 0, 0]]}]\nrobot: {surface: s, position: [0, 0, 0]}\n"
    )
    node = launch_node("sim_world", params={"world_file": str(bad)}, wait=False)
    wait_until(lambda: not node.alive(), 20)
    assert node.proc.returncode == 2
    assert "at least 3 vertices" in node.output() and "Traceback" not in node.output()


def test_drives_on_measured_wheel_speeds_and_magnet_state(ros, launch_node):
    """drive.source wheel_joint_states: the base follows the bridge's encoder speeds (any Arduino,
    simavr included) and stays put while magnet_state reports an array touched."""
    poses = ros.collector(PoseStamped, "ground_truth_pose")
    launch_node("sim_world", params_file=CONFIG, params={"drive.source": "wheel_joint_states", "camera.rate_hz": 0.5})
    poses.wait_for(1, timeout=10)
    wheels = ros.publisher(JointState, "wheel_joint_states")
    mags = ros.publisher(MagnetState, "magnet_state")
    ros.wait_for_subscribers(wheels)
    ros.wait_for_subscribers(mags)
    names = ["front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel"]

    def state(foot, mode, gap):
        return MagnetState(foot=foot, mode=mode, distance_mm=[gap, gap], on_surface=True)

    front = [MagnetState.TOUCHED, 0.0]

    def spin(velocity, pred, timeout):  # like the bridge: wheel speeds and magnet states keep coming
        def step():
            wheels.publish(JointState(name=names, position=[0.0] * 4, velocity=velocity))
            mags.publish(state(MagnetState.FRONT, *front))
            mags.publish(state(MagnetState.REAR, MagnetState.UNTOUCHED, 1.0))
            return pred()

        wait_until(step, timeout, interval=0.05)

    def x_now():
        return poses.messages[-1].pose.position.x

    def settled():  # the last 5 poses (0.25 s) are the same
        last = [m.pose.position.x for m in poses.messages[-5:]]
        return len(last) == 5 and max(last) - min(last) < 1e-9

    spin([0.0] * 4, lambda: len(poses.messages) > 5, 5)  # the lock is in place before the wheels turn
    poses.clear()
    spin([2.0] * 4, lambda: len(poses.messages) >= 20, 5)  # 1 s at 2 rad/s x 0.05 m, front array touched
    assert abs(x_now()) < 1e-9
    front[:] = [MagnetState.UNTOUCHED, 1.0]
    spin([2.0] * 4, lambda: x_now() > 0.05, 10)
    # Turning on the spot: left wheels back, right forward.
    spin([0.0] * 4, settled, 5)
    x = x_now()

    def yaw():
        q = poses.messages[-1].pose.orientation
        return 2.0 * math.atan2(q.z, q.w)

    spin([-2.0, 2.0, -2.0, 2.0], lambda: yaw() > 0.2, 10)
    assert x_now() == pytest.approx(x, abs=1e-6)


def test_follows_a_completed_jump_and_ignores_a_failed_one(ros, launch_node):
    """jump.follow: the INCHWORM foothold seen before robot_mode entered INCHWORM is where the
    front foot went; INCHWORM -> MOBILE 'jump_done' puts the base behind it, a failed jump moves nothing."""
    poses = ros.collector(PoseStamped, "ground_truth_pose")
    node = launch_node("sim_world", params_file=CONFIG, params={"world_file": "step_down", "camera.rate_hz": 0.5})
    poses.wait_for(1, timeout=10)
    setp = ros.publisher(PoseStamped, "set_base_pose")
    assess = ros.publisher(SurfaceAssessment, "surface_assessment")
    latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    modes = ros.publisher(RobotMode, "robot_mode", latched)
    for pub in (setp, assess, modes):
        ros.wait_for_subscribers(pub)
    start = PoseStamped()
    start.header.frame_id = "world"
    start.pose.position.x = 0.6
    start.pose.orientation.w = 1.0
    setp.publish(start)
    wait_until(lambda: abs(poses.messages[-1].pose.position.x - 0.6) < 1e-9, 5)
    foothold = SurfaceAssessment(mode=SurfaceAssessment.INCHWORM, foot_pose_valid=True)
    foothold.foot_pose.position.x, foothold.foot_pose.position.z = 0.55, -0.07  # on the lower slab
    foothold.foot_pose.orientation.w = 1.0

    def jump(end_state, event):
        assess.publish(foothold)  # best effort: sent again each try
        modes.publish(RobotMode(state=RobotMode.INCHWORM, previous_state=RobotMode.ASSESS, event="assessment"))
        modes.publish(RobotMode(state=end_state, previous_state=RobotMode.INCHWORM, event=event))

    jump(RobotMode.HOLD, "jump_failed")
    poses.clear()
    wait_until(lambda: len(poses.messages) >= 10, 5)
    assert poses.messages[-1].pose.position.x == pytest.approx(0.6, abs=1e-9)

    def landed():
        jump(RobotMode.MOBILE, "jump_done")
        p = poses.messages[-1].pose.position
        return abs(p.z + 0.07) < 1e-9

    wait_until(landed, 10, interval=0.2)
    p = poses.messages[-1].pose.position
    assert p.x == pytest.approx(0.6 + 0.55 - 0.15) and abs(p.y) < 1e-9  # base_behind_front 0.15 m
    assert "jump done: base placed on 'lower'" in node.output()
