"""inspector: the ROS wrapper of :mod:`ara_inspection.inspector`.

Subscribes ``image`` (sensor_msgs/Image, rgb8 or bgr8) and ``odom`` (nav_msgs/Odometry); publishes
``defect_mask`` (mono8, 255 = rust), ``defect_overlay`` (rgb8) and ``defect_summary``
(ara_msgs/DefectSummary: defect fraction, regions, the robot pose at the image's capture time),
all stamped with the image's header. Writes the inspection log (CSV + JSON lines) to ``log_dir``.

Inference runs in a worker thread fed by a one-frame slot: when a new image arrives before the
previous one was taken up, the older one is dropped (the newest frame is the useful one on a
moving robot; a queue would only add latency), counted, and reported in a throttled warning.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, fields, replace
from pathlib import Path

import cv2
import numpy as np
import rclpy
from ara_msgs.msg import DefectRegion, DefectSummary
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image

from ara_inspection.corrosion_data import InspectionDataError
from ara_inspection.inspection_log import InspectionLog, InspectionLogError, LoggedPose, yaw_from_quaternion
from ara_inspection.inspector import CorrosionInspector, InspectorConfigError, make_overlay
from ara_inspection.pose_history import PoseHistory, PoseHistoryError
from ara_inspection.segmentation_net import ModelLoadError


class ImageMessageError(ValueError):
    """A sensor_msgs/Image the inspector cannot use (encoding, size, data length)."""


@dataclass(frozen=True)
class InspectorParams:
    """Every parameter of the node."""

    model_path: str = ""
    threshold: float = 0.5
    min_region_px: int = 20
    max_regions: int = 32
    odom_tolerance_s: float = 0.25
    odom_history_s: float = 5.0
    publish_overlay: bool = True
    log_dir: str = "~/.ros/ara_inspection"
    save_overlays: bool = False
    drop_report_s: float = 5.0
    threads: int = 1
    image_reliability: str = "reliable"

    def validate(self) -> InspectorParams:
        for name, lo, hi in (("threshold", 0.01, 0.99), ("odom_tolerance_s", 0.0, 10.0),
                             ("odom_history_s", 0.1, 600.0), ("drop_report_s", 0.1, 3600.0)):
            v = getattr(self, name)
            if not math.isfinite(v) or not lo <= v <= hi:
                raise InspectorConfigError(f"{name} must be in [{lo}, {hi}], got {v!r}")
        for name, lo, hi in (("min_region_px", 0, 307200), ("max_regions", 0, 10000), ("threads", 1, 64)):
            v = getattr(self, name)
            if not lo <= v <= hi:
                raise InspectorConfigError(f"{name} must be in [{lo}, {hi}], got {v!r}")
        if self.image_reliability not in ("reliable", "best_effort"):
            raise InspectorConfigError(
                f"image_reliability must be 'reliable' or 'best_effort', got {self.image_reliability!r}")
        return self


_DESCRIPTIONS = {
    "model_path": ("model file; empty = the model shipped in the package (read-only)", None, True),
    "threshold": ("rust probability above which a pixel is corroded", (0.01, 0.99), False),
    "min_region_px": ("[px at 640x480, scaled with the image] smaller regions are dropped", (0, 307200), False),
    "max_regions": ("most regions listed per summary (0 = all)", (0, 10000), False),
    "odom_tolerance_s": ("[s] largest gap between the image stamp and odometry for a valid pose", (0.0, 10.0), False),
    "odom_history_s": ("[s] odometry history kept for capture-time look-up (read-only)", (0.1, 600.0), True),
    "publish_overlay": ("publish defect_overlay (rgb8)", None, False),
    "log_dir": ("inspection log folder (CSV + JSONL); empty = no log (read-only)", None, True),
    "save_overlays": ("also write an overlay PNG into log_dir/overlays for frames with rust", None, False),
    "drop_report_s": ("[s] period of the 'dropped frames' warning", (0.1, 3600.0), False),
    "threads": ("torch CPU threads for inference (read-only)", (1, 64), True),
    "image_reliability": ("image subscription QoS: 'reliable' or 'best_effort' (sensor-data cameras; read-only)",
                          None, True),
}


def image_to_rgb(msg: Image) -> np.ndarray:
    """sensor_msgs/Image (rgb8/bgr8) -> RGB uint8 (H, W, 3) copy.

    Raises:
        ImageMessageError: another encoding, zero size, or data shorter than height x step.
    """
    enc = msg.encoding.lower()
    if enc not in ("rgb8", "bgr8"):
        raise ImageMessageError(f"image encoding '{msg.encoding}' is not supported (rgb8 or bgr8)")
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    if h == 0 or w == 0:
        raise ImageMessageError(f"zero-size image ({w}x{h})")
    if step < 3 * w:
        raise ImageMessageError(f"step {step} < 3 x width {w} for {enc}")
    # rclpy hands uint8[] over as array.array: np.frombuffer reads it without a copy.
    data = np.frombuffer(msg.data, np.uint8) if len(msg.data) else np.zeros(0, np.uint8)
    if data.size < h * step:
        raise ImageMessageError(f"image data has {data.size} bytes, expected height x step = {h * step}")
    arr = data[: h * step].reshape(h, step)[:, : 3 * w].reshape(h, w, 3)
    if enc == "bgr8":
        arr = arr[..., ::-1]
    return np.ascontiguousarray(arr)


def _image_msg(header, array: np.ndarray, encoding: str) -> Image:
    msg = Image()
    msg.header = header
    msg.height, msg.width = int(array.shape[0]), int(array.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = 0
    channels = 1 if array.ndim == 2 else array.shape[2]
    msg.step = msg.width * channels
    msg.data = np.ascontiguousarray(array).tobytes()
    return msg


def _stamp_s(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


class InspectorNode(Node):
    """The inspector node (see the module docstring)."""

    def __init__(self, **kwargs) -> None:
        super().__init__("inspector", **kwargs)
        defaults = InspectorParams()
        for f in fields(InspectorParams):
            text, rng, read_only = _DESCRIPTIONS[f.name]
            desc = ParameterDescriptor(description=text, read_only=read_only)
            if rng is not None and isinstance(rng[0], int):
                desc.integer_range = [IntegerRange(from_value=rng[0], to_value=rng[1], step=1)]
            elif rng is not None:
                desc.floating_point_range = [FloatingPointRange(from_value=float(rng[0]), to_value=float(rng[1]))]
            self.declare_parameter(f.name, getattr(defaults, f.name), desc)
        self.params = InspectorParams(**{f.name: self.get_parameter(f.name).value for f in fields(InspectorParams)})
        self.params.validate()

        import torch

        torch.set_num_threads(self.params.threads)
        self._inspector = CorrosionInspector(self.params.model_path or None, threshold=self.params.threshold,
                                             min_region_px=self.params.min_region_px,
                                             max_regions=self.params.max_regions)
        self._poses = PoseHistory(self.params.odom_history_s, self.params.odom_tolerance_s)
        self._log: InspectionLog | None = InspectionLog(self.params.log_dir) if self.params.log_dir else None
        self._lock = threading.Condition()
        self._slot: Image | None = None
        self._stop = False
        self._received = self._processed = self._dropped = self._bad = 0
        self._dropped_reported = 0
        self._last_drop_report = 0.0
        self._refusals: dict[str, float] = {}

        self.add_on_set_parameters_callback(self._on_set_parameters)
        # The image callback only moves the message into the one-frame slot, so the executor drains
        # DDS at once and the small depth is no queue: it only lets the slot see (and count) the
        # frames it replaces, where a depth of 1 would drop them silently inside DDS.
        # Reliable by default: best-effort loses
        # whole 640x480 frames (900 kB, many fragments) on a loaded machine; a best-effort camera
        # (sensor-data QoS) needs image_reliability = best_effort, or it will not match.
        rel = (ReliabilityPolicy.RELIABLE if self.params.image_reliability == "reliable"
               else ReliabilityPolicy.BEST_EFFORT)
        img_qos = QoSProfile(depth=4, history=HistoryPolicy.KEEP_LAST, reliability=rel)
        self._mask_pub = self.create_publisher(Image, "defect_mask", 10)
        self._overlay_pub = self.create_publisher(Image, "defect_overlay", 10)
        self._summary_pub = self.create_publisher(DefectSummary, "defect_summary", 10)
        self.create_subscription(Odometry, "odom", self._on_odom, 50)
        self.create_subscription(Image, "image", self._on_image, img_qos)
        self._worker = threading.Thread(target=self._work, name="inspector-worker", daemon=True)
        self._worker.start()
        meta = self._inspector.info.get("meta", {})
        self.get_logger().info(
            f"inspector ready: model {self._inspector.info.get('path')} "
            f"({'skip' if self._inspector.config.skip else 'paper'}"
            f" net, input {self._inspector.config.input_size[0]}x{self._inspector.config.input_size[1]}, "
            f"trained epoch {meta.get('epoch', '?')}), threshold {self.params.threshold}, "
            f"log {self._log.folder if self._log else 'off'}")

    # ---------------------------------------------------------------- parameters
    def _on_set_parameters(self, params) -> SetParametersResult:
        names = {f.name for f in fields(InspectorParams)}
        updates = {}
        for p in params:
            if p.name not in names:
                continue
            if _DESCRIPTIONS[p.name][2]:
                return SetParametersResult(successful=False, reason=f"{p.name} is read-only (restart the node)")
            updates[p.name] = p.value
        try:
            new = replace(self.params, **updates).validate()
            if new.threshold != self.params.threshold or new.min_region_px != self.params.min_region_px \
                    or new.max_regions != self.params.max_regions:
                self._inspector.set_postprocessing(new.threshold, new.min_region_px, new.max_regions)
            self._poses.tolerance_s = new.odom_tolerance_s
        except (InspectorConfigError, TypeError) as exc:
            self.get_logger().warning(f"refused parameter update {updates}: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        self.params = new
        return SetParametersResult(successful=True)

    # ---------------------------------------------------------------- inputs
    def _on_odom(self, msg: Odometry) -> None:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        try:
            self._poses.add(_stamp_s(msg.header.stamp), (p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
        except PoseHistoryError as exc:
            self.get_logger().warning(f"ignored odometry sample: {exc}", throttle_duration_sec=2.0)
            return
        self._odom_frame = msg.header.frame_id or "odom"

    def _on_image(self, msg: Image) -> None:
        with self._lock:
            self._received += 1
            if self._slot is not None:
                self._dropped += 1
            self._slot = msg
            self._lock.notify()
        self._report_drops()

    def _report_drops(self) -> None:
        now = time.monotonic()
        if self._dropped > self._dropped_reported and now - self._last_drop_report >= self.params.drop_report_s:
            self.get_logger().warning(
                f"falling behind: dropped {self._dropped - self._dropped_reported} frames since the last report "
                f"({self._dropped} of {self._received} in total); inspecting the newest frame only")
            self._dropped_reported = self._dropped
            self._last_drop_report = now

    # ---------------------------------------------------------------- worker
    def _work(self) -> None:
        while True:
            with self._lock:
                while self._slot is None and not self._stop:
                    self._lock.wait(0.5)
                if self._stop:
                    return
                msg, self._slot = self._slot, None
            try:
                self._process(msg)
            except (ImageMessageError, InspectionDataError) as exc:
                self._bad += 1
                self._log_refusal(msg, exc)
            except InspectionLogError as exc:
                self.get_logger().error(f"inspection log: {exc}", throttle_duration_sec=10.0)

    def _log_refusal(self, msg: Image, exc: Exception) -> None:
        # Each distinct problem is logged at once; the same one repeated at most every 2 s
        # (a camera with the wrong encoding would otherwise flood the log at frame rate).
        key = type(exc).__name__ + str(exc)[:40]
        now = time.monotonic()
        if now - self._refusals.get(key, -1e9) < 2.0:
            return
        self._refusals[key] = now
        self.get_logger().error(
            f"frame refused ({msg.width}x{msg.height} '{msg.encoding}', stamp {_stamp_s(msg.header.stamp):.3f}): {exc}"
            f" [{self._bad} refused so far]")

    def _process(self, msg: Image) -> None:
        rgb = image_to_rgb(msg)
        res = self._inspector.inspect(rgb, name="image")
        stamp = _stamp_s(msg.header.stamp)
        header = msg.header
        if stamp == 0.0:  # an unstamped camera: the receive time is the best capture time we have
            header.stamp = self.get_clock().now().to_msg()
            stamp = _stamp_s(header.stamp)
        pose = self._poses.at(stamp)

        summary = DefectSummary()
        summary.header = header
        summary.defect_fraction = float(res.defect_fraction)
        summary.inference_ms = float(res.inference_ms)
        for r in res.regions:
            summary.regions.append(DefectRegion(x=r.x, y=r.y, width=r.width, height=r.height, area_px=r.area_px,
                                                area_fraction=float(r.area_fraction)))
        summary.robot_pose_valid = pose is not None
        ps = PoseStamped()
        ps.header.stamp = header.stamp
        ps.header.frame_id = getattr(self, "_odom_frame", "odom")
        if pose is not None:
            ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = pose.position
            (ps.pose.orientation.x, ps.pose.orientation.y, ps.pose.orientation.z,
             ps.pose.orientation.w) = pose.orientation
        summary.robot_pose = ps

        self._mask_pub.publish(_image_msg(header, res.mask.astype(np.uint8) * 255, "mono8"))
        overlay = None
        if self.params.publish_overlay or (self.params.save_overlays and res.regions):
            overlay = make_overlay(rgb, res.mask, res.regions)
        if self.params.publish_overlay:
            self._overlay_pub.publish(_image_msg(header, overlay, "rgb8"))
        self._summary_pub.publish(summary)
        self._processed += 1

        if self._log is not None:
            overlay_file = ""
            if self.params.save_overlays and res.regions:
                folder = self._log.folder / "overlays"
                folder.mkdir(exist_ok=True)
                overlay_file = str(Path("overlays") / f"frame_{self._processed:06d}_{stamp:.3f}.png")
                cv2.imwrite(str(self._log.folder / overlay_file), overlay[..., ::-1])
            lp = None
            if pose is not None:
                lp = LoggedPose(*pose.position, yaw_from_quaternion(*pose.orientation))
            self._log.record(frame=self._processed, stamp_s=stamp, camera_frame=header.frame_id, pose=lp,
                             defect_fraction=res.defect_fraction, regions=res.regions,
                             inference_ms=res.inference_ms, overlay_file=overlay_file)

    def shutdown(self) -> None:
        with self._lock:
            self._stop = True
            self._lock.notify()
        self._worker.join(timeout=5.0)
        if self._log is not None:
            self._log.close()
        self.get_logger().info(f"inspected {self._processed} of {self._received} frames "
                               f"({self._dropped} dropped while busy, {self._bad} refused)")


def main(args=None) -> None:
    rclpy.init(args=args)
    node = None
    try:
        node = InspectorNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ModelLoadError, InspectorConfigError, InspectionLogError, PoseHistoryError) as exc:
        # A bad model file or parameter at start-up: say which, and exit non-zero.
        import sys

        print(f"inspector: cannot start: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        raise SystemExit(2) from exc
    finally:
        if node is not None:
            node.shutdown()
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
