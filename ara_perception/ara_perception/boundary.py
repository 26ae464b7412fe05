"""Algorithm 1: non-convex boundary points of a planar cloud by slicing.

Faithful to the paper: the cloud is cut into slices of width ``alpha_s`` along each of three
axes (slice ``i`` holds the points within ``alpha_s / 2`` of ``d_min + i * alpha_s``), and the
two mutually furthest points of every slice are boundary points.

Why it is fast: the paper's arg-max over all pairs is O(k^2) per slice.  The two mutually
furthest points of a set are always two vertices of its convex hull, so each slice's hull is
computed (Qhull, O(k log k)) and only the h << k hull vertices are compared pairwise.  The
result is the same pair as the exhaustive search (up to ties).  Points are grouped into slices
with one ``argsort`` per axis instead of one mask per slice.

Deviation (documented): the paper starts at ``i = 1``, which silently drops the points within
``alpha_s / 2`` of ``d_min``; here slices start at ``i = 0`` so the first edge is seen too.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.distance import pdist, squareform

_BRUTE_MAX = 48  # below this many points a direct pairwise search is cheaper than Qhull


class BoundaryError(ValueError):
    """Bad input to the boundary estimation (shape, slice width)."""


def _check(points: np.ndarray, alpha_s: float) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise BoundaryError(f"points must be (k, 2) or (k, 3), got shape {pts.shape}")
    if not np.isfinite(alpha_s) or alpha_s <= 0:
        raise BoundaryError(f"slice width must be > 0, got {alpha_s!r}")
    return pts


def _slices(values: np.ndarray, alpha_s: float) -> list[np.ndarray]:
    """Index arrays of the points in each slice (slice centres d_min + i * alpha_s)."""
    b = np.floor((values - values.min()) / alpha_s + 0.5).astype(np.int64)
    order = np.argsort(b, kind="stable")
    sb = b[order]
    cuts = np.flatnonzero(np.diff(sb)) + 1
    return np.split(order, cuts)


def _sqdist_argmax(sub: np.ndarray) -> tuple[int, int]:
    d = ((sub[:, None, :] - sub[None, :, :]) ** 2).sum(-1)
    a, b = np.unravel_index(int(np.argmax(d)), d.shape)
    return int(a), int(b)


def furthest_pair(pts: np.ndarray) -> tuple[int, int]:
    """Indices ``(a, b)`` of the two mutually furthest points of ``pts`` (exact)."""
    k = pts.shape[0]
    if k == 1:
        return 0, 0
    if k <= _BRUTE_MAX:
        return _sqdist_argmax(pts)
    try:
        hv = ConvexHull(pts).vertices
    except QhullError:
        # degenerate (collinear / flat in 3-D): a collinear set's furthest pair are its
        # extremes along the principal axis; compare the extremes along all principal axes
        c = pts - pts.mean(axis=0)
        _, _, vt = np.linalg.svd(c, full_matrices=False)
        cand = set()
        for axis in vt:
            s = c @ axis
            cand.update((int(np.argmin(s)), int(np.argmax(s))))
        hv = np.array(sorted(cand))
    a, b = _sqdist_argmax(pts[hv])
    return int(hv[a]), int(hv[b])


def boundary_indices(
    points: np.ndarray, alpha_s: float, axes: np.ndarray | None = None, coords: np.ndarray | None = None
) -> np.ndarray:
    """Algorithm 1: indices of the boundary points of a planar cloud.

    Args:
        points: ``(k, 3)`` planar points.
        alpha_s: slice width [m].
        axes: ``(3, 3)`` rows = the three slicing directions (default: the frame's x, y, z,
            i.e. the paper's yz, zx and xy planes).
        coords: optional coordinates ``(k, 2|3)`` in which "furthest" is measured (e.g. the
            points projected onto the fitted plane, which removes depth noise).

    Returns:
        Sorted unique indices into ``points``.
    """
    pts = _check(points, alpha_s)
    if pts.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    ax = np.eye(pts.shape[1]) if axes is None else np.asarray(axes, dtype=np.float64)
    cc = pts if coords is None else np.asarray(coords, dtype=np.float64)
    out: list[int] = []
    for a in ax:
        for idx in _slices(pts @ a, alpha_s):
            i, j = furthest_pair(cc[idx])
            out.extend((int(idx[i]), int(idx[j])))
    return np.unique(np.asarray(out, dtype=np.int64))


def _pairwise_argmax(pts: np.ndarray, block: int = 2048) -> tuple[int, int]:
    """All-pairs furthest pair, O(k^2) time, in row blocks so memory stays bounded."""
    k = pts.shape[0]
    if k <= block:
        d = squareform(pdist(pts, "sqeuclidean"))
        a, b = np.unravel_index(int(np.argmax(d)), d.shape)
        return int(a), int(b)
    best, pair = -1.0, (0, 0)
    sq = (pts**2).sum(axis=1)
    for s in range(0, k, block):
        blk = pts[s : s + block]
        d = sq[s : s + block, None] + sq[None, :] - 2.0 * blk @ pts.T
        j = int(np.argmax(d))
        r, c = divmod(j, k)
        if d[r, c] > best:
            best, pair = float(d[r, c]), (s + r, c)
    return pair


def boundary_indices_naive(
    points: np.ndarray, alpha_s: float, axes: np.ndarray | None = None, coords: np.ndarray | None = None
) -> np.ndarray:
    """The paper's Algorithm 1 literally: one mask per slice, all-pairs distances per slice.

    O(k^2) per slice; kept as the benchmark baseline and as the reference in tests.
    """
    pts = _check(points, alpha_s)
    if pts.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    ax = np.eye(pts.shape[1]) if axes is None else np.asarray(axes, dtype=np.float64)
    cc = pts if coords is None else np.asarray(coords, dtype=np.float64)
    out: list[int] = []
    for a in ax:
        s = pts @ a
        dmin, dmax = s.min(), s.max()
        i = 0
        while True:
            sl = dmin + i * alpha_s
            if sl - alpha_s / 2 > dmax:
                break
            idx = np.flatnonzero((s >= sl - alpha_s / 2) & (s < sl + alpha_s / 2))
            i += 1
            if idx.size == 0:
                continue
            p, q = _pairwise_argmax(cc[idx])
            out.extend((int(idx[p]), int(idx[q])))
    return np.unique(np.asarray(out, dtype=np.int64))
