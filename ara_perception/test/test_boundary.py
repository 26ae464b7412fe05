"""Algorithm 1: same pairs as the literal O(k^2) version, and boundary points on the outline."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ara_perception.boundary import BoundaryError, boundary_indices, boundary_indices_naive, furthest_pair


def _plate(rng, n, lx=0.5, ly=0.4, noise=0.002):
    uv = rng.random((n, 2)) * [lx, ly]
    return np.c_[uv, rng.normal(0, noise, n)]


@settings(max_examples=25, deadline=None, database=None)
@given(st.integers(0, 10_000), st.integers(50, 1500), st.floats(0.01, 0.08))
def test_matches_the_literal_algorithm(seed, n, alpha):
    rng = np.random.default_rng(seed)
    pts = _plate(rng, n)
    fast = boundary_indices(pts, alpha, coords=pts[:, :2])
    slow = boundary_indices_naive(pts, alpha, coords=pts[:, :2])
    np.testing.assert_array_equal(fast, slow)


def test_furthest_pair_exact_against_brute_force():
    rng = np.random.default_rng(3)
    for k in (2, 5, 47, 48, 49, 300, 2000):
        p = rng.normal(size=(k, 2))
        i, j = furthest_pair(p)
        d = np.linalg.norm(p[:, None] - p[None], axis=-1)
        assert np.linalg.norm(p[i] - p[j]) == pytest.approx(d.max())
    line = np.c_[np.linspace(0, 1, 200), np.zeros(200)]  # collinear: Qhull fails, fallback
    assert sorted(furthest_pair(line)) == [0, 199]


def test_boundary_points_lie_on_the_outline():
    rng = np.random.default_rng(4)
    pts = _plate(rng, 20000)
    b = pts[boundary_indices(pts, 0.02, coords=pts[:, :2])]
    # every boundary point is within 1.5 cm of the plate's outline
    edge = np.minimum.reduce([b[:, 0], 0.5 - b[:, 0], b[:, 1], 0.4 - b[:, 1]])
    assert edge.max() < 0.015
    # and the outline is covered: points near every side
    assert b[:, 0].min() < 0.01 and b[:, 0].max() > 0.49
    assert b[:, 1].min() < 0.01 and b[:, 1].max() > 0.39
    # ~ two per slice per axis: 26 + 21 slices (+1 for the normal axis)
    assert 60 <= len(b) <= 2 * (26 + 21 + 1)


def test_bad_input():
    with pytest.raises(BoundaryError):
        boundary_indices(np.zeros((5, 4)), 0.02)
    with pytest.raises(BoundaryError):
        boundary_indices(np.zeros((5, 3)), 0.0)
    assert boundary_indices(np.zeros((0, 3)), 0.02).size == 0
    one = boundary_indices(np.ones((7, 3)), 0.02)  # duplicated points: one index, no crash
    assert one.size >= 1
