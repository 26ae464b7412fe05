"""live_view: a Foxglove WebSocket server carrying the robot live, for people without RViz.

Subscribes the suite's topics and forwards them (converted by :mod:`ara_inspection.live_view`) on
Foxglove channels; open ``ws://HOST:PORT`` in the Foxglove app:

| channel | from | schema |
|---|---|---|
| ``/camera/image`` | ``image`` | foxglove.RawImage |
| ``/inspection/overlay`` | ``defect_overlay`` (rust red, non-steel dimmed) | foxglove.RawImage |
| ``/points`` | ``points`` (decimated) | foxglove.PointCloud |
| ``/assessment`` | ``surface_markers`` | foxglove.SceneUpdate |
| ``/planned_path`` | ``planned_path_markers`` | foxglove.SceneUpdate |
| ``/defect_map`` | ``defect_markers`` (latched) | foxglove.SceneUpdate |
| ``/robot`` | the robot's boxes in base_link | foxglove.SceneUpdate |
| ``/tf`` | ``odom`` (map -> base_link) and the camera extrinsic | foxglove.FrameTransforms |

A separate process: the server's sends never block the inspector or perception.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field, fields

import foxglove
from ara_common.ros_node import run_node
from ara_common.stamps import stamp_to_seconds
from foxglove.channels import FrameTransformsChannel, PointCloudChannel, RawImageChannel, SceneUpdateChannel
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image, PointCloud2
from visualization_msgs.msg import MarkerArray

from ara_inspection import live_view as lv
from ara_inspection.msg_convert import CloudMessageError, ImageMessageError, cloud_to_xyz, image_to_rgb


class LiveViewConfigError(ValueError):
    """A bad port, rate or frame parameter."""


@dataclass(frozen=True)
class LiveViewParams:
    """Every parameter of the node."""

    host: str = "127.0.0.1"
    port: int = 8765
    max_cloud_points: int = 40000
    image_max_hz: float = 5.0
    cloud_max_hz: float = 2.0
    base_frame: str = "base_link"
    camera_to_base__translation: list = field(default_factory=lambda: [0.10, 0.0, 0.50])
    camera_to_base__rotation: list = field(default_factory=lambda: [0.6830127, -0.6830127, 0.1830127, -0.1830127])

    def validate(self) -> LiveViewParams:
        if not 0 <= self.port <= 65535:
            raise LiveViewConfigError(f"port must be in [0, 65535] (0 = any free port), got {self.port}")
        if self.max_cloud_points < 1:
            raise LiveViewConfigError(f"max_cloud_points must be >= 1, got {self.max_cloud_points}")
        for name in ("image_max_hz", "cloud_max_hz"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 < v <= 100.0):
                raise LiveViewConfigError(f"{name} must be in (0, 100] Hz, got {v}")
        if len(self.camera_to_base__translation) != 3 or len(self.camera_to_base__rotation) != 4:
            raise LiveViewConfigError("camera_to_base needs translation [x, y, z] and rotation [qx, qy, qz, qw]")
        if not self.host or not self.base_frame:
            raise LiveViewConfigError("host and base_frame must not be empty")
        return self


_DESCRIPTIONS = {
    "host": "address the WebSocket server listens on (0.0.0.0 = every interface)",
    "port": "WebSocket port; 0 = any free port (logged)",
    "max_cloud_points": "clouds are decimated to at most this many points",
    "image_max_hz": "[Hz] most images forwarded per second per image channel",
    "cloud_max_hz": "[Hz] most clouds forwarded per second",
    "base_frame": "frame of the robot model (the odometry's child frame)",
    "camera_to_base__translation": "[m] camera -> base_link: p_base = R p_cam + t",
    "camera_to_base__rotation": "[qx, qy, qz, qw] camera optical frame -> base_link",
}


class LiveViewNode(Node):
    """The live view node (see the module docstring). All parameters are read-only (restart)."""

    def __init__(self, **kwargs) -> None:
        super().__init__("live_view", **kwargs)
        defaults = LiveViewParams()
        for f in fields(LiveViewParams):
            desc = ParameterDescriptor(description=_DESCRIPTIONS[f.name], read_only=True)
            if f.name == "port":
                desc.integer_range = [IntegerRange(from_value=0, to_value=65535, step=1)]
            self.declare_parameter(f.name.replace("__", "."), getattr(defaults, f.name), desc)
        vals = {}
        for f in fields(LiveViewParams):
            v = self.get_parameter(f.name.replace("__", ".")).value
            vals[f.name] = list(v) if hasattr(v, "tolist") and not isinstance(v, str) else v
        self.params = LiveViewParams(**vals).validate()
        self._ctx = foxglove.Context()
        self.server = foxglove.start_server(name="ara", host=self.params.host, port=self.params.port,
                                            context=self._ctx)
        ch = {"context": self._ctx}
        self._image = RawImageChannel("/camera/image", **ch)
        self._overlay = RawImageChannel("/inspection/overlay", **ch)
        self._points = PointCloudChannel("/points", **ch)
        self._assessment = SceneUpdateChannel("/assessment", **ch)
        self._path = SceneUpdateChannel("/planned_path", **ch)
        self._defects = SceneUpdateChannel("/defect_map", **ch)
        self._robot = SceneUpdateChannel("/robot", **ch)
        self._tf = FrameTransformsChannel("/tf", **ch)
        self._last: dict[str, float] = {}
        self._lock = threading.Lock()
        self._cam_frame = "camera_depth_optical_frame"
        self._last_defects = None  # the latched map, re-sent to late viewers by the timer

        sensor = QoSProfile(depth=2, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.BEST_EFFORT)
        latched = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.create_subscription(Image, "image", lambda m: self._on_image(m, self._image, "image"), sensor)
        self.create_subscription(Image, "defect_overlay", lambda m: self._on_image(m, self._overlay, "overlay"),
                                 sensor)
        self.create_subscription(PointCloud2, "points", self._on_points, sensor)
        self.create_subscription(MarkerArray, "surface_markers", lambda m: self._on_markers(m, self._assessment), 5)
        self.create_subscription(MarkerArray, "planned_path_markers", lambda m: self._on_markers(m, self._path), 5)
        self.create_subscription(MarkerArray, "defect_markers", self._on_defects, latched)
        self.create_subscription(Odometry, "odom", self._on_odom, 20)
        self.create_timer(1.0, self._on_timer)
        self.get_logger().info(f"live view: Foxglove WebSocket server on ws://{self.params.host}:{self.server.port} "
                               f"(channels /camera/image /inspection/overlay /points /assessment /planned_path "
                               f"/defect_map /robot /tf)")

    # ------------------------------------------------------------------------------------------
    def _due(self, key: str, hz: float) -> bool:
        now = time.monotonic()
        with self._lock:
            if now - self._last.get(key, -1e9) < 1.0 / hz:
                return False
            self._last[key] = now
            return True

    def _on_image(self, msg: Image, channel, key: str) -> None:
        if not self._due(key, self.params.image_max_hz):
            return
        try:
            rgb = image_to_rgb(msg)
        except ImageMessageError as exc:
            self.get_logger().warning(f"image on {key} not forwarded: {exc}", throttle_duration_sec=5.0)
            return
        self._cam_frame = msg.header.frame_id or self._cam_frame
        channel.log(lv.raw_image(rgb, stamp_to_seconds(msg.header.stamp), msg.header.frame_id))

    def _on_points(self, msg: PointCloud2) -> None:
        if not self._due("points", self.params.cloud_max_hz):
            return
        try:
            xyz = cloud_to_xyz(msg)
        except CloudMessageError as exc:
            self.get_logger().warning(f"cloud not forwarded: {exc}", throttle_duration_sec=5.0)
            return
        self._cam_frame = msg.header.frame_id or self._cam_frame
        self._points.log(lv.point_cloud(xyz, stamp_to_seconds(msg.header.stamp), msg.header.frame_id,
                                        self.params.max_cloud_points))

    def _on_markers(self, msg: MarkerArray, channel) -> None:
        channel.log(lv.markers_scene(msg, time.time(), self.params.base_frame))

    def _on_defects(self, msg: MarkerArray) -> None:
        self._last_defects = msg
        self._defects.log(lv.markers_scene(msg, time.time(), "odom"))

    def _on_odom(self, msg: Odometry) -> None:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        t = stamp_to_seconds(msg.header.stamp)
        child = msg.child_frame_id or self.params.base_frame
        self._tf.log(lv.transforms([(msg.header.frame_id or "odom", child, (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)),
                                    self._camera_tf()], t))

    def _camera_tf(self):
        return (self.params.base_frame, self._cam_frame, tuple(self.params.camera_to_base__translation),
                tuple(self.params.camera_to_base__rotation))

    def _on_timer(self) -> None:
        # The robot model, the camera mount and the latest defect map once a second: a viewer that
        # connects later gets them without waiting for the next change.
        t = time.time()
        self._robot.log(lv.robot_scene(t, self.params.base_frame))
        self._tf.log(lv.transforms([self._camera_tf()], t))
        if self._last_defects is not None:
            self._defects.log(lv.markers_scene(self._last_defects, t, "odom"))

    def shutdown(self) -> None:
        self.server.stop()


def _shutdown(node: LiveViewNode) -> None:
    node.shutdown()


def main(args=None) -> int:
    return run_node(LiveViewNode, args=args, name="live_view", on_stop=_shutdown,
                    config_errors=(LiveViewConfigError, RuntimeError))


if __name__ == "__main__":
    raise SystemExit(main())

