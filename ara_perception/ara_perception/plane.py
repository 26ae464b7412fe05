"""Plane availability (S_pa): pass-through box, voxel downsample, RANSAC planes.

Two plane extractors: :func:`extract_planes_sampled` (default) runs RANSAC on a fixed-size
subsample of the full-resolution points and selects each plane's inliers among all points
with one vectorised test (no voxel grid: the foothold raster is already a 2-D grid);
:func:`extract_planes` runs Open3D's RANSAC on all (voxel-downsampled) points, the previous
pipeline, kept as the baseline (``ransac.sample_points: 0``).

The lab code refitted the same plane in its multi-plane loop and averaged per-point normals
(NaN for isolated points).  Here each plane's inliers are removed before the next RANSAC run,
the normal comes from a least-squares (PCA) refit of the inliers, and it is oriented towards
the sensor (camera origin), i.e. away from the steel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d


class PlaneError(ValueError):
    """Input unusable for plane extraction (too few points, bad parameters)."""


@dataclass
class Plane:
    """One extracted plane, in the frame of the points it was fitted to (camera frame)."""

    normal: np.ndarray  # (3,) unit, pointing towards the sensor
    centroid: np.ndarray  # (3,)
    offset: float  # d of n.p + d = 0
    points: np.ndarray  # (k, 3) inlier points (a subsample of them: see ``count``)
    u: np.ndarray  # (3,) in-plane axis
    v: np.ndarray  # (3,) in-plane axis, v = n x u
    count: int = -1  # inliers at full resolution (-1: ``points`` are all of them)
    index: np.ndarray | None = None  # indices of the full-resolution inliers in the input

    @property
    def inlier_count(self) -> int:
        return int(self.points.shape[0]) if self.count < 0 else int(self.count)

    def to_plane_coords(self, pts: np.ndarray) -> np.ndarray:
        """2-D coordinates ``(k, 2)`` of points in the plane frame (origin at the centroid)."""
        # one (N, 3) x (3, 2) product; no (N, 3) temporary
        axes = np.stack([self.u, self.v], axis=1)
        return np.asarray(pts, dtype=np.float64) @ axes - self.centroid @ axes

    def to_plane_coords_t(self, pts_t: np.ndarray) -> np.ndarray:
        """:meth:`to_plane_coords` of points given as ``(3, k)`` rows x, y, z: a ``(k, 2)`` view
        whose u and v columns are each contiguous (what the raster reads)."""
        axes = np.stack([self.u, self.v], axis=0)
        uv = axes @ pts_t
        uv -= (axes @ self.centroid)[:, None]
        return uv.T

    def from_plane_coords(self, uv: np.ndarray) -> np.ndarray:
        """3-D points on the plane from plane coordinates ``(k, 2)``."""
        uv = np.atleast_2d(uv)
        return self.centroid + uv[:, :1] * self.u + uv[:, 1:2] * self.v

    def distance(self, pts: np.ndarray) -> np.ndarray:
        """Unsigned distance of points to the (infinite) plane."""
        return np.abs(np.asarray(pts) @ self.normal + self.offset)


def columns(points: np.ndarray) -> np.ndarray:
    """The x, y, z columns of ``(N, 3)`` points as the contiguous rows of one ``(3, N)``
    float64 copy (``x, y, z = columns(p)``).

    Element-wise tests on a strided column of an (N, 3) array are several times slower than
    on a contiguous one; one transposing copy is cheaper than three column copies."""
    return np.ascontiguousarray(np.asarray(points).T, dtype=np.float64)


def passthrough_t(cols: np.ndarray, lo, hi) -> np.ndarray:
    """The points inside the axis-aligned box ``lo <= p <= hi`` as ``(3, M)`` rows, from the
    :func:`columns` of a cloud.  NaN compares false: invalid points never pass."""
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    x, y, z = cols
    m = z >= lo[2]
    m &= z <= hi[2]
    m &= x >= lo[0]
    m &= x <= hi[0]
    m &= y >= lo[1]
    m &= y <= hi[1]
    # np.take with indices is several times faster than boolean indexing
    return np.take(cols, np.flatnonzero(m), axis=1)


def passthrough(points: np.ndarray, lo, hi, cols=None) -> np.ndarray:
    """Keep the points inside the axis-aligned box ``lo <= p <= hi`` (camera frame): ``(M, 3)``.

    NaN compares false, so invalid points never pass (no separate finite filter needed).
    ``cols``: the :func:`columns` of ``points`` when already made.
    """
    c = cols if cols is not None else columns(points)
    return np.ascontiguousarray(passthrough_t(c, lo, hi).T)


def count_invalid(points: np.ndarray, cols=None) -> int:
    """Number of rows holding a NaN or inf (one sum of the columns, no (N, 3) mask)."""
    p = np.asarray(points)
    if p.shape[0] == 0:
        return 0
    x, y, z = cols if cols is not None else (p[:, 0], p[:, 1], p[:, 2])
    s = np.add(x, y)
    s += z
    return int(s.size - np.count_nonzero(np.isfinite(s)))


def to_o3d(points: np.ndarray) -> o3d.geometry.PointCloud:
    """Wrap ``(N, 3)`` points in an Open3D cloud."""
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.ascontiguousarray(points, np.float64)))


def voxel_downsample(points: np.ndarray, voxel_size: float) -> np.ndarray:
    """Open3D voxel-grid downsample (centroid per voxel); ``voxel_size <= 0`` returns a copy."""
    if voxel_size <= 0 or points.shape[0] == 0:
        return np.array(points, dtype=np.float64)
    pc = to_o3d(points)
    # (Open3D's bounds: numpy's axis-0 reductions over (N, 3) are strided and ~20x slower)
    extent = float(np.max(np.asarray(pc.get_max_bound()) - np.asarray(pc.get_min_bound())))
    if extent / voxel_size > 2**30:  # Open3D's voxel index would overflow
        raise PlaneError(f"cloud spans {extent:.3g} m: too large for a {voxel_size} m voxel grid")
    try:
        return np.asarray(pc.voxel_down_sample(float(voxel_size)).points)
    except RuntimeError as exc:  # Open3D reports its errors as RuntimeError
        raise PlaneError(f"voxel grid failed: {exc}") from exc


def fit_plane(points: np.ndarray, sensor_origin=(0.0, 0.0, 0.0)) -> Plane:
    """Least-squares plane through ``points`` (PCA), normal oriented towards ``sensor_origin``."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.shape[0] < 3:
        raise PlaneError(f"a plane needs 3 points, got {pts.shape[0]}")
    c = np.ones(pts.shape[0]) @ pts / pts.shape[0]  # BLAS; mean(axis=0) is a strided reduce
    d = pts - c
    w, vecs = np.linalg.eigh(d.T @ d)
    if w[1] <= 1e-12 * max(w[2], 1e-300):
        raise PlaneError("points are collinear or coincident: no plane")
    n = vecs[:, 0]
    if np.dot(np.asarray(sensor_origin, dtype=np.float64) - c, n) < 0:
        n = -n
    # in-plane axes: the sensor x axis projected on the plane (stable for a camera), else y
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = ref - np.dot(ref, n) * n
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    return Plane(normal=n, centroid=c, offset=float(-n @ c), points=pts, u=u, v=v)


