"""Synthetic steel scenes with analytic ground truth (tests, benchmarks, simulation).

A :class:`Shape` is a union of rectangles minus circular/rectangular holes in a surface's own
2-D frame; a :class:`Surface` places a shape on a plane in some 3-D frame.  Clouds are made
either by sampling the shapes directly (:func:`sample_surface`) or by rendering a 640 x 480
pinhole depth camera (:func:`render_depth`), with depth noise and dropouts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from .geometry import RigidTransform


@dataclass
class Shape:
    """Union of axis-aligned rectangles ``(u0, v0, u1, v1)`` minus holes, in metres."""

    rects: list[tuple[float, float, float, float]]
    circles: list[tuple[float, float, float]] = field(default_factory=list)  # (u, v, r) holes
    cutouts: list[tuple[float, float, float, float]] = field(default_factory=list)

    def bounds(self) -> tuple[float, float, float, float]:
        r = np.asarray(self.rects)
        return float(r[:, 0].min()), float(r[:, 1].min()), float(r[:, 2].max()), \
            float(r[:, 3].max())

    def contains(self, uv: np.ndarray) -> np.ndarray:
        """Membership of points ``(k, 2)``."""
        u, v = uv[:, 0], uv[:, 1]
        m = np.zeros(len(uv), dtype=bool)
        for u0, v0, u1, v1 in self.rects:
            m |= (u >= u0) & (u <= u1) & (v >= v0) & (v <= v1)
        for cu, cv, r in self.circles:
            m &= (u - cu) ** 2 + (v - cv) ** 2 > r * r
        for u0, v0, u1, v1 in self.cutouts:
            m &= ~((u > u0) & (u < u1) & (v > v0) & (v < v1))
        return m

    def raster(self, res: float = 0.001, pad: float = 0.05):
        """``(inside mask, origin, res)`` at ``res`` resolution."""
        u0, v0, u1, v1 = self.bounds()
        us = np.arange(u0 - pad, u1 + pad + res / 2, res)
        vs = np.arange(v0 - pad, v1 + pad + res / 2, res)
        uu, vv = np.meshgrid(us, vs)
        inside = self.contains(np.stack([uu.ravel(), vv.ravel()], 1)).reshape(uu.shape)
        return inside, np.array([us[0], vs[0]]), res


class GroundTruth:
    """Distance of points to a shape (0 inside) and rectangle clearance, from a fine raster."""

    def __init__(self, shape: Shape, res: float = 0.001) -> None:
        self.shape = shape
        inside, self.origin, self.res = shape.raster(res)
        self.inside = inside
        self.out_dist = ndimage.distance_transform_edt(~inside) * res
        self.in_dist = ndimage.distance_transform_edt(inside) * res

    def _lookup(self, field_: np.ndarray, uv: np.ndarray, outside_value: float) -> np.ndarray:
        cr = np.rint((uv - self.origin) / self.res).astype(np.int64)
        h, w = field_.shape
        ok = (cr[:, 0] >= 0) & (cr[:, 0] < w) & (cr[:, 1] >= 0) & (cr[:, 1] < h)
        out = np.full(len(uv), outside_value)
        out[ok] = field_[cr[ok, 1], cr[ok, 0]]
        return out

    def outside_distance(self, uv: np.ndarray) -> np.ndarray:
        """[m] distance from each point to the surface (0 on it; 1 m beyond the raster)."""
        return self._lookup(self.out_dist, uv, 1.0)

    def clearance(self, center_uv, yaw: float, length: float, width: float) -> float:
        """[m] min distance to the edge over a rectangle (negative-ish when off surface)."""
        from .foothold import rect_samples

        pts = rect_samples(center_uv, yaw, length, width, self.res * 2)
        if self.outside_distance(pts).max() > 0:
            return -float(self.outside_distance(pts).max())
        return float(self._lookup(self.in_dist, pts, 0.0).min())

    def max_inscribed_radius(self) -> float:
        return float(self.in_dist.max())

    def witness(self, length: float, width: float, rng: np.random.Generator,
                tries: int = 400, need: float = 0.02) -> float:
        """Best clearance found by a random search over poses, independent of the pipeline.

        Only centres at least ``min(length, width) / 2 + need`` inside the shape can give a
        clearance of ``need``; the search stops as soon as one does.
        """
        cand = np.argwhere(self.in_dist >= min(length, width) / 2 + need)
        if cand.size == 0:
            return -1.0
        best = -1.0
        idx = rng.integers(0, len(cand), size=tries)
        yaws = rng.uniform(0, math.pi, size=tries)
        # axis-aligned placements are the usual witnesses on rectilinear steel
        yaws[: tries // 2] = rng.choice([0.0, math.pi / 2], size=tries // 2)
        for k in range(tries):
            rc = cand[idx[k]]
            c = self.origin + rc[::-1] * self.res
            best = max(best, self.clearance(c, float(yaws[k]), length, width))
            if best >= need:
                break
        return best


@dataclass
class Surface:
    """A shape on a plane: point = origin + u_axis * u + v_axis * v."""

    shape: Shape
    origin: np.ndarray
    u_axis: np.ndarray
    v_axis: np.ndarray

    @property
    def normal(self) -> np.ndarray:
        n = np.cross(self.u_axis, self.v_axis)
        return n / np.linalg.norm(n)

    def to_local(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(uv (k, 2), signed normal offset (k,))`` of 3-D points."""
        d = np.asarray(p) - self.origin
        return np.stack([d @ self.u_axis, d @ self.v_axis], 1), d @ self.normal


