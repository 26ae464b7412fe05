"""Reach-aware footholds: reachable now, after the shortest approach within the standing surface, or
hold with the reach model's reason; the standing edge; the fields in the JSON and the message."""

import json
import math

import numpy as np
import pytest
from ara_inchworm.reach import ReachModel

from ara_perception.assessment import assess
from ara_perception.cli import main
from ara_perception.cloud_io import write_pcd
from ara_perception.foothold import rasterize
from ara_perception.geometry import RigidTransform, quat_to_matrix
from ara_perception.params import AssessorParams, ParameterError, from_dict
from ara_perception.reach_choice import PlaneFrame, standing_edge_distance
from ara_perception.synthetic import Shape, Surface, base_surface, sample_surface

# a camera that sees the whole scene (the lab's 0.5-0.72 m depth band sees the floor only from
# ~0.3 m ahead): the choice is tested on what is measured, not on the view
# (and the plane rule's remaining share is one of a camera's pixel area: these uniformly sampled clouds
# weigh the near plate too little, so every plane of 5 % is kept; Open3D's RANSAC on all points)
P = AssessorParams().replace(
    passthrough_min=[-3.0, -3.0, 0.05],
    passthrough_max=[3.0, 3.0, 3.0],
    plane_min_remaining_ratio=0.05,
    ransac_sample_points=0,
)
CAM = RigidTransform(P.camera_to_base_translation, P.camera_to_base_rotation)
MODEL = ReachModel.default()
DZ = -0.07
# furthest foot centre ahead of base_link the arm reaches on a level plane 7 cm lower
S_MAX = MODEL.s_limits([0, 0, 1], [0.25, 0.0, DZ])[1] - 0.11


def cloud(*surfaces, seed=0, spacing=0.003):
    rng = np.random.default_rng(seed)
    pts = np.concatenate([sample_surface(s, spacing, rng) for s in surfaces])
    return (pts - CAM.t) @ CAM.R  # base_link -> camera frame


def step(edge, lower_from=None, dz=DZ):
    """The standing plate ends at ``edge`` and is 0.23 m long (too short for a foot: the mode is not
    mobile), 1.6 m wide (a plane of its own); the lower plate starts at ``lower_from``."""
    lower_from = edge if lower_from is None else lower_from
    return cloud(
        base_surface(Shape([(edge - 0.23, -0.8, edge, 0.8)])),
        base_surface(Shape([(lower_from, -0.4, lower_from + 0.7, 0.4)]), dz),
    )


def foot_extent_x(a):
    return a.foot_corners[:, 0].min(), a.foot_corners[:, 0].max()


HALF = 0.12 + 0.0075  # half the foot's length plus the raster's conservative slack (5 mm cells)


def test_reachable_now():
    edge = S_MAX - HALF - 0.02
    a = assess(step(edge), P)
    assert a.mode == "inchworm", a.reason
    assert a.approach_distance == 0.0
    assert a.standing_edge_distance == pytest.approx(edge, abs=0.012)
    lo, _ = foot_extent_x(a)
    assert lo > edge  # wholly on the lower plate
    x_axis = quat_to_matrix(a.foot_orientation)[:, 0]
    r = MODEL.query(a.foot_position, MODEL.yaw_of(x_axis, a.plane.normal), a.plane.normal)
    assert r.reachable, r.reason
    # at the yaw the arm reaches there (sideways offset and yaw are coupled)
    assert MODEL.yaw_of(x_axis, a.plane.normal) == pytest.approx(MODEL.query(a.foot_position, None, a.plane.normal).yaw)
    # the placement of most clearance (reach off) lies further out, beyond the reach
    off = assess(step(edge), P.replace(reach_method="none"))
    assert off.mode == "inchworm" and off.foot_position[0] > a.foot_position[0] + 0.05
    assert not MODEL.query(off.foot_position, None, off.plane.normal).reachable


def test_reachable_after_the_shortest_approach():
    # a step 4 cm down 0.30 m ahead: the front wheels (0.17 m) may go to 1 cm from the edge. (At 7 cm the
    # reach leaves < 1 cm for the foot rectangle and the raster's slack: only a foot straight ahead fits.)
    dz = -0.04
    s_max = MODEL.s_limits([0, 0, 1], [0.25, 0.0, dz])[1] - 0.11
    edge = 0.30
    a = assess(step(edge, dz=dz), P)
    assert a.mode == "inchworm", a.reason
    d = a.approach_distance
    assert d == pytest.approx(edge + HALF - s_max, abs=0.02), a.reason
    assert 0 < d <= a.standing_edge_distance - P.reach_wheel_contact_x - P.reach_edge_margin
    x_axis = quat_to_matrix(a.foot_orientation)[:, 0]
    n = a.plane.normal
    moved = a.foot_position - [d, 0, 0]
    assert MODEL.query(moved, MODEL.yaw_of(x_axis, n), n).reachable
    assert not MODEL.query(a.foot_position, None, n).reachable  # not from where it stands
    assert a.foot_corners[:, 0].min() > edge
    assert f"{d:.3f} m approach" in a.reason


def test_no_approach_beyond_the_standing_edge_holds_with_the_reach_reason():
    # the lower plate starts 0.25 m past the standing edge: its footholds lie beyond the reach even
    # with the front wheels driven up to the edge
    a = assess(step(0.30, lower_from=0.55), P)
    assert a.mode == "hold" and a.area_available
    assert math.isnan(a.approach_distance)
    assert a.standing_edge_distance == pytest.approx(0.30, abs=0.012)
    assert "beyond reach" in a.reason and "dz -0.07" in a.reason and "even after an approach of 0.1" in a.reason


