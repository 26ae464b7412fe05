"""Synthetic steel scenes with analytic ground truth (tests, benchmarks, simulation).

A :class:`Shape` is a union of rectangles minus circular/rectangular holes in a surface's own
2-D frame; a :class:`Surface` places a shape on a plane in some 3-D frame.  Clouds are made
either by sampling the shapes directly (:func:`sample_surface`, :func:`sample_surface_sparse`)
or by rendering a 640 x 480 pinhole depth camera (:func:`render_depth`), with depth noise and
dropouts.  Bare steel as a depth camera sees it: specular dropout stripes across a plate
(:attr:`Surface.stripes`: no return where the projector's light is mirrored away), sparse
sampling, and clutter lying on it (:func:`box_surfaces`: a bolt, a cable tray, debris).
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
        return float(r[:, 0].min()), float(r[:, 1].min()), float(r[:, 2].max()), float(r[:, 3].max())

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

    def __init__(self, shape: Shape | None, res: float = 0.001, mask=None) -> None:
        self.shape = shape
        if mask is not None:  # (inside, origin, res): a surface known as a raster
            inside, self.origin, self.res = mask
        else:
            inside, self.origin, self.res = shape.raster(res)
        self.inside = inside
        self.out_dist = ndimage.distance_transform_edt(~inside) * self.res
        self.in_dist = ndimage.distance_transform_edt(inside) * self.res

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

    def witness(
        self, length: float, width: float, rng: np.random.Generator, tries: int = 400, need: float = 0.02
    ) -> float:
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
    # specular dropout bands (u, v, angle [rad], width [m]): a band of that width through
    # (u, v) along the angle (from u), across the whole surface; nothing is measured in it
    stripes: list[tuple[float, float, float, float]] = field(default_factory=list)

    def in_stripe(self, uv: np.ndarray) -> np.ndarray:
        """Whether local points ``(k, 2)`` fall in a dropout stripe."""
        m = np.zeros(len(uv), dtype=bool)
        for u0, v0, ang, wid in self.stripes:
            # distance across the band: along its normal (-sin, cos)
            d = -(uv[:, 0] - u0) * math.sin(ang) + (uv[:, 1] - v0) * math.cos(ang)
            m |= np.abs(d) <= wid / 2
        return m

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


def sample_surface(
    surface: Surface, spacing: float, rng: np.random.Generator, noise: float = 0.0015, dropout: float = 0.02
) -> np.ndarray:
    """Points on a surface on a jittered grid of ``spacing``, normal noise, random dropouts."""
    u0, v0, u1, v1 = surface.shape.bounds()
    uu, vv = np.meshgrid(np.arange(u0, u1 + spacing / 2, spacing), np.arange(v0, v1 + spacing / 2, spacing))
    uv = np.stack([uu.ravel(), vv.ravel()], 1)
    uv = uv + rng.uniform(-spacing / 2, spacing / 2, uv.shape)
    uv = uv[surface.shape.contains(uv)]
    uv = uv[rng.random(len(uv)) >= dropout]
    off = rng.normal(0.0, noise, len(uv))
    return surface.origin + uv[:, :1] * surface.u_axis + uv[:, 1:] * surface.v_axis + off[:, None] * surface.normal


def render_depth(
    surfaces: list[Surface],
    cam_to_base: RigidTransform,
    width: int = 640,
    height: int = 480,
    fx: float = 570.3,
    fy: float = 570.3,
    rng: np.random.Generator | None = None,
    noise: bool = True,
    dropout: float = 0.01,
    max_range: float = 4.0,
) -> np.ndarray:
    """Organized cloud ``(height*width, 3)``, camera optical frame, NaN where nothing is hit.

    ``surfaces`` are in base_link; rays are cast from the camera (``cam_to_base``) and the
    nearest hit wins.  Depth noise grows with range like a structured-light sensor
    (sigma = 1 mm + 1.5 mm/m^2 * z^2).
    """
    rng = rng or np.random.default_rng(0)
    cx, cy = (width - 1) / 2, (height - 1) / 2
    xs, ys = np.meshgrid((np.arange(width) - cx) / fx, (np.arange(height) - cy) / fy)
    rays = np.stack([xs.ravel(), ys.ravel(), np.ones(xs.size)], 1)  # z = 1 in camera
    dirs = cam_to_base.vectors(rays)
    depth = np.full(len(rays), np.inf)
    specular = np.zeros(len(rays), dtype=bool)
    for s in surfaces:
        n = s.normal
        denom = dirs @ n
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((s.origin - cam_to_base.t) @ n) / denom
        ok = np.isfinite(t) & (t > 0.05) & (t < depth)
        hit = cam_to_base.t + dirs[ok] * t[ok, None]
        uv, _ = s.to_local(hit)
        inside = s.shape.contains(uv)
        idx = np.flatnonzero(ok)[inside]
        depth[idx] = t[idx]
        # the nearest hit decides: a stripe on a nearer surface hides what lies behind it
        specular[idx] = s.in_stripe(uv[inside]) if s.stripes else False
    depth[specular] = np.inf
    depth[depth > max_range] = np.inf
    if noise:
        fin = np.isfinite(depth)
        depth[fin] += rng.normal(0, 1, fin.sum()) * (0.001 + 0.0015 * depth[fin] ** 2)
    if dropout > 0:
        depth[rng.random(len(depth)) < dropout] = np.inf
    pts = rays * depth[:, None]
    pts[~np.isfinite(depth)] = np.nan
    return pts


def sample_surface_sparse(
    surface: Surface,
    spacing: float,
    rng: np.random.Generator,
    noise: float = 0.0015,
    dropout: float = 0.03,
    nan_ratio: float = 0.01,
) -> np.ndarray:
    """Uniform random points, one per ``spacing``^2 on average (no grid), normal noise,
    ``dropout`` of them missing and ``nan_ratio`` of the rows NaN (kept, as a driver
    publishes them); stripes of the surface are left unmeasured."""
    u0, v0, u1, v1 = surface.shape.bounds()
    n = int(round((u1 - u0) * (v1 - v0) / spacing**2))
    uv = np.c_[rng.uniform(u0, u1, n), rng.uniform(v0, v1, n)]
    uv = uv[surface.shape.contains(uv) & ~surface.in_stripe(uv)]
    uv = uv[rng.random(len(uv)) >= dropout]
    off = rng.normal(0.0, noise, len(uv))
    pts = surface.origin + uv[:, :1] * surface.u_axis + uv[:, 1:] * surface.v_axis + off[:, None] * surface.normal
    pts[rng.random(len(pts)) < nan_ratio] = np.nan
    return pts


def box_surfaces(on: Surface, center_uv, size_uv, height: float, yaw: float = 0.0) -> list[Surface]:
    """Clutter: a box of ``size_uv`` footprint and ``height`` lying on surface ``on`` (its
    top and four sides, facing out), in ``on``'s frame."""
    c, s = math.cos(yaw), math.sin(yaw)
    ax_u = c * on.u_axis + s * on.v_axis
    ax_v = -s * on.u_axis + c * on.v_axis
    n = on.normal
    cu, cv = center_uv
    base = on.origin + cu * on.u_axis + cv * on.v_axis
    lu, lv = size_uv
    top = Surface(Shape([(-lu / 2, -lv / 2, lu / 2, lv / 2)]), base + height * n, ax_u, ax_v)
    out = [top]
    for axis, other, half, half_o in ((ax_u, ax_v, lu / 2, lv / 2), (ax_v, ax_u, lv / 2, lu / 2)):
        for sign in (1.0, -1.0):
            face_o = base + sign * half * axis
            # side: spans `other` and the normal; its normal is +-axis
            u_ax, v_ax = (other, n) if sign > 0 else (-other, n)
            if np.dot(np.cross(u_ax, v_ax), sign * axis) < 0:
                u_ax = -u_ax
            out.append(Surface(Shape([(-half_o, 0.0, half_o, height)]), face_o, u_ax, v_ax))
    return out


