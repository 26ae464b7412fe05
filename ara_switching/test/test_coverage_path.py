"""The boustrophedon coverage path and the 'rest of the path' search."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ara_switching.coverage_path import CoverageSpec, PathError, coverage_path, remaining_path


def test_lanes_cover_the_rectangle_with_even_steps():
    p = coverage_path(CoverageSpec(length=1.0, width=0.5, lane_spacing=0.25, step=0.05))
    assert np.allclose(p[0, :2], [0.0, 0.0])
    # three lanes: the points lying along x (not on a lane change) have y in {0, 0.25, 0.5}
    along_x = np.isclose(np.abs(np.cos(p[1:, 2])), 1.0)
    assert set(np.round(p[1:][along_x, 1], 6)) == {0.0, 0.25, 0.5}
    steps = np.hypot(*np.diff(p[:, :2], axis=0).T)
    assert steps.max() <= 0.05 + 1e-9 and steps.min() > 0.0
    assert p[:, 0].min() >= -1e-9 and p[:, 0].max() <= 1.0 + 1e-9
    # lanes alternate direction: first lane heads +x, second -x
    lane1 = p[np.isclose(p[:, 1], 0.25)]
    assert np.allclose(lane1[1:, 2], math.pi)


def test_start_pose_transforms_the_path():
    local = coverage_path(CoverageSpec(length=0.5, width=0.0))
    moved = coverage_path(CoverageSpec(length=0.5, width=0.0), x0=1.0, y0=2.0, yaw0=math.pi / 2)
    assert np.allclose(moved[:, 0], 1.0 - local[:, 1])
    assert np.allclose(moved[:, 1], 2.0 + local[:, 0])
    assert np.allclose(moved[1:, 2], math.pi / 2)


def test_remaining_path_is_monotonic_and_does_not_jump_lanes():
    p = coverage_path(CoverageSpec(length=1.0, width=0.25, lane_spacing=0.25, step=0.05))
    i, rest = remaining_path(p, 0.52, 0.01, 0, window=40)
    assert np.allclose(p[i, :2], [0.5, 0.0]) and len(rest) == len(p) - i
    # near the start of lane 2 in space, but lane 2 is beyond the window: stays on lane 1
    j, _ = remaining_path(p, 0.52, 0.24, i, window=5)
    assert j >= i and np.isclose(p[j, 1], 0.0)


@pytest.mark.parametrize("spec", [CoverageSpec(length=0.0), CoverageSpec(lane_spacing=0.0),
                                  CoverageSpec(step=math.nan), CoverageSpec(width=-1.0),
                                  CoverageSpec(length=0.1, step=0.2)])
def test_bad_specs_raise(spec):
    with pytest.raises(PathError):
        coverage_path(spec)


def test_bad_pose_raises():
    with pytest.raises(PathError):
        coverage_path(CoverageSpec(), x0=math.nan)
    with pytest.raises(PathError):
        remaining_path(np.zeros((0, 3)), 0.0, 0.0)
    with pytest.raises(PathError):
        remaining_path(coverage_path(CoverageSpec()), math.inf, 0.0)
