"""Paths for the mobile transformation: polylines, arcs, the standard test paths and coverage.

A :class:`Path` is a planar polyline in the ``odom`` frame, parametrised by arc length ``s``. The
tracker asks it for points ahead of the robot, projections of the robot onto it (searched in a
window around the previous projection so that closed loops and self-crossing paths such as the
lemniscate are followed in order) and its sharp corners (where the robot must stop and turn).

:func:`boustrophedon` builds the lawn-mower coverage path over a surface polygon (the steel plate
found by perception) so that a camera with a given swath width sees all of it while the robot
centre keeps an edge margin from the plate's border.
"""

from __future__ import annotations

import bisect
import heapq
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
            k = far[j:j + 128]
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


# --------------------------------------------------------------------------- coverage
class CoverageError(PathError):
    """No coverage path fits in the polygon (too small for the margin, degenerate polygon)."""


def _polygon(poly) -> np.ndarray:
    p = np.asarray(poly, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3:
        raise CoverageError(f"polygon must be an (N >= 3, 2) array, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise CoverageError("polygon has non-finite vertices")
    if np.linalg.norm(p[0] - p[-1]) < 1e-12:
        p = p[:-1]
    area = 0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))
    if abs(area) < 1e-9:
        raise CoverageError("polygon has zero area")
    return p if area > 0 else p[::-1].copy()


