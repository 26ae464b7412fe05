"""surface_assessor over DDS: the node in its own process, clouds published from the test."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from ara_msgs.msg import SurfaceAssessment
from ara_msgs.srv import AssessSurface
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import PointCloud2
from visualization_msgs.msg import MarkerArray

from ara_harness import wait_until
from ara_perception.geometry import RigidTransform
from ara_perception.params import AssessorParams
from ara_perception.surface_assessor_node import pointcloud2_msg
from ara_perception.synthetic import Shape, base_surface, render_depth

CONFIG = Path(__file__).resolve().parents[1] / "config" / "surface_assessor.yaml"
P = AssessorParams()
CAM = RigidTransform(P.camera_to_base_translation, P.camera_to_base_rotation)


def _frame(*surfaces):
    # a 320 x 240 frame (half the Xtion's resolution) keeps DDS traffic small in tests
    return render_depth(list(surfaces), CAM, width=320, height=240, fx=285.0, fy=285.0, rng=np.random.default_rng(0))


FLOOR = _frame(base_surface(Shape([(-0.5, -2, 3, 2)])))
STEP = _frame(base_surface(Shape([(-0.5, -2, 0.2, 2)])), base_surface(Shape([(0.2, -2, 3, 2)]), -0.07))


class Rig:
    def __init__(self, ros, prefix=""):
        self.ros = ros
        self.pub = ros.publisher(PointCloud2, prefix + "points", qos_profile_sensor_data)
        self.out = ros.collector(SurfaceAssessment, prefix + "surface_assessment", 10)
        ros.wait_for_subscribers(self.pub)
        self.out.wait_for_publishers()

    def send(self, msg, predicate, timeout=15.0):
        """Publish (again, best effort) until an assessment matching ``predicate`` arrives."""
        self.out.clear()
        found: list = []

        def got() -> bool:
            ok = [m for m in self.out.messages if predicate(m)]
            if ok:
                found.append(ok[-1])
                return True
            msg.header.stamp = self.ros.node.get_clock().now().to_msg()
            self.pub.publish(msg)
            return False

        wait_until(got, timeout, interval=0.5, message="no matching surface_assessment")
        return found[0]


@pytest.fixture(scope="module")
def node(ros):
    """One node process for the tests that share it (starting one costs seconds)."""
    from ara_harness.process import NodeProcess

    proc = NodeProcess("surface_assessor", params_file=CONFIG)
    try:
        wait_until(
            lambda: proc.alive() and ("surface_assessor", "/") in ros.node.get_node_names_and_namespaces(),
            20,
            interval=0.05,
            message="surface_assessor did not come up",
        )
        yield proc
    finally:
        proc.stop()


def test_floor_is_mobile_and_step_is_inchworm(ros, node):
    rig = Rig(ros)
    m = rig.send(pointcloud2_msg(FLOOR, "camera_depth_optical_frame", height=240), lambda m: True)
    assert m.mode == SurfaceAssessment.MOBILE and m.switch_value and m.foot_pose_valid
    assert m.approach_distance == 0.0 and 0.4 < m.standing_edge_distance < 1.0  # the end of the view
    assert m.header.frame_id == "base_link" and m.input_points == 320 * 240
    assert abs(m.foot_pose.position.z) < 0.01 and m.plane_normal.z > 0.99
    assert m.processing_time_ms > 0 and m.plane_count >= 1 and m.inlier_count > 100
    s = rig.send(
        pointcloud2_msg(STEP, "camera_depth_optical_frame", height=240), lambda m: m.mode != SurfaceAssessment.MOBILE
    )
    # the lab's view: a foot fits on the lower plate only beyond the arm's reach, and the standing
    # surface's edge (0.2 m) is out of view, so no approach: hold with the reach model's reason
    assert s.mode == SurfaceAssessment.HOLD and s.area_available and not s.height_available
    assert "beyond reach" in s.reason and math.isnan(s.approach_distance)
    assert math.isnan(s.standing_edge_distance)
    assert s.height_difference == pytest.approx(-0.07, abs=0.006)
    assert s.foot_pose.position.z == pytest.approx(-0.07, abs=0.01)
    q = s.foot_pose.orientation
    assert np.linalg.norm([q.x, q.y, q.z, q.w]) == pytest.approx(1.0)
    assert node.alive()


def test_service_and_markers(ros, node):
    cli = ros.client(AssessSurface, "assess_surface")
    markers = ros.collector(MarkerArray, "surface_markers", 10)
    rig = Rig(ros)
    wait_until(lambda: markers.subscription.get_publisher_count() > 0, 10)
    rig.send(pointcloud2_msg(FLOOR, "camera_depth_optical_frame", height=240), lambda m: True)
    r = ros.call(cli, AssessSurface.Request())
    assert r.success and r.assessment.mode == SurfaceAssessment.MOBILE and "mobile" in r.message
    ma = markers.wait_for(1, timeout=10)[-1]
    ns = {m.ns for m in ma.markers}
    assert {"plane_inliers", "boundary", "candidates", "foot"} <= ns
    inl = next(m for m in ma.markers if m.ns == "plane_inliers")
    assert len(inl.points) > 100 and inl.header.frame_id == "base_link"


def test_bad_clouds_hold_and_the_node_survives(ros, node):
    rig = Rig(ros)
    bad = pointcloud2_msg(FLOOR[:4000], "camera_depth_optical_frame")
    bad.data = bytes(bad.data)[:1000]  # truncated
    m = rig.send(bad, lambda m: True)
    assert m.mode == SurfaceAssessment.HOLD and "unreadable cloud" in m.reason
    nan = pointcloud2_msg(np.full((5000, 3), np.nan), "camera_depth_optical_frame")
    m = rig.send(nan, lambda m: m.dropped_points == 5000)
    assert m.mode == SurfaceAssessment.HOLD and "need at least 3" in m.reason
    empty = pointcloud2_msg(np.zeros((0, 3)), "camera_depth_optical_frame")
    m = rig.send(empty, lambda m: m.input_points == 0)
    assert m.mode == SurfaceAssessment.HOLD
    # and it still works afterwards
    m = rig.send(
        pointcloud2_msg(FLOOR, "camera_depth_optical_frame", height=240), lambda m: m.mode == SurfaceAssessment.MOBILE
    )
    assert node.alive()


def _set(ros, name, value: ParameterValue, node="/surface_assessor"):
    cli = ros.client(SetParameters, f"{node}/set_parameters")
    req = SetParameters.Request(parameters=[Parameter(name=name, value=value)])
    return ros.call(cli, req).results[0]


def test_parameters_refused_and_accepted(ros, node):
    bad = _set(ros, "foot.length", ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=-0.5))
    assert not bad.successful and "foot.length" in bad.reason
    bad = _set(ros, "area.method", ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="magic"))
    assert not bad.successful and "area.method" in bad.reason
    ok = _set(ros, "height.tolerance", ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.1))
    assert ok.successful
    rig = Rig(ros)
    try:
        m = rig.send(
            pointcloud2_msg(STEP, "camera_depth_optical_frame", height=240),
            lambda m: m.mode == SurfaceAssessment.MOBILE,
        )
        assert m.height_difference == pytest.approx(-0.07, abs=0.006)  # now within tolerance
    finally:  # the node is shared by the module's tests
        _set(
            ros,
            "height.tolerance",
            ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=P.height_tolerance),
        )


def test_absurd_params_file_holds_with_the_reason_then_recovers(ros, launch_node, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    foot:\n      length: -0.5\n")
    proc = launch_node(
        "surface_assessor",
        name="bad_assessor",
        params_file=bad,
        remaps={
            "points": "bad/points",
            "surface_assessment": "bad/surface_assessment",
            "assess_surface": "bad/assess_surface",
        },
    )
    r = ros.call(ros.client(AssessSurface, "bad/assess_surface"), AssessSurface.Request())
    assert not r.success and r.assessment.mode == SurfaceAssessment.HOLD  # nothing received
    rig = Rig(ros, prefix="bad/")
    m = rig.send(pointcloud2_msg(FLOOR, "camera_depth_optical_frame", height=240), lambda m: True)
    assert m.mode == SurfaceAssessment.HOLD and "parameter error" in m.reason
    assert "foot.length" in m.reason and proc.alive()
    ok = _set(
        ros, "foot.length", ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.24), node="/bad_assessor"
    )
    assert ok.successful
    m = rig.send(
        pointcloud2_msg(FLOOR, "camera_depth_optical_frame", height=240), lambda m: m.mode == SurfaceAssessment.MOBILE
    )
