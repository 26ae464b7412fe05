"""``surface_assessor``: the rclpy wrapper around :func:`ara_perception.assessment.assess`.

Subscribes ``points`` (sensor_msgs/PointCloud2, sensor-data QoS, camera optical frame),
publishes ``surface_assessment`` (ara_msgs/SurfaceAssessment, base_link) and
``surface_markers`` (visualization_msgs/MarkerArray: plane inliers, boundary points, candidate
rectangles, chosen foot), and serves ``assess_surface`` (ara_msgs/AssessSurface) on the latest
cloud.  Parameters: see ``config/surface_assessor.yaml`` (names shared with ``ara-assess``),
declared from :class:`~.assessor_params.SurfaceAssessorParams` with ara_common's Spec helper; a bad
update is refused with the reason.
"""

from __future__ import annotations

from typing import Any

import dataclasses

import numpy as np
import rclpy
from ara_common.params import ParamError, coerce, ros_name
from ara_common.ros_node import declare, on_set
from ara_msgs.msg import SurfaceAssessment
from ara_msgs.srv import AssessSurface
from geometry_msgs.msg import Point
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .assessment import HOLD, INCHWORM, MOBILE, Assessment, assess
from .cloud_io import CloudFormatError, cloud_from_msg, pointcloud2_fields
from .geometry import quat_to_matrix
from .assessor_params import SPECS, SurfaceAssessorParams
from .params import AssessorParams

BASE_FRAME = "base_link"
_MODES = {MOBILE: SurfaceAssessment.MOBILE, INCHWORM: SurfaceAssessment.INCHWORM, HOLD: SurfaceAssessment.HOLD}
_MAX_MARKER_POINTS = 4000


def pointcloud2_msg(points: np.ndarray, frame_id: str, stamp=None, height: int = 1) -> PointCloud2:
    """A sensor_msgs/PointCloud2 (float32 x, y, z) from ``(N, 3)`` points (organized if
    ``height > 1``)."""
    f = pointcloud2_fields(points, height=height)
    m = PointCloud2()
    if stamp is not None:
        m.header.stamp = stamp
    m.header.frame_id = frame_id
    m.height, m.width = f["height"], f["width"]
    m.fields = [PointField(name=x.name, offset=x.offset, datatype=x.datatype, count=x.count) for x in f["fields"]]
    m.is_bigendian, m.point_step, m.row_step = f["is_bigendian"], f["point_step"], f["row_step"]
    m.data = f["data"]
    m.is_dense = f["is_dense"]
    return m


def assessment_to_msg(a: Assessment, stamp, frame_id: str = BASE_FRAME) -> SurfaceAssessment:
    """Fill an ara_msgs/SurfaceAssessment from a core :class:`Assessment`."""
    m = SurfaceAssessment()
    m.header.stamp = stamp
    m.header.frame_id = frame_id
    m.plane_available = bool(a.plane_available)
    m.area_available = bool(a.area_available)
    m.height_available = bool(a.height_available)
    m.switch_value = a.switch_value
    m.mode = _MODES[a.mode]
    m.foot_pose.orientation.w = 1.0
    if a.foot_position is not None:
        m.foot_pose_valid = True
        m.foot_pose.position.x, m.foot_pose.position.y, m.foot_pose.position.z = (float(v) for v in a.foot_position)
        q = a.foot_orientation
        (m.foot_pose.orientation.x, m.foot_pose.orientation.y, m.foot_pose.orientation.z, m.foot_pose.orientation.w) = (
            float(v) for v in q
        )
    m.foot_clearance = float(a.foot_clearance)
    m.approach_distance = float(a.approach_distance)
    m.standing_edge_distance = float(a.standing_edge_distance)
    nan = float("nan")
    m.height_difference = nan
    m.tilt_deg = nan
    if a.plane is not None:
        m.plane_normal.x, m.plane_normal.y, m.plane_normal.z = (float(v) for v in a.plane.normal)
        m.plane_centroid.x, m.plane_centroid.y, m.plane_centroid.z = (float(v) for v in a.plane.centroid)
        m.height_difference = float(a.plane.height_difference)
        m.tilt_deg = float(a.plane.tilt_deg)
        m.inlier_count = int(a.plane.inliers)
    m.plane_count = int(a.plane_count)
    m.input_points = int(a.input_points)
    m.dropped_points = int(a.dropped_points)
    m.processing_time_ms = float(a.timing_ms.get("total", 0.0))
    m.reason = a.reason
    return m


