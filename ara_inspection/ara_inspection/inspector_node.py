"""inspector: the ROS wrapper of :mod:`ara_inspection.inspector` and :mod:`ara_inspection.defect_map`.

Subscribes ``image`` (sensor_msgs/Image, rgb8 or bgr8), ``points`` (the organized cloud registered
to the image), ``camera_info`` and ``odom`` (nav_msgs/Odometry). Image and cloud are paired by
stamp (:mod:`ara_inspection.frame_sync`); each pair is put on the steel (planes in the depth), only
the steel is inspected, and its rust regions are merged into the defect map with the camera pose
at capture time. Publishes ``defect_mask`` (mono8, 255 = rust), ``defect_overlay`` (rgb8),
``defect_summary`` (ara_msgs/DefectSummary), all stamped with the image's header, and
``defect_map`` (ara_msgs/DefectMap, latched) with ``defect_markers`` (MarkerArray). Service
``save_defect_map`` (std_srvs/Trigger) writes the map as GeoJSON and CSV into ``log_dir``.
Frames that cannot be registered (no depth paired, no camera_info, no pose, no plane) are
refused, logged with the reason and counted (``frames_refused``). Writes the inspection log
(CSV + JSON lines) to ``log_dir``. ``require_depth: false`` inspects whole images (no map).

Inference runs in a worker thread fed by a one-frame slot: when a new image arrives before the
previous one was taken up, the older one is dropped (the newest frame is the useful one on a
moving robot; a queue would only add latency), counted, and reported in a throttled warning.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from ara_common.params import Spec
from ara_common.ros_node import declare, on_set, run_node
from ara_common.stamps import stamp_to_seconds
from ara_common.transforms import QuaternionError, TransformError, pose_to_matrix, yaw_from_quaternion
from ara_msgs.msg import Defect, DefectMap, DefectRegion, DefectSummary
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PoseStamped, Vector3
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image, PointCloud2
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker, MarkerArray

from ara_inspection.corrosion_data import InspectionDataError
from ara_inspection.defect_export import DefectExportError, write_defect_files
from ara_inspection.defect_map import DefectMap as CoreDefectMap
from ara_inspection.defect_map import DefectMapError, DefectMapParams
from ara_inspection.fiducials import FiducialError, MarkerMasker
from ara_inspection.frame_sync import ApproximateTimeSync
from ara_inspection.inspection_log import InspectionLog, InspectionLogError, LoggedPose
from ara_inspection.inspector import CorrosionInspector, InspectorConfigError, make_overlay
from ara_inspection.mapping_pipeline import inspect_and_map
from ara_inspection.msg_convert import CloudMessageError, ImageMessageError, cloud_to_xyz, image_to_rgb
from ara_inspection.pose_history import PoseHistory, PoseHistoryError
from ara_inspection.segmentation_net import ModelLoadError
from ara_inspection.steel_registration import CameraModel, RegistrationError, RegistrationParams


class FrameRefused(ValueError):
    """A frame that cannot be put on the map (no camera_info, no pose at capture time)."""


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
    require_depth: bool = True
    sync_slop_s: float = 0.05
    camera_to_base__translation: tuple = (0.10, 0.0, 0.50)
    camera_to_base__rotation: tuple = (0.6830127, -0.6830127, 0.1830127, -0.1830127)
    registration__tolerance: float = 0.012
    registration__max_depth: float = 1.2
    map__threshold: float = 0.7
    map__merge_distance: float = 0.01
    map__cell_size: float = 0.002
    map__min_vote: float = 0.5
    map__publish_period_s: float = 1.0
    marker_dictionary: str = "DICT_4X4_50"

    def validate(self) -> InspectorParams:
        """The checks across fields and beyond ranges (the ranges are in :data:`SPECS`)."""
        if self.image_reliability not in ("reliable", "best_effort"):
            raise InspectorConfigError(
                f"image_reliability must be 'reliable' or 'best_effort', got {self.image_reliability!r}"
            )
        t, q = list(self.camera_to_base__translation), list(self.camera_to_base__rotation)
        if len(t) != 3 or len(q) != 4 or not all(math.isfinite(float(v)) for v in t + q):
            raise InspectorConfigError(
                f"camera_to_base needs translation [x, y, z] and rotation [qx, qy, qz, qw], got {t!r}, {q!r}"
            )
        if abs(math.sqrt(sum(float(v) ** 2 for v in q)) - 1.0) > 1e-3:
            raise InspectorConfigError(f"camera_to_base.rotation must be a unit quaternion, got {q!r}")
        if self.marker_dictionary:
            try:
                MarkerMasker(self.marker_dictionary)
            except FiducialError as exc:
                raise InspectorConfigError(str(exc)) from exc
        return self

    def T_base_cam(self) -> np.ndarray:
        """The camera extrinsic: p_base = R p_cam + t."""
        return pose_to_matrix(
            [float(v) for v in self.camera_to_base__translation], [float(v) for v in self.camera_to_base__rotation]
        )

    def registration(self) -> RegistrationParams:
        return RegistrationParams(
            tolerance=self.registration__tolerance,
            max_depth=self.registration__max_depth,
            fit_tolerance=min(0.004, self.registration__tolerance),
        ).validate()

    def map_params(self) -> DefectMapParams:
        return DefectMapParams(
            merge_distance=self.map__merge_distance,
            cell_size=self.map__cell_size,
            min_vote=self.map__min_vote,
            min_region_px=max(1, self.min_region_px),
        ).validate()


#: Every parameter's description, range and read-only flag (names: ``a__b`` is ``a.b``).
SPECS = {
    "model_path": Spec("model file; empty = the model shipped in the package", read_only=True),
    "threshold": Spec("rust probability above which a pixel is corroded", 0.01, 0.99),
    "min_region_px": Spec("[px at 640x480, scaled with the image] smaller regions are dropped", 0, 307200),
    "max_regions": Spec("most regions listed per summary (0 = all)", 0, 10000),
    "odom_tolerance_s": Spec("[s] largest gap between the image stamp and odometry for a valid pose", 0.0, 10.0),
    "odom_history_s": Spec("[s] odometry history kept for capture-time look-up", 0.1, 600.0, read_only=True),
    "publish_overlay": Spec("publish defect_overlay (rgb8)"),
    "log_dir": Spec("inspection log folder (CSV + JSONL); empty = no log", read_only=True),
    "save_overlays": Spec("also write an overlay PNG into log_dir/overlays for frames with rust"),
    "drop_report_s": Spec("[s] period of the 'dropped frames' warning", 0.1, 3600.0),
    "threads": Spec("torch CPU threads for inference", 1, 64, read_only=True),
    "image_reliability": Spec(
        "image subscription QoS (best_effort for sensor-data cameras)",
        read_only=True,
        choices=("reliable", "best_effort"),
    ),
    "require_depth": Spec(
        "inspect only registered (image, depth) pairs on the steel and map them; false = whole images, no map",
        read_only=True,
    ),
    "sync_slop_s": Spec("[s] largest image-cloud stamp difference of a pair", 0.0, 1.0),
    "camera_to_base__translation": Spec("[m] camera -> base_link: p_base = R p_cam + t", read_only=True),
    "camera_to_base__rotation": Spec("[qx, qy, qz, qw] camera optical frame -> base_link", -1.0, 1.0, read_only=True),
    "registration__tolerance": Spec("[m] largest distance of a steel pixel's point from its plane", 0.001, 0.2),
    "registration__max_depth": Spec("[m] farther pixels are not inspected", 0.1, 20.0),
    "map__threshold": Spec(
        "rust probability above which a pixel enters the map (the model over-segments rims)", 0.01, 0.999
    ),
    "map__merge_distance": Spec("[m] rust this close to a defect joins it", 0.0, 0.5, read_only=True),
    "map__cell_size": Spec("[m] vote grid cell on the surfaces", 0.0005, 0.05, read_only=True),
    "map__min_vote": Spec("fraction of the views of a cell that must call it rust", 0.01, 1.0, read_only=True),
    "map__publish_period_s": Spec("[s] shortest period between defect_map messages", 0.0, 3600.0),
    "marker_dictionary": Spec(
        "ArUco dictionary of the localisation markers, not inspected; empty = none", read_only=True
    ),
}


def _to_time(t: float) -> Time:
    sec = int(math.floor(t))
    return Time(sec=sec, nanosec=min(int(round((t - sec) * 1e9)), 999_999_999))


def defect_markers(msg: DefectMap) -> MarkerArray:
    """RViz/Foxglove markers of a DefectMap: each outline a closed red line, its id and area as text."""
    out = MarkerArray()
    clear = Marker()
    clear.header = msg.header
    clear.action = Marker.DELETEALL
    out.markers.append(clear)
    for d in msg.defects:
        line = Marker()
        line.header = msg.header
        line.ns, line.id, line.type, line.action = "defect_outlines", int(d.id), Marker.LINE_STRIP, Marker.ADD
        lift = d.surface_normal  # 2 mm off the steel, so the line is not hidden in the surface
        line.points = [
            Point(x=p.x + 0.002 * lift.x, y=p.y + 0.002 * lift.y, z=p.z + 0.002 * lift.z)
            for p in list(d.outline) + list(d.outline[:1])
        ]
        line.scale.x = 0.004
        line.color.r, line.color.g, line.color.b, line.color.a = 1.0, 0.15, 0.1, 1.0
        line.pose.orientation.w = 1.0
        text = Marker()
        text.header = msg.header
        text.ns, text.id, text.type, text.action = "defect_labels", int(d.id), Marker.TEXT_VIEW_FACING, Marker.ADD
        text.pose.position = Point(
            x=d.centroid.x + 0.03 * lift.x, y=d.centroid.y + 0.03 * lift.y, z=d.centroid.z + 0.03 * lift.z
        )
        text.pose.orientation.w = 1.0
        text.scale.z = 0.03
        text.color.r = text.color.g = text.color.b = text.color.a = 1.0
        text.text = f"#{d.id} {d.area_cm2:.0f} cm2"
        out.markers.extend([line, text])
    return out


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


class InspectorNode(Node):
    """The inspector node (see the module docstring)."""

    def __init__(self, **kwargs) -> None:
        super().__init__("inspector", **kwargs)
        self.params: InspectorParams = declare(self, InspectorParams, SPECS, check=InspectorParams.validate)

        import torch

        torch.set_num_threads(self.params.threads)
        self._inspector = CorrosionInspector(
            self.params.model_path or None,
            threshold=self.params.threshold,
            min_region_px=self.params.min_region_px,
            max_regions=self.params.max_regions,
        )
        self._poses = PoseHistory(self.params.odom_history_s, self.params.odom_tolerance_s)
        self._log: InspectionLog | None = InspectionLog(self.params.log_dir) if self.params.log_dir else None
        self._lock = threading.Condition()
        self._slot: Image | None = None
        self._stop = False
        self._received = self._processed = self._dropped = self._bad = 0
        self._dropped_reported = 0
        self._last_drop_report = 0.0
        self._refusals: dict[str, float] = {}
        self._reg_params = self.params.registration()
        self._map = CoreDefectMap(self.params.map_params())
        self._map_lock = threading.Lock()
        self._T_base_cam = self.params.T_base_cam()
        self._markers = MarkerMasker(self.params.marker_dictionary) if self.params.marker_dictionary else None
        self._sync = ApproximateTimeSync(self.params.sync_slop_s, queue_size=8)
        self._camera: CameraModel | None = None
        self._map_dirty = False
        self._last_map_pub = -1e9
        self._odom_frame = "odom"

        self.add_on_set_parameters_callback(on_set(self, InspectorParams, SPECS, self._apply_params))
        # The image callback only moves the message into the one-frame slot, so the executor drains
        # DDS at once and the small depth is no queue: it only lets the slot see (and count) the
        # frames it replaces, where a depth of 1 would drop them silently inside DDS.
        # Reliable by default: best-effort loses
        # whole 640x480 frames (900 kB, many fragments) on a loaded machine; a best-effort camera
        # (sensor-data QoS) needs image_reliability = best_effort, or it will not match.
        rel = (
            ReliabilityPolicy.RELIABLE if self.params.image_reliability == "reliable" else ReliabilityPolicy.BEST_EFFORT
        )
        img_qos = QoSProfile(depth=4, history=HistoryPolicy.KEEP_LAST, reliability=rel)
        self._mask_pub = self.create_publisher(Image, "defect_mask", 10)
        self._overlay_pub = self.create_publisher(Image, "defect_overlay", 10)
        self._summary_pub = self.create_publisher(DefectSummary, "defect_summary", 10)
        latched = QoSProfile(
            depth=1,
            history=HistoryPolicy.KEEP_LAST,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        self._map_pub = self.create_publisher(DefectMap, "defect_map", latched)
        self._markers_pub = self.create_publisher(MarkerArray, "defect_markers", latched)
        self.create_subscription(Odometry, "odom", self._on_odom, 50)
        self.create_subscription(Image, "image", self._on_image, img_qos)
        if self.params.require_depth:
            self.create_subscription(
                PointCloud2,
                "points",
                self._on_points,
                QoSProfile(depth=4, history=HistoryPolicy.KEEP_LAST, reliability=rel),
            )
            self.create_subscription(CameraInfo, "camera_info", self._on_camera_info, 10)
            self.create_service(Trigger, "save_defect_map", self._on_save)
        self._worker = threading.Thread(target=self._work, name="inspector-worker", daemon=True)
        self._worker.start()
        meta = self._inspector.info.get("meta", {})
        self.get_logger().info(
            f"inspector ready: model {self._inspector.info.get('path')} "
            f"({'skip' if self._inspector.config.skip else 'paper'}"
            f" net, input {self._inspector.config.input_size[0]}x{self._inspector.config.input_size[1]}, "
            f"trained epoch {meta.get('epoch', '?')}), threshold {self.params.threshold}, "
            f"log {self._log.folder if self._log else 'off'}; "
            + (
                "registered frames only (image + points), defect map on"
                if self.params.require_depth
                else "whole images (require_depth false), no defect map"
            )
        )

    # ---------------------------------------------------------------- parameters
    def _apply_params(self, new: InspectorParams) -> None:
        # Called with a range-checked candidate; a ValueError refuses it (logged with its reason).
        new.validate()
        reg = new.registration()
        if (
            new.threshold != self.params.threshold
            or new.min_region_px != self.params.min_region_px
            or new.max_regions != self.params.max_regions
        ):
            self._inspector.set_postprocessing(new.threshold, new.min_region_px, new.max_regions)
        self._poses.tolerance_s = new.odom_tolerance_s
        self._sync.slop_s = new.sync_slop_s
        self._reg_params = reg

    # ---------------------------------------------------------------- inputs
    def _on_odom(self, msg: Odometry) -> None:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        try:
            self._poses.add(stamp_to_seconds(msg.header.stamp), (p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
        except PoseHistoryError as exc:
            self.get_logger().warning(f"ignored odometry sample: {exc}", throttle_duration_sec=2.0)
            return
        self._odom_frame = msg.header.frame_id or "odom"

    def _on_camera_info(self, msg: CameraInfo) -> None:
        k = list(msg.k)
        cam = CameraModel(int(msg.width), int(msg.height), float(k[0]), float(k[4]), float(k[2]), float(k[5]))
        try:
            self._camera = cam.validate()
        except RegistrationError as exc:
            self.get_logger().warning(f"ignored camera_info: {exc}", throttle_duration_sec=5.0)

    def _on_image(self, msg: Image) -> None:
        with self._lock:
            self._received += 1
        if not self.params.require_depth:
            self._offer((msg, None))
            return
        self._pair("a", msg)

    def _on_points(self, msg: PointCloud2) -> None:
        self._pair("b", msg)

    def _pair(self, stream: str, msg) -> None:
        with self._lock:
            before = self._sync.counts.unmatched["a"]
            pair = self._sync.add(stream, stamp_to_seconds(msg.header.stamp), msg)
            lost = self._sync.counts.unmatched["a"] - before
        if lost:
            with self._map_lock:
                for _ in range(lost):
                    self._map.refuse()
                self._map_dirty = True
            self._bad += lost
            self._log_refusal(
                msg,
                FrameRefused(
                    f"{lost} image(s) had no cloud within {self.params.sync_slop_s} s of their stamp (is 'points' "
                    f"published, registered to the image?)"
                ),
                kind="image",
            )
        if pair is not None:
            self._offer((pair[1], pair[2]))

    def _offer(self, pair) -> None:
        with self._lock:
            if self._slot is not None:
                self._dropped += 1
            self._slot = pair
            self._lock.notify()
        self._report_drops()

    def _report_drops(self) -> None:
        now = time.monotonic()
        if self._dropped > self._dropped_reported and now - self._last_drop_report >= self.params.drop_report_s:
            self.get_logger().warning(
                f"falling behind: dropped {self._dropped - self._dropped_reported} frames since the last report "
                f"({self._dropped} of {self._received} in total); inspecting the newest frame only"
            )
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
                self._process(*msg)
            except (
                ImageMessageError,
                InspectionDataError,
                CloudMessageError,
                FrameRefused,
                RegistrationError,
                DefectMapError,
                TransformError,
            ) as exc:
                self._bad += 1
                if isinstance(exc, (CloudMessageError, FrameRefused, DefectMapError, TransformError)):
                    with self._map_lock:
                        self._map.refuse()  # (RegistrationError: counted by the pipeline)
                with self._map_lock:
                    self._map_dirty = True
                self._log_refusal(msg[0], exc)
                self._maybe_publish_map()
            except InspectionLogError as exc:
                self.get_logger().error(f"inspection log: {exc}", throttle_duration_sec=10.0)

    def _log_refusal(self, msg, exc: Exception, kind: str = "frame") -> None:
        # Each distinct problem is logged at once; the same one repeated at most every 2 s
        # (a camera with the wrong encoding would otherwise flood the log at frame rate).
        key = type(exc).__name__ + str(exc)[:40]
        now = time.monotonic()
        if now - self._refusals.get(key, -1e9) < 2.0:
            return
        self._refusals[key] = now
        self.get_logger().error(
            f"{kind} refused ({msg.width}x{msg.height} '{getattr(msg, 'encoding', 'cloud')}', "
            f"stamp {stamp_to_seconds(msg.header.stamp):.3f}): {exc}"
            f" [{self._bad} refused so far]"
        )

    def _process(self, msg: Image, cloud: PointCloud2 | None) -> None:
        rgb = image_to_rgb(msg)
        stamp = stamp_to_seconds(msg.header.stamp)
        header = msg.header
        if stamp == 0.0:  # an unstamped camera: the receive time is the best capture time we have
            header.stamp = self.get_clock().now().to_msg()
            stamp = stamp_to_seconds(header.stamp)
        pose = self._poses.at(stamp)
        steel = None
        if cloud is None:
            res = self._inspector.inspect(rgb, name="image")
        else:
            xyz = cloud_to_xyz(cloud)
            if self._camera is None:
                raise FrameRefused("no camera_info received yet: the image's rays are unknown")
            if pose is None:
                raise FrameRefused(f"no odometry within {self.params.odom_tolerance_s} s of the capture time")
            T_map_cam = pose_to_matrix(pose.position, pose.orientation) @ self._T_base_cam
            with self._map_lock:
                mf = inspect_and_map(
                    self._inspector,
                    self._map,
                    rgb,
                    xyz,
                    self._camera,
                    T_map_cam,
                    stamp,
                    self._reg_params,
                    map_threshold=self.params.map__threshold,
                    markers=self._markers,
                )
                self._map_dirty = True
            res, steel = mf.result, mf.steel.steel

        summary = DefectSummary()
        summary.header = header
        summary.defect_fraction = float(res.defect_fraction)
        summary.inference_ms = float(res.inference_ms)
        for r in res.regions:
            summary.regions.append(
                DefectRegion(
                    x=r.x,
                    y=r.y,
                    width=r.width,
                    height=r.height,
                    area_px=r.area_px,
                    area_fraction=float(r.area_fraction),
                )
            )
        summary.robot_pose_valid = pose is not None
        ps = PoseStamped()
        ps.header.stamp = header.stamp
        ps.header.frame_id = getattr(self, "_odom_frame", "odom")
        if pose is not None:
            ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = pose.position
            (ps.pose.orientation.x, ps.pose.orientation.y, ps.pose.orientation.z, ps.pose.orientation.w) = (
                pose.orientation
            )
        summary.robot_pose = ps

        self._mask_pub.publish(_image_msg(header, res.mask.astype(np.uint8) * 255, "mono8"))
        overlay = None
        if self.params.publish_overlay or (self.params.save_overlays and res.regions):
            overlay = make_overlay(rgb, res.mask, res.regions)
            if steel is not None:
                overlay[~steel] = overlay[~steel] // 3  # not inspected: dimmed
        if self.params.publish_overlay:
            self._overlay_pub.publish(_image_msg(header, overlay, "rgb8"))
        self._summary_pub.publish(summary)
        self._processed += 1
        if cloud is not None:
            self._maybe_publish_map()

        if self._log is not None:
            overlay_file = ""
            if self.params.save_overlays and res.regions:
                folder = self._log.folder / "overlays"
                folder.mkdir(exist_ok=True)
                overlay_file = str(Path("overlays") / f"frame_{self._processed:06d}_{stamp:.3f}.png")
                cv2.imwrite(str(self._log.folder / overlay_file), overlay[..., ::-1])
            lp = None
            if pose is not None:
                try:
                    lp = LoggedPose(*pose.position, yaw_from_quaternion(pose.orientation))
                except QuaternionError as exc:
                    self.get_logger().warning(f"pose not logged: {exc}", throttle_duration_sec=5.0)
            self._log.record(
                frame=self._processed,
                stamp_s=stamp,
                camera_frame=header.frame_id,
                pose=lp,
                defect_fraction=res.defect_fraction,
                regions=res.regions,
                inference_ms=res.inference_ms,
                overlay_file=overlay_file,
            )

    # ---------------------------------------------------------------- the defect map
    def _maybe_publish_map(self, force: bool = False) -> None:
        now = time.monotonic()
        with self._map_lock:
            if not (force or (self._map_dirty and now - self._last_map_pub >= self.params.map__publish_period_s)):
                return
            self._map_dirty = False
            self._last_map_pub = now
            summary = self._map.summary()
            msg = DefectMap()
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.header.frame_id = self._odom_frame
            msg.inspected_area_m2 = float(self._map.inspected_area_m2)
            msg.frames_used = int(self._map.frames_used)
            msg.frames_refused = int(self._map.frames_refused)
        for d in summary:
            m = Defect()
            m.id = int(d["id"])
            m.surface_id = d["surface"]
            m.surface_normal = Vector3(x=d["normal"][0], y=d["normal"][1], z=d["normal"][2])
            m.outline = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in d["outline"]]
            c = d["centroid"]
            m.centroid = Point(x=c[0], y=c[1], z=c[2])
            m.area_cm2 = float(d["area_cm2"])
            m.first_seen = _to_time(d["first_seen"])
            m.last_seen = _to_time(d["last_seen"])
            m.views = int(d["views"])
            m.mean_probability = float(d["mean_probability"])
            msg.defects.append(m)
        self._map_pub.publish(msg)
        self._markers_pub.publish(defect_markers(msg))

    def _on_save(self, request, response):
        if not self._log:
            response.success = False
            response.message = "log_dir is empty: no folder to write the defect map into"
            return response
        try:
            gj, cs = self.save_map()
        except DefectExportError as exc:
            response.success, response.message = False, str(exc)
            return response
        response.success = True
        response.message = f"{len(self._map.defects)} defects written to {gj} and {cs}"
        return response

    def save_map(self):
        with self._map_lock:
            summary = self._map.summary()
            meta = dict(
                inspected_area_m2=self._map.inspected_area_m2,
                frames_used=self._map.frames_used,
                frames_refused=self._map.frames_refused,
            )
        return write_defect_files(summary, self._log.folder, frame_id=self._odom_frame, **meta)

    def shutdown(self) -> None:
        with self._lock:
            self._stop = True
            self._lock.notify()
        self._worker.join(timeout=5.0)
        if self._log is not None and self.params.require_depth and self._map.frames_used:
            try:
                gj, _ = self.save_map()
                self.get_logger().info(f"defect map ({len(self._map.defects)} defects) written to {gj}")
            except DefectExportError as exc:
                self.get_logger().error(f"defect map not written: {exc}")
        if self._log is not None:
            self._log.close()
        self.get_logger().info(
            f"inspected {self._processed} of {self._received} frames "
            f"({self._dropped} dropped while busy, {self._bad} refused); "
            f"map: {len(self._map.defects)} defects, {self._map.frames_used} frames used, "
            f"{self._map.frames_refused} refused"
        )


def _shutdown(node: InspectorNode) -> None:
    node.shutdown()


def main(args=None) -> int:
    # A bad model file or parameter at start-up: one line naming it, exit code 2.
    return run_node(
        InspectorNode,
        args=args,
        name="inspector",
        on_stop=_shutdown,
        config_errors=(ModelLoadError, InspectorConfigError, InspectionLogError, PoseHistoryError),
    )


if __name__ == "__main__":
    raise SystemExit(main())
