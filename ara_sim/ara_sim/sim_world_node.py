"""sim_world: the simulated steel structure, robot base and RGB-D camera as a ROS 2 node.

Publishes ``points`` (sensor_msgs/PointCloud2, organized, x/y/z float32, camera optical frame),
``image`` (rgb8), ``camera_info``, ``ground_truth_pose`` (PoseStamped in the world frame) and
``diagnostics``. The base moves on wheels (``cmd_vel`` or an external wheel plant, see
``drive.source``) and by ``set_base_pose`` (PoseStamped, world frame: a jump's outcome);
``reset_base`` (std_srvs/Trigger) puts it back at the world's start. ``joint_states`` locks the
wheels while the arm is away from its folded pose (when ``arm.home_positions`` is given).
"""

from __future__ import annotations

import math
import signal
import threading
import time
from dataclasses import dataclass, field, fields, replace
from typing import Callable

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from ara_common.events import MissionEvent
from ara_msgs.msg import MagnetState, RobotMode, SurfaceAssessment
from geometry_msgs.msg import PoseStamped, Twist
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud2, PointField
from std_srvs.srv import SetBool, Trigger

from ara_mobile.diff_drive_sim import SimError as DriveError
from ara_mobile.diff_drive_sim import SimParams, wheel_speeds
from ara_perception.cloud_io import cloud_from_msg, pointcloud2_fields

from ara_sim.camera import CameraError, CameraIntrinsics, DepthNoise, VirtualRgbdCamera
from ara_sim.geometry import GeometryError, extrinsic_transform, make_transform, matrix_to_quat, quat_to_matrix
from ara_sim.robot import OffSurfaceError, SimRobot, sim_drive_params
from ara_sim.world import WorldError, load_world, resolve_world

DRIVE_SOURCES = ("cmd_vel", "fake_arduino", "wheel_joint_states", "external", "none")


@dataclass
class SimWorldParams:
    """Every parameter of the node (names as declared, '.' -> '__' in the field names)."""

    world_file: str = "two_slabs"
    world_frame: str = "world"
    camera_frame: str = "camera_depth_optical_frame"
    camera__rate_hz: float = 5.0
    camera__width: int = 640
    camera__height: int = 480
    camera__fx: float = 570.3
    camera__fy: float = 570.3
    camera__cx: float = 319.5
    camera__cy: float = 239.5
    camera__seed: int = -1
    camera__noise__axial_coefficient: float = 1.425e-3
    camera__noise__dropout_probability: float = 0.005
    camera__noise__min_range: float = 0.35
    camera__noise__max_range: float = 3.5
    camera__noise__max_incidence_deg: float = 80.0
    camera__noise__shadow_jump: float = 0.04
    camera__noise__rgb_noise: float = 2.0
    camera_to_base__translation: list[float] = field(default_factory=lambda: [0.25, 0.0, 0.40])
    camera_to_base__rotation: list[float] = field(
        default_factory=lambda: [-0.6272114, 0.6272114, -0.3265056, 0.3265056])  # looking ahead, 35 deg down
    base__rate_hz: float = 50.0
    base__track_width: float = 0.30
    base__wheel_radius: float = 0.05
    base__max_wheel_speed: float = 0.60
    base__motor_time_constant: float = 0.05
    base__foot_offset: float = 0.17
    base__teleport_tolerance: float = 0.03
    base__teleport_max_tilt_deg: float = 15.0
    drive__source: str = "cmd_vel"
    drive__cmd_timeout: float = 0.5
    fake_arduino__link: str = "/tmp/ara_arduino"
    fake_arduino__seed: int = 0
    drive__touched_gap_mm: float = 0.5
    fake_arduino__drop_duration: float = 1.0
    arm__home_positions: list[float] = field(default_factory=list)
    arm__home_tolerance: float = 0.05
    ground_truth_rate_hz: float = 20.0
    jump__follow: bool = True
    jump__base_behind_front: float = 0.15

    def intrinsics(self) -> CameraIntrinsics:
        return CameraIntrinsics(self.camera__width, self.camera__height, self.camera__fx, self.camera__fy,
                                self.camera__cx, self.camera__cy)

    def noise(self) -> DepthNoise:
        return DepthNoise(self.camera__noise__axial_coefficient, self.camera__noise__dropout_probability,
                          self.camera__noise__min_range, self.camera__noise__max_range,
                          self.camera__noise__max_incidence_deg, self.camera__noise__shadow_jump,
                          self.camera__noise__rgb_noise)

    def drive(self) -> SimParams:
        # With the fake Arduino (or measured wheel speeds) the speeds come out of the plant's own
        # motor model already lagged and limited: the sim must not filter them a second time.
        fake = self.drive__source in ("fake_arduino", "wheel_joint_states")
        return sim_drive_params(self.base__track_width, self.base__wheel_radius,
                                1e3 if fake else self.base__max_wheel_speed,
                                0.0 if fake else self.base__motor_time_constant)

    def wheel_contacts(self) -> list[tuple[float, float]]:
        """Wheel contact points (x, y) in base_link: under both feet, on both sides."""
        x, y = self.base__foot_offset, self.base__track_width / 2.0
        return [(x, y), (x, -y), (-x, y), (-x, -y)]

    def T_base_cam(self) -> np.ndarray:
        return extrinsic_transform(self.camera_to_base__translation, self.camera_to_base__rotation)

    def validate(self) -> None:
        """Raise a core error (CameraError, DriveError, GeometryError) or ValueError for bad values."""
        self.intrinsics().validate()
        self.noise().validate()
        self.drive().validate()
        self.T_base_cam()
        if self.drive__source not in DRIVE_SOURCES:
            raise ValueError(f"drive.source must be one of {DRIVE_SOURCES}, got {self.drive__source!r}")
        if not all(math.isfinite(v) for v in self.arm__home_positions):
            raise ValueError(f"arm.home_positions must be finite, got {self.arm__home_positions}")


