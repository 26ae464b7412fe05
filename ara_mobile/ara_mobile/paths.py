"""Paths for the mobile transformation: polylines, arcs and the standard test paths.

A :class:`Path` is a planar polyline in the ``odom`` frame, parametrised by arc length ``s``. The
tracker asks it for points ahead of the robot, projections of the robot onto it (searched in a
window around the previous projection so that closed loops and self-crossing paths such as the
lemniscate are followed in order) and its sharp corners (where the robot must stop and turn).

Coverage paths over a surface are in :mod:`ara_mobile.coverage`.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from pathlib import Path as FsPath

import numpy as np


class PathError(ValueError):
    """A path (or the data it was built from) is unusable: too few points, NaN, bad file."""


def wrap_angle(a: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Projection:
    """The closest point of a path to a query point.

    ``cross_track`` is signed: positive when the query point lies left of the path direction.
    """

    s: float
    x: float
    y: float
    heading: float
    cross_track: float
    segment: int


class Path:
    """A planar polyline parametrised by arc length.

    Consecutive duplicate points are dropped; fewer than two distinct points, or any non-finite
    coordinate, raises :class:`PathError`.
    """

    def __init__(self, points) -> None:
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise PathError(f"path points must be an (N, 2) array, got shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            bad = int(np.flatnonzero(~np.all(np.isfinite(pts), axis=1))[0])
            raise PathError(f"path point {bad} is not finite: {pts[bad].tolist()}")
        if len(pts) >= 2:
            keep = np.ones(len(pts), dtype=bool)
            keep[1:] = np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9
            pts = pts[keep]
        if len(pts) < 2:
            raise PathError("a path needs at least two distinct points")
        self.points = pts
        self._a = pts[:-1]
        self._d = np.diff(pts, axis=0)
        self._len = np.linalg.norm(self._d, axis=1)
        self._u = self._d / self._len[:, None]
        self._heading = np.arctan2(self._d[:, 1], self._d[:, 0])
        self.cum_s = np.concatenate(([0.0], np.cumsum(self._len)))
        self.length = float(self.cum_s[-1])
        # python lists for the scalar hot path (point_at is called every control step)
        self._cum_list = self.cum_s.tolist()
        self._pts_list = pts.tolist()
        self._u_list = self._u.tolist()
        self._heading_list = self._heading.tolist()
        self._nseg = len(self._len)
        self._kd = None  # lazily built sample tree for distance()
        self._ax = np.ascontiguousarray(self._a[:, 0])
        self._ay = np.ascontiguousarray(self._a[:, 1])
        self._ux = np.ascontiguousarray(self._u[:, 0])
        self._uy = np.ascontiguousarray(self._u[:, 1])

    def __len__(self) -> int:
        return len(self.points)

    @property
    def start(self) -> np.ndarray:
        return self.points[0]

    @property
    def end(self) -> np.ndarray:
        return self.points[-1]

    def segment_at(self, s: float) -> int:
        """Index of the segment holding arc length ``s`` (clamped to the path)."""
        # bisect on a list: a numpy call on one scalar costs more than the search itself
        i = bisect.bisect_right(self._cum_list, s) - 1
        return min(max(i, 0), self._nseg - 1)

    def point_at(self, s: float) -> tuple[float, float]:
        """The point at arc length ``s`` (clamped to [0, length])."""
        s = min(max(s, 0.0), self.length)
        i = self.segment_at(s)
        t = s - self._cum_list[i]
        p = self._pts_list[i]
        u = self._u_list[i]
        return p[0] + t * u[0], p[1] + t * u[1]

    def heading_at(self, s: float) -> float:
        """Direction [rad] of the segment holding arc length ``s``."""
        return self._heading_list[self.segment_at(s)]

    def project(self, xy, s_hint: float | None = None, behind: float = 0.05, ahead: float = 0.5) -> Projection:
        """Closest point of the path to ``xy``.

        With ``s_hint`` only the stretch [s_hint - behind, s_hint + ahead] is searched: the robot
        progresses along the path, so on a closed loop (start = end) or at a self-crossing the
        projection must not jump to another lap.
        """
        x, y = float(xy[0]), float(xy[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            raise PathError(f"cannot project a non-finite point ({x}, {y})")
        if s_hint is None:
            i0, i1 = 0, len(self._len)
        else:
            i0 = self.segment_at(s_hint - behind)
            i1 = self.segment_at(s_hint + ahead) + 1
        # contiguous per-coordinate arrays and in-place ops: this runs every control step
        rx = x - self._ax[i0:i1]
        ry = y - self._ay[i0:i1]
        ux = self._ux[i0:i1]
        uy = self._uy[i0:i1]
        t = rx * ux
        t += ry * uy
        np.maximum(t, 0.0, out=t)
        np.minimum(t, self._len[i0:i1], out=t)
        ex = rx - t * ux
        ey = ry - t * uy
        d2 = ex * ex
        d2 += ey * ey
        k = int(d2.argmin())
        i = i0 + k
        tk = float(t[k])
        ux_, uy_ = self._u_list[i]
        exk, eyk = float(ex[k]), float(ey[k])
        side = ux_ * eyk - uy_ * exk
        dist = math.sqrt(exk * exk + eyk * eyk)
        a = self._pts_list[i]
        return Projection(
            s=self._cum_list[i] + tk,
            x=a[0] + tk * ux_,
            y=a[1] + tk * uy_,
            heading=self._heading_list[i],
            cross_track=dist if side >= 0.0 else -dist,
            segment=i,
        )

    def distance(self, xy) -> np.ndarray | float:
        """Unsigned distance of one point (or an (M, 2) array of points) to the whole path.

        Exact, and fast for long trajectories: a KD-tree over samples every ``h`` along the path
        gives an upper bound u; the nearest path point lies within h / 2 of a sample of its own
        segment, so only segments with a sample within u + h / 2 need the exact test.
        """
        from scipy.spatial import cKDTree

        q = np.asarray(xy, dtype=float)
        single = q.ndim == 1
        q = np.atleast_2d(q)
        if self._kd is None:
            h = max(self.length / 20000.0, 0.01)
            pts, ids = [], []
            for i in range(self._nseg):
                n = int(math.ceil(self._len[i] / h)) + 1
                f = np.linspace(0.0, 1.0, n)
                pts.append(self._a[i] + f[:, None] * self._d[i])
                ids.append(np.full(n, i))
            self._kd = (cKDTree(np.vstack(pts)), np.concatenate(ids), h)
        tree, ids, h = self._kd
        u, _ = tree.query(q)
        out = np.full(len(q), np.inf)
        close = np.flatnonzero(u < 10.0 * h)  # trajectories: nearly all; a handful of candidates each
        if len(close):
            near = tree.query_ball_point(q[close], u[close] + 0.5 * h + 1e-12)
            rows = np.concatenate([np.full(len(n), k) for k, n in zip(close, near)])
            segs = ids[np.concatenate([np.asarray(n, dtype=int) for n in near])]
            pair = np.unique(rows * self._nseg + segs)
            rows, segs = pair // self._nseg, pair % self._nseg
            out_close = self._seg_distance(q[rows], segs)
            np.minimum.at(out, rows, out_close)
        far = np.flatnonzero(u >= 10.0 * h)
        for j in range(0, len(far), 128):  # brute force, chunked, per coordinate
            k = far[j : j + 128]
            rx = q[k, 0][:, None] - self._ax[None, :]
            ry = q[k, 1][:, None] - self._ay[None, :]
            t = np.clip(rx * self._ux + ry * self._uy, 0.0, self._len)
            ex, ey = rx - t * self._ux, ry - t * self._uy
            out[k] = np.sqrt(np.min(ex * ex + ey * ey, axis=1))
        return float(out[0]) if single else out

    def _seg_distance(self, q: np.ndarray, segs: np.ndarray) -> np.ndarray:
        r = q - self._a[segs]
        t = np.clip(np.sum(r * self._u[segs], axis=1), 0.0, self._len[segs])
        e = r - t[:, None] * self._u[segs]
        return np.sqrt(np.sum(e * e, axis=1))

    def corners(self, min_turn: float) -> list[float]:
        """Arc lengths of the vertices where the direction turns by more than ``min_turn`` [rad]."""
        if len(self._heading) < 2:
            return []
        turn = np.abs(np.vectorize(wrap_angle)(np.diff(self._heading)))
        return [float(self.cum_s[i + 1]) for i in np.flatnonzero(turn > min_turn)]

    def resampled(self, step: float) -> Path:
        """The same path with points every ``step`` metres (vertices kept)."""
        if not step > 0.0:
            raise PathError(f"resampling step must be > 0, got {step}")
        out = [self.points[0]]
        for i in range(len(self._len)):
            n = max(1, int(math.ceil(self._len[i] / step)))
            for k in range(1, n + 1):
                out.append(self.points[i] + self._d[i] * (k / n))
        return Path(np.array(out))


def polyline(points) -> Path:
    """A path through the given (x, y) points [m]."""
    return Path(points)


def arc_points(center, radius: float, start_angle: float, sweep: float, max_step: float = 0.01) -> np.ndarray:
    """Points of a circular arc: centre [m], radius [m], start angle and signed sweep [rad] (CCW > 0)."""
    if not (radius > 0.0 and math.isfinite(radius)):
        raise PathError(f"arc radius must be finite and > 0, got {radius}")
    if not (math.isfinite(sweep) and sweep != 0.0):
        raise PathError(f"arc sweep must be finite and non-zero, got {sweep}")
    n = max(2, int(math.ceil(abs(sweep) * radius / max_step)) + 1)
    a = start_angle + np.linspace(0.0, sweep, n)
    return np.column_stack((center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)))


def arc(center, radius: float, start_angle: float, sweep: float, max_step: float = 0.01) -> Path:
    """A circular-arc path (see :func:`arc_points`)."""
    return Path(arc_points(center, radius, start_angle, sweep, max_step))


def join(*pieces) -> Path:
    """Concatenate paths / point arrays into one path (shared end points are merged)."""
    pts = [p.points if isinstance(p, Path) else np.asarray(p, dtype=float) for p in pieces]
    if not pts:
        raise PathError("nothing to join")
    return Path(np.vstack(pts))


# --------------------------------------------------------------------------- standard paths
STANDARD_PATHS = ("line", "square", "circle", "lemniscate")


def standard_path(name: str) -> Path:
    """The benchmark paths, each starting at the origin heading +x.

    - ``line``: 2 m straight.
    - ``square``: 1 m sides, four 90-degree corners (sharp: the robot must stop and turn).
    - ``circle``: R = 0.5 m, one full lap counter-clockwise.
    - ``lemniscate``: Bernoulli, half-width a = 1.5 m (tightest radius a/3 = 0.5 m), one loop.
    """
    if name == "line":
        return Path([[0.0, 0.0], [2.0, 0.0]])
    if name == "square":
        return Path([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    if name == "circle":
        return arc((0.0, 0.5), 0.5, -math.pi / 2.0, 2.0 * math.pi, max_step=0.005)
    if name == "lemniscate":
        a = 1.5
        t = np.linspace(0.5 * math.pi, 2.5 * math.pi, 2401)
        den = 1.0 + np.sin(t) ** 2
        x = a * np.cos(t) / den
        y = a * np.sin(t) * np.cos(t) / den
        # starts at the crossing (origin); rotate so that it heads +x there
        h0 = math.atan2(y[1] - y[0], x[1] - x[0])
        c, s = math.cos(-h0), math.sin(-h0)
        return Path(np.column_stack((c * x - s * y, s * x + c * y)))
    raise PathError(f"unknown standard path {name!r}; choose one of {', '.join(STANDARD_PATHS)}")


def load_xy_csv(path) -> Path:
    """Load a path from a CSV of two columns x,y [m] without header."""
    p = FsPath(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise PathError(f"cannot read path file {p}: {exc}") from exc
    rows = []
    for n, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        cols = [c.strip() for c in line.replace(";", ",").split(",")]
        if len(cols) != 2:
            raise PathError(f"{p}:{n}: expected two columns x,y, got {len(cols)}: {line!r}")
        try:
            xy = (float(cols[0]), float(cols[1]))
        except ValueError as exc:
            raise PathError(f"{p}:{n}: not a number: {line!r}") from exc
        if not all(math.isfinite(v) for v in xy):
            raise PathError(f"{p}:{n}: non-finite coordinate: {line!r}")
        rows.append(xy)
    try:
        return Path(rows)
    except PathError as exc:
        raise PathError(f"{p}: {exc}") from exc
