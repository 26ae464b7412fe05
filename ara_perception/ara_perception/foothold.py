"""Foothold search (``area.method: footprint``): a foot rectangle wholly on measured surface.

The paper's check (Algorithm 2) compares distances to the centroid, which only works for
star-shaped outlines; holes, notches and L/T shapes fool it (the lab measured feet hanging
over gaps).  This search works on what was measured:

1. The plane's inlier points, in plane coordinates, are rasterised into an occupancy grid
   (cell ``cell_size``); empty specks of at most ``fill_cells`` cells (sensor dropouts) are
   filled, real gaps and holes are not.
2. A Euclidean distance transform gives, for every occupied cell, the distance to the nearest
   unmeasured cell.  The clearance of a rectangle (its distance to the edge) is the minimum of
   that field over the rectangle.
3. For every yaw in ``[0, 180)`` deg (a rectangle is symmetric under 180 deg) the field is
   resampled in the rotated frame and a separable minimum filter of the foot's size gives the
   clearance at every position: the best (largest clearance) position per yaw is a candidate.
4. Candidates are verified, best first, by sampling the rectangle densely and measuring the
   exact distance of every sample to the unmeasured cells; only a rectangle whose
   *conservative* clearance (minus the raster's discretisation) is ``>= min_clearance`` is
   returned.  A rectangle over a gap, a hole or past an edge is therefore never returned.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree


class FootholdError(ValueError):
    """Bad input to the foothold search."""


@dataclass
class Raster:
    """Occupancy of a plane in plane coordinates; cell (row, col) centre =
    ``origin + (col, row) * cell``."""

    occupied: np.ndarray  # (H, W) bool
    origin: np.ndarray  # (2,) uv of cell (0, 0) centre
    cell: float
    edt: np.ndarray = field(repr=False, default=None)  # [m] distance to nearest empty centre
    measured: np.ndarray | None = field(repr=False, default=None)  # cells holding points
    bridged: np.ndarray | None = field(repr=False, default=None)  # filled dropouts / gaps
    foreign: np.ndarray | None = field(repr=False, default=None)  # other surfaces' cells
    _tree: cKDTree | None = field(repr=False, default=None)
    _edge: np.ndarray | None = field(repr=False, default=None)

    def edge_points(self) -> np.ndarray:
        """``(k, 2)`` uv centres of the empty cells that touch an occupied one (the measured
        edge)."""
        if self._edge is None:
            ring = ~self.occupied & ndimage.binary_dilation(self.occupied, structure=np.ones((3, 3), bool))
            rc = np.argwhere(ring)
            if rc.size == 0:  # no edge anywhere: one far away keeps the distances finite
                rc = np.array([[-1e6, -1e6]])
            self._edge = self.origin + rc[:, ::-1] * self.cell
        return self._edge

    def empty_tree(self) -> cKDTree:
        """KD-tree of :meth:`edge_points`."""
        if self._tree is None:
            self._tree = cKDTree(self.edge_points())
        return self._tree

    def is_occupied(self, uv: np.ndarray) -> np.ndarray:
        """Whether each uv point falls in an occupied cell (False outside the raster)."""
        cr = np.rint((np.asarray(uv) - self.origin) / self.cell).astype(np.int64)
        h, w = self.occupied.shape
        inside = (cr[:, 0] >= 0) & (cr[:, 0] < w) & (cr[:, 1] >= 0) & (cr[:, 1] < h)
        out = np.zeros(len(cr), dtype=bool)
        out[inside] = self.occupied[cr[inside, 1], cr[inside, 0]]
        return out


@dataclass
class Foothold:
    """Best foot placement, in plane coordinates."""

    center_uv: np.ndarray  # (2,)
    yaw: float  # [rad] foot x axis (length) angle from the plane's u axis
    clearance: float  # [m] conservative distance from the rectangle to the edge
    candidates: list[tuple[np.ndarray, float, float]] = field(default_factory=list)


def rasterize(
    uv: np.ndarray, cell: float, fill_cells: int = 2, max_gap: float = 0.0, foreign_uv: np.ndarray | None = None
) -> Raster:
    """Occupancy raster of plane points (k, 2) with a border of empty cells.

    Sensor dropouts leave empty cells inside the surface; two rules fill them:

    * empty 8-connected specks of at most ``fill_cells`` cells are filled (such a speck is
      at most ~2 cells across, so any point of it is within one cell of measured surface);
    * ``max_gap > 0``: gaps are bridged (:func:`bridge_gaps`): an empty cell on a straight
      run (rows, columns, both diagonals) between two measured cells whose measured points
      are less than ``max_gap`` apart along the run.

    ``foreign_uv``: plane coordinates of points that are NOT on this plane (clutter above it,
    a surface seen through a hole below it): their cells are something else, never bridged.
    """
    uv = np.asarray(uv, dtype=np.float64)
    if uv.ndim != 2 or uv.shape[1] != 2 or uv.shape[0] == 0:
        raise FootholdError(f"need (k, 2) plane coordinates, got shape {uv.shape}")
    if not np.isfinite(uv).all():
        raise FootholdError("plane coordinates contain NaN/inf")
    pad = 2
    u, v = uv[:, 0], uv[:, 1]
    # column-wise: axis-0 reductions of an (N, 2) array are strided and much slower
    lo = np.array([u.min(), v.min()]) - pad * cell
    # all offsets are positive: truncation of x + 0.5 rounds (cheaper than np.rint)
    cu = _cell_index(u, lo[0], cell)
    cv = _cell_index(v, lo[1], cell)
    w, h = int(cu.max()) + pad + 1, int(cv.max()) + pad + 1
    if w * h > 4e7:
        raise FootholdError(f"raster of {h} x {w} cells too large (cell {cell} m)")
    occ = np.zeros((h, w), dtype=bool)
    flat = cv
    flat *= w
    flat += cu
    occ.ravel()[flat] = True
    measured = occ.copy()
    foreign = np.zeros((h, w), dtype=bool)
    if foreign_uv is not None and len(foreign_uv):
        f = np.asarray(foreign_uv, dtype=np.float64)
        fu = np.floor((f[:, 0] - lo[0]) * (1.0 / cell) + 0.5)
        fv = np.floor((f[:, 1] - lo[1]) * (1.0 / cell) + 0.5)
        ok = (fu >= 0) & (fu < w) & (fv >= 0) & (fv < h)
        foreign.ravel()[fv[ok].astype(np.int64) * w + fu[ok].astype(np.int64)] = True
        foreign &= ~occ
    bridged = np.zeros((h, w), dtype=bool)
    if fill_cells > 0 or max_gap > 0:
        lab, _ = ndimage.label(~occ & ~foreign, structure=np.ones((3, 3), dtype=bool))
        sizes = np.bincount(lab.ravel())
        if fill_cells > 0:
            small = sizes <= fill_cells
            small[0] = False
            small[lab[0, 0]] = False  # the outside (the padded border is always empty)
            bridged |= small[lab]
        if max_gap > 0:
            bridged |= bridge_gaps(occ, foreign, lab, uv, flat, cell, max_gap)
        occ = occ | bridged
    edt = ndimage.distance_transform_edt(occ) * cell
    return Raster(occ, lo, cell, edt, measured=measured, bridged=bridged, foreign=foreign)


def _cell_index(x: np.ndarray, lo: float, cell: float) -> np.ndarray:
    """``int((x - lo) / cell + 0.5)`` (x >= lo: rounds), in place on one temporary."""
    t = np.subtract(x, lo)
    t *= 1.0 / cell
    t += 0.5
    return t.astype(np.intp)


_SQ = math.sqrt(0.5)
# run directions (d_row, d_col), the unit vector in (u, v) their widths are measured along,
# and the offset to the neighbouring parallel run (across the direction)
_DIRECTIONS = (
    ((0, 1), (1.0, 0.0), (1, 0)),
    ((1, 0), (0.0, 1.0), (0, 1)),
    ((1, 1), (_SQ, _SQ), (1, -1)),
    ((1, -1), (-_SQ, _SQ), (1, 1)),
)


_ACROSS_K = np.array([0, 1, -1, 2, -2, 3, -3, 4, -4])


@functools.lru_cache(maxsize=32)
def _lines(h: int, w: int, d: tuple[int, int]) -> np.ndarray:
    """Flat cell indices of every straight line of direction ``d`` across an (h, w) raster,
    one line per row of the result, in order along ``d``; ``-1`` pads."""
    idx = np.arange(h * w).reshape(h, w)
    if d == (0, 1):
        out = idx
    elif d == (1, 0):
        out = np.ascontiguousarray(idx.T)
    else:
        rr, cc = np.mgrid[0:h, 0:w]
        out = np.full((h + w - 1, h), -1, dtype=np.int64)
        out[cc - rr + (h - 1) if d == (1, 1) else rr + cc, rr] = idx
    out.setflags(write=False)  # cached: shared between calls
    return out


def bridge_gaps(
    occ: np.ndarray, foreign: np.ndarray, lab: np.ndarray, uv: np.ndarray, flat: np.ndarray, cell: float, max_gap: float
) -> np.ndarray:
    """Empty cells that lie inside a gap narrower than ``max_gap`` (returns an (H, W) mask).

    A gap is bridged along a straight run of empty cells (rows, columns, both diagonals)
    that is bounded at both ends by measured cells of this plane (never by a foreign cell
    or the outside), when the measured *points* of those two end cells are less than
    ``max_gap`` apart along the run.  A width measured on points is never less than the
    true width there: a straight slot of width >= ``max_gap`` is never bridged, whatever
    the raster's phase or its angle (a stripe oblique to all four directions reads up to
    8 % wider, so is bridged from ``max_gap / 1.08``).  An end cell holds few points, so a
    run also takes the width of the parallel runs up to four cells away across it when they
    have the same length (+-1 cell): the sides of one gap are seen by several cells' points.
    What then remains of a bridged gap (enclosed empty cells, each next to surface) is
    filled.  Past the outer boundary
    a run has measured surface on one side only and stays empty.  Enclosed empty regions
    (holes) whose inscribed circle, measured between cell centres, is at least
    ``max_gap - cell`` across stay empty as a whole: a hole's rim would otherwise be
    bridged along its short chords.
    """
    h, w = occ.shape
    empty = ~occ & ~foreign
    occ_ext = np.append(occ.ravel(), False)  # index -1: outside the raster
    stop_ext = np.append((occ | foreign).ravel(), True)
    # the runs of empty cells between two measured cells, per direction: found on the run
    # boundaries of each line (a line's first and last cells are border cells, never
    # measured: made stops, so no run crosses from one line into the next)
    runs = []
    ends = np.zeros(h * w + 1, dtype=bool)
    for d, _, _ in _DIRECTIONS:
        lines = _lines(h, w, d)
        stop = stop_ext[lines]
        stop[:, 0] = True
        stop[:, -1] = True
        flip = np.diff(stop.ravel().view(np.int8))
        first = np.flatnonzero(flip == -1) + 1  # first empty cell of each run
        last = np.flatnonzero(flip == 1)  # its last empty cell
        lf = lines.ravel()
        a, b = lf[first - 1], lf[last + 1]  # the stop cells before and after
        ok = occ_ext[a] & occ_ext[b]
        first, last, a, b = first[ok], last[ok], a[ok], b[ok]
        ends[a] = True
        ends[b] = True
        runs.append((first, last, a, b, lf))
    out = np.zeros(h * w, dtype=bool)
    # the measured points of the run end cells: their extent along each direction
    sel = np.flatnonzero(ends[flat])
    pc = flat[sel]
    # (fancy indexing: np.take would first copy a strided column whole)
    pu, pv = uv[sel, 0], uv[sel, 1]
    for (_, (eu, ev), (ar, ac)), (first, last, a, b, lf) in zip(_DIRECTIONS, runs):
        if first.size == 0:
            continue
        proj = pu * eu + pv * ev
        pmax = np.full(h * w + 1, -np.inf)
        pmin = np.full(h * w + 1, np.inf)
        np.maximum.at(pmax, pc, proj)
        np.minimum.at(pmin, pc, proj)
        n_run = last - first + 1
        pos = np.arange(int(n_run.sum())) + np.repeat(first - (np.cumsum(n_run) - n_run), n_run)
        cells = lf[pos]
        width = np.full(h * w + 1, np.inf)  # index -1: outside the raster
        width[cells] = np.repeat(pmin[b] - pmax[a], n_run)
        runlen = np.full(h * w + 1, -10, dtype=np.int64)
        runlen[cells] = np.repeat(n_run + 1, n_run)
        # the parallel runs across, up to 4 cells away (all at once, by flat index)
        rc, cc = np.divmod(cells, w)
        r2 = rc[:, None] + _ACROSS_K * ar
        c2 = cc[:, None] + _ACROSS_K * ac
        nb = np.where((r2 >= 0) & (r2 < h) & (c2 >= 0) & (c2 < w), r2 * w + c2, -1)
        same = np.abs(runlen[nb] - runlen[cells][:, None]) <= 1
        best = np.where(same, width[nb], np.inf).min(axis=1)
        out[cells[best < max_gap]] = True
    out = out.reshape(h, w)
    eight = np.ones((3, 3), dtype=bool)
    # holes: enclosed empty components with a wide inscribed circle stay whole (only a
    # component of several cells can be one)
    sizes = np.bincount(lab.ravel())
    enclosed = sizes >= max(3, int((max_gap - cell) ** 2 / (2 * cell * cell)))
    enclosed[0] = False
    enclosed[np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]])] = False
    if enclosed.any() and out.any():
        hole = enclosed & _far_from(occ, lab, sizes.size, cell, max_gap - cell)
        out &= ~hole[lab]
    out &= empty
    # remnants: enclosed empty components, away from foreign cells, every cell of which
    # touches surface (measured or bridged), e.g. a gap cell whose runs all read a hair
    # over max_gap between bridged neighbours along the gap
    if max_gap >= 2 * cell:
        surf = occ | out
        rest = empty & ~out
        lab2, n2 = ndimage.label(rest, structure=eight)
        if n2:
            bad = np.zeros(n2 + 1, dtype=bool)
            bad[lab2[~ndimage.binary_dilation(surf, structure=eight)]] = True  # no surface near
            if foreign.any():
                bad[lab2[ndimage.binary_dilation(foreign, structure=eight)]] = True
            bad[np.concatenate([lab2[0], lab2[-1], lab2[:, 0], lab2[:, -1]])] = True
            bad[0] = True
            out |= ~bad[lab2]
    return out


def _far_from(occ: np.ndarray, lab: np.ndarray, n_labels: int, cell: float, across: float) -> np.ndarray:
    """Per label of ``lab``: whether one of its cells is at least ``across / 2`` from every
    occupied cell centre (``2 * distance * cell >= across``, distances between centres)."""
    # the offsets (in cells) nearer than that: a cell is far iff no occupied cell lies at one
    r = int(math.ceil(max(across, 0.0) / (2 * cell))) + 1
    dr, dc = np.mgrid[-r : r + 1, -r : r + 1]
    near = ~(2 * (np.sqrt((dr * dr + dc * dc).astype(np.float64)) * cell) >= across)
    k = int(np.abs(dr[near]).max()) if near.any() else -1
    if k < 0:
        far_cell = np.ones(occ.shape, dtype=bool)
    elif k <= 2:  # a small disk: one dilation is cheaper than a distance transform
        far_cell = ~ndimage.binary_dilation(occ, structure=near[r - k : r + k + 1, r - k : r + k + 1])
    else:
        far_cell = 2 * (ndimage.distance_transform_edt(~occ) * cell) >= across
    out = np.zeros(n_labels, dtype=bool)
    out[lab[far_cell]] = True
    return out


def _rotated(edt: np.ndarray, theta: float) -> tuple[np.ndarray, dict]:
    """Resample ``edt`` in a frame rotated by ``theta`` (output x = foot length axis)."""
    h, w = edt.shape
    d = int(math.ceil(math.hypot(h, w))) + 2
    c, s = math.cos(theta), math.sin(theta)
    rc0 = cc0 = (d - 1) / 2
    ri0, ci0 = (h - 1) / 2, (w - 1) / 2
    mat = np.array([[c, s], [-s, c]])
    off = np.array([ri0 - c * rc0 - s * cc0, ci0 + s * rc0 - c * cc0])
    out = ndimage.affine_transform(edt, mat, offset=off, output_shape=(d, d), order=0, mode="constant", cval=0.0)
    return out, {"c": c, "s": s, "rc0": rc0, "cc0": cc0, "ri0": ri0, "ci0": ci0}


def rect_samples(center_uv, yaw: float, length: float, width: float, spacing: float) -> np.ndarray:
    """Points covering a rectangle (edges included) at ``spacing`` or finer."""
    nl = max(2, int(math.ceil(length / spacing)) + 1)
    nw = max(2, int(math.ceil(width / spacing)) + 1)
    x, y = np.meshgrid(np.linspace(-length / 2, length / 2, nl), np.linspace(-width / 2, width / 2, nw))
    c, s = math.cos(yaw), math.sin(yaw)
    pts = np.stack([x.ravel(), y.ravel()], axis=1)
    return np.asarray(center_uv) + pts @ np.array([[c, s], [-s, c]])


def rect_clearance(raster: Raster, center_uv, yaw: float, length: float, width: float) -> float:
    """Conservative clearance [m] of a rectangle; negative when it leaves measured cells.

    The empty cells next to measured ones (the measured edge, :meth:`Raster.empty_tree`)
    bound every unmeasured region.  The rectangle must hold none of them and its centre
    must be measured: an empty cell the rectangle overlaps then has such an edge cell
    inside the rectangle or near its outline.  The nearest edge cell outside the (convex)
    rectangle is nearest to its outline: only outline samples are measured (exact KD-tree
    distance).  The result is reduced by half a cell diagonal (cell extent), half a cell (an
    occupied edge cell may be only partly covered) and the outline sampling gap, so a
    clearance >= 0 keeps the outline >= ~1.3 cells from every edge cell.
    """
    spacing = raster.cell / 2
    c0 = np.asarray(center_uv, dtype=np.float64).reshape(2)
    if not raster.is_occupied(c0[None])[0]:
        return -1.0
    edge = raster.edge_points()
    q = edge - c0
    c, s = math.cos(yaw), math.sin(yaw)
    x, y = np.abs(q[:, 0] * c + q[:, 1] * s), np.abs(-q[:, 0] * s + q[:, 1] * c)
    if np.any((x <= length / 2) & (y <= width / 2)):
        return -1.0
    # the distance to the outline samples is at least the exact distance to the rectangle and
    # at most that plus half the samples' spacing: only the edge cells within a spacing of
    # the nearest one can hold the minimum, measured to every sample
    dx = np.maximum(x - length / 2, 0.0)
    dy = np.maximum(y - width / 2, 0.0)
    exact = dx * dx + dy * dy
    near = edge[exact <= (math.sqrt(exact.min()) + spacing) ** 2 + 1e-12]
    outline = rect_outline(c0, yaw, length, width, spacing)
    du = outline[:, :1] - near[:, 0]
    dv = outline[:, 1:] - near[:, 1]
    d2 = du * du + dv * dv
    margin = raster.cell * (math.sqrt(0.5) + 0.5) + spacing / 2
    return float(math.sqrt(d2.min()) - margin)


def rect_outline(center_uv, yaw: float, length: float, width: float, spacing: float) -> np.ndarray:
    """Points along a rectangle's outline, at most ``spacing`` apart."""
    nl = max(2, int(math.ceil(length / spacing)) + 1)
    nw = max(2, int(math.ceil(width / spacing)) + 1)
    xl = np.linspace(-length / 2, length / 2, nl)
    yw = np.linspace(-width / 2, width / 2, nw)
    pts = np.concatenate(
        [
            np.stack([xl, np.full(nl, -width / 2)], 1),
            np.stack([xl, np.full(nl, width / 2)], 1),
            np.stack([np.full(nw, -length / 2), yw], 1),
            np.stack([np.full(nw, length / 2), yw], 1),
        ]
    )
    c, s = math.cos(yaw), math.sin(yaw)
    return np.asarray(center_uv) + pts @ np.array([[c, s], [-s, c]])


