"""Unmeasured is not a hole: gaps narrower than foothold.max_gap are bridged, wider ones and
everything past the outer boundary are not; sparse clouds keep the dense cloud's footholds."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ara_perception.assessment import assess
from ara_perception.foothold import find_foothold, rasterize, rect_samples
from ara_perception.geometry import RigidTransform
from ara_perception.params import AssessorParams, from_dict
from ara_perception.synthetic import (
    GroundTruth,
    Shape,
    Surface,
    plate_frame,
    render_depth,
    sample_surface_sparse,
    steel_scene,
)

sys.path.insert(0, str(Path(__file__).parent))
from scenes import SHAPES, L, W, sample_uv, unrotate  # noqa: E402

GAP = 0.02


def _seam_plate(width: float) -> Shape:
    """Two 0.40 x 0.20 m plates: the foot (0.24 x 0.28) fits only across the seam at v = 0.2."""
    return Shape([(0, 0, 0.40, 0.20), (0, 0.20 + width, 0.40, 0.40 + width)])


def _off(shape: Shape, center, yaw) -> float:
    return float(GroundTruth(shape).outside_distance(rect_samples(center, yaw, L, W, 0.001)).max())


@pytest.mark.parametrize("yaw_deg", [0, 45, 90, 135])
def test_a_19_mm_seam_is_bridged_a_21_mm_slot_is_not(yaw_deg):
    rng = np.random.default_rng(yaw_deg)
    yaw = math.radians(yaw_deg)
    for width, bridged in ((0.019, True), (0.021, False)):
        uv = sample_uv(_seam_plate(width), rng, yaw=yaw)
        fh, r = find_foothold(uv, L, W, max_gap=GAP)
        assert (fh is not None) == bridged, (width, yaw_deg)
        # without bridging, even the seam is an edge
        assert find_foothold(uv, L, W, max_gap=0.0, raster=None)[0] is None


@settings(max_examples=12, deadline=None, database=None)
@given(st.floats(0.0, 0.0185), st.floats(0, 2 * math.pi), st.integers(0, 2**31 - 1))
def test_seams_narrower_than_max_gap_are_bridged_at_any_angle(width, yaw, seed):
    """Measured along 4 directions, an oblique seam reads up to 8 % wider: bridged at any
    angle when narrower than max_gap / 1.08."""
    uv = sample_uv(_seam_plate(width), np.random.default_rng(seed), yaw=yaw)
    fh, _ = find_foothold(uv, L, W, max_gap=GAP)
    assert fh is not None


@settings(max_examples=12, deadline=None, database=None)
@given(st.floats(0.021, 0.06), st.floats(0, 2 * math.pi), st.integers(0, 2**31 - 1))
def test_slots_wider_than_max_gap_are_never_bridged(width, yaw, seed):
    rng = np.random.default_rng(seed)
    spacing = rng.uniform(0.0015, 0.003)
    uv = sample_uv(_seam_plate(width), rng, spacing=spacing, yaw=yaw)
    fh, r = find_foothold(uv, L, W, max_gap=GAP)
    assert fh is None
    # and no cell of the slot's middle line is bridged
    mid = np.c_[np.linspace(0.02, 0.38, 80), np.full(80, 0.20 + width / 2)]
    c, s = math.cos(yaw), math.sin(yaw)
    assert not r.is_occupied(mid @ np.array([[c, s], [-s, c]])).any()


@settings(max_examples=15, deadline=None, database=None)
@given(st.integers(0, 2**31 - 1))
def test_random_shapes_never_give_an_unsafe_foot_with_bridging(seed):
    """Plates with holes, a slot and a notch, turned at random, sampled at 1.5-3 mm: a
    returned foot lies on the shape in which only the gaps narrower than max_gap are closed
    (within 5 mm: a concave corner's bridged cells reach a few mm past it)."""
    rng = np.random.default_rng(seed)
    s, t = rng.uniform(0.3, 0.7), rng.uniform(0.3, 0.7)
    holes = [(rng.uniform(0, s), rng.uniform(0, t), rng.uniform(0.015, 0.08)) for _ in range(int(rng.integers(0, 4)))]
    g = rng.uniform(0.3 * s, 0.7 * s)
    slot = rng.uniform(0.008, 0.05)
    cut = [(g, -0.1, g + slot, rng.uniform(0.05, t + 0.1))]
    shape = Shape([(0, 0, s, t)], circles=holes, cutouts=cut)
    # what may be bridged: the slot when narrower than max_gap (holes here are >= 3 cm)
    allowed = Shape([(0, 0, s, t)], circles=holes, cutouts=[] if slot < GAP else cut)
    yaw = rng.uniform(0, math.pi)
    uv = sample_uv(shape, rng, spacing=rng.uniform(0.0015, 0.003), yaw=yaw)
    fh, _ = find_foothold(uv, L, W, max_gap=GAP)
    if fh is not None:
        assert _off(allowed, unrotate(fh.center_uv, yaw)[0], fh.yaw - yaw) <= 0.005


def test_holes_and_the_outer_boundary_stay_edges():
    rng = np.random.default_rng(7)
    # a 25 mm hole where every placement would cover it: not bridged
    plate = Shape([(0, 0, 0.27, 0.31)], circles=[(0.135, 0.155, 0.0125)])
    assert find_foothold(sample_uv(plate, rng), L, W, max_gap=GAP)[0] is None
    assert find_foothold(sample_uv(Shape([(0, 0, 0.27, 0.31)]), rng), L, W, max_gap=GAP)[0] is not None
    # a plate just too small for the foot stays too small: nothing past its outline is added
    small = Shape([(0, 0, 0.245, 0.285)])
    fh, r = find_foothold(sample_uv(small, rng), L, W, max_gap=GAP)
    assert fh is None
    assert not r.bridged[~r.measured].any() or r.bridged.sum() < 0.01 * r.measured.sum()


def test_other_things_seen_over_the_gap_are_not_bridged():
    """A 10 mm band where a cable lies on the plate: its points are off the plane (foreign),
    so the band is something, not a dropout."""
    rng = np.random.default_rng(8)
    uv = sample_uv(_seam_plate(0.010), rng)
    assert find_foothold(uv, L, W, max_gap=GAP)[0] is not None
    cable = np.c_[rng.uniform(0, 0.4, 3000), rng.uniform(0.2, 0.21, 3000)]
    fh, r = find_foothold(uv, L, W, max_gap=GAP, foreign_uv=cable)
    assert fh is None and r.foreign.any()


@pytest.mark.parametrize("name", sorted(n for n, (_, ok) in SHAPES.items() if ok))
def test_sparse_clouds_keep_the_dense_footholds(name):
    """3 mm random spacing, 3 % dropouts, 1 % NaN (dropped as the pipeline does), two
    specular stripes across the plate: every foothold of the dense cloud is still found,
    and is on the shape."""
    shape, _ = SHAPES[name]
    rng = np.random.default_rng(abs(hash(name)) % 2**32)
    u0, v0, u1, v1 = shape.bounds()
    surf = Surface(
        shape,
        np.zeros(3),
        np.array([1.0, 0, 0]),
        np.array([0, 1.0, 0]),
        stripes=[
            ((u0 + u1) / 2, (v0 + v1) / 2, rng.uniform(0, math.pi), 0.012),
            (u0 + 0.1, v0 + 0.1, rng.uniform(0, math.pi), 0.008),
        ],
    )
    dense, _ = find_foothold(sample_uv(shape, rng), L, W, max_gap=GAP)
    assert dense is not None
    pts = sample_surface_sparse(surf, 0.003, rng, noise=0.0)
    uv = pts[np.isfinite(pts).all(1), :2]
    fh, _ = find_foothold(uv, L, W, max_gap=GAP)
    assert fh is not None, name
    assert _off(shape, fh.center_uv, fh.yaw) <= 0.005


P = AssessorParams()
CAM = RigidTransform(P.camera_to_base_translation, P.camera_to_base_rotation)


def _params(**kw):
    values = {"passthrough.min": [-1, -1, 0.3], "passthrough.max": [1, 1, 1.2]} | kw
    return from_dict(values | {"reach.method": "none"})  # the geometry, not the arm's reach


def test_striped_step_down_through_the_pipeline_organized_or_shuffled():
    """The paper's step onto a plate crossed by specular stripes (6-15 mm), clutter and 3 %
    dropouts: inch-worm with bridging; the previous rule (unmeasured = edge) holds.  A
    shuffled cloud gives the same answer."""
    rng = np.random.default_rng(21)
    scene = steel_scene("step_down", rng, stripes=3, clutter=2)
    for plate in scene.plates:  # stripes every ~8 cm: no stripe-free room for a foot
        u0, v0, u1, v1 = plate.shape.bounds()
        plate.stripes = [
            (u0 + k * 0.08, 0.0, math.pi / 2 + rng.uniform(-0.3, 0.3), rng.uniform(0.006, 0.015))
            for k in range(int((u1 - u0) / 0.08))
        ]
    pts = render_depth(scene.surfaces, CAM, width=320, height=240, fx=285.15, fy=285.15, rng=rng, dropout=0.03)
    a = assess(pts, _params())
    assert a.mode == "inchworm" and a.foot_position is not None
    assert a.foot_position[2] == pytest.approx(scene.plates[1].origin[2], abs=0.01)
    assert assess(pts, _params(**{"foothold.max_gap": 0.0})).mode == "hold"
    b = assess(pts[rng.permutation(len(pts))], _params())
    assert b.mode == a.mode
    assert np.linalg.norm(b.foot_position - a.foot_position) < 0.01
    assert abs(b.foot_orientation @ a.foot_orientation) > math.cos(math.radians(1))


def test_plate_frame_helper_unchanged():
    o, u, v = plate_frame([0, 0, 0.6], [0, 0, -1.0])
    assert np.cross(u, v) @ [0, 0, -1.0] == pytest.approx(1.0)
    assert rasterize(np.zeros((3, 2)), 0.005).measured.sum() == 1
