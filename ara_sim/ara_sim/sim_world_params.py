"""The parameters of the ``sim_world`` node (no rclpy): one typed dataclass, a
:class:`~ara_common.params.Spec` per field (description with units, range, read-only, choices) and
the cross-field check. The node declares them with :func:`ara_common.ros_node.declare` and refuses
bad updates with :func:`ara_common.ros_node.on_set`.

Field ``a__b`` is the ROS parameter ``a.b`` (the YAML group ``a:`` / ``b:``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ara_common.params import Spec
from ara_mobile.diff_drive_sim import SimParams

from ara_sim.camera import CameraIntrinsics, DepthNoise
from ara_sim.geometry import extrinsic_transform
from ara_sim.robot import sim_drive_params

DRIVE_SOURCES = ("cmd_vel", "wheel_joint_states", "none")


@dataclass(frozen=True)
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
    camera_to_base__translation: tuple[float, ...] = (0.25, 0.0, 0.40)
    camera_to_base__rotation: tuple[float, ...] = (-0.6272114, 0.6272114, -0.3265056, 0.3265056)  # ahead, 35 deg down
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
    drive__touched_gap_mm: float = 0.5
    arm__home_positions: tuple[float, ...] = ()
    arm__home_tolerance: float = 0.05
    ground_truth_rate_hz: float = 20.0
    jump__follow: bool = True
    jump__base_behind_front: float = 0.15

    def intrinsics(self) -> CameraIntrinsics:
        return CameraIntrinsics(
            self.camera__width, self.camera__height, self.camera__fx, self.camera__fy, self.camera__cx, self.camera__cy
        )

    def noise(self) -> DepthNoise:
        return DepthNoise(
            self.camera__noise__axial_coefficient,
            self.camera__noise__dropout_probability,
            self.camera__noise__min_range,
            self.camera__noise__max_range,
            self.camera__noise__max_incidence_deg,
            self.camera__noise__shadow_jump,
            self.camera__noise__rgb_noise,
        )

    def drive(self) -> SimParams:
        """The wheel plant's parameters."""
        # Measured wheel speeds come out of the Arduino plant's own motor model, already lagged and
        # limited: the sim must not filter them a second time.
        measured = self.drive__source == "wheel_joint_states"
        return sim_drive_params(
            self.base__track_width,
            self.base__wheel_radius,
            1e3 if measured else self.base__max_wheel_speed,
            0.0 if measured else self.base__motor_time_constant,
        )

    def wheel_contacts(self) -> list[tuple[float, float]]:
        """Wheel contact points (x, y) in base_link: under both feet, on both sides."""
        x, y = self.base__foot_offset, self.base__track_width / 2.0
        return [(x, y), (x, -y), (-x, y), (-x, -y)]

    def T_base_cam(self) -> np.ndarray:
        return extrinsic_transform(self.camera_to_base__translation, self.camera_to_base__rotation)