# (name, description, range (lo, hi) or None, read_only)
_DESCRIPTIONS: dict[str, tuple[str, tuple[float, float] | None, bool]] = {
    "world_file": ("world YAML: a path or a shipped world's name (two_slabs, step_down, ibeam)", None, True),
    "world_frame": ("frame of ground_truth_pose and set_base_pose", None, True),
    "camera_frame": ("frame_id of points, image, camera_info (z forward, x right, y down)", None, True),
    "camera.rate_hz": ("[Hz] camera frame rate", (0.2, 30.0), False),
    "camera.width": ("[px] image width", (8, 8192), True),
    "camera.height": ("[px] image height", (8, 8192), True),
    "camera.fx": ("[px] focal length x", (1.0, 10000.0), True),
    "camera.fy": ("[px] focal length y", (1.0, 10000.0), True),
    "camera.cx": ("[px] principal point x", (-10000.0, 10000.0), True),
    "camera.cy": ("[px] principal point y", (-10000.0, 10000.0), True),
    "camera.seed": ("noise seed; -1 = random each start", (-1, 2**31 - 1), True),
    "camera.noise.axial_coefficient": ("[1/m] depth sigma = k z^2 (Xtion: 1.425e-3)", (0.0, 0.1), False),
    "camera.noise.dropout_probability": ("fraction of pixels randomly without a return", (0.0, 1.0), False),
    "camera.noise.min_range": ("[m] nearest return", (0.0, 10.0), False),
    "camera.noise.max_range": ("[m] farthest return", (0.01, 100.0), False),
    "camera.noise.max_incidence_deg": ("[deg] steeper incidence gives no return", (1.0, 90.0), False),
    "camera.noise.shadow_jump": ("[m] depth jump that shadows the far pixel; 0 = off", (0.0, 10.0), False),
    "camera.noise.rgb_noise": ("colour noise sigma [levels]", (0.0, 50.0), False),
    "camera_to_base.translation": ("[m] camera -> base_link: p_base = R p_cam + t", None, False),
    "camera_to_base.rotation": ("[qx, qy, qz, qw] camera optical frame -> base_link", None, False),
    "base.rate_hz": ("[Hz] wheel plant integration rate", (1.0, 1000.0), True),
    "base.track_width": ("[m] distance between left and right wheels", (0.01, 5.0), True),
    "base.wheel_radius": ("[m] wheel radius", (0.001, 1.0), True),
    "base.max_wheel_speed": ("[m/s] motor saturation", (0.001, 10.0), True),
    "base.motor_time_constant": ("[s] first-order motor lag; 0 = ideal", (0.0, 10.0), True),
    "base.foot_offset": ("[m] distance of each foot's wheels from base_link along x", (0.0, 2.0), True),
    "base.teleport_tolerance": ("[m] how far set_base_pose may be off a surface plane", (0.0, 1.0), False),
    "base.teleport_max_tilt_deg": ("[deg] allowed angle between pose z and surface normal", (0.0, 90.0), False),
    "drive.source": ("wheel speeds from: cmd_vel | fake_arduino (ara_magnet's, served here on a pty) | "
                     "wheel_joint_states (the bridge's encoder speeds: any Arduino, simavr too) | "
                     "external (a plant hooked in-process) | none", None, True),
    "drive.cmd_timeout": ("[s] a cmd_vel / wheel_joint_states older than this stops the wheels", (0.01, 10.0),
                          False),
    "fake_arduino.link": ("path of the fake Arduino's serial link (a symlink to its pty)", None, True),
    "fake_arduino.seed": ("fake Arduino sensor noise seed", (0, 2**31 - 1), True),
    "drive.touched_gap_mm": ("[mm] an array closer than this to the steel blocks the wheels", (0.0, 6.0),
                                    False),
    "fake_arduino.drop_duration": ("[s] how long ~/fake_arduino/drop_link takes the serial link away", (0.0, 60.0),
                                   False),
    "arm.home_positions": ("[rad] folded arm (joint_states order); empty = never lock the wheels", None, False),
    "arm.home_tolerance": ("[rad] joint deviation from home that locks the wheels", (0.0, 10.0), False),
    "ground_truth_rate_hz": ("[Hz] ground_truth_pose rate", (0.1, 1000.0), True),
    "jump.follow": ("move the base where a completed inch-worm jump put it (robot_mode INCHWORM -> MOBILE "
                    "'jump_done', target = the deciding surface_assessment's foot_pose)", None, True),
    "jump.base_behind_front": ("[m] base_link behind the front foot after a jump (half the switching "
                               "controller's rear_follow_offset_m)", (0.0, 1.0), False),
}