def plate_frame(center, normal, yaw: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orthonormal ``(origin, u, v)`` of a plane through ``center`` with ``normal``."""
    n = np.asarray(normal, dtype=np.float64)
    n /= np.linalg.norm(n)
    ref = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
    u = ref - (ref @ n) * n
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    c, s = math.cos(yaw), math.sin(yaw)
    return np.asarray(center, dtype=np.float64), c * u + s * v, -s * u + c * v


def sample_surface(surface: Surface, spacing: float, rng: np.random.Generator,
                   noise: float = 0.0015, dropout: float = 0.02) -> np.ndarray:
    """Points on a surface on a jittered grid of ``spacing``, normal noise, random dropouts."""
    u0, v0, u1, v1 = surface.shape.bounds()
    uu, vv = np.meshgrid(np.arange(u0, u1 + spacing / 2, spacing),
                         np.arange(v0, v1 + spacing / 2, spacing))
    uv = np.stack([uu.ravel(), vv.ravel()], 1)
    uv = uv + rng.uniform(-spacing / 2, spacing / 2, uv.shape)
    uv = uv[surface.shape.contains(uv)]
    uv = uv[rng.random(len(uv)) >= dropout]
    off = rng.normal(0.0, noise, len(uv))
    return (surface.origin + uv[:, :1] * surface.u_axis + uv[:, 1:] * surface.v_axis
            + off[:, None] * surface.normal)


def render_depth(surfaces: list[Surface], cam_to_base: RigidTransform, width: int = 640,
                 height: int = 480, fx: float = 570.3, fy: float = 570.3,
                 rng: np.random.Generator | None = None, noise: bool = True,
                 dropout: float = 0.01, max_range: float = 4.0) -> np.ndarray:
    """Organized cloud ``(height*width, 3)``, camera optical frame, NaN where nothing is hit.

    ``surfaces`` are in base_link; rays are cast from the camera (``cam_to_base``) and the
    nearest hit wins.  Depth noise grows with range like a structured-light sensor
    (sigma = 1 mm + 1.5 mm/m^2 * z^2).
    """
    rng = rng or np.random.default_rng(0)
    cx, cy = (width - 1) / 2, (height - 1) / 2
    xs, ys = np.meshgrid((np.arange(width) - cx) / fx, (np.arange(height) - cy) / fy)
    rays = np.stack([xs.ravel(), ys.ravel(), np.ones(xs.size)], 1)   # z = 1 in camera
    dirs = cam_to_base.vectors(rays)
    depth = np.full(len(rays), np.inf)
    for s in surfaces:
        n = s.normal
        denom = dirs @ n
        with np.errstate(divide='ignore', invalid='ignore'):
            t = ((s.origin - cam_to_base.t) @ n) / denom
        ok = np.isfinite(t) & (t > 0.05) & (t < depth)
        hit = cam_to_base.t + dirs[ok] * t[ok, None]
        uv, _ = s.to_local(hit)
        inside = s.shape.contains(uv)
        idx = np.flatnonzero(ok)[inside]
        depth[idx] = t[idx]
    depth[depth > max_range] = np.inf
    if noise:
        fin = np.isfinite(depth)
        depth[fin] += rng.normal(0, 1, fin.sum()) * (0.001 + 0.0015 * depth[fin] ** 2)
    if dropout > 0:
        depth[rng.random(len(depth)) < dropout] = np.inf
    pts = rays * depth[:, None]
    pts[~np.isfinite(depth)] = np.nan
    return pts


def base_surface(shape: Shape, height: float = 0.0) -> Surface:
    """A horizontal surface in base_link at ``height`` (u = x forward, v = y left)."""
    return Surface(shape, np.array([0.0, 0.0, height]), np.array([1.0, 0, 0]),
                   np.array([0, 1.0, 0]))
