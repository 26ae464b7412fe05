"""Exact geometry helpers: the point-in-polygon test against matplotlib's, quaternions round-trip."""

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from matplotlib.path import Path

from ara_sim.geometry import matrix_to_quat, points_in_rings, quat_to_matrix, rings_cross, self_intersection


def star_ring(rng, n, centre, rmin, rmax):
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(rmin, rmax, n)
    return np.stack([centre[0] + r * np.cos(ang), centre[1] + r * np.sin(ang)], axis=1)


@settings(max_examples=60, deadline=None, database=None)  # no .hypothesis folder in the tree
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 24))
def test_even_odd_matches_matplotlib_with_holes(seed, n):
    rng = np.random.default_rng(seed)
    outer = star_ring(rng, n, (0, 0), 0.6, 1.0)
    hole = star_ring(rng, max(3, n // 2), (0.1, -0.05), 0.05, 0.25)
    assume(points_in_rings(hole, [outer]).all() and rings_cross(hole, outer) is None)  # a valid hole
    pts = rng.uniform(-1.1, 1.1, (2000, 2))
    ours = points_in_rings(pts, [outer, hole])
    ref = Path(outer).contains_points(pts) & ~Path(hole).contains_points(pts)

    # Ignore points within 1e-9 of an edge, where conventions may differ.
    def dist_to_ring(ring):
        a, b = ring, np.roll(ring, -1, axis=0)
        ab = b - a
        t = np.clip(np.einsum("pij,ij->pi", pts[:, None, :] - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
        return np.min(np.linalg.norm(pts[:, None, :] - (a + t[..., None] * ab), axis=2), axis=1)

    clear = (dist_to_ring(outer) > 1e-9) & (dist_to_ring(hole) > 1e-9)
    np.testing.assert_array_equal(ours[clear], ref[clear])


def test_self_intersection_and_quaternions():
    assert self_intersection(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)) is None
    assert self_intersection(np.array([[0, 0], [1, 0], [0.2, 1], [0.8, 1]], float)) is not None
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        R = quat_to_matrix(q)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        q2 = matrix_to_quat(R)
        np.testing.assert_allclose(q2, q if q[3] >= 0 else -q, atol=1e-9)