def extract_planes(
    points: np.ndarray,
    distance_threshold: float,
    iterations: int,
    seed: int,
    max_planes: int = 4,
    min_remaining_ratio: float = 0.3,
    min_inliers: int = 100,
) -> list[Plane]:
    """Extract planes in turn with Open3D RANSAC (seeded), largest first.

    After each plane its inliers are removed; extraction continues while more than
    ``min_remaining_ratio`` of the input remains (the lab's 30 % rule), up to ``max_planes``.
    Planes with fewer than ``min_inliers`` inliers are not returned.
    """
    pts = np.asarray(points, dtype=np.float64)
    n0 = pts.shape[0]
    planes: list[Plane] = []
    rest = pts
    while len(planes) < max_planes and rest.shape[0] >= max(3, min_inliers):
        if planes and rest.shape[0] <= min_remaining_ratio * n0:
            break
        o3d.utility.random.seed(int(seed))  # reproducible RANSAC
        try:
            _, idx = to_o3d(rest).segment_plane(float(distance_threshold), 3, int(iterations))
        except RuntimeError as exc:  # Open3D reports its errors as RuntimeError
            raise PlaneError(f"RANSAC failed: {exc}") from exc
        idx = np.asarray(idx, dtype=np.int64)
        if idx.size < max(3, min_inliers):
            break
        try:
            plane = fit_plane(rest[idx])
        except PlaneError:
            break
        # Least-squares refinement: re-select the inliers of the refitted plane among all
        # remaining points and refit, twice.  Besides a better plane, this makes the result
        # independent of which of several near-equal RANSAC models Open3D's parallel loop
        # kept (seeding alone does not make its OpenMP search bit-reproducible).
        for _ in range(2):
            sel = np.flatnonzero(plane.distance(rest) <= distance_threshold)
            if sel.size < max(3, min_inliers):
                break
            idx = sel
            plane = fit_plane(rest[idx])
        planes.append(plane)
        mask = np.ones(rest.shape[0], dtype=bool)
        mask[idx] = False
        rest = np.take(rest, np.flatnonzero(mask), axis=0)
    return planes


