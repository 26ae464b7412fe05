"""The whole pipeline on rendered depth frames with analytic ground truth, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ara_perception.assessment import assess
from ara_perception.geometry import RigidTransform, quat_to_matrix
from ara_perception.params import AssessorParams, ParameterError, from_dict
from ara_perception.synthetic import Shape, Surface, base_surface, render_depth, sample_surface

P = AssessorParams()
CAM = RigidTransform(P.camera_to_base_translation, P.camera_to_base_rotation)


def frame(*surfaces, seed=0, full=False, **kw):
    """A rendered frame: 640 x 480 when ``full``, else 320 x 240 (same view, faster tests)."""
    if not full:
        kw = {"width": 320, "height": 240, "fx": 285.15, "fy": 285.15} | kw
    return render_depth(list(surfaces), CAM, rng=np.random.default_rng(seed), **kw)


def to_camera(points_base: np.ndarray) -> np.ndarray:
    return (points_base - CAM.t) @ CAM.R


def _check_foot_on(a, z, params=P):
    """The foot pose: on the plane at height z, z axis up, corners inside the seen band."""
    assert a.foot_position is not None
    assert a.foot_position[2] == pytest.approx(z, abs=0.01)
    r = quat_to_matrix(a.foot_orientation)
    assert np.linalg.norm(a.foot_orientation) == pytest.approx(1.0)
    assert r[:, 2] @ [0, 0, 1] > math.cos(math.radians(3))
    # x along foot.length: the corner spacing along x is the length
    c = a.foot_corners
    assert np.linalg.norm(c[0] - c[1]) == pytest.approx(params.foot_length, abs=1e-6)
    assert np.linalg.norm(c[1] - c[2]) == pytest.approx(params.foot_width, abs=1e-6)


def test_flat_standing_surface_is_mobile():
    a = assess(frame(base_surface(Shape([(-0.5, -2, 3, 2)])), full=True))
    assert (a.plane_available, a.area_available, a.height_available) == (True, True, True)
    assert a.switch_value and a.mode == "mobile"
    assert a.plane.height_difference == pytest.approx(0.0, abs=0.005)
    np.testing.assert_allclose(a.plane.normal, [0, 0, 1], atol=0.01)
    _check_foot_on(a, 0.0)
    assert a.input_points == 640 * 480 and a.dropped_points > 0  # dropouts counted
    assert set(a.timing_ms) >= {"passthrough", "voxel", "planes", "area", "total"}


def test_paper_seven_cm_step_down_is_inchworm():
    # the standing surface ends at x = 0.2; a wide surface 7 cm lower continues beyond
    pts = frame(base_surface(Shape([(-0.5, -2, 0.2, 2)])), base_surface(Shape([(0.2, -2, 3, 2)]), -0.07))
    a = assess(pts, P.replace(reach_method="none"))
    assert a.mode == "inchworm" and not a.height_available and a.area_available
    assert a.plane.height_difference == pytest.approx(-0.07, abs=0.005)
    _check_foot_on(a, -0.07)
    assert a.foot_corners[:, 0].min() > 0.2  # wholly past the edge, on the lower plate
    # the arm's reach: this view shows the lower plate only from ~0.3 m ahead (the lab's depth band),
    # where a foot is beyond the arm's reach at 7 cm lower, and not the standing surface's edge (0.2 m)
    # to approach it: hold, with the reach model's reason
    r = assess(pts)
    assert r.mode == "hold" and r.area_available and "beyond reach" in r.reason
    assert math.isnan(r.approach_distance) and math.isnan(r.standing_edge_distance)


def test_step_up_is_inchworm():
    # reach none: the geometry (test_reach_choice.py covers the reach)
    a = assess(
        frame(base_surface(Shape([(-0.5, -2, 0.15, 2)])), base_surface(Shape([(0.15, -2, 3, 2)]), 0.05)),
        P.replace(reach_method="none"),
    )
    assert a.mode == "inchworm" and a.plane.height_difference == pytest.approx(0.05, abs=0.005)


def test_narrow_flange_ahead_holds():
    # only a 12 cm wide flange is in view: no room for a 24 x 28 cm foot
    a = assess(frame(base_surface(Shape([(0.2, -0.06, 2, 0.06)]), -0.1)))
    assert a.plane_available and not a.area_available and a.mode == "hold"
    assert "no foothold" in a.reason and a.foot_position is None


def test_plate_with_hole_in_view():
    # a hole under the only place a foot could go: hold, where the paper method would step
    a = assess(frame(base_surface(Shape([(-0.5, -2, 3, 2)], circles=[(0.39, 0.0, 0.09)]))))
    assert a.plane_available and a.height_available
    if a.area_available:  # the band beside the hole may hold a foot: then never over it
        xy = a.foot_corners[:, :2]
        d = np.hypot(*(np.linspace(xy[0], xy[2], 50) - [0.39, 0.0]).T)
        assert d.min() > 0.09


@pytest.mark.parametrize("tilt,drivable", [(5.0, True), (25.0, False)])
def test_tilted_plate(tilt, drivable):
    t = math.radians(tilt)
    u = np.array([math.cos(t), 0, math.sin(t)])  # rising ahead
    s = Surface(Shape([(-0.5, -2, 3, 2)]), np.array([0.39, 0, 0.0]) - 0.39 * u, u, np.array([0, 1.0, 0]))
    a = assess(frame(s), P.replace(reach_method="none"))  # the geometry, not the reach
    assert a.plane.tilt_deg == pytest.approx(tilt, abs=1.0)
    assert a.height_available == drivable
    assert a.mode == ("mobile" if drivable else "inchworm")


def test_wall_at_base_height_is_not_drivable():
    """A vertical face whose centroid is level with the base: passes the paper's height test,
    fails the tilt test."""
    wall = Surface(
        Shape([(-0.3, -0.3, 0.3, 0.3)]), np.array([0.45, 0, 0.0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0])
    )  # normal -x: faces the robot
    pts = to_camera(sample_surface(wall, 0.003, np.random.default_rng(1)))
    p = from_dict({"passthrough.min": [-2, -2, 0.05], "passthrough.max": [2, 2, 2], "reach.method": "none"})
    a = assess(pts, p)
    assert abs(a.plane.height_difference) < p.height_tolerance
    assert a.plane.tilt_deg == pytest.approx(90, abs=2)
    assert not a.height_available and a.mode == "inchworm"
    np.testing.assert_allclose(a.plane.normal, [-1, 0, 0], atol=0.02)  # towards the sensor


def test_several_planes_reported_and_target_rule():
    # standing surface ahead + a wall beyond it: both found, the drivable one is the target
    wall = Surface(Shape([(-1, 0.0, 1, 0.6)]), np.array([0.5, 0, 0.0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0]))
    pts = frame(base_surface(Shape([(-0.5, -2, 0.5, 2)])), wall, max_range=3.0)
    p = from_dict({"passthrough.max": [2, 2, 1.2]})
    a = assess(pts, p)
    assert a.plane_count >= 2 and a.mode == "mobile"
    assert any(abs(o.tilt_deg - 90) < 5 for o in a.other_planes)


def test_reproducible():
    pts = frame(base_surface(Shape([(-0.5, -2, 0.2, 2)])), base_surface(Shape([(0.2, -2, 3, 2)]), -0.07), seed=3)
    a, b = assess(pts), assess(pts)
    assert a.as_json() | {"timing_ms": 0} == b.as_json() | {"timing_ms": 0}


@pytest.mark.parametrize(
    "pts,why",
    [
        (np.zeros((0, 3)), "need at least 3"),
        (np.full((1000, 3), np.nan), "need at least 3"),
        (np.array([[0.0, 0.0, 0.6], [0.01, 0.0, 0.6]]), "need at least 3"),
        (np.full((500, 3), np.inf), "need at least 3"),
        (np.tile([[0.0, 0.0, 0.6]], (5000, 1)), "no plane"),  # duplicated points
        (np.c_[np.linspace(-0.2, 0.2, 3000), np.zeros(3000), np.full(3000, 0.6)], "no plane"),
        (np.zeros((10, 2)), "N x 3"),
    ],
)
def test_bad_clouds_hold_with_a_reason(pts, why):
    a = assess(pts)
    assert a.mode == "hold" and not a.switch_value and why in a.reason
    assert a.foot_position is None and "total" in a.timing_ms


@pytest.mark.parametrize("kind", ["huge", "tiny", "plane_huge", "int"])
def test_absurd_geometry_holds_with_a_reason(kind):
    rng = np.random.default_rng(0)
    pts = {
        "huge": rng.uniform(-1e8, 1e8, (5000, 3)),
        "tiny": rng.normal(0, 1e-9, (5000, 3)) + [0, 0, 0.6],
        "plane_huge": np.c_[rng.uniform(-1e4, 1e4, (5000, 2)), np.zeros(5000)],
        "int": np.ones((100, 3), dtype=int),
    }[kind]
    wide = from_dict({"passthrough.min": [-1e9] * 3, "passthrough.max": [1e9] * 3})
    a = assess(pts, wide)
    assert a.mode == "hold" and a.reason and a.foot_position is None


def test_nan_and_inf_are_dropped_and_counted_not_used():
    pts = frame(base_surface(Shape([(-0.5, -2, 3, 2)])), dropout=0.0)
    pts[::7] = np.nan
    pts[1::11, 2] = np.inf
    a = assess(pts)
    assert a.mode == "mobile"
    assert a.dropped_points == np.count_nonzero(~np.isfinite(pts).all(axis=1))


def test_absurd_parameters_are_refused_before_use():
    with pytest.raises(ParameterError):
        from_dict({"voxel_size": -1})
    with pytest.raises(ParameterError):
        AssessorParams().replace(foot_length=0.0)


def test_paper_method_through_the_pipeline():
    p = from_dict({"area.method": "paper"})
    a = assess(frame(base_surface(Shape([(-0.5, -2, 3, 2)]))), p)
    assert a.plane_available and a.boundary_points is not None and len(a.candidate_rects) >= 1
    assert "boundary" in a.timing_ms
