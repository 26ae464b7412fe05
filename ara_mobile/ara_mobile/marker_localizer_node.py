"""marker_localizer: sensor_msgs/Image + CameraInfo -> geometry_msgs/PoseStamped ``marker_pose``.

Detects the ArUco markers of the marker map in ``image`` (with the intrinsics of the latest
``camera_info``) and publishes the robot *base* pose in the odom frame (stamped with the image
time, so the odometry can compensate the latency). Marker map: ``marker_ids`` and, per id, 7
numbers in ``marker_poses`` (x y z [m], qx qy qz qw) of the marker in the odom frame; the fixed
camera extrinsic is ``camera_to_base.translation`` [m] and ``camera_to_base.rotation`` (qx qy qz
qw): p_base = R p_cam + t, camera optical frame (the names ara_perception and ara_sim use).
With ``planar`` (default) the fix is the base upright on the odom plane (x, y, yaw; z = 0), and a
base off that plane gives none; ``corner_refinement`` picks ArUco's corner refinement.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from ara_common.params import ParamError, Spec
from ara_common.ros_node import declare, on_set, run_node
from ara_common.transforms import TransformError, matrix_to_quat, pose_to_matrix
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image

from ara_mobile.marker_localization import (
    CameraIntrinsics,
    MarkerLocalizationError,
    MarkerLocalizer,
    image_to_gray,
    supported_encoding,
)


@dataclass
class MarkerLocalizerParams:
    marker_length: float = 0.05
    dictionary: str = "DICT_4X4_50"
    marker_ids: list = field(default_factory=lambda: [0])
    marker_poses: list = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    # the extrinsic under the same names as ara_perception / ara_sim (defaults: ara_sim's camera)
    camera_to_base__translation: list = field(default_factory=lambda: [0.25, 0.0, 0.40])
    camera_to_base__rotation: list = field(default_factory=lambda: [-0.6532815, 0.6532815, -0.2705981, 0.2705981])
    max_reprojection_error_px: float = 3.0
    min_marker_side_px: float = 12.0
    planar: bool = True
    corner_refinement: str = "contour"
    frame_id: str = "odom"


SPECS = {
    "marker_length": Spec("[m] side of the markers' black square", 0.005, 2.0),
    "dictionary": Spec("OpenCV ArUco dictionary name, e.g. DICT_4X4_50"),
    "marker_ids": Spec("ids of the mapped markers"),
    "marker_poses": Spec("per id: x y z [m] qx qy qz qw of the marker in the odom frame"),
    "camera_to_base__translation": Spec("[m] camera origin in base_link: p_base = R p_cam + t (optical frame)"),
    "camera_to_base__rotation": Spec("[qx, qy, qz, qw] rotation R of camera_to_base"),
    "max_reprojection_error_px": Spec("[px] pose solutions worse than this are refused", 0.1, 50.0),
    "min_marker_side_px": Spec("[px] smaller markers are ignored", 4.0, 1000.0),
    "planar": Spec("solve x, y, yaw of a base upright on the odom plane z = 0 (false: the 6-DOF pose)"),
    "corner_refinement": Spec("ArUco corner refinement: contour | subpix | apriltag | none"),
    "frame_id": Spec("frame of the published pose (the marker map's)", read_only=True),
}


def build_localizer(p: MarkerLocalizerParams) -> MarkerLocalizer:
    """Localizer from the node parameters; raises MarkerLocalizationError with the bad value."""
    ids = list(p.marker_ids)
    poses = list(p.marker_poses)
    if len(poses) != 7 * len(ids):
        raise MarkerLocalizationError(
            f"marker_poses needs 7 numbers per marker id: {len(ids)} ids, {len(poses)} numbers"
        )
    if len(set(ids)) != len(ids):
        raise MarkerLocalizationError(f"duplicate marker ids in {ids}")
    mmap = {}
    for k, mid in enumerate(ids):
        v = poses[7 * k : 7 * k + 7]
        try:
            mmap[int(mid)] = pose_to_matrix(v[0:3], v[3:7])
        except TransformError as exc:
            raise MarkerLocalizationError(f"marker_poses of id {mid}: {exc}") from exc
    t, q = list(p.camera_to_base__translation), list(p.camera_to_base__rotation)
    if len(t) != 3 or len(q) != 4:
        raise MarkerLocalizationError(f"camera_to_base needs translation [3] and rotation [4], got {t} and {q}")
    try:
        T = pose_to_matrix(t, q)
    except TransformError as exc:
        raise MarkerLocalizationError(f"camera_to_base: {exc}") from exc
    return MarkerLocalizer(
        mmap,
        p.marker_length,
        T,
        p.dictionary,
        p.max_reprojection_error_px,
        p.min_marker_side_px,
        planar=bool(p.planar),
        corner_refinement=str(p.corner_refinement),
    )


class MarkerLocalizerNode(Node):
    def __init__(self) -> None:
        super().__init__("marker_localizer")
        self.params: MarkerLocalizerParams = declare(self, MarkerLocalizerParams, SPECS)
        try:
            self.localizer = build_localizer(self.params)
        except MarkerLocalizationError as exc:
            raise ParamError(f"invalid parameters: {exc}") from exc
        self.add_on_set_parameters_callback(on_set(self, MarkerLocalizerParams, SPECS, self._apply))
        self.camera: CameraIntrinsics | None = None
        self._bad_encodings: set[str] = set()
        sensor = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.pub = self.create_publisher(PoseStamped, "marker_pose", 10)
        self.create_subscription(CameraInfo, "camera_info", self._on_info, sensor)
        self.create_subscription(Image, "image", self._on_image, sensor)
        self.get_logger().info(
            f"marker_localizer: {len(self.localizer.marker_map)} mapped markers, "
            f"{self.params.dictionary}, {self.params.marker_length} m"
        )

    def _apply(self, candidate: MarkerLocalizerParams) -> None:
        try:
            self.localizer = build_localizer(candidate)
        except MarkerLocalizationError as exc:
            raise ValueError(str(exc)) from exc

    def _on_info(self, msg: CameraInfo) -> None:
        try:
            self.camera = CameraIntrinsics.from_lists(list(msg.k), list(msg.d), msg.width, msg.height)
        except MarkerLocalizationError as exc:
            self.get_logger().warning(f"camera_info ignored: {exc} (k={list(msg.k)})", throttle_duration_sec=5.0)

    def _on_image(self, msg: Image) -> None:
        if self.camera is None:
            self.get_logger().warning("image ignored: no valid camera_info yet", throttle_duration_sec=5.0)
            return
        if not supported_encoding(msg.encoding):
            # a configuration problem: say it once per encoding, not at the frame rate
            if msg.encoding not in self._bad_encodings:
                self._bad_encodings.add(msg.encoding)
                self.get_logger().error(f"images ignored: unsupported image encoding {msg.encoding!r}")
            return
        try:
            gray = image_to_gray(msg.data, msg.width, msg.height, msg.encoding, msg.step)
        except MarkerLocalizationError as exc:
            self.get_logger().warning(f"image ignored: {exc}", throttle_duration_sec=2.0)
            return
        try:
            est = self.localizer.localize(gray, self.camera)
        except MarkerLocalizationError as exc:
            self.get_logger().warning(f"no marker fix: {exc}", throttle_duration_sec=2.0)
            return
        if est is None:
            self.get_logger().debug(f"no marker fix: {self.localizer.last_rejection}")
            return
        out = PoseStamped()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = self.params.frame_id
        T = est.T_odom_base
        out.pose.position.x, out.pose.position.y, out.pose.position.z = (float(v) for v in T[:3, 3])
        q = matrix_to_quat(T[:3, :3])
        out.pose.orientation.x, out.pose.orientation.y, out.pose.orientation.z, out.pose.orientation.w = q
        if not np.all(np.isfinite(T)):
            self.get_logger().warning("non-finite marker pose dropped", throttle_duration_sec=2.0)
            return
        self.pub.publish(out)


def main(args=None) -> int:
    return run_node(MarkerLocalizerNode, args=args, name="marker_localizer")


if __name__ == "__main__":
    raise SystemExit(main())