def _pooled_edt(r: Raster, target: int = 80) -> tuple[np.ndarray, float, np.ndarray]:
    """Block-minimum of the EDT so the search image is at most ~``target`` cells a side.

    The minimum keeps the search conservative (never more clearance than the fine field);
    each verified candidate is re-measured on the fine raster anyway.
    """
    h, w = r.edt.shape
    f = max(1, int(math.ceil(max(h, w) / target)))
    if f == 1:
        return r.edt, r.cell, r.origin
    hp, wp = -(-h // f) * f, -(-w // f) * f
    e = np.zeros((hp, wp))
    e[:h, :w] = r.edt
    # block minimum as f - 1 element-wise minima per axis (a reduction over the strided axes of
    # the 4-D view is several times slower)
    rows = e.reshape(hp // f, f, wp)
    m = np.minimum(rows[:, 0], rows[:, 1])  # f >= 2 here
    for i in range(2, f):
        np.minimum(m, rows[:, i], out=m)
    cols = m.reshape(hp // f, wp // f, f)
    pooled = np.minimum(cols[:, :, 0], cols[:, :, 1])
    for i in range(2, f):
        np.minimum(pooled, cols[:, :, i], out=pooled)
    # pooled cell (i, j) covers fine cells i*f .. i*f+f-1: its centre in fine index units
    origin = r.origin + (f - 1) / 2 * r.cell
    return pooled, r.cell * f, origin


def _best_at_yaw(
    edt: np.ndarray,
    cell: float,
    origin: np.ndarray,
    theta: float,
    length: float,
    width: float,
    also_turned: bool = False,
) -> list[tuple[float, np.ndarray, float]]:
    """Best (largest min-EDT) rectangle centre at one yaw: ``[(score [m], centre uv, yaw)]``.

    With ``also_turned`` the same resampled image also gives yaw + 90 deg (the footprint with
    length and width swapped), so a search over [0, 180) needs only [0, 90) resamplings.
    """
    img, g = _rotated(edt, theta)
    nl = int(math.ceil(length / cell)) + 1
    nw = int(math.ceil(width / cell)) + 1
    out = []
    for size, yaw in (((nw, nl), theta), ((nl, nw), theta + math.pi / 2))[: 2 if also_turned else 1]:
        mf = ndimage.minimum_filter(img, size=size, mode="constant", cval=0.0)
        k = int(np.argmax(mf))
        ro, co = divmod(k, mf.shape[1])
        xo, yo = co - g["cc0"], ro - g["rc0"]
        col = g["ci0"] + g["c"] * xo - g["s"] * yo
        row = g["ri0"] + g["s"] * xo + g["c"] * yo
        out.append((float(mf.flat[k]), origin + np.array([col, row]) * cell, yaw))
    return out


def _refine(
    r: Raster, center_uv: np.ndarray, theta: float, length: float, width: float, slack: float
) -> tuple[float, np.ndarray]:
    """Re-run the search on the fine raster in a window around a coarse candidate."""
    half = 0.5 * math.hypot(length, width) + slack
    lo = np.floor((center_uv - half - r.origin) / r.cell).astype(int)
    hi = np.ceil((center_uv + half - r.origin) / r.cell).astype(int) + 1
    h, w = r.edt.shape
    c0, r0 = max(lo[0], 0), max(lo[1], 0)
    c1, r1 = min(hi[0], w), min(hi[1], h)
    sub = r.edt[r0:r1, c0:c1]
    if sub.size == 0:
        return 0.0, center_uv
    score, uv, _ = _best_at_yaw(sub, r.cell, r.origin + np.array([c0, r0]) * r.cell, theta, length, width)[0]
    return score, uv


def find_foothold(
    uv: np.ndarray,
    length: float,
    width: float,
    cell: float = 0.005,
    yaw_step_deg: float = 15.0,
    min_clearance: float = 0.0,
    fill_cells: int = 2,
    max_verify: int = 8,
    raster: Raster | None = None,
    max_gap: float = 0.0,
    foreign_uv: np.ndarray | None = None,
) -> tuple[Foothold | None, Raster]:
    """Largest-clearance placement of a ``length`` x ``width`` foot on measured surface.

    Args:
        uv: ``(k, 2)`` plane coordinates of the measured surface points.
        length, width: foot size [m] (foot x axis along ``length``).
        cell: raster cell [m]; yaw_step_deg: yaw search step; min_clearance: required
            conservative clearance [m]; fill_cells: largest dropout speck filled [cells];
            max_verify: candidates (best yaws) refined and verified at most.
        raster: a raster of ``uv`` made before (``uv`` is then not used).
        max_gap: [m] unmeasured gaps narrower than this, measured on both sides, are
            bridged (:func:`bridge_gaps`); 0 = never.
        foreign_uv: ``(j, 2)`` plane coordinates of points off this plane (never bridged).

    Returns:
        ``(foothold or None, raster)``; the foothold has the largest verified clearance
        among the refined candidates.
    """
    if not (length > 0 and width > 0 and cell > 0 and yaw_step_deg > 0):
        raise FootholdError(f"bad sizes: length {length}, width {width}, cell {cell}, yaw step {yaw_step_deg}")
    r = raster if raster is not None else rasterize(uv, cell, fill_cells, max_gap, foreign_uv)
    # a rectangle holds its inscribed circle: no position can fit if the EDT never reaches
    # half the shorter side (cheap early exit for small planes)
    if r.edt.max() < min(length, width) / 2:
        return None, r
    edt, scell, sorigin = _pooled_edt(r)
    cands: list[tuple[float, np.ndarray, float]] = []
    yaws = np.arange(0.0, 180.0, yaw_step_deg)
    # when the yaw grid holds yaw + 90 deg for every yaw below 90, one resampling serves both
    paired = bool(np.isclose(90.0 / yaw_step_deg, round(90.0 / yaw_step_deg)))
    for yaw in yaws[yaws < 90.0 - 1e-9] if paired else yaws:
        found = _best_at_yaw(edt, scell, sorigin, math.radians(float(yaw)), length, width, also_turned=paired)
        cands.extend(c for c in found if c[0] > 0)
    cands.sort(key=lambda t: -t[0])
    tried: list[tuple[np.ndarray, float, float]] = []
    best: tuple[np.ndarray, float, float] | None = None
    for n, (score, cuv, theta) in enumerate(cands[:max_verify]):
        # the two best coarse yaws decide (more only while none verified); the second is
        # not refined when the first's verified clearance beats what its coarse score allows
        # (pooling hides at most ~1.5 coarse cells of clearance)
        if best is not None and (n >= 2 or best[2] >= score + 1.5 * scell):
            break
        if scell > r.cell:
            _, cuv = _refine(r, cuv, theta, length, width, 2 * scell)
        clr = rect_clearance(r, cuv, theta, length, width)
        tried.append((cuv, theta, clr))
        if clr >= min_clearance and (best is None or clr > best[2]):
            best = (cuv, theta, clr)
    if best is None:
        return None, r
    return Foothold(best[0], best[1], best[2], tried), r