SPECS: dict[str, Spec] = {
    "world_file": Spec("world YAML: a path or a shipped world's name (two_slabs, step_down, ibeam)", read_only=True),
    "world_frame": Spec("frame of ground_truth_pose and set_base_pose", read_only=True),
    "camera_frame": Spec("frame_id of points, image, camera_info (z forward, x right, y down)", read_only=True),
    "camera__rate_hz": Spec("[Hz] camera frame rate", 0.2, 30.0),
    "camera__width": Spec("[px] image width", 8, 8192, read_only=True),
    "camera__height": Spec("[px] image height", 8, 8192, read_only=True),
    "camera__fx": Spec("[px] focal length x", 1.0, 10000.0, read_only=True),
    "camera__fy": Spec("[px] focal length y", 1.0, 10000.0, read_only=True),
    "camera__cx": Spec("[px] principal point x", -10000.0, 10000.0, read_only=True),
    "camera__cy": Spec("[px] principal point y", -10000.0, 10000.0, read_only=True),
    "camera__seed": Spec("noise seed; -1 = random each start", -1, 2**31 - 1, read_only=True),
    "camera__noise__axial_coefficient": Spec("[1/m] depth sigma = k z^2 (Xtion: 1.425e-3)", 0.0, 0.1),
    "camera__noise__dropout_probability": Spec("fraction of pixels randomly without a return", 0.0, 1.0),
    "camera__noise__min_range": Spec("[m] nearest return", 0.0, 10.0),
    "camera__noise__max_range": Spec("[m] farthest return", 0.01, 100.0),
    "camera__noise__max_incidence_deg": Spec("[deg] steeper incidence gives no return", 1.0, 90.0),
    "camera__noise__shadow_jump": Spec("[m] depth jump that shadows the far pixel; 0 = off", 0.0, 10.0),
    "camera__noise__rgb_noise": Spec("colour noise sigma [levels]", 0.0, 50.0),
    "camera_to_base__translation": Spec("[m] camera -> base_link: p_base = R p_cam + t"),
    "camera_to_base__rotation": Spec("[qx, qy, qz, qw] camera optical frame -> base_link"),
    "base__rate_hz": Spec("[Hz] wheel plant integration rate", 1.0, 1000.0, read_only=True),
    "base__track_width": Spec("[m] distance between left and right wheels", 0.01, 5.0, read_only=True),
    "base__wheel_radius": Spec("[m] wheel radius", 0.001, 1.0, read_only=True),
    "base__max_wheel_speed": Spec("[m/s] motor saturation", 0.001, 10.0, read_only=True),
    "base__motor_time_constant": Spec("[s] first-order motor lag; 0 = ideal", 0.0, 10.0, read_only=True),
    "base__foot_offset": Spec("[m] distance of each foot's wheels from base_link along x", 0.0, 2.0, read_only=True),
    "base__teleport_tolerance": Spec("[m] how far set_base_pose may be off a surface plane", 0.0, 1.0),
    "base__teleport_max_tilt_deg": Spec("[deg] allowed angle between pose z and surface normal", 0.0, 90.0),
    "drive__source": Spec(
        "wheel speeds from: cmd_vel (the sim's motor model) | wheel_joint_states (the bridge's "
        "encoder speeds: any Arduino, simavr too) | none",
        read_only=True,
        choices=DRIVE_SOURCES,
    ),
    "drive__cmd_timeout": Spec("[s] a cmd_vel / wheel_joint_states older than this stops the wheels", 0.01, 10.0),
    "drive__touched_gap_mm": Spec("[mm] an array closer than this to the steel blocks the wheels", 0.0, 6.0),
    "arm__home_positions": Spec("[rad] folded arm (joint_states order); empty = never lock the wheels"),
    "arm__home_tolerance": Spec("[rad] joint deviation from home that locks the wheels", 0.0, 10.0),
    "ground_truth_rate_hz": Spec("[Hz] ground_truth_pose rate", 0.1, 1000.0, read_only=True),
    "jump__follow": Spec(
        "move the base where a completed inch-worm jump put it (robot_mode INCHWORM -> MOBILE "
        "'jump_done', target = the deciding surface_assessment's foot_pose)",
        read_only=True,
    ),
    "jump__base_behind_front": Spec(
        "[m] base_link behind the front foot after a jump (half the switching controller's rear_follow_offset_m)",
        0.0,
        1.0,
    ),
}


def check(params: SimWorldParams) -> None:
    """The checks across fields and inside the core's types (ranges are the Specs').

    Raises:
        ValueError: a ``CameraError`` (intrinsics, noise), ``SimError`` (wheel plant),
            ``GeometryError`` (a non-unit quaternion, a bad translation) or a plain ``ValueError``.
    """
    params.intrinsics().validate()
    params.noise().validate()
    params.drive().validate()
    params.T_base_cam()
    if not all(math.isfinite(v) for v in params.arm__home_positions):
        raise ValueError(f"arm.home_positions must be finite, got {list(params.arm__home_positions)}")