def _inside(poly: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon for an (M, 2) array."""
    x, y = q[:, 0][:, None], q[:, 1][:, None]
    a = poly
    b = np.roll(poly, -1, axis=0)
    cond = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return (np.sum(cond & (x < xint), axis=1) % 2) == 1


def _boundary_distance(poly: np.ndarray, q: np.ndarray) -> np.ndarray:
    a = poly
    d = np.roll(poly, -1, axis=0) - a
    ln2 = np.maximum(np.sum(d * d, axis=1), 1e-18)
    r = q[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("mnk,nk->mn", r, d) / ln2, 0.0, 1.0)
    p = a[None] + t[:, :, None] * d[None]
    return np.sqrt(np.min(np.sum((q[:, None, :] - p) ** 2, axis=2), axis=1))


def _line_intervals(poly: np.ndarray, y: float, margin: float) -> list[tuple[float, float]]:
    """x-intervals of the horizontal line y inside the polygon and >= margin from its border.

    Inside intervals come from the edge crossings; the points closer than the margin to an edge
    are a capsule around it, which is convex, so each capsule cuts one interval out of the line.
    """
    a = poly
    b = np.roll(poly, -1, axis=0)
    xs = []
    for (x0, y0), (x1, y1) in zip(a, b):
        if (y0 > y) != (y1 > y):
            xs.append(x0 + (y - y0) * (x1 - x0) / (y1 - y0))
    xs.sort()
    inside = [(xs[i], xs[i + 1]) for i in range(0, len(xs) - 1, 2)]
    cuts = []
    for (x0, y0), (x1, y1) in zip(a, b):
        lo, hi = math.inf, -math.inf
        for cx, cy in ((x0, y0), (x1, y1)):  # the two end discs
            h = margin * margin - (y - cy) ** 2
            if h > 0:
                w = math.sqrt(h)
                lo, hi = min(lo, cx - w), max(hi, cx + w)
        dx, dy = x1 - x0, y1 - y0
        ln = math.hypot(dx, dy)
        nx, ny = -dy / ln, dx / ln
        # band |n . (p - a)| < margin, 0 < u . (p - a) < ln, intersected with the line
        ts = []
        for sgn in (-1.0, 1.0):
            for uu in (0.0, ln):
                # corners of the band rectangle
                px = x0 + dx / ln * uu + sgn * margin * nx
                py = y0 + dy / ln * uu + sgn * margin * ny
                ts.append((px, py))
        rect = [ts[0], ts[1], ts[3], ts[2]]
        for i in range(4):
            (ax_, ay_), (bx_, by_) = rect[i], rect[(i + 1) % 4]
            if (ay_ > y) != (by_ > y):
                xx = ax_ + (y - ay_) * (bx_ - ax_) / (by_ - ay_)
                lo, hi = min(lo, xx), max(hi, xx)
        if lo < hi:
            cuts.append((lo, hi))
    out = []
    for lo, hi in inside:
        segs = [(lo, hi)]
        for c0, c1 in cuts:
            nxt = []
            for s0, s1 in segs:
                if c1 <= s0 or c0 >= s1:
                    nxt.append((s0, s1))
                    continue
                if c0 > s0:
                    nxt.append((s0, c0))
                if c1 < s1:
                    nxt.append((c1, s1))
            segs = nxt
        out.extend(s for s in segs if s[1] - s[0] > 1e-6)
    out.sort()
    return out


@dataclass
class _Cell:
    rows: list  # [(y, x0, x1)]


def _segment_allowed(poly, margin, p, q, step) -> bool:
    # samples close enough that the clearance cannot dip measurably between two of them
    if margin > 0.0:
        step = min(step, 0.1 * margin)
    n = max(2, int(math.ceil(np.linalg.norm(q - p) / step)) + 1)
    pts = p[None] + np.linspace(0.0, 1.0, n)[:, None] * (q - p)[None]
    return bool(np.all(_inside(poly, pts)) and np.all(_boundary_distance(poly, pts) >= margin - 1e-6))


def _transit(poly, margin, p, q, res) -> list[np.ndarray]:
    """A collision-free link from p to q inside the margin-shrunk polygon (straight or grid A*)."""
    if _segment_allowed(poly, margin, p, q, res / 2.0):
        return [q]
    lo = poly.min(axis=0)
    hi = poly.max(axis=0)
    nx = int(math.ceil((hi[0] - lo[0]) / res)) + 1
    ny = int(math.ceil((hi[1] - lo[1]) / res)) + 1
    gx, gy = np.meshgrid(lo[0] + res * np.arange(nx), lo[1] + res * np.arange(ny), indexing="ij")
    g = np.column_stack((gx.ravel(), gy.ravel()))
    free = (_inside(poly, g) & (_boundary_distance(poly, g) >= margin - 1e-6)).reshape(nx, ny)

    def cell(pt):
        i, j = np.clip(np.round((pt - lo) / res).astype(int), 0, [nx - 1, ny - 1])
        return int(i), int(j)

    start, goal = cell(p), cell(q)
    free[start] = free[goal] = True
    openq = [(0.0, start)]
    came = {start: None}
    cost = {start: 0.0}
    while openq:
        _, cur = heapq.heappop(openq)
        if cur == goal:
            break
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                if di == dj == 0:
                    continue
                nb = (cur[0] + di, cur[1] + dj)
                if not (0 <= nb[0] < nx and 0 <= nb[1] < ny) or not free[nb]:
                    continue
                c = cost[cur] + math.hypot(di, dj)
                if c < cost.get(nb, math.inf):
                    cost[nb] = c
                    came[nb] = cur
                    heapq.heappush(openq, (c + math.hypot(goal[0] - nb[0], goal[1] - nb[1]), nb))
    if goal not in came:
        raise CoverageError("coverage cells are not connected inside the margin")
    chain = []
    node = goal
    while node is not None:
        chain.append(lo + res * np.array(node, dtype=float))
        node = came[node]
    chain.reverse()
    chain[0], chain[-1] = p, q
    # shortcut the grid staircase where the straight link is allowed
    out = [chain[0]]
    i = 0
    while i < len(chain) - 1:
        j = len(chain) - 1
        while j > i + 1 and not _segment_allowed(poly, margin, chain[i], chain[j], res / 2.0):
            j -= 1
        out.append(chain[j])
        i = j
    return out[1:]


def boustrophedon(polygon, swath: float, margin: float, sweep_angle: float | None = None,
                  overlap: float = 0.1) -> Path:
    """Lawn-mower coverage path over a surface polygon.

    Args:
        polygon: (N, 2) vertices [m] of the surface (any orientation; concave allowed).
        swath: width [m] the inspection camera sees across the driving direction.
        margin: the robot centre keeps at least this distance [m] from the polygon border.
        sweep_angle: driving direction of the passes [rad]; default: along the longest edge
            (fewest turns on the usual long, narrow steel members).
        overlap: fraction of the swath shared by neighbouring passes (pose error tolerance).

    Passes are spaced at most ``swath * (1 - overlap)``; the outer passes lie ``max(margin,
    swath / 2)`` inside the extreme vertices, so with ``margin <= swath / 2`` the camera footprint
    reaches the border. Concave polygons are split into boustrophedon cells (a cell ends where a
    pass splits or merges); cells are linked by straight transits, or a grid A* route when the
    straight link would leave the margin-shrunk polygon. Raises :class:`CoverageError` when no
    pass fits.
    """
    if not (swath > 0.0 and math.isfinite(swath)):
        raise CoverageError(f"swath must be finite and > 0, got {swath}")
    if not (margin >= 0.0 and math.isfinite(margin)):
        raise CoverageError(f"margin must be finite and >= 0, got {margin}")
    if not 0.0 <= overlap < 0.9:
        raise CoverageError(f"overlap must be in [0, 0.9), got {overlap}")
    poly = _polygon(polygon)
    if sweep_angle is None:
        e = np.roll(poly, -1, axis=0) - poly
        k = int(np.argmax(np.hypot(e[:, 0], e[:, 1])))
        sweep_angle = math.atan2(e[k, 1], e[k, 0])
    c, s = math.cos(sweep_angle), math.sin(sweep_angle)
    rot = np.array([[c, s], [-s, c]])  # world -> sweep frame
    q = poly @ rot.T
    ymin, ymax = float(q[:, 1].min()), float(q[:, 1].max())
    inset = max(margin, swath / 2.0)
    y0, y1 = ymin + inset, ymax - inset
    spacing = swath * (1.0 - overlap)
    if y1 < y0:
        ys = [0.5 * (ymin + ymax)]
    else:
        n = int(math.ceil((y1 - y0) / spacing - 1e-9)) + 1
        ys = list(np.linspace(y0, y1, n)) if n > 1 else [y0]
        # passes hugging each vertex level (an inner edge of a concave plate): evenly spaced
        # passes alone would fall inside the margin band there and leave a strip unseen; a
        # regular pass within 10 % of the spacing of one of these is dropped (gaps stay < swath)
        extra = sorted({float(v) + sgn * inset for v in q[:, 1] for sgn in (-1.0, 1.0)
                        if y0 + 1e-9 < float(v) + sgn * inset < y1 - 1e-9})
        if extra:
            ex = np.array(extra)
            ys = sorted([y for y in ys if np.min(np.abs(ex - y)) > 0.1 * spacing] + extra)
    # build cells: an interval continues a cell only when the overlap relation is one-to-one
    cells: list[_Cell] = []
    open_cells: list[_Cell] = []
    for y in ys:
        ivs = _line_intervals(q, y, margin)
        nxt = []
        links = {}
        for k, (a0, a1) in enumerate(ivs):
            links[k] = [c_ for c_ in open_cells if min(a1, c_.rows[-1][2]) > max(a0, c_.rows[-1][1])]
        counts = {}
        for k in links:
            for c_ in links[k]:
                counts[id(c_)] = counts.get(id(c_), 0) + 1
        for k, (a0, a1) in enumerate(ivs):
            if len(links[k]) == 1 and counts[id(links[k][0])] == 1:
                cell = links[k][0]
            else:
                cell = _Cell(rows=[])
                cells.append(cell)
            cell.rows.append((float(y), a0, a1))
            nxt.append(cell)
        open_cells = nxt
    if not cells:
        raise CoverageError(
            f"no pass fits: polygon narrower than twice the margin {margin} m (sweep {sweep_angle:.3f} rad)")
    res = max(min(swath / 4.0, 0.02), 1e-3)

    def cell_points(cell: _Cell, from_top: bool, start_right: bool) -> list[np.ndarray]:
        rows = cell.rows[::-1] if from_top else cell.rows
        pts: list[np.ndarray] = []
        right = start_right
        for y, a0, a1 in rows:
            seq = [(a1, y), (a0, y)] if right else [(a0, y), (a1, y)]
            if pts:
                prev = pts[-1]
                nxt0 = np.array(seq[0])
                if not _segment_allowed(q, margin, prev, nxt0, res / 2.0):
                    # step across at the x both passes share, reversing along the passes
                    xs = min(prev[0], nxt0[0]) if right else max(prev[0], nxt0[0])
                    pts.append(np.array([xs, prev[1]]))
                    pts.append(np.array([xs, y]))
            pts.extend(np.array(p) for p in seq)
            right = not right
        return pts

    route: list[np.ndarray] = []
    todo = list(cells)
    first = todo.pop(0)
    route.extend(cell_points(first, from_top=False, start_right=False))
    while todo:
        cur = route[-1]
        best = None
        for cell in todo:
            for from_top in (False, True):
                row = cell.rows[-1] if from_top else cell.rows[0]
                for start_right in (False, True):
                    p = np.array([row[2] if start_right else row[1], row[0]])
                    d = float(np.linalg.norm(p - cur))
                    if best is None or d < best[0]:
                        best = (d, cell, from_top, start_right)
        _, cell, from_top, start_right = best
        todo.remove(cell)
        pts = cell_points(cell, from_top, start_right)
        route.extend(_transit(q, margin, cur, pts[0], res))
        route.extend(pts[1:])
    pts = np.array(route) @ rot  # back to the world frame
    return Path(pts)
