"""odometry and marker_localizer over DDS, each in its own process."""

import math
from pathlib import Path as FsPath

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import CameraInfo, Image, Imu, JointState

from ara_harness import wait_until
from ara_common.transforms import matrix_to_quat
from ara_mobile.marker_localization import marker_on_surface
from ara_mobile.marker_render import look_at, render_markers

CONFIG = FsPath(__file__).resolve().parents[1] / "config"
NAMES = ["front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel"]


def _joints(ros, stamp_s, left, right, names=NAMES):
    m = JointState()
    m.header.stamp.sec = int(stamp_s)
    m.header.stamp.nanosec = int(round((stamp_s % 1) * 1e9))
    m.name = list(names)
    pos = {"front_left_wheel": left, "rear_left_wheel": left, "front_right_wheel": right, "rear_right_wheel": right}
    m.position = [float(pos.get(n, 0.0)) for n in names]
    return m


def test_odometry_node_integrates_wheels_imu_and_marker_fixes(ros, launch_node):
    ns = "/odometry_test"
    node = launch_node("odometry", namespace=ns, params_file=CONFIG / "odometry.yaml")
    js = ros.publisher(JointState, f"{ns}/wheel_joint_states")
    imu = ros.publisher(Imu, f"{ns}/imu")
    marker = ros.publisher(PoseStamped, f"{ns}/marker_pose")
    odom = ros.collector(Odometry, f"{ns}/odom")
    ros.wait_for_subscribers(js)
    ros.wait_for_subscribers(imu)
    ros.wait_for_subscribers(marker)
    odom.wait_for_publishers()
    r = 0.05
    t0 = 1000.0

    def stamp(t):
        g = Imu()
        g.header.stamp.sec, g.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
        return g

    # the first sample starts the integration: repeat it until the node has it
    wait_until(
        lambda: (imu.publish(stamp(t0)), js.publish(_joints(ros, t0, 0.0, 0.0)), odom.messages)[-1],
        10,
        interval=0.1,
        message="first odom",
    )
    # 1 s straight at 0.1 m/s in 0.2 s steps (wheel angle 0.1 / r rad/s, gyro 0); each sample is
    # repeated until its odom is out (best-effort sensor QoS may drop one; the node must not
    # integrate over gaps longer than max_dt, so the test must not create them)
    for k in range(1, 6):
        t = t0 + 0.2 * k

        def delivered(t=t, k=k):
            imu.publish(stamp(t))
            js.publish(_joints(ros, t, 0.1 / r * 0.2 * k, 0.1 / r * 0.2 * k))
            return [m for m in odom.messages if abs(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 - t) < 1e-6]

        msgs = wait_until(delivered, 10, interval=0.1, message=f"odom of sample {k}")
    last = msgs[-1]
    assert last.header.frame_id == "odom" and last.child_frame_id == "base_link"
    assert abs(last.pose.pose.position.x - 0.1) < 1e-6 and abs(last.pose.pose.position.y) < 1e-9
    assert abs(last.twist.twist.linear.x - 0.1) < 1e-6

    # the first marker fix defines the pose in the marker map's frame
    fix = PoseStamped()
    fix.header.frame_id = "odom"
    fix.header.stamp.sec = int(t0 + 1)
    fix.pose.position.x, fix.pose.position.y = 2.0, 1.0
    fix.pose.orientation.z, fix.pose.orientation.w = math.sin(0.25), math.cos(0.25)  # yaw 0.5
    marker.publish(fix)
    odom.clear()
    k = 51
    wait_until(
        lambda: (
            js.publish(_joints(ros, t0 + 0.02 * k, 0.1 / r, 0.1 / r))
            or any(abs(m.pose.pose.position.x - 2.0) < 1e-6 for m in odom.messages)
        ),
        10,
        interval=0.1,
        message="odom at the marker fix",
    )
    m = odom.messages[-1]
    yaw = 2 * math.atan2(m.pose.pose.orientation.z, m.pose.pose.orientation.w)
    assert abs(m.pose.pose.position.y - 1.0) < 1e-6 and abs(yaw - 0.5) < 1e-6

    # later fixes are corrections: half of a 2 cm innovation (marker_gain 0.5) is applied, a
    # fix 3 m away (a mis-mapped marker) is refused by the gate
    def fix_then_odom(x, t_fix, t_js, expect):
        fix.header.stamp.sec, fix.header.stamp.nanosec = int(t_fix), int(round((t_fix % 1) * 1e9))
        fix.pose.position.x = x
        marker.publish(fix)  # once: each fix received is applied
        return wait_until(
            lambda: (
                js.publish(_joints(ros, t_js, 0.1 / r, 0.1 / r)),
                [o for o in odom.messages if abs(o.pose.pose.position.x - expect) < 1e-6],
            )[-1],
            10,
            interval=0.1,
            message=f"odom at x = {expect} after the fix x = {x}",
        )

    fix_then_odom(2.02, t0 + 1.02, t0 + 1.03, expect=2.01)
    odom.clear()
    fix_then_odom(5.0, t0 + 1.03, t0 + 1.05, expect=2.01)  # refused: stays
    wait_until(lambda: "marker fix refused" in node.output(), 5, message="refusal logged")

    # a faulted IMU (REP-145 covariance -1) spinning wildly is not believed: the equal wheel
    # angles (encoder heading) keep the yaw
    for k in range(3):
        g = stamp(t0 + 1.1 + 0.02 * k)
        g.angular_velocity.z = 5.0
        g.angular_velocity_covariance[0] = -1.0
        imu.publish(g)
    odom.clear()
    msgs = wait_until(
        lambda: (js.publish(_joints(ros, t0 + 1.2, 0.1 / r, 0.1 / r)), odom.messages)[-1],
        10,
        interval=0.1,
        message="odom after the IMU fault",
    )
    m = msgs[-1]
    assert abs(2 * math.atan2(m.pose.pose.orientation.z, m.pose.pose.orientation.w) - 0.5) < 1e-6
    assert "invalid angular velocity" in node.output()

    # bad input: missing joint names, NaN angles -> ignored, the node lives on
    odom.clear()
    js.publish(_joints(ros, t0 + 2.0, 0.0, 0.0, names=["front_left_wheel", "x"]))
    bad = _joints(ros, t0 + 2.1, float("nan"), 0.0)
    js.publish(bad)
    msgs = wait_until(
        lambda: (js.publish(_joints(ros, t0 + 2.2, 0.1 / r, 0.1 / r)), odom.messages)[-1],
        10,
        interval=0.1,
        message="odom after bad samples",
    )
    assert abs(msgs[-1].pose.pose.position.x - 2.01) < 1e-6  # nothing moved, nothing lost
    assert node.alive()
    assert "lacks the configured joints" in node.output() and "non-finite" in node.output()


