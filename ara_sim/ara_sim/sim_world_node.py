"""sim_world: the simulated steel structure, robot base and RGB-D camera as a ROS 2 node.

Publishes ``points`` (sensor_msgs/PointCloud2, organized, x/y/z float32, camera optical frame),
``image`` (rgb8), ``camera_info``, ``ground_truth_pose`` (PoseStamped in the world frame) and
``diagnostics``. The base moves on wheels (``cmd_vel`` or the bridge's measured wheel speeds, see
``drive.source``) and by ``set_base_pose`` (PoseStamped, world frame: a jump's outcome) or a
completed jump it follows (``jump.follow``); ``reset_base`` (std_srvs/Trigger) puts it back at the
world's start. ``joint_states`` locks the wheels while the arm is away from its folded pose (when
``arm.home_positions`` is given).

The node converts messages, holds the parameters (:mod:`ara_sim.sim_world_params`) and calls the
core: :mod:`ara_sim.robot` (base on the world), :mod:`ara_sim.camera` (renderer),
:mod:`ara_sim.base_inputs` (wheel command, locks) and :mod:`ara_sim.jump_follow`.
"""

from __future__ import annotations

import threading
import time

import numpy as np
from ara_common.enums import Foot
from ara_common.ros_node import declare, on_set, run_node
from ara_mobile.diff_drive_sim import SimError
from ara_msgs.msg import MagnetState, RobotMode, SurfaceAssessment
from ara_perception.cloud_io import cloud_from_msg, pointcloud2_fields
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Twist
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud2, PointField
from std_srvs.srv import Trigger

from ara_sim.base_inputs import WheelCommand, WheelInputError, arm_deviation, array_touched, magnet_lock_reason
from ara_sim.camera import VirtualRgbdCamera
from ara_sim.geometry import GeometryError, make_transform, matrix_to_quat, quat_to_matrix
from ara_sim.jump_follow import JumpFollower, JumpFollowError, land
from ara_sim.robot import OffSurfaceError, SimRobot
from ara_sim.sim_world_params import SPECS, SimWorldParams, check
from ara_sim.world import WorldError, load_world, resolve_world


def _pose_matrix(pose) -> np.ndarray:
    """4x4 of a geometry_msgs/Pose (raises GeometryError for a bad quaternion)."""
    p, q = pose.position, pose.orientation
    return make_transform(quat_to_matrix([q.x, q.y, q.z, q.w]), [p.x, p.y, p.z])


def pack_pointcloud2(xyz: np.ndarray, header) -> PointCloud2:
    """An organized PointCloud2 (float32 x, y, z) of an (H, W, 3) array, NaN where no return.

    The encoding is ara_perception.cloud_io's (the one the surface assessor decodes), so the
    simulator and perception share one packer.
    """
    h, w, _ = xyz.shape
    enc = pointcloud2_fields(xyz.reshape(-1, 3), height=h, width=w)
    msg = PointCloud2()
    msg.header = header
    msg.height, msg.width = enc["height"], enc["width"]
    msg.fields = [PointField(name=f.name, offset=f.offset, datatype=f.datatype, count=f.count) for f in enc["fields"]]
    msg.is_bigendian = enc["is_bigendian"]
    msg.point_step, msg.row_step = enc["point_step"], enc["row_step"]
    msg.is_dense = bool(enc["is_dense"])
    msg.data = enc["data"]
    return msg


def unpack_pointcloud2(msg: PointCloud2) -> np.ndarray:
    """(H, W, 3) float32 xyz of an organized PointCloud2 (ara_perception.cloud_io's decoder)."""
    cloud = cloud_from_msg(msg)
    return np.asarray(cloud.points, dtype=np.float32).reshape(msg.height, msg.width, 3)