def _attr(name: str) -> str:
    return name.replace(".", "__")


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
    msg.fields = [PointField(name=f.name, offset=f.offset, datatype=f.datatype, count=f.count)
                  for f in enc["fields"]]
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
        self._declare()
        self.params = self._read_params()
        try:
            self.params.validate()
        except (CameraError, DriveError, GeometryError, ValueError) as exc:
            raise SystemExit(f"sim_world: bad parameters: {exc}") from exc
        path = resolve_world(self.params.world_file)
        self.world = load_world(path)
        self.robot = SimRobot(self.world, self.params.drive(), self.params.wheel_contacts())
        self.camera = VirtualRgbdCamera(self.world, self.params.intrinsics(), self.params.noise())
        self.T_base_cam = self.params.T_base_cam()
        seed = self.params.camera__seed
        self.rng = np.random.default_rng(None if seed < 0 else seed)
        self.lock = threading.Lock()
        self._wheel_source: Callable[[], tuple[float, float]] | None = None
        self._cmd = (0.0, 0.0)
        self._cmd_time = -math.inf
        self._blocked = ""
        self._last_warn = ""
        self._frames = 0
        self._render_ms = 0.0
        self._last_step = time.monotonic()
        self.fake = None
        self._feet_on = [None, None]

        self._cam_group = MutuallyExclusiveCallbackGroup()
        self._base_group = MutuallyExclusiveCallbackGroup()
        sensor_qos = QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE)
        self.pub_points = self.create_publisher(PointCloud2, "points", sensor_qos)
        self.pub_image = self.create_publisher(Image, "image", sensor_qos)
        self.pub_info = self.create_publisher(CameraInfo, "camera_info", 10)
        self.pub_pose = self.create_publisher(PoseStamped, "ground_truth_pose", 10)
        self.pub_diag = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.create_subscription(Twist, "cmd_vel", self._on_cmd_vel, 10, callback_group=self._base_group)
        self.create_subscription(PoseStamped, "set_base_pose", self._on_set_base_pose, 10,
                                 callback_group=self._base_group)
        self.create_subscription(JointState, "joint_states", self._on_joint_states, 10,
                                 callback_group=self._base_group)
        self.create_service(Trigger, "reset_base", self._on_reset, callback_group=self._base_group)
        self._wheel_meas = (0.0, 0.0)
        self._wheel_meas_time = -math.inf
        if self.params.drive__source == "wheel_joint_states":
            self.create_subscription(JointState, "wheel_joint_states", self._on_wheel_joint_states, 20,
                                     callback_group=self._base_group)
            self.create_subscription(MagnetState, "magnet_state", self._on_magnet_state, 20,
                                     callback_group=self._base_group)
        self._touched = [False, False]
        # The arm is not simulated physically: the outcome of a jump is where the base lands.
        self._jump_candidate = None  # (T_base_foot, stamp) of the newest INCHWORM foothold
        self._jump_target = None  # frozen when the controller enters INCHWORM
        if self.params.jump__follow:
            self.create_subscription(SurfaceAssessment, "surface_assessment", self._on_assessment,
                                     QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT),
                                     callback_group=self._base_group)
            self.create_subscription(RobotMode, "robot_mode", self._on_robot_mode,
                                     QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL),
                                     callback_group=self._base_group)
        self._cam_timer = self.create_timer(1.0 / self.params.camera__rate_hz, self._on_camera,
                                            callback_group=self._cam_group)
        self.create_timer(1.0 / self.params.base__rate_hz, self._on_base_step, callback_group=self._base_group)
        self.create_timer(1.0 / self.params.ground_truth_rate_hz, self._publish_pose,
                          callback_group=self._base_group)
        self.create_timer(1.0, self._publish_diagnostics, callback_group=self._base_group)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        if self.params.drive__source == "fake_arduino":
            self._start_fake_arduino()
        self.get_logger().info(
            f"world '{self.world.name}' ({path}): {len(self.world.surfaces)} surfaces, "
            f"{len(self.world.markers)} markers; camera {self.params.camera__width}x{self.params.camera__height} "
            f"at {self.params.camera__rate_hz} Hz; wheels from {self.params.drive__source}")

    # ------------------------------------------------------------------------------------------
    # Parameters
    def _declare(self) -> None:
        defaults = SimWorldParams()
        for name, (desc, rng, ro) in _DESCRIPTIONS.items():
            value = getattr(defaults, _attr(name))
            d = ParameterDescriptor(description=desc, read_only=ro)
            if rng is not None and isinstance(value, float):
                d.floating_point_range = [FloatingPointRange(from_value=float(rng[0]), to_value=float(rng[1]))]
            elif rng is not None and isinstance(value, int):
                d.integer_range = [IntegerRange(from_value=int(rng[0]), to_value=int(rng[1]), step=1)]
            if isinstance(value, list) and not value:
                from rclpy.parameter import Parameter

                self.declare_parameter(name, Parameter.Type.DOUBLE_ARRAY, d)
            else:
                self.declare_parameter(name, value, d)

    def _read_params(self) -> SimWorldParams:
        p = SimWorldParams()
        for f in fields(SimWorldParams):
            name = f.name.replace("__", ".")
            if not self.has_parameter(name):
                continue
            value = self.get_parameter_or(name).value  # an unset typed array reads as None
            if value is None:
                continue
            setattr(p, f.name, list(value) if isinstance(getattr(p, f.name), list) else value)
        return p

    def _on_set_parameters(self, params) -> SetParametersResult:
        candidate = replace(self.params)
        try:
            for prm in params:
                attr = _attr(prm.name)
                if not hasattr(candidate, attr):
                    continue
                value = prm.value
                if isinstance(getattr(candidate, attr), list):
                    value = [float(v) for v in (value or [])]
                setattr(candidate, attr, value)
            candidate.validate()
        except (CameraError, DriveError, GeometryError, ValueError, TypeError) as exc:
            names = ", ".join(f"{p.name}={p.value!r}" for p in params)
            self.get_logger().warning(f"refused parameter update {names}: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        with self.lock:
            rate_changed = candidate.camera__rate_hz != self.params.camera__rate_hz
            self.params = candidate
            self.camera.noise = candidate.noise()
            self.T_base_cam = candidate.T_base_cam()
            if not candidate.arm__home_positions:
                self.robot.unlock("arm")
        if rate_changed:
            # the same timer with a new period: destroying it while the executor waits on it could
            # fail there ("cannot use Destroyable because destruction was requested") and stop frames
            self._cam_timer.timer_period_ns = int(round(1e9 / candidate.camera__rate_hz))
            self._cam_timer.reset()
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------------------------------
    # Wheels and base
    def set_wheel_source(self, source: Callable[[], tuple[float, float]] | None) -> None:
        """Hook an in-process wheel plant (e.g. ara_magnet's fake Arduino): ``source()`` returns the
        commanded rim speeds (v_left, v_right) [m/s]; used when ``drive.source`` is 'external'."""
        self._wheel_source = source

    def _start_fake_arduino(self) -> None:
        # Imported here: ara_magnet is needed only for this source.
        from ara_magnet.fake_arduino import FakeArduino, FakeArduinoError

        try:
            self.fake = FakeArduino(self.params.fake_arduino__link, seed=self.params.fake_arduino__seed).start()
        except FakeArduinoError as exc:
            link = self.params.fake_arduino__link
            raise SystemExit(f"sim_world: cannot serve the fake Arduino on {link}: {exc}") from exc
        r = self.params.base__wheel_radius

        def wheels() -> tuple[float, float]:
            w = self.fake.plant.wheels  # FL FR RL RR [rad/s]; float reads need no lock
            return 0.5 * (w[0].omega + w[2].omega) * r, 0.5 * (w[1].omega + w[3].omega) * r

        self._wheel_source = wheels
        self._lifted = [False, False]
        # Fault injection and jump state for tests and the mission (private names: this node's).
        grp = self._base_group
        self.create_service(Trigger, "~/fake_arduino/drop_link", self._on_drop_link, callback_group=grp)
        for foot, name in ((0, "front"), (1, "rear")):
            for what in ("refuse", "stall", "lift"):
                self.create_service(SetBool, f"~/fake_arduino/{what}_{name}",
                                    self._fault_handler(what, foot), callback_group=grp)
        self.get_logger().info(f"fake Arduino serving on {self.params.fake_arduino__link}")

    def _on_drop_link(self, request, response):
        self.fake.drop_link(self.params.fake_arduino__drop_duration)
        response.success = True
        response.message = f"serial link dropped for {self.params.fake_arduino__drop_duration} s"
        self.get_logger().warning(response.message)
        return response

    def _fault_handler(self, what: str, foot: int):
        name = ("front", "rear")[foot]

        def handler(request, response):
            on = bool(request.data)
            if what == "refuse":
                self.fake.set_refuse(foot, on)
            elif what == "stall":
                self.fake.set_stall(foot, on)
            else:
                # A lifted foot (the moving foot of a jump) is off the steel for its sensors.
                with self.lock:
                    self._lifted[foot] = on
                    self._feet_on[foot] = None  # re-sync on the next base step
            response.success = True
            response.message = f"{name} foot: {what} {'on' if on else 'off'}"
            self.get_logger().info(f"fake Arduino {response.message}")
            return response

        return handler

    def _sync_fake_arduino(self) -> None:
        """Tell the fake Arduino's plant which feet are over steel; block the wheels while a
        magnetic array touches (full holding force: the wheels cannot turn the robot)."""
        fake = self.fake
        T = self.robot.T_world_base
        for foot, sign in ((0, 1.0), (1, -1.0)):  # FRONT, REAR
            centre = T @ np.array([sign * self.params.base__foot_offset, 0.0, 0.0, 1.0])
            on = not self._lifted[foot] and self.world.surface_under(centre[:3], tolerance=0.01) is not None
            if on != self._feet_on[foot]:
                fake.set_surface(foot, on)
                self._feet_on[foot] = on
        gaps = [fake.gap_mm(0), fake.gap_mm(1)]
        if min(gaps) < self.params.drive__touched_gap_mm:
            self.robot.lock("magnets", f"magnetic array touched (front {gaps[0]:.2f} mm, rear {gaps[1]:.2f} mm)")
        else:
            self.robot.unlock("magnets")

    def _on_wheel_joint_states(self, msg: JointState) -> None:
        vel = dict(zip(msg.name, msg.velocity))
        try:
            left = 0.5 * (vel["front_left_wheel"] + vel["rear_left_wheel"])
            right = 0.5 * (vel["front_right_wheel"] + vel["rear_right_wheel"])
        except KeyError as exc:
            self.get_logger().error(f"wheel_joint_states without velocity of {exc} (names {list(msg.name)}): ignored")
            return
        if not (math.isfinite(left) and math.isfinite(right)):
            self.get_logger().error(f"wheel_joint_states non-finite velocity {list(msg.velocity)}: wheels stopped")
            left = right = 0.0
        r = self.params.base__wheel_radius
        self._wheel_meas = (left * r, right * r)
        self._wheel_meas_time = time.monotonic()

    def _on_magnet_state(self, msg: MagnetState) -> None:
        if msg.foot not in (MagnetState.FRONT, MagnetState.REAR):
            return
        gap = [float(d) for d in msg.distance_mm]
        touched = msg.mode == MagnetState.TOUCHED or (
            msg.mode != MagnetState.FAULT and all(math.isfinite(g) for g in gap)
            and sum(gap) / 2.0 < self.params.drive__touched_gap_mm)
        with self.lock:
            self._touched[msg.foot] = touched
            if any(self._touched):
                feet = [n for n, t in zip(("front", "rear"), self._touched) if t]
                self.robot.lock("magnets", f"magnetic array touched ({', '.join(feet)})")
            else:
                self.robot.unlock("magnets")

    def _on_cmd_vel(self, msg: Twist) -> None:
        v, w = float(msg.linear.x), float(msg.angular.z)
        if not (math.isfinite(v) and math.isfinite(w)):
            self.get_logger().error(f"cmd_vel refused: non-finite linear.x={v} angular.z={w}; wheels stopped")
            v = w = 0.0
        self._cmd = wheel_speeds(v, w, self.params.base__track_width)
        self._cmd_time = time.monotonic()

    def _wheel_command(self, now: float) -> tuple[float, float]:
        src = self.params.drive__source
        if src == "cmd_vel":
            return self._cmd if now - self._cmd_time <= self.params.drive__cmd_timeout else (0.0, 0.0)
        if src == "wheel_joint_states":
            fresh = now - self._wheel_meas_time <= self.params.drive__cmd_timeout
            return self._wheel_meas if fresh else (0.0, 0.0)
        if src in ("external", "fake_arduino") and self._wheel_source is not None:
            return self._wheel_source()
        return 0.0, 0.0

    def _on_base_step(self) -> None:
        now = time.monotonic()
        dt = min(now - self._last_step, 0.2)  # a stalled executor must not teleport the base
        self._last_step = now
        if dt <= 0:
            return
        vl, vr = self._wheel_command(now)
        try:
            with self.lock:
                if self.fake is not None:
                    self._sync_fake_arduino()
                result = self.robot.drive(vl, vr, dt)
        except DriveError as exc:
            self.get_logger().error(f"wheel command refused: {exc}")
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
        p, q = msg.pose.position, msg.pose.orientation
        try:
            T = make_transform(quat_to_matrix([q.x, q.y, q.z, q.w]), [p.x, p.y, p.z])
            with self.lock:
                s = self.robot.teleport(T, self.params.base__teleport_tolerance,
                                        self.params.base__teleport_max_tilt_deg)
        except (GeometryError, OffSurfaceError) as exc:
            self.get_logger().error(f"set_base_pose refused ({p.x:.3f}, {p.y:.3f}, {p.z:.3f}): {exc}")
            return
        self.get_logger().info(f"base placed on '{s.name}' at {np.round(self.robot.T_world_base[:3, 3], 3).tolist()}")
        self._publish_pose()

    # ------------------------------------------------------------------------------------------
    # Jumps: the switching controller sends the deciding assessment's foot_pose (base_link) as the
    # front foot's target, then the rear foot follows behind it. The sim cannot see action goals
    # (they travel on hidden services), so it watches the same two public streams the controller
    # acts on: the newest INCHWORM foothold before the controller entered INCHWORM is the target
    # (the k deciding assessments agree to the foothold raster's cells), and the transition
    # INCHWORM -> MOBILE with event 'jump_done' (both goals succeeded) moves the base there.
    def _on_assessment(self, msg: SurfaceAssessment) -> None:
        if msg.mode != SurfaceAssessment.INCHWORM or not msg.foot_pose_valid:
            return
        p, q = msg.foot_pose.position, msg.foot_pose.orientation
        try:
            T = make_transform(quat_to_matrix([q.x, q.y, q.z, q.w]), [p.x, p.y, p.z])
        except GeometryError as exc:
            self.get_logger().warning(f"surface_assessment foot_pose ignored: {exc}")
            return
        self._jump_candidate = T

    def _on_robot_mode(self, msg: RobotMode) -> None:
        if msg.state == RobotMode.INCHWORM and msg.previous_state != RobotMode.INCHWORM:
            self._jump_target = self._jump_candidate
            return
        if msg.previous_state != RobotMode.INCHWORM:
            return
        target, self._jump_target = self._jump_target, None
        if msg.state != RobotMode.MOBILE or msg.event != MissionEvent.JUMP_DONE:
            return  # a failed or cancelled jump: the feet stay where they are held
        if target is None:
            self.get_logger().error("jump done but no INCHWORM foothold was seen: base not moved")
            return
        try:
            with self.lock:
                T = self.robot.pose_after_jump(target, self.params.jump__base_behind_front, "front")
                s = self.robot.teleport(T, self.params.base__teleport_tolerance,
                                        self.params.base__teleport_max_tilt_deg)
        except (GeometryError, OffSurfaceError) as exc:
            self.get_logger().error(f"jump outcome refused (foothold {np.round(target[:3, 3], 3).tolist()} "
                                    f"in base_link): {exc}")
            return
        self.get_logger().info(f"jump done: base placed on '{s.name}' at "
                               f"{np.round(self.robot.T_world_base[:3, 3], 3).tolist()}")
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
        pos = list(msg.position)
        if len(pos) != len(home):
            self.get_logger().error(f"joint_states has {len(pos)} positions, arm.home_positions {len(home)}: ignored")
            return
        dev = max(abs(a - b) for a, b in zip(pos, home)) if all(math.isfinite(a) for a in pos) else math.inf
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
            float(v) for v in q)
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
        values = {"surface": surface, "x": f"{T[0, 3]:.4f}", "y": f"{T[1, 3]:.4f}", "z": f"{T[2, 3]:.4f}",
                  "odometer_m": f"{odo:.4f}", "frames": str(self._frames), "render_ms": f"{self._render_ms:.1f}",
                  "blocked": self._blocked}
        st.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [st]
        self.pub_diag.publish(arr)


def _raise_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def main(args=None) -> None:
    # Our own SIGINT/SIGTERM handler: rclpy's shuts the context down from C and then also raises
    # KeyboardInterrupt, which can land a second time inside destroy_node (an unclean exit).
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, _raise_interrupt)
    signal.signal(signal.SIGTERM, _raise_interrupt)
    node = None
    executor = None
    code = 0
    try:
        node = SimWorldNode()
        executor = MultiThreadedExecutor(num_threads=3)
        executor.add_node(node)
        executor.spin()
    except (WorldError, OffSurfaceError, InvalidParameterValueException) as exc:
        # A bad world file or parameter is a user error: say which, exit non-zero, no traceback.
        print(f"sim_world: {exc}", flush=True)
        code = 2
    except SystemExit as exc:  # bad parameter combination, message already in exc
        print(exc, flush=True)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not break the cleanup
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if executor is not None:
            executor.shutdown(timeout_sec=2.0)
        if node is not None:
            if node.fake is not None:
                node.fake.stop()
            node.destroy_node()
        rclpy.try_shutdown()
    if code:
        raise SystemExit(code)


if __name__ == "__main__":
    main()
