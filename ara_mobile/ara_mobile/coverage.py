"""Coverage paths for the mobile transformation (paper Sec. III-C, Fig. 9), one module for all.

Two planners, both in the ``odom`` plane:

- :func:`surface_lanes` / :class:`SurfaceRegion`: what the switching controller drives. Lanes
  along the start heading, ``lane_spacing`` apart to the left, inside a *region* where base_link
  may go: a prior box (the lanes' rectangle: how far the steel may reach) cut by every edge of
  the standing surface that perception measured (:meth:`SurfaceRegion.cut_ahead`, shapely
  polygons). A lane that would leave the region is shortened to its boundary, never driven past
  it; :func:`bound_path` shortens a path already sent. The first lane runs until the next surface
  is assessed (the robot stops there) or the measured edge.
- :func:`boustrophedon`: lawn-mower coverage of a whole surface polygon (the steel plate once its
  outline is known) so that a camera with a given swath width sees all of it while the robot
  centre keeps an edge margin from the border (concave plates: cells + A* transits).

:func:`remaining_path` is the "rest of the path" after a stop.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

from ara_mobile.paths import Path, PathError


class CoverageError(PathError):
    """No coverage path fits (degenerate polygon, too small for the margin) or bad input."""


# --------------------------------------------------------------------------- surface lanes


@dataclass(frozen=True)
class LaneSpec:
    """Lanes ahead of and to the left of the start pose."""

    length: float = 3.0  # [m] along the start heading: the prior extent of the steel ahead
    width: float = 0.0  # [m] to the left; 0 = a single lane
    lane_spacing: float = 0.25  # [m]
    step: float = 0.05  # [m] between path points

    def validate(self) -> "LaneSpec":
        for name, lo in (("length", 1e-3), ("width", 0.0), ("lane_spacing", 1e-3), ("step", 1e-3)):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v < lo or v > 1000.0:
                raise CoverageError(f"{name} must be in [{lo}, 1000] m, got {v!r}")
        if self.step > self.length:
            raise CoverageError(f"step ({self.step} m) must not exceed length ({self.length} m)")
        return self


def _finite_pose(**kw) -> None:
    for name, v in kw.items():
        if not isinstance(v, (int, float)) or not math.isfinite(v):
            raise CoverageError(f"{name} must be finite, got {v!r}")


class SurfaceRegion:
    """Where base_link may go on the standing surface (odom frame), as a shapely polygon.

    Starts as the lanes' rectangle from the start pose (``behind`` m behind it, ``slack`` m wider
    on every side so the lanes lie inside) and only ever shrinks: each :meth:`cut_ahead` removes
    the half-plane beyond a measured edge.
    """

    def __init__(
        self, spec: LaneSpec, x0: float, y0: float, yaw0: float, behind: float = 0.5, slack: float = 0.01
    ) -> None:
        spec.validate()
        _finite_pose(x0=x0, y0=y0, yaw0=yaw0)
        local = [
            (-behind, -slack),
            (spec.length + slack, -slack),
            (spec.length + slack, spec.width + slack),
            (-behind, spec.width + slack),
        ]
        self.polygon: Polygon = Polygon(_to_odom(np.asarray(local, float), x0, y0, yaw0))
        self.cuts = 0

    def cut_ahead(self, x: float, y: float, yaw: float, distance: float) -> bool:
        """Remove what lies more than ``distance`` [m] ahead of (x, y) along ``yaw``.

        Returns True when the region changed (a path bounded by it may have to be shortened).
        """
        _finite_pose(x=x, y=y, yaw=yaw, distance=distance)
        big = 1e3
        beyond = _to_odom(
            np.array([[distance, -big], [distance + big, -big], [distance + big, big], [distance, big]]), x, y, yaw
        )
        new = self.polygon.difference(Polygon(beyond))
        if new.is_empty:
            new = Polygon()
        elif new.geom_type != "Polygon":
            # keep the piece the robot stands in (a cut can only leave pieces behind the line)
            pieces = list(getattr(new, "geoms", [new]))
            here = Point(x, y)
            pieces = [g for g in pieces if g.geom_type == "Polygon"]
            new = min(pieces, key=lambda g: g.distance(here)) if pieces else Polygon()
        changed = not new.equals(self.polygon)
        self.polygon = new
        self.cuts += int(changed)
        return changed

    def contains(self, x: float, y: float, tol: float = 1e-6) -> bool:
        return bool(self.polygon.buffer(tol).covers(Point(x, y))) if not self.polygon.is_empty else False


def _to_odom(local: np.ndarray, x0: float, y0: float, yaw0: float) -> np.ndarray:
    c, s = math.cos(yaw0), math.sin(yaw0)
    return local @ np.array([[c, s], [-s, c]]) + np.array([x0, y0])


def _segment(a: np.ndarray, b: np.ndarray, step: float) -> np.ndarray:
    n = max(1, int(math.ceil(np.linalg.norm(b - a) / step)))
    t = np.linspace(0.0, 1.0, n + 1)[1:, None]
    return a + t * (b - a)


def _with_yaw(xy: np.ndarray, yaw0: float) -> np.ndarray:
    if len(xy) < 2:
        return np.column_stack([xy, np.full(len(xy), yaw0)])
    d = np.diff(xy, axis=0)
    yaw = np.arctan2(d[:, 1], d[:, 0])
    return np.column_stack([xy, np.concatenate([yaw[:1], yaw])])


def _clipped_lane(region: Polygon, a: np.ndarray, b: np.ndarray, tol: float = 1e-6) -> np.ndarray | None:
    """The part of segment a -> b inside ``region`` that starts at a: (2, 2), or None if a is outside."""
    if region.is_empty or not region.buffer(tol).covers(Point(*a)):
        return None
    # the exact region (not the buffered one): the far end never lies outside it
    inter = region.intersection(LineString([a, b]))
    best = None
    for g in getattr(inter, "geoms", [inter]):
        if g.geom_type != "LineString" or g.length < tol:
            continue
        c = np.asarray(g.coords, float)
        if min(np.linalg.norm(c[0] - a), np.linalg.norm(c[-1] - a)) <= 10 * tol:
            far = c[-1] if np.linalg.norm(c[0] - a) <= 2 * tol else c[0]
            best = np.array([a, far])
    return best


def surface_lanes(region: SurfaceRegion, spec: LaneSpec, x0: float, y0: float, yaw0: float) -> np.ndarray:
    """Boustrophedon lanes from the start pose, each shortened to ``region`` (N x 3: x, y, yaw).

    The first point is the start position. Lane i runs at ``i * lane_spacing`` to the left of the
    start line; lanes alternate direction. The path stops at the first lane (or lane change) that
    would leave the region: a lane that would leave the measured surface is shortened, not driven.
    """
    spec.validate()
    _finite_pose(x0=x0, y0=y0, yaw0=yaw0)
    poly = region.polygon
    lanes = int(math.floor(spec.width / spec.lane_spacing + 1e-9)) + 1
    start = np.array([x0, y0], float)
    pts = [start[None]]
    cur = start
    for i in range(lanes):
        off = i * spec.lane_spacing
        ends = _to_odom(np.array([[0.0, off], [spec.length, off]]), x0, y0, yaw0)
        a, b = (ends[0], ends[1]) if i % 2 == 0 else (ends[1], ends[0])
        if i > 0:
            # a returning lane starts where the lane's far end is inside the region
            a = _first_inside(poly, a, b)
            if a is None:
                break
            link = _clipped_lane(poly, cur, a)
            if link is None or np.linalg.norm(link[1] - a) > 1e-4:
                break  # the lane change would leave the region
            pts.append(_segment(cur, a, spec.step))
        lane = _clipped_lane(poly, a, b)
        if lane is None or np.linalg.norm(lane[1] - lane[0]) < spec.step:
            break
        pts.append(_segment(lane[0], lane[1], spec.step))
        cur = lane[1]
        if np.linalg.norm(lane[1] - b) > 1e-4:
            break  # shortened: the surface ends before the lane does; do not turn into the unknown
    return _with_yaw(np.vstack(pts), yaw0)


def _first_inside(poly: Polygon, a: np.ndarray, b: np.ndarray, tol: float = 1e-6) -> np.ndarray | None:
    """The first point from a towards b inside ``poly`` (a itself when inside), or None."""
    if poly.is_empty:
        return None
    if poly.buffer(tol).covers(Point(*a)):
        return a
    inter = poly.buffer(tol).intersection(LineString([a, b]))
    if inter.is_empty:
        return None
    c = np.asarray(shapely.get_coordinates(inter), float)
    return c[np.argmin(np.linalg.norm(c - a, axis=1))]


def bound_path(path: np.ndarray, region: SurfaceRegion) -> np.ndarray:
    """The prefix of ``path`` (N x 2+) that stays in ``region``, ending on its boundary.

    Empty (0 rows) when the first point is already outside.
    """
    path = np.asarray(path, float)
    if path.ndim != 2 or path.shape[1] < 2:
        raise CoverageError(f"path must be an N x 2+ array, got shape {path.shape}")
    poly = region.polygon
    out = []
    for k in range(len(path)):
        if not region.contains(path[k, 0], path[k, 1]):
            if k > 0:
                seg = _clipped_lane(poly, path[k - 1, :2], path[k, :2])
                if seg is not None and np.linalg.norm(seg[1] - seg[0]) > 1e-6:
                    last = path[k].copy()
                    last[:2] = seg[1]
                    out.append(last)
            break
        out.append(path[k])
    return np.asarray(out, float).reshape(-1, path.shape[1])


def remaining_path(
    path: np.ndarray, x: float, y: float, start_index: int = 0, window: int = 200
) -> tuple[int, np.ndarray]:
    """The rest of ``path`` from the point nearest (x, y) at or after ``start_index``.

    The search only looks ``window`` points ahead, so a path that passes near itself (adjacent
    lanes) never jumps a lane; the index is monotonic across calls. Returns (index, path[index:]).
    """
    if path.ndim != 2 or path.shape[0] == 0 or path.shape[1] < 2:
        raise CoverageError(f"path must be a non-empty N x 2+ array, got shape {path.shape}")
    if not (math.isfinite(x) and math.isfinite(y)):
        raise CoverageError(f"position must be finite, got ({x!r}, {y!r})")
    start = min(max(0, int(start_index)), path.shape[0] - 1)
    seg = path[start : start + window, :2]
    i = start + int(np.argmin(np.hypot(seg[:, 0] - x, seg[:, 1] - y)))
    return i, path[i:]


# --------------------------------------------------------------------------- whole-surface boustrophedon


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


def boustrophedon(polygon, swath: float, margin: float, sweep_angle: float | None = None, overlap: float = 0.1) -> Path:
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
        extra = sorted(
            {
                float(v) + sgn * inset
                for v in q[:, 1]
                for sgn in (-1.0, 1.0)
                if y0 + 1e-9 < float(v) + sgn * inset < y1 - 1e-9
            }
        )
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
            f"no pass fits: polygon narrower than twice the margin {margin} m (sweep {sweep_angle:.3f} rad)"
        )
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
