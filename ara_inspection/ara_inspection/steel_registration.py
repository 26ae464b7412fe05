"""Which pixels of a camera frame lie on the steel: planes in the registered depth.

The depth registered to the image (an organized xyz cloud in the camera's optical frame, one point
per pixel, NaN where the sensor has no return) is searched for planes by RANSAC (sequential: the
largest plane, then the largest in what is left, ...). A pixel is on the steel when its point lies
within ``tolerance`` of one of those planes and no farther than ``max_depth``: the sky, the void
around a slab, a hole in the steel and anything standing off the surface have no return or lie off
every plane and are masked out. Pixels without a return inside a steel area (random dropouts,
projector shadows a few pixels wide) are given to the surrounding plane by a small closing, so a
rust patch is not cut into pieces by the depth's holes.

Each plane's pixels are then projected exactly: a pixel's ray is intersected with its plane, so
outlines on the surface carry no depth noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np


class RegistrationError(ValueError):
    """A frame that cannot be put on the steel (no depth, wrong size, no plane)."""


@dataclass(frozen=True)
class CameraModel:
    """Pinhole intrinsics [px] of the depth-registered image."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def validate(self) -> CameraModel:
        """Raise :class:`RegistrationError` unless the intrinsics describe a usable camera."""
        if self.width <= 0 or self.height <= 0:
            raise RegistrationError(f"camera size {self.width}x{self.height} is not positive")
        vals = (self.fx, self.fy, self.cx, self.cy)
        if not all(math.isfinite(v) for v in vals) or self.fx <= 0 or self.fy <= 0:
            raise RegistrationError(f"camera intrinsics fx={self.fx} fy={self.fy} cx={self.cx} cy={self.cy} unusable")
        return self

    def rays(self, uv: np.ndarray) -> np.ndarray:
        """Ray directions (N, 3), z = 1, of pixel coordinates (N, 2) (u right, v down)."""
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        return np.stack([(uv[:, 0] - self.cx) / self.fx, (uv[:, 1] - self.cy) / self.fy, np.ones(len(uv))], axis=1)


@dataclass(frozen=True)
class Plane:
    """n . p + d = 0 in the camera frame; unit ``normal`` points towards the camera (d > 0)."""

    normal: np.ndarray
    d: float
    inliers: int

    def in_frame(self, T: np.ndarray) -> tuple[np.ndarray, float]:
        """(normal, d) of the plane in the frame that ``T`` (4x4, camera -> that frame) maps to."""
        n = T[:3, :3] @ self.normal
        return n, float(self.d - n @ T[:3, 3])


@dataclass(frozen=True)
class RegistrationParams:
    """How a frame is put on the steel."""

    tolerance: float = 0.012  # [m] largest distance of a steel point from its plane
    fit_tolerance: float = 0.004  # [m] band that scores a plane hypothesis (about 2 sigma of the depth noise)
    max_depth: float = 1.2  # [m] farther pixels are not inspected (too few pixels per cm)
    min_depth: float = 0.05  # [m]
    min_plane_fraction: float = 0.03  # a plane must hold this fraction of the frame's pixels
    max_planes: int = 4
    ransac_iterations: int = 150
    ransac_samples: int = 4000  # points the hypotheses are scored on
    close_px: int = 5  # [px] dropouts narrower than this inside steel are filled
    core_fraction: float = 0.75  # of a plane's inliers, at least this many within half the tolerance
    min_valid_fraction: float = 0.02  # a frame with fewer depth returns than this is refused
    seed: int = 0

    def validate(self) -> RegistrationParams:
        """Raise :class:`RegistrationError` for values the registration cannot use."""
        checks = [
            ("tolerance", 0.0 < self.tolerance <= 0.2),
            ("fit_tolerance", 0.0 < self.fit_tolerance <= self.tolerance),
            ("max_depth", self.max_depth > self.min_depth),
            ("min_depth", self.min_depth >= 0.0),
            ("min_plane_fraction", 0.0 < self.min_plane_fraction < 1.0),
            ("max_planes", 1 <= self.max_planes <= 16),
            ("ransac_iterations", 1 <= self.ransac_iterations),
            ("ransac_samples", 100 <= self.ransac_samples),
            ("close_px", 0 <= self.close_px <= 51),
            ("min_valid_fraction", 0.0 <= self.min_valid_fraction < 1.0),
            ("core_fraction", 0.0 <= self.core_fraction <= 1.0),
        ]
        for name, ok in checks:
            if not ok:
                raise RegistrationError(f"registration {name} = {getattr(self, name)!r} is out of range")
        return self


@dataclass
class SteelFrame:
    """One frame put on the steel: ``labels`` (H, W) int8 = index into ``planes``, -1 = not steel."""

    labels: np.ndarray
    planes: list[Plane]
    valid_fraction: float

    @property
    def steel(self) -> np.ndarray:
        return self.labels >= 0


def _plane_from(p: np.ndarray) -> tuple[np.ndarray, float] | None:
    c = p.mean(axis=0)
    _, s, vt = np.linalg.svd(p - c, full_matrices=False)
    n = vt[-1]
    if s[0] < 1e-9:
        return None
    d = -float(n @ c)
    if d < 0:  # towards the camera at the origin
        n, d = -n, -d
    return n, d


