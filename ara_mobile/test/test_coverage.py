"""Surface lanes bounded by the measured surface, bound_path, remaining_path (ara_mobile.coverage)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ara_mobile.coverage import CoverageError, LaneSpec, SurfaceRegion, bound_path, remaining_path, surface_lanes


def lanes(spec, x0=0.0, y0=0.0, yaw0=0.0, cuts=()):
    region = SurfaceRegion(spec, x0, y0, yaw0)
    for c in cuts:
        region.cut_ahead(*c)
    return surface_lanes(region, spec, x0, y0, yaw0), region


def test_lanes_cover_the_rectangle_with_even_steps_and_alternate():
    p, _ = lanes(LaneSpec(length=1.0, width=0.5, lane_spacing=0.25, step=0.05))
    assert np.allclose(p[0, :2], [0.0, 0.0])
    along_x = np.isclose(np.abs(np.cos(p[1:, 2])), 1.0)
    assert set(np.round(p[1:][along_x, 1], 6)) == {0.0, 0.25, 0.5}
    steps = np.hypot(*np.diff(p[:, :2], axis=0).T)
    assert steps.max() <= 0.05 + 1e-9 and steps.min() > 0.0
    assert p[:, 0].min() >= -1e-9 and p[:, 0].max() <= 1.0 + 1e-9
    lane1 = p[np.isclose(p[:, 1], 0.25)]
    assert np.allclose(lane1[1:, 2], math.pi)


def test_start_pose_transforms_the_lanes():
    local, _ = lanes(LaneSpec(length=0.5))
    moved, _ = lanes(LaneSpec(length=0.5), x0=1.0, y0=2.0, yaw0=math.pi / 2)
    assert np.allclose(moved[:, 0], 1.0 - local[:, 1])
    assert np.allclose(moved[:, 1], 2.0 + local[:, 0])
    assert np.allclose(moved[1:, 2], math.pi / 2)


def test_a_measured_edge_shortens_the_lane_and_nothing_turns_into_the_unknown():
    # an edge measured 0.9 m ahead (less the wheel offset and margin: base_link to 0.72 m)
    p, region = lanes(LaneSpec(length=3.0, width=0.5), cuts=[(0.0, 0.0, 0.0, 0.72)])
    assert region.cuts == 1
    assert p[:, 0].max() == pytest.approx(0.72, abs=1e-6)
    assert np.allclose(p[:, 1], 0.0)  # shortened: no second lane beyond the surface's end
    assert np.allclose(p[-1, :2], [0.72, 0.0], atol=1e-6)


def test_a_tilted_start_measures_the_edge_along_the_heading():
    yaw = math.radians(8.0)
    p, region = lanes(LaneSpec(length=3.0), x0=0.0, y0=0.08, yaw0=yaw, cuts=[(0.0, 0.08, yaw, 1.0)])
    along = (p[:, 0]) * math.cos(yaw) + (p[:, 1] - 0.08) * math.sin(yaw)
    assert along.max() == pytest.approx(1.0, abs=1e-6)
    # a second measurement from further on, slightly shorter: the region only shrinks
    assert region.cut_ahead(0.5 * math.cos(yaw), 0.08 + 0.5 * math.sin(yaw), yaw, 0.45)
    assert not region.cut_ahead(0.0, 0.08, yaw, 1.5)  # a longer one changes nothing


def test_bound_path_cuts_a_path_already_sent_at_the_new_edge():
    spec = LaneSpec(length=2.0, step=0.05)
    p, region = lanes(spec)
    region.cut_ahead(0.3, 0.0, 0.0, 0.5)  # edge measured from x = 0.3: base_link may go to 0.8
    b = bound_path(p, region)
    assert b[-1, 0] == pytest.approx(0.8, abs=1e-6) and np.all(b[:, 0] <= 0.8 + 1e-6)
    assert len(b) < len(p)
    region.cut_ahead(0.9, 0.0, 0.0, -0.2)  # the robot is already beyond the bound
    assert len(bound_path(p[18:], region)) == 0


def test_an_empty_or_missed_region_drives_nothing():
    spec = LaneSpec(length=1.0)
    region = SurfaceRegion(spec, 0.0, 0.0, 0.0)
    region.cut_ahead(0.0, 0.0, 0.0, -0.6)  # everything cut away
    assert region.polygon.is_empty
    p = surface_lanes(region, spec, 0.0, 0.0, 0.0)
    assert len(p) == 1  # the start point only: no lane is driven


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-math.pi, math.pi),
    st.floats(-0.1, 0.1),
    st.lists(st.floats(0.05, 2.5), min_size=1, max_size=4),
    st.floats(0.0, 0.6),
)
def test_lanes_never_leave_the_region(yaw, y0, edges, width):
    spec = LaneSpec(length=2.5, width=width, lane_spacing=0.2, step=0.05)
    region = SurfaceRegion(spec, 0.0, y0, yaw)
    for e in edges:
        region.cut_ahead(0.0, y0, yaw, e)
    p = surface_lanes(region, spec, 0.0, y0, yaw)
    along = p[:, 0] * math.cos(yaw) + (p[:, 1] - y0) * math.sin(yaw)
    assert along.max() <= min(edges) + 1e-6
    assert all(region.contains(x, y, 1e-5) for x, y in p[:, :2])


def test_remaining_path_is_monotonic_and_does_not_jump_lanes():
    p, _ = lanes(LaneSpec(length=1.0, width=0.25, lane_spacing=0.25, step=0.05))
    i, rest = remaining_path(p, 0.52, 0.01, 0, window=40)
    assert np.allclose(p[i, :2], [0.5, 0.0]) and len(rest) == len(p) - i
    j, _ = remaining_path(p, 0.52, 0.24, i, window=5)
    assert j >= i and np.isclose(p[j, 1], 0.0)


@pytest.mark.parametrize(
    "spec",
    [
        LaneSpec(length=0.0),
        LaneSpec(lane_spacing=0.0),
        LaneSpec(step=math.nan),
        LaneSpec(width=-1.0),
        LaneSpec(length=0.1, step=0.2),
    ],
)
def test_bad_specs_raise(spec):
    with pytest.raises(CoverageError):
        SurfaceRegion(spec, 0.0, 0.0, 0.0)


def test_bad_input_raises():
    with pytest.raises(CoverageError):
        SurfaceRegion(LaneSpec(), math.nan, 0.0, 0.0)
    region = SurfaceRegion(LaneSpec(), 0.0, 0.0, 0.0)
    with pytest.raises(CoverageError):
        region.cut_ahead(0.0, 0.0, 0.0, math.inf)
    with pytest.raises(CoverageError):
        remaining_path(np.zeros((0, 3)), 0.0, 0.0)
    with pytest.raises(CoverageError):
        remaining_path(np.zeros((3, 3)), math.inf, 0.0)
    with pytest.raises(CoverageError):
        bound_path(np.zeros(3), region)