def _points(arr: np.ndarray | None, limit: int = _MAX_MARKER_POINTS) -> list[Point]:
    if arr is None or len(arr) == 0:
        return []
    step = max(1, len(arr) // limit)
    return [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in arr[::step]]


def markers_for(a: Assessment, stamp, frame_id: str = BASE_FRAME) -> MarkerArray:
    """Markers as in the paper's Fig. 9: inliers, boundary, candidate rectangles, foot."""
    out = MarkerArray()

    def mk(mid: int, ns: str, mtype: int, rgba, scale: float) -> Marker:
        m = Marker()
        m.header.stamp = stamp
        m.header.frame_id = frame_id
        m.ns, m.id, m.type = ns, mid, mtype
        m.action = Marker.ADD
        m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = m.scale.z = scale
        m.color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
        return m

    clear = Marker()
    clear.action = Marker.DELETEALL
    out.markers.append(clear)
    inl = mk(0, "plane_inliers", Marker.POINTS, (0.6, 0.6, 0.6, 0.8), 0.004)
    inl.points = _points(a.inlier_points)
    out.markers.append(inl)
    bnd = mk(1, "boundary", Marker.SPHERE_LIST, (0.1, 0.3, 1.0, 1.0), 0.01)
    bnd.points = _points(a.boundary_points)
    out.markers.append(bnd)
    cand = mk(2, "candidates", Marker.LINE_LIST, (1.0, 0.6, 0.0, 1.0), 0.003)
    for r in a.candidate_rects:
        c = r[:4]
        for i in range(4):
            cand.points.extend(_points(np.stack([c[i], c[(i + 1) % 4]])))
    out.markers.append(cand)
    if a.foot_corners is not None:
        foot = mk(3, "foot", Marker.LINE_STRIP, (1.0, 0.0, 0.0, 1.0), 0.006)
        foot.points = _points(np.vstack([a.foot_corners, a.foot_corners[:1]]))
        out.markers.append(foot)
        rot = quat_to_matrix(a.foot_orientation)
        for axis, rgba in enumerate([(1.0, 0.0, 0.0, 1.0), (0.0, 1.0, 0.0, 1.0), (0.0, 0.0, 1.0, 1.0)]):
            arrow = mk(4 + axis, "foot_axes", Marker.ARROW, rgba, 0.01)
            d = rot[:, axis] * 0.1
            arrow.points = _points(np.stack([a.foot_position, a.foot_position + d]))
            arrow.scale.y = arrow.scale.z = 0.02
            out.markers.append(arrow)
    return out


class SurfaceAssessorNode(Node):
    """Assesses every incoming cloud and on demand."""

    def __init__(self, **kwargs) -> None:
        super().__init__("surface_assessor", **kwargs)
        # A bad params file must neither crash the node (the switching controller would only
        # see a stale topic) nor run half-configured: the node comes up, refuses to assess
        # and publishes HOLD with the offending value until the parameters are fixed.
        self.param_error: str | None = None
        self.params = AssessorParams()  # the pipeline's, from node_params.core()
        try:
            self.node_params = declare(self, SurfaceAssessorParams, SPECS, check=SurfaceAssessorParams.core)
            self.params = self.node_params.core()
        except ParamError as exc:
            self._config_error(str(exc))
            self.node_params = self._declare_rest()
        self.add_on_set_parameters_callback(
            on_set(self, SurfaceAssessorParams, SPECS, self._apply_params, attr="node_params")
        )
        self._last_cloud: tuple[np.ndarray, Any] | None = None
        self.pub = self.create_publisher(SurfaceAssessment, "surface_assessment", 10)
        self.marker_pub = self.create_publisher(MarkerArray, "surface_markers", 1)
        # sensor-data QoS (best effort, volatile) with a queue of one: when an assessment
        # takes longer than a camera frame, the next one starts from the newest cloud instead
        # of working through stale ones
        qos = QoSProfile(
            depth=1,
            reliability=qos_profile_sensor_data.reliability,
            durability=qos_profile_sensor_data.durability,
            history=qos_profile_sensor_data.history,
        )
        self.sub = self.create_subscription(PointCloud2, "points", self._on_points, qos)
        self.srv = self.create_service(AssessSurface, "assess_surface", self._on_assess)
        self.get_logger().info(
            f"surface_assessor ready: area.method={self.params.area_method}, foot "
            f"{self.params.foot_length} x {self.params.foot_width} m"
        )

    def _config_error(self, text: str) -> None:
        self.param_error = text
        self.get_logger().error(f"invalid parameter, holding until fixed: {text}")

    def _declare_rest(self) -> SurfaceAssessorParams:
        """After a refused params file: declare what is not declared yet at its default (the
        refused value itself included) and return what was declared, unchecked (an update that
        makes the whole valid ends the hold)."""
        defaults = SurfaceAssessorParams()
        values = {}
        for f in dataclasses.fields(SurfaceAssessorParams):
            name, default = ros_name(f.name), getattr(defaults, f.name)
            if not self.has_parameter(name):
                value = list(default) if isinstance(default, tuple) else default
                try:
                    self.declare_parameter(
                        name, value, ParameterDescriptor(description=SPECS[f.name].description), ignore_override=True
                    )
                except (InvalidParameterValueException, InvalidParameterTypeException):
                    continue  # cannot happen with the default; the field keeps it
            v = self.get_parameter(name).value
            values[f.name] = default if v is None else coerce(default, v)
        return SurfaceAssessorParams(**values)

    def _apply_params(self, candidate: SurfaceAssessorParams) -> None:
        """``on_set``'s apply: the pipeline's parameters from an accepted candidate (its
        :meth:`core` refuses a bad combination with the reason)."""
        self.params = candidate.core()
        if self.param_error is not None:
            self.get_logger().info("parameters valid again")
            self.param_error = None

    def _run(self, points: np.ndarray, stamp) -> Assessment:
        if self.param_error is not None:
            a = Assessment(
                reason=f"parameter error: {self.param_error}", input_points=int(len(points)), timing_ms={"total": 0.0}
            )
            self.pub.publish(assessment_to_msg(a, stamp))
            return a
        want_markers = self.marker_pub.get_subscription_count() > 0
        a = assess(points, self.params, compute_boundary=want_markers)
        self.pub.publish(assessment_to_msg(a, stamp))
        if want_markers:
            self.marker_pub.publish(markers_for(a, stamp))
        return a

    def _on_points(self, msg: PointCloud2) -> None:
        try:
            cloud = cloud_from_msg(msg)
        except CloudFormatError as exc:
            self.get_logger().warning(
                f"unreadable PointCloud2 ({msg.width} x {msg.height}, point_step "
                f"{msg.point_step}, {len(msg.data)} bytes): {exc}"
            )
            a = Assessment(reason=f"unreadable cloud: {exc}", timing_ms={"total": 0.0})
            self.pub.publish(assessment_to_msg(a, msg.header.stamp))
            return
        self._last_cloud = (cloud.points, msg.header.stamp)
        a = self._run(cloud.points, msg.header.stamp)
        if a.mode == HOLD:
            self.get_logger().debug(f"hold: {a.reason}")

    def _on_assess(self, request, response):
        if self._last_cloud is None:
            response.success = False
            response.message = "no point cloud received yet on points"
            a = Assessment(reason=response.message, timing_ms={"total": 0.0})
            response.assessment = assessment_to_msg(a, self.get_clock().now().to_msg())
            return response
        points, stamp = self._last_cloud
        a = self._run(points, stamp)
        response.success = True
        response.message = f"{a.mode}: {a.reason}"
        response.assessment = assessment_to_msg(a, stamp)
        return response


def main(args=None) -> None:
    rclpy.init(args=args)
    node = None
    try:
        node = SurfaceAssessorNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
