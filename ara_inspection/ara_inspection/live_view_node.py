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

import threading
import time
from dataclasses import dataclass

import foxglove
from ara_common.params import Spec
from ara_common.ros_node import declare, on_set, run_node
from ara_common.stamps import stamp_to_seconds
from foxglove.channels import FrameTransformsChannel, PointCloudChannel, RawImageChannel, SceneUpdateChannel
from nav_msgs.msg import Odometry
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
    camera_to_base__translation: tuple = (0.10, 0.0, 0.50)
    camera_to_base__rotation: tuple = (0.6830127, -0.6830127, 0.1830127, -0.1830127)

    def validate(self) -> LiveViewParams:
        """The checks beyond the ranges of :data:`SPECS`."""
        for name in ("image_max_hz", "cloud_max_hz"):
            if not getattr(self, name) > 0.0:  # the range [0, 100] includes 0; a rate of 0 Hz does not
                raise LiveViewConfigError(f"{name} must be in (0, 100] Hz, got {getattr(self, name)}")
        if len(self.camera_to_base__translation) != 3 or len(self.camera_to_base__rotation) != 4:
            raise LiveViewConfigError("camera_to_base needs translation [x, y, z] and rotation [qx, qy, qz, qw]")
        if not self.host or not self.base_frame:
            raise LiveViewConfigError("host and base_frame must not be empty")
        return self


#: Every parameter (all read-only: the server and subscriptions are set up once; restart to change).
SPECS = {
    "host": Spec("address the WebSocket server listens on (0.0.0.0 = every interface)", read_only=True),
    "port": Spec("WebSocket port; 0 = any free port (logged)", 0, 65535, read_only=True),
    "max_cloud_points": Spec("clouds are decimated to at most this many points", 1, 10_000_000, read_only=True),
    "image_max_hz": Spec("[Hz] most images forwarded per second per image channel", 0.0, 100.0, read_only=True),
    "cloud_max_hz": Spec("[Hz] most clouds forwarded per second", 0.0, 100.0, read_only=True),
    "base_frame": Spec("frame of the robot model (the odometry's child frame)", read_only=True),
    "camera_to_base__translation": Spec("[m] camera -> base_link: p_base = R p_cam + t", read_only=True),
    "camera_to_base__rotation": Spec("[qx, qy, qz, qw] camera optical frame -> base_link", -1.0, 1.0, read_only=True),
}


class LiveViewNode(Node):
    """The live view node (see the module docstring). All parameters are read-only (restart)."""

    def __init__(self, **kwargs) -> None:
        super().__init__("live_view", **kwargs)
        self.params: LiveViewParams = declare(self, LiveViewParams, SPECS, check=LiveViewParams.validate)
        self.add_on_set_parameters_callback(on_set(self, LiveViewParams, SPECS))  # refuses: all read-only
        self._ctx = foxglove.Context()
        self.server = foxglove.start_server(name="ara", host=self.params.host, port=self.params.port, context=self._ctx)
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
        latched = QoSProfile(
            depth=1,
            history=HistoryPolicy.KEEP_LAST,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        p = self.params
        for msg_type, topic, channel, hz in (
            (Image, "image", self._image, p.image_max_hz),
            (Image, "defect_overlay", self._overlay, p.image_max_hz),
            (PointCloud2, "points", self._points, p.cloud_max_hz),
        ):
            self.create_subscription(
                msg_type, topic, lambda m, c=channel, t=topic, h=hz: self._forward(m, c, t, h), sensor
            )
        self.create_subscription(MarkerArray, "surface_markers", lambda m: self._on_markers(m, self._assessment), 5)
        self.create_subscription(MarkerArray, "planned_path_markers", lambda m: self._on_markers(m, self._path), 5)
        self.create_subscription(MarkerArray, "defect_markers", self._on_defects, latched)
        self.create_subscription(Odometry, "odom", self._on_odom, 20)
        self.create_timer(1.0, self._on_timer)
        self.get_logger().info(
            f"live view: Foxglove WebSocket server on ws://{self.params.host}:{self.server.port} "
            f"(channels /camera/image /inspection/overlay /points /assessment /planned_path "
            f"/defect_map /robot /tf)"
        )

    # ------------------------------------------------------------------------------------------
    def _due(self, key: str, hz: float) -> bool:
        now = time.monotonic()
        with self._lock:
            if now - self._last.get(key, -1e9) < 1.0 / hz:
                return False
            self._last[key] = now
            return True

    def _convert(self, msg):
        """A camera message as its Foxglove message (raises ImageMessageError / CloudMessageError)."""
        stamp = stamp_to_seconds(msg.header.stamp)
        if isinstance(msg, Image):
            return lv.raw_image(image_to_rgb(msg), stamp, msg.header.frame_id)
        return lv.point_cloud(cloud_to_xyz(msg), stamp, msg.header.frame_id, self.params.max_cloud_points)

    def _forward(self, msg, channel, topic: str, max_hz: float) -> None:
        # One path for images and clouds: rate limit per topic, convert, remember the camera frame.
        if not self._due(topic, max_hz):
            return
        try:
            out = self._convert(msg)
        except (ImageMessageError, CloudMessageError) as exc:
            self.get_logger().warning(f"{topic} not forwarded: {exc}", throttle_duration_sec=5.0)
            return
        self._cam_frame = msg.header.frame_id or self._cam_frame
        channel.log(out)

    def _on_markers(self, msg: MarkerArray, channel) -> None:
        channel.log(lv.markers_scene(msg, time.time(), self.params.base_frame))

    def _on_defects(self, msg: MarkerArray) -> None:
        self._last_defects = msg
        self._defects.log(lv.markers_scene(msg, time.time(), "odom"))

    def _on_odom(self, msg: Odometry) -> None:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        t = stamp_to_seconds(msg.header.stamp)
        child = msg.child_frame_id or self.params.base_frame
        self._tf.log(
            lv.transforms(
                [(msg.header.frame_id or "odom", child, (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)), self._camera_tf()], t
            )
        )

    def _camera_tf(self):
        return (
            self.params.base_frame,
            self._cam_frame,
            tuple(self.params.camera_to_base__translation),
            tuple(self.params.camera_to_base__rotation),
        )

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
    return run_node(
        LiveViewNode, args=args, name="live_view", on_stop=_shutdown, config_errors=(LiveViewConfigError, RuntimeError)
    )


if __name__ == "__main__":
    raise SystemExit(main())