def test_marker_localizer_node_publishes_the_base_pose(ros, launch_node):
    ns = "/marker_test"
    K = np.array([[525.0, 0, 319.5], [0, 525.0, 239.5], [0, 0, 1]])
    T_base_cam = look_at((0.05, 0.0, 0.25), (0.30, 0.0, 0.0))
    q = matrix_to_quat(T_base_cam[:3, :3])
    params = {
        "marker_length": 0.06,
        "marker_ids": [3, 4],
        "marker_poses": [
            0.45,
            0.06,
            0.0,
            0.0,
            0.0,
            math.sin(0.15),
            math.cos(0.15),
            0.45,
            -0.08,
            0.0,
            0.0,
            0.0,
            math.sin(-0.1),
            math.cos(-0.1),
        ],
        "camera_to_base.translation": [0.05, 0.0, 0.25],
        "camera_to_base.rotation": q.tolist(),
    }
    node = launch_node("marker_localizer", namespace=ns, params_file=CONFIG / "marker_localizer.yaml", params=params)
    info_pub = ros.publisher(CameraInfo, f"{ns}/camera_info")
    img_pub = ros.publisher(Image, f"{ns}/image")
    poses = ros.collector(PoseStamped, f"{ns}/marker_pose")
    ros.wait_for_subscribers(info_pub)
    ros.wait_for_subscribers(img_pub)
    poses.wait_for_publishers()
    base = (0.12, 0.03, 0.1)
    mmap = {3: marker_on_surface(0.45, 0.06, 0.3), 4: marker_on_surface(0.45, -0.08, -0.2)}
    gray = render_markers(K, (640, 480), marker_on_surface(*base) @ T_base_cam, mmap, 0.06, blur_sigma=0.8)
    info = CameraInfo()
    info.width, info.height = 640, 480
    info.k = K.ravel().tolist()
    info.d = [0.0] * 5
    info.distortion_model = "plumb_bob"
    img = Image()
    img.header.frame_id = "camera_link"
    img.header.stamp.sec = 42
    img.width, img.height, img.encoding, img.step = 640, 480, "bgr8", 640 * 3
    img.data = np.repeat(gray[:, :, None], 3, axis=2).tobytes()

    def publish_and_check():
        info_pub.publish(info)
        img_pub.publish(img)
        return len(poses.messages) > 0

    wait_until(publish_and_check, 15, interval=0.2, message="marker_pose")
    p = poses.messages[-1]
    assert p.header.frame_id == "odom" and p.header.stamp.sec == 42  # the image time, for latency
    yaw = 2 * math.atan2(p.pose.orientation.z, p.pose.orientation.w)
    assert math.hypot(p.pose.position.x - base[0], p.pose.position.y - base[1]) < 0.004
    assert abs(yaw - base[2]) < math.radians(0.6)

    # garbage: an unsupported encoding and a truncated buffer are refused, the node lives on
    junk = Image(width=640, height=480, encoding="yuv422", step=1280, data=b"\x00" * 100)
    short = Image(width=640, height=480, encoding="mono8", step=640, data=b"\x00" * 100)
    for bad_img in (junk, short):
        bad_img.header.stamp.sec = 43
        img_pub.publish(bad_img)
    wait_until(
        lambda: "unsupported image encoding" in node.output() and "too small" in node.output(),
        10,
        message="refusals logged",
    )
    assert node.alive() and not [m for m in poses.messages if m.header.stamp.sec == 43]

    # a marker map that does not parse is refused, the running one is kept
    setp = ros.client(SetParameters, f"{ns}/marker_localizer/set_parameters")
    bad = Parameter(
        name="marker_poses",
        value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=[1.0, 2.0]),
    )
    r = ros.call(setp, SetParameters.Request(parameters=[bad])).results[0]
    assert not r.successful and "7 numbers per marker" in r.reason
    wait_until(publish_and_check, 15, interval=0.2, message="marker_pose after the refused update")