class SimWorldNode(Node):
    """The simulation node; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__("sim_world", **kwargs)
        self.params: SimWorldParams = declare(self, SimWorldParams, SPECS, check=check)
        p = self.params
        path = resolve_world(p.world_file)
        self.world = load_world(path)
        self.robot = SimRobot(self.world, p.drive(), p.wheel_contacts())
        self.camera = VirtualRgbdCamera(self.world, p.intrinsics(), p.noise())
        self.T_base_cam = p.T_base_cam()
        self.rng = np.random.default_rng(None if p.camera__seed < 0 else p.camera__seed)
        self.lock = threading.Lock()
        self.wheels = WheelCommand(p.drive__source, p.base__track_width, p.base__wheel_radius)
        self.jumps = JumpFollower()
        self._touched = {"front": False, "rear": False}
        self._blocked = ""
        self._last_warn = ""
        self._frames = 0
        self._render_ms = 0.0
        self._last_step = time.monotonic()

        self._cam_group = MutuallyExclusiveCallbackGroup()
        grp = self._base_group = MutuallyExclusiveCallbackGroup()
        sensor_qos = QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE)
        self.pub_points = self.create_publisher(PointCloud2, "points", sensor_qos)
        self.pub_image = self.create_publisher(Image, "image", sensor_qos)
        self.pub_info = self.create_publisher(CameraInfo, "camera_info", 10)
        self.pub_pose = self.create_publisher(PoseStamped, "ground_truth_pose", 10)
        self.pub_diag = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.create_subscription(Twist, "cmd_vel", self._on_cmd_vel, 10, callback_group=grp)
        self.create_subscription(PoseStamped, "set_base_pose", self._on_set_base_pose, 10, callback_group=grp)
        self.create_subscription(JointState, "joint_states", self._on_joint_states, 10, callback_group=grp)
        self.create_service(Trigger, "reset_base", self._on_reset, callback_group=grp)
        if p.drive__source == "wheel_joint_states":
            self.create_subscription(
                JointState, "wheel_joint_states", self._on_wheel_joint_states, 20, callback_group=grp
            )
            self.create_subscription(MagnetState, "magnet_state", self._on_magnet_state, 20, callback_group=grp)
        if p.jump__follow:
            self.create_subscription(
                SurfaceAssessment,
                "surface_assessment",
                self._on_assessment,
                QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT),
                callback_group=grp,
            )
            self.create_subscription(
                RobotMode,
                "robot_mode",
                self._on_robot_mode,
                QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL),
                callback_group=grp,
            )
        self._cam_timer = self.create_timer(1.0 / p.camera__rate_hz, self._on_camera, callback_group=self._cam_group)
        self.create_timer(1.0 / p.base__rate_hz, self._on_base_step, callback_group=grp)
        self.create_timer(1.0 / p.ground_truth_rate_hz, self._publish_pose, callback_group=grp)
        self.create_timer(1.0, self._publish_diagnostics, callback_group=grp)
        self.add_on_set_parameters_callback(on_set(self, SimWorldParams, SPECS, self._apply))
        self.get_logger().info(
            f"world '{self.world.name}' ({path}): {len(self.world.surfaces)} surfaces, "
            f"{len(self.world.markers)} markers; camera {p.camera__width}x{p.camera__height} "
            f"at {p.camera__rate_hz} Hz; wheels from {p.drive__source}"
        )

    # ------------------------------------------------------------------------------------------
    # Parameters
    def _apply(self, candidate: SimWorldParams) -> None:
        """Take an accepted update (raises ValueError, through ``check``, to refuse it)."""
        check(candidate)
        with self.lock:
            rate_changed = candidate.camera__rate_hz != self.params.camera__rate_hz
            self.camera.noise = candidate.noise()
            self.T_base_cam = candidate.T_base_cam()
            if not candidate.arm__home_positions:
                self.robot.unlock("arm")
        if rate_changed:
            # the same timer with a new period: destroying it while the executor waits on it could
            # fail there ("cannot use Destroyable because destruction was requested") and stop frames
            self._cam_timer.timer_period_ns = int(round(1e9 / candidate.camera__rate_hz))
            self._cam_timer.reset()

    # ------------------------------------------------------------------------------------------
    # Wheels and base
    def _on_cmd_vel(self, msg: Twist) -> None:
        try:
            self.wheels.twist(float(msg.linear.x), float(msg.angular.z), time.monotonic())
        except WheelInputError as exc:
            self.get_logger().error(f"cmd_vel refused: {exc}")

    def _on_wheel_joint_states(self, msg: JointState) -> None:
        try:
            self.wheels.joint_velocities(list(msg.name), list(msg.velocity), time.monotonic())
        except WheelInputError as exc:
            self.get_logger().error(str(exc))

    def _on_magnet_state(self, msg: MagnetState) -> None:
        if msg.foot not in (Foot.FRONT, Foot.REAR):
            return
        touched = array_touched(int(msg.mode), msg.distance_mm, self.params.drive__touched_gap_mm)
        with self.lock:
            self._touched[Foot(msg.foot).name.lower()] = touched
            reason = magnet_lock_reason(self._touched)
            if reason:
                self.robot.lock("magnets", reason)
            else:
                self.robot.unlock("magnets")

    def _on_base_step(self) -> None:
        now = time.monotonic()
        dt = min(now - self._last_step, 0.2)  # a stalled executor must not teleport the base
        self._last_step = now
        if dt <= 0:
            return
        vl, vr = self.wheels.rims(now, self.params.drive__cmd_timeout)
        try:
            with self.lock:
                result = self.robot.drive(vl, vr, dt)
        except SimError as exc:
            self.get_logger().error(f"wheel command refused ({vl}, {vr}) over {dt} s: {exc}")
            return
        self._blocked = result.blocked
        if result.blocked and result.blocked != self._last_warn and (vl or vr):
            self.get_logger().warning(f"base not moving: {result.blocked}")
            self._last_warn = result.blocked
        elif not result.blocked:
            self._last_warn = ""

    def _on_set_base_pose(self, msg: PoseStamped) -> None:
        frame = msg.header.frame_id or self.params.world_frame
        if frame != self.params.world_frame:
            self.get_logger().error(f"set_base_pose refused: frame '{frame}' is not '{self.params.world_frame}'")
            return
        p = msg.pose.position
        try:
            T = _pose_matrix(msg.pose)
            with self.lock:
                s = self.robot.teleport(
                    T, self.params.base__teleport_tolerance, self.params.base__teleport_max_tilt_deg
                )
        except (GeometryError, OffSurfaceError) as exc:
            self.get_logger().error(f"set_base_pose refused ({p.x:.3f}, {p.y:.3f}, {p.z:.3f}): {exc}")
            return
        self.get_logger().info(f"base placed on '{s.name}' at {np.round(self.robot.T_world_base[:3, 3], 3).tolist()}")
        self._publish_pose()

    # ------------------------------------------------------------------------------------------
    # Jumps (see ara_sim.jump_follow)
    def _on_assessment(self, msg: SurfaceAssessment) -> None:
        if msg.mode != SurfaceAssessment.INCHWORM or not msg.foot_pose_valid:
            return
        try:
            T = _pose_matrix(msg.foot_pose)
        except GeometryError as exc:
            self.get_logger().warning(f"surface_assessment foot_pose ignored: {exc}")
            return
        self.jumps.on_assessment(int(msg.mode), bool(msg.foot_pose_valid), T)

    def _on_robot_mode(self, msg: RobotMode) -> None:
        try:
            target = self.jumps.on_mode(int(msg.state), int(msg.previous_state), msg.event)
            if target is None:
                return
            p = self.params
            with self.lock:
                landing = land(
                    self.robot,
                    target,
                    p.jump__base_behind_front,
                    p.base__teleport_tolerance,
                    p.base__teleport_max_tilt_deg,
                )
        except JumpFollowError as exc:
            self.get_logger().error(str(exc))
            return
        self.get_logger().info(
            f"jump done: base placed on '{landing.surface.name}' at {np.round(landing.T_world_base[:3, 3], 3).tolist()}"
        )
        self._publish_pose()

    def _on_reset(self, request, response):
        with self.lock:
            self.robot.teleport(self.world.T_world_start)
        response.success = True
        response.message = f"base back at the start of '{self.world.name}' on '{self.robot.surface.name}'"
        self._publish_pose()
        return response

    def _on_joint_states(self, msg: JointState) -> None:
        home = self.params.arm__home_positions
        if not home:
            return
        try:
            dev = arm_deviation(list(msg.position), home)
        except ValueError as exc:
            self.get_logger().error(str(exc))
            return
        with self.lock:
            if dev > self.params.arm__home_tolerance:
                self.robot.lock("arm", f"arm {dev:.3f} rad from its folded pose")
            else:
                self.robot.unlock("arm")

    # ------------------------------------------------------------------------------------------
    # Publishing
    def _pose_msg(self, stamp) -> PoseStamped:
        with self.lock:
            T = self.robot.T_world_base.copy()
        msg = PoseStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = self.params.world_frame
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in T[:3, 3])
        q = matrix_to_quat(T[:3, :3])
        msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = (
            float(v) for v in q
        )
        return msg

    def _publish_pose(self) -> None:
        self.pub_pose.publish(self._pose_msg(self.get_clock().now().to_msg()))

    def camera_info(self, header) -> CameraInfo:
        k = self.camera.intrinsics
        info = CameraInfo()
        info.header = header
        info.width, info.height = k.width, k.height
        info.distortion_model = "plumb_bob"
        info.d = [0.0] * 5
        info.k = [k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0]
        info.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        info.p = [k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
        return info

    def _on_camera(self) -> None:
        stamp = self.get_clock().now().to_msg()
        with self.lock:
            T_world_cam = self.robot.camera_pose(self.T_base_cam)
        t0 = time.perf_counter()
        frame = self.camera.render(T_world_cam, self.rng)
        ms = (time.perf_counter() - t0) * 1e3
        self._render_ms = ms if self._frames == 0 else 0.9 * self._render_ms + 0.1 * ms
        self._frames += 1
        cloud = pack_pointcloud2(frame.xyz, self._header(stamp))
        img = Image()
        img.header = self._header(stamp)
        img.height, img.width = frame.rgb.shape[:2]
        img.encoding = "rgb8"
        img.is_bigendian = 0
        img.step = 3 * img.width
        img.data = frame.rgb.tobytes()
        self.pub_points.publish(cloud)
        self.pub_image.publish(img)
        self.pub_info.publish(self.camera_info(self._header(stamp)))

    def _header(self, stamp):
        from std_msgs.msg import Header

        return Header(stamp=stamp, frame_id=self.params.camera_frame)

    def _publish_diagnostics(self) -> None:
        with self.lock:
            T = self.robot.T_world_base.copy()
            surface = self.robot.surface.name
            locks = dict(self.robot.locks)
            odo = self.robot.odometer
        st = DiagnosticStatus()
        st.name = f"{self.get_name()}: base"
        st.hardware_id = f"sim:{self.world.name}"
        problem = "; ".join(locks.values()) or self._blocked
        st.level = DiagnosticStatus.WARN if problem else DiagnosticStatus.OK
        st.message = problem or "driving freely"
        values = {
            "surface": surface,
            "x": f"{T[0, 3]:.4f}",
            "y": f"{T[1, 3]:.4f}",
            "z": f"{T[2, 3]:.4f}",
            "odometer_m": f"{odo:.4f}",
            "frames": str(self._frames),
            "render_ms": f"{self._render_ms:.1f}",
            "blocked": self._blocked,
        }
        st.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [st]
        self.pub_diag.publish(arr)


def main(args=None) -> int:
    return run_node(
        SimWorldNode, args=args, name="sim_world", num_threads=3, config_errors=(WorldError, OffSurfaceError)
    )


if __name__ == "__main__":
    raise SystemExit(main())