def _fit_lsq(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """``(unit normal, centroid, second-smallest / largest eigenvalue)`` of points (PCA)."""
    c = np.ones(pts.shape[0]) @ pts / pts.shape[0]
    d = pts - c
    w, vecs = np.linalg.eigh(d.T @ d)
    return vecs[:, 0], c, float(w[1] / max(w[2], 1e-300))


def extract_planes_sampled(
    points: np.ndarray,
    distance_threshold: float,
    iterations: int,
    seed: int,
    max_planes: int = 4,
    min_remaining_ratio: float = 0.3,
    min_inliers: int = 100,
    sample_points: int = 4096,
) -> list[Plane]:
    """Planes in turn, largest first: RANSAC on a fixed-size subsample, inliers at full res.

    The subsample is every k-th point (``sample_points`` of them); ``iterations`` random
    triples (seeded numpy generator: bit-reproducible) are scored against all of it in one
    vectorised product; the best model is refined by two least-squares refits on its
    subsample inliers.  Then one vectorised test selects the plane's inliers among all
    ``points`` (``Plane.index``, ``Plane.count``; ``Plane.points`` holds the subsample
    inliers).  Each plane's inliers are removed before the next, which is kept while more
    than ``min_remaining_ratio`` of the area seen remained for it (the share the lab's rule
    measured on a voxel grid: a point weighs the area its pixel covers), up to
    ``max_planes``.
    Planes with fewer than ``min_inliers`` full-resolution inliers are not returned.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise PlaneError(f"points must be N x 3, got shape {pts.shape}")
    return extract_planes_sampled_t(
        np.ascontiguousarray(pts.T),
        distance_threshold,
        iterations,
        seed,
        max_planes,
        min_remaining_ratio,
        min_inliers,
        sample_points,
    )


def extract_planes_sampled_t(
    pts_t: np.ndarray,
    distance_threshold: float,
    iterations: int,
    seed: int,
    max_planes: int = 4,
    min_remaining_ratio: float = 0.3,
    min_inliers: int = 100,
    sample_points: int = 4096,
) -> list[Plane]:
    """:func:`extract_planes_sampled` of points given as ``(3, N)`` rows x, y, z (the layout
    of :func:`passthrough_t`); ``Plane.index`` indexes its columns."""
    n_all = pts_t.shape[1]
    if n_all < 3:
        raise PlaneError(f"a plane needs 3 points, got {n_all}")
    step = max(1, n_all // max(int(sample_points), 3))
    sample = np.ascontiguousarray(pts_t[:, ::step].T)
    # The remaining share is one of area, as the lab's rule on voxel centroids was.  A
    # camera pixel at p covers an area ~ z^3 / |n . p| on a surface of normal n: points
    # weigh that once their plane is known, z^3 / |p| (seen face-on) before.
    zc = np.abs(sample[:, 2]) ** 3
    rng_ = np.sqrt(np.einsum("ij,ij->i", sample, sample))
    weight = zc / np.maximum(rng_, 1e-9)
    taken = 0.0  # area of the accepted planes
    rng = np.random.default_rng(int(seed))
    free = np.ones(n_all, dtype=bool)  # full-resolution points not yet on a plane
    planes: list[Plane] = []
    rest = sample
    while len(planes) < max_planes and rest.shape[0] >= 3:
        m = rest.shape[0]
        tri = rng.integers(0, m, size=(int(iterations), 3))
        a, b, c = rest[tri[:, 0]], rest[tri[:, 1]], rest[tri[:, 2]]
        nrm = np.cross(b - a, c - a)
        ln = np.sqrt(np.einsum("ij,ij->i", nrm, nrm))
        good = ln > 1e-12
        if not good.any():
            break
        nrm = nrm[good] / ln[good, None]
        off = -np.einsum("ij,ij->i", nrm, a[good])
        # hypotheses are ranked on a quarter of the subsample (spread over it): plenty to
        # tell the planes apart, a quarter of the (m x iterations) distance products
        score_pts = rest[::4] if m >= 2048 else rest
        score = np.count_nonzero(np.abs(score_pts @ nrm.T + off) <= distance_threshold, axis=0)
        best = int(np.argmax(score))
        n, d0 = nrm[best], off[best]
        sel = np.flatnonzero(np.abs(rest @ n + d0) <= distance_threshold)
        ok = sel.size >= 3
        for _ in range(2):  # least-squares refinement on the subsample inliers
            if not ok:
                break
            n_new, cen, ratio = _fit_lsq(rest[sel])
            if ratio <= 1e-12:
                ok = False
                break
            n, d0 = n_new, float(-n_new @ cen)
            s2 = np.flatnonzero(np.abs(rest @ n + d0) <= distance_threshold)
            if s2.size < 3:
                break
            sel = s2
        if not ok:
            break
        try:
            plane = fit_plane(rest[sel])
        except PlaneError:
            break
        # the candidate's inliers weigh with its normal; stop once what remained before it
        # (it included) is no more than min_remaining_ratio of all the area seen
        w_sel = zc[sel] / np.maximum(np.abs(rest[sel] @ plane.normal), 0.05 * rng_[sel])
        w_rest = float(weight.sum() - weight[sel].sum() + w_sel.sum())
        if planes and w_rest <= min_remaining_ratio * (taken + w_rest):
            break
        dist = plane.normal @ pts_t
        dist += plane.offset
        near = np.abs(dist, out=dist) <= distance_threshold
        near &= free
        idx = np.flatnonzero(near)
        keep = np.ones(m, dtype=bool)
        keep[sel] = False
        rest, weight, zc, rng_ = rest[keep], weight[keep], zc[keep], rng_[keep]
        taken += float(w_sel.sum())
        if idx.size < max(3, min_inliers):
            break
        free[idx] = False
        plane.count = int(idx.size)
        plane.index = idx
        planes.append(plane)
    return planes
