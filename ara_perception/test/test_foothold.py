"""Footprint foothold search vs analytic ground truth: never off the surface, finds the room."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ara_perception.area import paper_area_check
from ara_perception.boundary import boundary_indices
from ara_perception.foothold import FootholdError, find_foothold, rect_samples, rasterize
from ara_perception.synthetic import GroundTruth, Shape

sys.path.insert(0, str(Path(__file__).parent))
from scenes import SHAPES, L, W, sample_uv, unrotate  # noqa: E402


def _off_surface(gt: GroundTruth, center, yaw) -> float:
    """[m] the furthest any point of the foot rectangle is from the true surface."""
    return float(gt.outside_distance(rect_samples(center, yaw, L, W, 0.001)).max())


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_footprint_on_shapes(name):
    shape, feasible = SHAPES[name]
    rng = np.random.default_rng(hash(name) % 2**32)
    uv = sample_uv(shape, rng)
    fh, raster = find_foothold(uv, L, W)
    gt = GroundTruth(shape)
    if fh is None:
        assert not feasible, f"{name}: feasible scene rejected"
        return
    assert feasible, f"{name}: infeasible scene accepted at {fh.center_uv} yaw {fh.yaw}"
    assert _off_surface(gt, fh.center_uv, fh.yaw) == 0.0
    true_clearance = gt.clearance(fh.center_uv, fh.yaw, L, W)
    assert 0 <= fh.clearance <= true_clearance + 1e-3  # conservative


def test_largest_clearance_is_preferred():
    shape = Shape([(0, 0, 0.8, 0.6)])
    fh, _ = find_foothold(sample_uv(shape, np.random.default_rng(1)), L, W)
    # the tighter side limits the clearance: the foot's length (0.24) goes across the 0.6 m
    # side, centred (0.18 m to both long edges), anywhere along the plateau in u
    assert math.cos(fh.yaw) ** 2 < 0.05  # yaw 90 deg: length along v
    assert fh.center_uv[1] == pytest.approx(0.3, abs=0.01)
    assert 0.32 - 0.01 <= fh.center_uv[0] <= 0.48 + 0.01
    assert 0.16 < fh.clearance <= 0.18


def test_orientation_search_finds_the_only_fitting_yaw():
    # a 0.27 m wide strip at 30 deg: only a foot turned with it fits (width 0.28 > 0.27)
    yaw = math.radians(30)
    shape = Shape([(0, 0, 0.8, 0.27)])
    uv = sample_uv(shape, np.random.default_rng(2), yaw=yaw)
    fh, _ = find_foothold(uv, L, W, yaw_step_deg=15)
    assert fh is not None
    # the foot's length (0.24) lies across the strip: foot yaw = strip yaw + 90 deg (mod 180)
    d = (math.degrees(fh.yaw) - 120) % 180
    assert min(d, 180 - d) < 1e-6
    local = unrotate(fh.center_uv, yaw)[0]
    gt = GroundTruth(shape)
    assert _off_surface(gt, local, fh.yaw - yaw) == 0.0
    none, _ = find_foothold(uv, L, W, yaw_step_deg=45)  # 30 deg never tried -> honest "no"
    assert none is None


def test_min_clearance_is_respected():
    shape = Shape([(0, 0, 0.30, 0.34)])  # 3 cm of room around the foot
    uv = sample_uv(shape, np.random.default_rng(3))
    assert find_foothold(uv, L, W, min_clearance=0.0)[0] is not None
    assert find_foothold(uv, L, W, min_clearance=0.05)[0] is None


def test_dropouts_do_not_make_holes_but_real_gaps_stay():
    shape = Shape([(0, 0, 0.40, 0.45)])
    rng = np.random.default_rng(4)
    uv = sample_uv(shape, rng, dropout=0.3)  # 30 % of the points missing
    assert find_foothold(uv, L, W)[0] is not None
    for slot in (0.010, 0.015, 0.03):  # a slot across the plate: never bridged
        gap = Shape([(0, 0, 0.40, 0.20), (0, 0.20 + slot, 0.40, 0.45)])
        assert find_foothold(sample_uv(gap, rng), L, W)[0] is None, slot


def test_paper_method_hangs_over_a_hole_where_footprint_does_not():
    """The paper's check only compares distances to the centroid: a hole in the middle of
    the plate is invisible to it (Algorithm 1 never sees inner outlines)."""
    shape, _ = SHAPES["hole_big"]
    uv = sample_uv(shape, np.random.default_rng(5))
    pts = np.c_[uv, np.zeros(len(uv))]
    b = pts[boundary_indices(pts, 0.02, coords=uv)]
    placement, rects = paper_area_check(b, pts.mean(0), np.array([0, 0, 1.0]), L, W, 0.02)
    assert placement is not None and len(rects) >= 1
    gt = GroundTruth(shape)
    x = placement.rotation[:2, 0]
    off = _off_surface(gt, placement.position[:2], math.atan2(x[1], x[0]))
    assert off > 0.005, "the paper check was expected to accept a foot over the hole"
    assert find_foothold(uv, L, W)[0] is None


def test_paper_rectangle_extends_inward_from_the_boundary():
    shape = Shape([(0, 0, 0.6, 0.6)])
    uv = sample_uv(shape, np.random.default_rng(6))
    pts = np.c_[uv, np.zeros(len(uv))]
    b = pts[boundary_indices(pts, 0.02, coords=uv)]
    placement, _ = paper_area_check(b, pts.mean(0), np.array([0, 0, 1.0]), L, W, 0.02)
    assert placement is not None
    c = placement.corners
    # inside the plate (within noise of the edge it starts at), unit right-handed frame
    assert c[:, :2].min() > -0.01 and c[:, :2].max() < 0.61
    r = placement.rotation
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-9)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(r[:, 2], [0, 0, 1], atol=1e-9)
    # the foot centre is l/2 inside the edge it starts from
    edge = min(placement.position[0], 0.6 - placement.position[0], placement.position[1], 0.6 - placement.position[1])
    assert edge == pytest.approx(L / 2, abs=0.015)


def test_bad_input():
    with pytest.raises(FootholdError):
        rasterize(np.zeros((0, 2)), 0.005)
    with pytest.raises(FootholdError):
        rasterize(np.array([[0.0, np.nan]]), 0.005)
    with pytest.raises(FootholdError):
        find_foothold(np.zeros((5, 2)), -1, W)
    fh, _ = find_foothold(np.zeros((50, 2)), L, W)  # all points in one spot
    assert fh is None


@settings(max_examples=15, deadline=None, database=None)
@given(st.integers(0, 2**31 - 1))
def test_random_shapes_never_give_an_unsafe_foot(seed):
    """Random plates with holes and a slot, turned at random: a returned foot lies wholly on
    the shape (checked against the analytic shape at 1 mm)."""
    rng = np.random.default_rng(seed)
    s, t = rng.uniform(0.3, 0.7), rng.uniform(0.3, 0.7)
    holes = [(rng.uniform(0, s), rng.uniform(0, t), rng.uniform(0.01, 0.08)) for _ in range(int(rng.integers(0, 4)))]
    g = rng.uniform(0.3 * s, 0.7 * s)
    cut = [(g, -0.1, g + rng.uniform(0.008, 0.05), rng.uniform(0.05, t + 0.1))]
    shape = Shape([(0, 0, s, t)], circles=holes, cutouts=cut)
    yaw = rng.uniform(0, math.pi)
    uv = sample_uv(shape, rng, spacing=rng.uniform(0.0015, 0.003), yaw=yaw)
    fh, _ = find_foothold(uv, L, W)
    if fh is not None:
        local = unrotate(fh.center_uv, yaw)[0]
        assert _off_surface(GroundTruth(shape), local, fh.yaw - yaw) == 0.0