def base_surface(shape: Shape, height: float = 0.0) -> Surface:
    """A horizontal surface in base_link at ``height`` (u = x forward, v = y left)."""
    return Surface(shape, np.array([0.0, 0.0, height]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))


@dataclass
class SteelScene:
    """A rendered-or-sampled scene of steel as a depth camera sees it, with the truth.

    ``surfaces``: what the camera sees (plates and clutter, base_link); ``plates``: the
    steel a foot may stand on, each with its clutter footprints cut out (``steel``); the
    first plate is the one the robot stands on (z = 0)."""

    kind: str
    surfaces: list[Surface]
    plates: list[Surface]
    steel: list[Shape]


def _stripes(rng: np.random.Generator, n: int, widths=(0.006, 0.015)):
    # through the camera's view of the ground (0.15-0.8 m ahead, +-0.4 m), at one angle per
    # plate +-15 deg (a specular streak follows the light and the rolling direction)
    ang = rng.uniform(0, math.pi)
    return [
        (rng.uniform(0.15, 0.8), rng.uniform(-0.4, 0.4), ang + rng.uniform(-0.26, 0.26), rng.uniform(*widths))
        for _ in range(n)
    ]


def steel_scene(kind: str, rng: np.random.Generator, stripes: int = 6, clutter: int = 2) -> SteelScene:
    """One of the switching scenes (base_link, robot on plate 0 at z = 0), on bare steel:
    ``stripes // 2 + 1``..``stripes`` specular dropout stripes (6-15 mm) across each plate
    through the camera's view, roughly parallel, up to ``clutter``
    boxes (2-6 cm, 1-3 cm high) lying on the plates.

    kinds: ``flat`` (the standing plate continues: mobile), ``step_down`` / ``step_up`` (it
    ends 0.12-0.2 m ahead, a plate 4-12 cm lower / 3-8 cm higher follows after a 0-5 cm real
    gap: inchworm), ``holes`` (a lower plate with 1-3 real holes of 3-8 cm radius),
    ``flange`` (a lower flange 8-22 cm wide: no foot fits anywhere: hold).
    """
    u = rng.uniform
    if kind == "flat":
        rects = [(Shape([(-0.5, -2, 3, 2)]), 0.0)]
    else:
        e = u(0.12, 0.2)
        g = u(0.0, 0.05)
        if kind == "step_down":
            rects = [(Shape([(-0.5, -2, e, 2)]), 0.0), (Shape([(e + g, -2, 3, 2)]), -u(0.04, 0.12))]
        elif kind == "step_up":
            rects = [(Shape([(-0.5, -2, e, 2)]), 0.0), (Shape([(e + g, -2, 3, 2)]), u(0.03, 0.08))]
        elif kind == "holes":
            holes = [(u(e + 0.1, 0.9), u(-0.4, 0.4), u(0.03, 0.08)) for _ in range(int(rng.integers(1, 4)))]
            rects = [(Shape([(-0.5, -2, e, 2)]), 0.0), (Shape([(e + g, -2, 3, 2)], circles=holes), -u(0.04, 0.12))]
        elif kind == "flange":
            w = u(0.08, 0.22)
            y0 = u(-0.3, 0.3 - w)
            rects = [(Shape([(-0.5, -2, 0.15, 2)]), 0.0), (Shape([(0.15 + g, y0, 3, y0 + w)]), -u(0.04, 0.12))]
        else:
            raise ValueError(f"unknown scene kind {kind!r}")
    plates, steel, surfaces = [], [], []
    for shape, z in rects:
        plate = base_surface(shape, z)
        plate.stripes = _stripes(rng, int(rng.integers(stripes // 2 + 1, stripes + 1))) if stripes else []
        cut = []
        for _ in range(int(rng.integers(0, clutter + 1))):
            # clutter in the camera's view (0.2-1.0 m ahead), on this plate
            cu, cv = u(0.2, 1.0), u(-0.35, 0.35)
            lu, lv = u(0.02, 0.06), u(0.02, 0.06)
            if not shape.contains(np.array([[cu, cv]]))[0]:
                continue
            surfaces.extend(box_surfaces(plate, (cu, cv), (lu, lv), u(0.01, 0.03)))
            cut.append((cu - lu / 2, cv - lv / 2, cu + lu / 2, cv + lv / 2))
        plates.append(plate)
        steel.append(Shape(shape.rects, shape.circles, shape.cutouts + cut))
        surfaces.append(plate)
    return SteelScene(kind, surfaces, plates, steel)


def visible_truth(
    scene: SteelScene, cam: RigidTransform, lo, hi, width: int = 640, height: int = 480, res: float = 0.002
) -> list[GroundTruth]:
    """Per plate: the steel the camera sees inside the pass-through box ``lo``..``hi``
    (camera frame), from a clean render (no noise, dropouts or stripes; clutter occludes),
    as a :class:`GroundTruth` raster: where a foot could be found at best."""
    f = 570.3 * width / 640
    clean = []
    for s in scene.surfaces:
        clean.append(Surface(s.shape, s.origin, s.u_axis, s.v_axis))
    pts = render_depth(clean, cam, width=width, height=height, fx=f, fy=f, noise=False, dropout=0.0)
    ok = np.isfinite(pts).all(1) & (pts >= lo).all(1) & (pts <= hi).all(1)
    base = cam.points(pts[ok])
    out = []
    for plate, steel in zip(scene.plates, scene.steel):
        uv, off = plate.to_local(base)
        on = (np.abs(off) < 1e-4) & steel.contains(uv)
        uv = uv[on]
        if len(uv) == 0:
            mask = np.zeros((3, 3), dtype=bool)
            out.append(GroundTruth(None, mask=(mask, np.zeros(2), res)))
            continue
        lo_uv = uv.min(0) - 0.05
        idx = np.rint((uv - lo_uv) / res).astype(int)
        shp = idx.max(0) + int(0.05 / res) + 1
        mask = np.zeros((shp[1], shp[0]), dtype=bool)
        mask[idx[:, 1], idx[:, 0]] = True
        # pixels are 1-4 mm apart on the plate: close that spacing, then keep the steel only
        mask = ndimage.binary_closing(mask, structure=np.ones((3, 3), bool), iterations=2)
        vv, uu = np.mgrid[0 : shp[1], 0 : shp[0]]
        cells = lo_uv + np.c_[uu.ravel(), vv.ravel()] * res
        mask &= steel.contains(cells).reshape(mask.shape)
        out.append(GroundTruth(None, mask=(mask, lo_uv, res)))
    return out