def fit_planes(points: np.ndarray, params: RegistrationParams, total_pixels: int) -> list[Plane]:
    """Sequential RANSAC planes of ``points`` (N, 3, finite), largest first, each holding at least
    ``min_plane_fraction`` of ``total_pixels`` (estimated from a random sample of the points)."""
    rng = np.random.default_rng(params.seed)
    n_all = len(points)
    if n_all < 3:
        return []
    take = min(params.ransac_samples, n_all)
    sample = points[rng.choice(n_all, take, replace=False)] if take < n_all else points
    scale = n_all / len(sample)
    need = params.min_plane_fraction * total_pixels / scale
    planes: list[Plane] = []
    left = sample
    tol = params.tolerance
    for _ in range(params.max_planes):
        if len(left) < max(need, 3):
            break
        idx = rng.integers(0, len(left), size=(params.ransac_iterations, 3))
        a, b, c = left[idx[:, 0]], left[idx[:, 1]], left[idx[:, 2]]
        nrm = np.cross(b - a, c - a)
        norm = np.linalg.norm(nrm, axis=1)
        ok = norm > 1e-9
        if not ok.any():
            break
        nrm, a = nrm[ok] / norm[ok, None], a[ok]
        d = -np.einsum("ij,ij->i", nrm, a)
        dist = np.abs(left @ nrm.T + d)  # (points, hypotheses)
        # Hypotheses are scored on a tight band (the sensor noise): an oblique plane through two
        # parallel surfaces a few cm apart can hold more points in the wide band than either.
        score = (dist <= params.fit_tolerance).sum(axis=0)
        found = None
        # The best hypotheses in turn: a plane cutting obliquely through two parallel surfaces
        # (a slab and the one below it) can gather as many inliers as a true one, but they fill
        # the whole tolerance band, where a true plane's lie within the sensor noise of it.
        for best in np.argsort(-score)[:6]:
            if score[best] < need * 0.5:
                break
            refit = _plane_from(left[dist[:, best] <= params.fit_tolerance])
            if refit is None:
                continue
            n, dd = refit
            r = np.abs(left @ n + dd)
            inl = r <= tol
            if inl.sum() < need or np.count_nonzero(r <= 0.5 * tol) < params.core_fraction * inl.sum():
                continue
            found = (n, dd, inl)
            break
        if found is None:
            break
        n, dd, inl = found
        planes.append(Plane(normal=n, d=dd, inliers=int(round(inl.sum() * scale))))
        left = left[~inl]
    return planes


def register_frame(
    xyz: np.ndarray, params: RegistrationParams, image_shape: tuple[int, int] | None = None
) -> SteelFrame:
    """Label the pixels of an organized cloud ``xyz`` (H, W, 3, camera optical frame) by the plane
    they lie on (-1 = not on the steel).

    Raises:
        RegistrationError: a cloud of the wrong shape or size for the image, too few depth
            returns, or no plane large enough.
    """
    xyz = np.asarray(xyz)
    if xyz.ndim != 3 or xyz.shape[2] != 3:
        raise RegistrationError(f"the depth must be an organized (H, W, 3) cloud, got shape {xyz.shape}")
    h, w = xyz.shape[:2]
    if image_shape is not None and tuple(image_shape[:2]) != (h, w):
        raise RegistrationError(f"depth {w}x{h} is not registered to the {image_shape[1]}x{image_shape[0]} image")
    z = xyz[..., 2]
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(xyz).all(axis=2) & (z >= params.min_depth) & (z <= params.max_depth)
    frac = float(valid.mean()) if valid.size else 0.0
    if frac < params.min_valid_fraction:
        raise RegistrationError(
            f"only {100 * frac:.1f} % of the pixels have depth within "
            f"[{params.min_depth}, {params.max_depth}] m (need {100 * params.min_valid_fraction:.1f} %)"
        )
    pts = xyz[valid].astype(np.float64)
    planes = fit_planes(pts, params, h * w)
    if not planes:
        raise RegistrationError(f"no plane holding {100 * params.min_plane_fraction:.0f} % of the frame in the depth")
    dist = np.stack([np.abs(pts @ p.normal + p.d) for p in planes], axis=1)
    best = np.argmin(dist, axis=1)
    on = dist[np.arange(len(pts)), best] <= params.tolerance
    labels = np.full((h, w), -1, np.int8)
    lab = np.where(on, best, -1).astype(np.int8)
    labels[valid] = lab
    if params.close_px > 1:
        k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (params.close_px, params.close_px))
        no_return = ~np.isfinite(z)
        for i in range(len(planes)):
            m = (labels == i).astype(np.uint8)
            closed = cv2.morphologyEx(m, cv2.MORPH_CLOSE, k).astype(bool)
            # Only pixels without any return are filled: a return off the plane is real evidence.
            fill = closed & no_return & (labels < 0)
            labels[fill] = i
    return SteelFrame(labels=labels, planes=planes, valid_fraction=frac)


def pixels_on_plane(uv: np.ndarray, plane_n: np.ndarray, plane_d: float, camera: CameraModel) -> np.ndarray:
    """Camera-frame points (N, 3) where the rays of pixels ``uv`` (N, 2) meet the plane n.p + d = 0
    (NaN rows for rays parallel to it or meeting it behind the camera)."""
    r = camera.rays(uv)
    den = r @ plane_n
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -plane_d / den
    t = np.where((np.abs(den) > 1e-9) & (t > 0), t, np.nan)
    return r * t[:, None]