def wall_ahead(x, plate_end=None, top=0.6):
    """The standing plate (0.23 m long, not enough for a foot) ending at ``plate_end`` (default: at the
    wall), a wall rising at ``x``, facing the robot (two_slabs' inner corner)."""
    end = x if plate_end is None else plate_end
    wall = Surface(Shape([(-0.4, 0.0, 0.4, top)]), np.array([x, 0, 0.0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0]))
    return cloud(base_surface(Shape([(end - 0.23, -0.8, end, 0.8)])), wall)


def test_wall_foothold_is_one_the_arm_reaches():
    # a wall 0.44 m ahead (where two_slabs' robot meets it): a foot on it the table reaches now, at
    # the yaw the arm sets there
    a = assess(wall_ahead(0.44), P)
    assert a.mode == "inchworm", a.reason
    n = a.plane.normal
    np.testing.assert_allclose(n, [-1, 0, 0], atol=0.03)
    assert a.approach_distance == 0.0 and "reachable now" in a.reason
    x_axis = quat_to_matrix(a.foot_orientation)[:, 0]
    r = MODEL.query(a.foot_position, MODEL.yaw_of(x_axis, n), n)
    assert r.reachable and r.family == "wall", r.reason
    assert a.foot_corners[:, 2].min() > 0.0  # wholly on the wall, above the floor


def test_far_wall_after_an_approach_or_hold_with_the_reason():
    # 0.75 m ahead, the floor up to it: reachable after an approach, the front wheels on the floor
    a = assess(wall_ahead(0.75), P)
    assert a.mode == "inchworm", a.reason
    d = a.approach_distance
    assert 0.0 < d <= a.standing_edge_distance - P.reach_wheel_contact_x - P.reach_edge_margin
    n = a.plane.normal
    x_axis = quat_to_matrix(a.foot_orientation)[:, 0]
    assert MODEL.query(a.foot_position - [d, 0, 0], MODEL.yaw_of(x_axis, n), n).reachable
    assert not MODEL.query(a.foot_position, None, n).reachable
    # 0.80 m ahead beyond a trench from 0.30 m: the wheels stop before the trench, the wall stays out
    # of reach: hold, with the reach model's reason
    h = assess(wall_ahead(0.80, plate_end=0.30), P)
    assert h.mode == "hold" and math.isnan(h.approach_distance), h.reason
    assert "wall" in h.reason and "even after an approach of 0.1" in h.reason


def test_unmeasured_standing_edge_allows_no_approach():
    # only the lower plate is seen: where the standing surface ends is unknown, so no approach
    a = assess(cloud(base_surface(Shape([(0.40, -0.4, 1.1, 0.4)]), DZ)), P)
    assert a.mode == "hold" and math.isnan(a.standing_edge_distance) and math.isnan(a.approach_distance)
    assert "no approach allowed" in a.reason and "not measured" in a.reason


def test_mobile_is_zero_and_edge_is_the_end_of_the_measured_floor():
    a = assess(cloud(base_surface(Shape([(-0.5, -0.4, 0.9, 0.4)])), spacing=0.004), P)
    assert a.mode == "mobile" and a.approach_distance == 0.0
    assert a.standing_edge_distance == pytest.approx(0.9, abs=0.012)


def test_standing_edge_on_a_notched_floor_takes_the_nearer_wheel_line():
    # the floor ends at 0.6 on the left wheel line (y = +0.10) and 0.8 on the right one
    shape = Shape([(-0.1, -0.5, 0.8, 0.0), (-0.1, 0.0, 0.6, 0.5)])
    rng = np.random.default_rng(2)
    surf = base_surface(shape)
    pts = sample_surface(surf, 0.002, rng)
    frame = PlaneFrame(np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0]))
    r = rasterize(frame.to_uv(pts), 0.005)
    assert standing_edge_distance(r, frame, 0.10) == pytest.approx(0.6, abs=0.01)
    # a real 3 cm gap is an edge
    gap = base_surface(Shape([(-0.1, -0.5, 0.4, 0.5), (0.43, -0.5, 0.9, 0.5)]))
    r2 = rasterize(frame.to_uv(sample_surface(gap, 0.002, rng)), 0.005)
    assert standing_edge_distance(r2, frame, 0.10) == pytest.approx(0.4, abs=0.01)


def test_reach_parameters_are_checked():
    with pytest.raises(ParameterError):
        from_dict({"reach.method": "maybe"})
    with pytest.raises(ParameterError):
        from_dict({"reach.margin": -0.1})
    p = from_dict({"reach": {"edge_margin": 0.05, "table": "/nonexistent.npz"}}, P)
    a = assess(step(S_MAX - 0.17), p)
    assert a.mode == "hold" and "reach is unknown" in a.reason


def test_json_and_cli_carry_both_fields(tmp_path, capsys):
    path = tmp_path / "step.pcd"
    write_pcd(path, step(0.30, dz=-0.04))
    view = [
        "--set",
        "passthrough.min=[-3,-3,0.05]",
        "--set",
        "passthrough.max=[3,3,3]",
        "--set",
        "plane.min_remaining_ratio=0.05",
        "--set",
        "ransac.sample_points=0",
    ]
    rc = main([str(path), "--json", *view])
    out = json.loads(capsys.readouterr().out.strip())
    assert rc == 0 and out["mode"] == "inchworm", out["reason"]
    assert out["approach_distance"] > 0 and out["standing_edge_distance"] == pytest.approx(0.30, abs=0.012)
    rc = main([str(path), "--json", "--set", "reach.method=none"])  # the lab's view: the plate is not seen
    out = json.loads(capsys.readouterr().out.strip())
    assert "approach_distance" in out and "standing_edge_distance" in out
