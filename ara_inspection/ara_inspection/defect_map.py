"""The corrosion map of the structure: rust regions of many frames merged into defects on surfaces.

Each registered frame (:mod:`ara_inspection.steel_registration`) brings its planes, the pixels on
each, and the rust mask of those pixels. With the camera pose in the map frame at capture time:

- each plane is matched to a map surface (normal within ``surface_angle_deg``, offset within
  ``surface_offset``) or starts a new one; a surface has a fixed 2-D frame on its plane (u
  horizontal and v up on walls; u along map x on floors);
- the frame's steel pixels and its rust regions become polygons on the surface (a contour pixel's
  ray meets the plane: no depth noise in the outlines); the polygons vote on the surface's grid
  of ``cell_size`` cells: every view adds one "seen" to the cells of its steel, one "rust" to the
  cells of its rust;
- a cell is rust when at least ``min_vote`` of the views that saw it called it rust; connected
  rust cells (closer than ``merge_distance`` joins them) form one defect, its outline the polygon
  union of its cells. One patch seen in many frames is one defect whose outline grows as views
  show more of it (a patch cut by the image border is completed by the next frame), while one
  view's over- or under-segmentation is outvoted. A defect keeps its id while it grows; when
  two join, the older id stays.

No rclpy here: the node converts messages and calls :meth:`DefectMap.add_frame`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.ops import unary_union

from .steel_registration import CameraModel, SteelFrame, pixels_on_plane

#: The reference frame size for ``min_region_px`` (the camera's 640x480).
REFERENCE_PIXELS = 640 * 480
MAX_CELLS = 40_000_000  # per surface: about 400 MB of vote grid
# [cells] outline offset: cv2.fillPoly also fills cells the boundary only touches, a contour runs
# through the boundary cells' centres; together a quarter cell too wide, measured against the
# simulator's exact patch areas (errors < 1 % with true masks, test_defect_map.py).
BOUNDARY_GROW = -0.25


class DefectMapError(ValueError):
    """Bad map parameters, or inputs of inconsistent shapes."""


@dataclass(frozen=True)
class DefectMapParams:
    """How regions become defects."""

    merge_distance: float = 0.01  # [m] regions this close to a defect join it
    min_region_px: int = 30  # [px at 640x480] smaller regions are not mapped
    surface_angle_deg: float = 8.0  # [deg] a plane within this of a surface's normal ...
    surface_offset: float = 0.02  # [m] ... and this close to it is that surface
    simplify_px: float = 1.0  # [px] outline simplification (Douglas-Peucker) in the image
    cell_size: float = 0.002  # [m] vote grid resolution on the surfaces
    min_vote: float = 0.5  # a cell is rust when this fraction of the views that saw it called it rust
    min_area_cm2: float = 0.5  # [cm2] smaller defects are not listed

    def validate(self) -> DefectMapParams:
        """Raise :class:`DefectMapError` for values the map cannot use."""
        checks = [
            ("merge_distance", 0.0 <= self.merge_distance <= 0.5),
            ("min_region_px", self.min_region_px >= 1),
            ("surface_angle_deg", 0.0 < self.surface_angle_deg <= 45.0),
            ("surface_offset", 0.0 < self.surface_offset <= 0.5),
            ("simplify_px", 0.0 <= self.simplify_px <= 10),
            ("cell_size", 0.0005 <= self.cell_size <= 0.05),
            ("min_vote", 0.0 < self.min_vote <= 1.0),
            ("min_area_cm2", self.min_area_cm2 >= 0.0),
        ]
        for name, ok in checks:
            if not ok:
                raise DefectMapError(f"defect map {name} = {getattr(self, name)!r} is out of range")
        return self


@dataclass
class MapSurface:
    """A plane of the structure in the map frame, with a 2-D frame (origin, u, v) on it and the
    vote grid of its cells (grown as frames see more of it)."""

    id: str
    normal: np.ndarray
    d: float
    origin: np.ndarray
    u: np.ndarray
    v: np.ndarray
    cell: float = 0.002
    inspected: shapely.Geometry = field(default_factory=Polygon)
    # Grid: cell (row j, col i) covers u in [u0 + i cell, ...), v in [v0 + j cell, ...).
    u0: float = 0.0
    v0: float = 0.0
    seen: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.uint16))
    rust: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.uint16))
    prob: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.float32))
    ids: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.int32))

    def to_uv(self, points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3) - self.origin
        return np.stack([p @ self.u, p @ self.v], axis=1)

    def to_map(self, uv) -> np.ndarray:
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        return self.origin + uv[:, :1] * self.u + uv[:, 1:2] * self.v

    @property
    def inspected_area_m2(self) -> float:
        return float(self.inspected.area)

    def grow_to(self, bounds: tuple[float, float, float, float], margin: float) -> None:
        """Make the grid cover ``bounds`` (umin, vmin, umax, vmax) plus ``margin``."""
        c = self.cell
        umin, vmin, umax, vmax = bounds[0] - margin, bounds[1] - margin, bounds[2] + margin, bounds[3] + margin
        rows, cols = self.seen.shape
        if rows and (umin >= self.u0 and vmin >= self.v0 and umax < self.u0 + cols * c and vmax < self.v0 + rows * c):
            return
        if rows:
            umin, vmin = min(umin, self.u0), min(vmin, self.v0)
            umax, vmax = max(umax, self.u0 + cols * c), max(vmax, self.v0 + rows * c)
        # Grow by a quarter extra so that a robot driving on grows the grid rarely.
        pad = 0.25 * max(umax - umin, vmax - vmin)
        nu0 = math.floor((umin - (pad if rows else 0)) / c) * c
        nv0 = math.floor((vmin - (pad if rows else 0)) / c) * c
        ncols = int(math.ceil((umax + (pad if rows else 0) - nu0) / c)) + 1
        nrows = int(math.ceil((vmax + (pad if rows else 0) - nv0) / c)) + 1
        if ncols * nrows > MAX_CELLS:
            raise DefectMapError(
                f"surface {self.id}: a {ncols} x {nrows} grid at {c} m cells exceeds "
                f"{MAX_CELLS / 1e6:.0f} M cells (use a larger cell_size)"
            )
        i0, j0 = int(round((self.u0 - nu0) / c)), int(round((self.v0 - nv0) / c))
        for name, dtype in (("seen", np.uint16), ("rust", np.uint16), ("prob", np.float32), ("ids", np.int32)):
            new = np.zeros((nrows, ncols), dtype)
            old = getattr(self, name)
            if rows:
                new[j0 : j0 + rows, i0 : i0 + cols] = old
            setattr(self, name, new)
        self.u0, self.v0 = nu0, nv0

    def raster(self, geom: shapely.Geometry) -> tuple[slice, slice, np.ndarray] | None:
        """The grid cells whose centres ``geom`` covers: (row slice, col slice, bool mask)."""
        if geom.is_empty:
            return None
        c = self.cell
        umin, vmin, umax, vmax = geom.bounds
        i0 = max(int(math.floor((umin - self.u0) / c)), 0)
        j0 = max(int(math.floor((vmin - self.v0) / c)), 0)
        i1 = min(int(math.ceil((umax - self.u0) / c)) + 1, self.seen.shape[1])
        j1 = min(int(math.ceil((vmax - self.v0) / c)) + 1, self.seen.shape[0])
        if i0 >= i1 or j0 >= j1:
            return None
        m = np.zeros((j1 - j0, i1 - i0), np.uint8)
        shift = 4
        polys = (
            [geom] if isinstance(geom, Polygon) else [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon)]
        )
        for p in polys:
            rings = [p.exterior, *p.interiors]
            pts = [
                np.round(
                    (np.asarray(r.coords)[:, :2] - (self.u0 + i0 * c, self.v0 + j0 * c)) / c * (1 << shift)
                    - 0.5 * (1 << shift)
                )
                .astype(np.int32)
                .reshape(-1, 1, 2)
                for r in rings
            ]
            cv2.fillPoly(m, pts[:1], 1, lineType=cv2.LINE_8, shift=shift)
            for h in pts[1:]:
                cv2.fillPoly(m, [h], 0, lineType=cv2.LINE_8, shift=shift)
        return slice(j0, j1), slice(i0, i1), m.astype(bool)

    def cells_polygon(self, mask: np.ndarray, j0: int = 0, i0: int = 0) -> shapely.Geometry:
        """The polygon (union) of the cells of ``mask`` (a window at row j0, col i0 of the grid)."""
        parts = []
        c = self.cell
        for shell, holes in mask_contours(np.pad(mask, 1), 0.0):

            def to_uv(px):
                return (px - 1 + (i0, j0) + 0.5) * c + (self.u0, self.v0)

            parts.append(Polygon(to_uv(shell), [to_uv(h) for h in holes]))
        if not parts:
            return Polygon()
        g = _polygonal(shapely.make_valid(unary_union(parts)))
        return _polygonal(g.buffer(BOUNDARY_GROW * c, join_style="mitre")) if BOUNDARY_GROW else g


def surface_frame(normal: np.ndarray, point: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(origin, u, v) of a plane through ``point``: on floors u = map x projected, on walls u
    horizontal (to the right seen from the normal's side) and v up."""
    n = normal / np.linalg.norm(normal)
    if abs(n[2]) > 0.9:
        u = np.array([1.0, 0.0, 0.0]) - n[0] * n
        if np.linalg.norm(u) < 1e-6:
            u = np.array([0.0, 1.0, 0.0]) - n[1] * n
    else:
        u = np.cross([0.0, 0.0, 1.0], n)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    return np.asarray(point, dtype=np.float64), u, v


@dataclass
class Defect:
    """One corrosion defect, merged over every view of it."""

    id: int
    surface_id: str
    outline_uv: shapely.Geometry  # Polygon or MultiPolygon in the surface's 2-D frame [m]
    first_seen: float
    last_seen: float
    views: int = 1
    prob_sum: float = 0.0
    prob_px: int = 0
    last_view_frame: int = -1

    @property
    def area_cm2(self) -> float:
        return float(self.outline_uv.area) * 1e4

    @property
    def mean_probability(self) -> float:
        return self.prob_sum / self.prob_px if self.prob_px else 0.0


@dataclass
class FrameUpdate:
    """What one frame changed in the map."""

    regions: int = 0
    new: list[int] = field(default_factory=list)
    updated: list[int] = field(default_factory=list)
    surfaces: list[str] = field(default_factory=list)  # the map surface of each of the frame's planes


def _largest_polygon(g: shapely.Geometry) -> Polygon:
    if isinstance(g, Polygon):
        return g
    parts = list(getattr(g, "geoms", []))
    polys = [p for p in parts if isinstance(p, Polygon)]
    return max(polys, key=lambda p: p.area) if polys else Polygon()


def _polygonal(g: shapely.Geometry) -> shapely.Geometry:
    """Only the areal parts of ``g`` (a union or make_valid may add lines or points)."""
    if isinstance(g, (Polygon, MultiPolygon)):
        return g
    polys = []
    for p in getattr(g, "geoms", []):
        if isinstance(p, Polygon):
            polys.append(p)
        elif isinstance(p, MultiPolygon):
            polys.extend(p.geoms)
    return MultiPolygon(polys) if len(polys) > 1 else (polys[0] if polys else Polygon())


def mask_contours(mask: np.ndarray, simplify_px: float) -> list[tuple[np.ndarray, list[np.ndarray]]]:
    """Outer contours of a binary mask with their holes, as pixel-coordinate arrays (N, 2)."""
    m = np.ascontiguousarray(mask.astype(np.uint8))
    contours, hier = cv2.findContours(m, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    if hier is None:
        return []
    hier = hier[0]
    out: dict[int, tuple[np.ndarray, list[np.ndarray]]] = {}

    def simplify(c):
        if simplify_px > 0 and len(c) > 8:
            c = cv2.approxPolyDP(c, simplify_px, True)
        return c.reshape(-1, 2).astype(np.float64)

    for i, c in enumerate(contours):
        if hier[i][3] < 0:
            out[i] = (simplify(c), [])
    for i, c in enumerate(contours):
        parent = hier[i][3]
        if parent >= 0 and parent in out and len(c) >= 3:
            out[parent][1].append(simplify(c))
    return [v for v in out.values() if len(v[0]) >= 3]


class DefectMap:
    """The defects of the structure (see the module docstring)."""

    def __init__(self, params: DefectMapParams | None = None) -> None:
        self.params = (params or DefectMapParams()).validate()
        self.surfaces: list[MapSurface] = []
        self.defects: dict[int, Defect] = {}
        self.frames_used = 0
        self.frames_refused = 0
        self._next_id = 1
        # This frame's rust rasters per surface: which defects it viewed (counted in views).
        self._pending_views: dict[str, list] = {}

    @property
    def inspected_area_m2(self) -> float:
        """[m2] steel seen by registered frames, all surfaces."""
        return sum(s.inspected_area_m2 for s in self.surfaces)

    def surface(self, sid: str) -> MapSurface:
        for s in self.surfaces:
            if s.id == sid:
                return s
        raise DefectMapError(f"no surface {sid!r} in the map")

    def refuse(self) -> None:
        """Count a frame that could not be registered."""
        self.frames_refused += 1

    # ------------------------------------------------------------------------------------------
    def _match_surface(self, n: np.ndarray, d: float, centroid: np.ndarray) -> MapSurface:
        cos_lim = math.cos(math.radians(self.params.surface_angle_deg))
        best, best_off = None, math.inf
        for s in self.surfaces:
            if float(n @ s.normal) >= cos_lim:
                off = abs(float(s.normal @ centroid + s.d))
                if off <= self.params.surface_offset and off < best_off:
                    best, best_off = s, off
        if best is not None:
            return best
        origin = centroid - (n @ centroid + d) * n
        o, u, v = surface_frame(n, origin)
        s = MapSurface(
            id=f"surface_{len(self.surfaces)}",
            normal=n.copy(),
            d=float(-(n @ o)),
            origin=o,
            u=u,
            v=v,
            cell=self.params.cell_size,
        )
        self.surfaces.append(s)
        return s

    def _polygon_uv(self, contour_px, holes_px, n_cam, d_cam, camera, T_map_cam, surface, grow_m) -> shapely.Geometry:
        rings = []
        for ring in [contour_px, *holes_px]:
            p_cam = pixels_on_plane(ring, n_cam, d_cam, camera)
            ok = np.isfinite(p_cam).all(axis=1)
            if ok.sum() < 3:
                if ring is contour_px:
                    return Polygon()
                continue
            p_map = p_cam[ok] @ T_map_cam[:3, :3].T + T_map_cam[:3, 3]
            rings.append(surface.to_uv(p_map))
        poly = _polygonal(shapely.make_valid(Polygon(rings[0], rings[1:])))
        if grow_m > 0 and not poly.is_empty:
            poly = _polygonal(poly.buffer(grow_m, join_style="mitre"))
        return poly

    def add_frame(
        self,
        frame: SteelFrame,
        xyz: np.ndarray,
        rust: np.ndarray,
        probability: np.ndarray,
        camera: CameraModel,
        T_map_cam: np.ndarray,
        stamp: float,
    ) -> FrameUpdate:
        """Merge one registered frame into the map.

        Args:
            frame: the frame's planes and per-pixel plane labels.
            xyz: its organized cloud (H, W, 3), camera frame (for the planes' centroids).
            rust: bool (H, W) rust mask (pixels off the steel are ignored here).
            probability: float (H, W) rust probability (for the defects' mean probability).
            camera: the image's intrinsics.
            T_map_cam: 4x4 camera optical frame -> map at capture time.
            stamp: capture time [s].

        Raises:
            DefectMapError: masks of a different size than the labels, a bad transform, or a
                surface grown past the grid's limit.
        """
        h, w = frame.labels.shape
        if rust.shape != (h, w) or probability.shape != (h, w):
            raise DefectMapError(
                f"rust {rust.shape} / probability {probability.shape} do not match the registered frame {(h, w)}"
            )
        T = np.asarray(T_map_cam, dtype=np.float64)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise DefectMapError("T_map_cam must be a finite 4x4 transform")
        self.frames_used += 1
        upd = FrameUpdate()
        min_px = max(1, int(round(self.params.min_region_px * h * w / REFERENCE_PIXELS)))
        touched: dict[str, MapSurface] = {}
        for k, plane in enumerate(frame.planes):
            on = frame.labels == k
            if not on.any():
                upd.surfaces.append("")
                continue
            n_map, d_map = plane.in_frame(T)
            pts = xyz[on & np.isfinite(xyz).all(axis=2)]
            c_cam = pts.mean(axis=0) if len(pts) else -plane.d * plane.normal
            centroid = T[:3, :3] @ c_cam + T[:3, 3]
            surf = self._match_surface(n_map, d_map, centroid)
            upd.surfaces.append(surf.id)
            # Half a pixel's footprint: contours run through the boundary pixels' centres.
            grow = 0.5 * float(np.median(pts[:, 2])) / camera.fx if len(pts) else 0.0
            seen = [
                self._polygon_uv(c, hs, plane.normal, plane.d, camera, T, surf, grow)
                for c, hs in mask_contours(on, max(self.params.simplify_px, 2.0))
            ]
            seen = _polygonal(unary_union([g for g in seen if not g.is_empty]))
            if seen.is_empty:
                continue
            surf.inspected = _polygonal(unary_union([surf.inspected, seen]))
            surf.grow_to(seen.bounds, 2 * self.params.merge_distance + 4 * surf.cell)
            r = surf.raster(seen)
            if r is None:
                continue
            js, is_, m = r
            surf.seen[js, is_] += m
            touched[surf.id] = surf
            rust_k = (rust & on).astype(np.uint8)
            n_cc, cc, stats, _ = cv2.connectedComponentsWithStats(rust_k, connectivity=8)
            for i in range(1, n_cc):
                x, y, bw, bh, area = (int(v) for v in stats[i])
                if area < min_px:
                    continue
                sub = cc[y : y + bh, x : x + bw] == i
                mean_p = float(probability[y : y + bh, x : x + bw][sub].mean())
                parts = [
                    self._polygon_uv(
                        shell + (x, y), [hh + (x, y) for hh in holes], plane.normal, plane.d, camera, T, surf, grow
                    )
                    for shell, holes in mask_contours(sub, self.params.simplify_px)
                ]
                poly = _polygonal(unary_union([g for g in parts if not g.is_empty])).intersection(seen)
                r = surf.raster(_polygonal(poly))
                if r is None:
                    continue
                js, is_, m = r
                m &= surf.seen[js, is_] > 0
                surf.rust[js, is_] += m
                surf.prob[js, is_] += m * np.float32(mean_p)
                upd.regions += 1
                # Which defect this view adds to: the ids under it (after this frame's update).
                self._pending_views.setdefault(surf.id, []).append((js, is_, m))
        for surf in touched.values():
            new, updated = self._update_defects(surf, stamp)
            upd.new += new
            upd.updated += updated
        upd.updated = sorted(set(upd.updated) - set(upd.new))
        return upd

    def _update_defects(self, surf: MapSurface, stamp: float) -> tuple[list[int], list[int]]:
        """Re-derive the surface's defects from its votes; keep ids, count this frame's views."""
        p = self.params
        with np.errstate(invalid="ignore", divide="ignore"):
            is_rust = (surf.rust > 0) & (surf.rust >= p.min_vote * surf.seen)
        joined = is_rust.astype(np.uint8)
        r = int(math.ceil(p.merge_distance / surf.cell))
        if r > 0:
            k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
            joined = cv2.morphologyEx(joined, cv2.MORPH_CLOSE, k)
        n_cc, cc, stats, _ = cv2.connectedComponentsWithStats(joined, connectivity=8)
        views = self._pending_views.pop(surf.id, [])
        old_ids = surf.ids
        new_ids = np.zeros_like(old_ids)
        min_cells = max(1, int(round(p.min_area_cm2 * 1e-4 / surf.cell**2)))
        alive = {d.id for d in self.defects.values() if d.surface_id != surf.id}
        new, updated = [], []
        for i in range(1, n_cc):
            x, y, bw, bh, _ = (int(v) for v in stats[i])
            win = (slice(y, y + bh), slice(x, x + bw))
            comp = (cc[win] == i) & is_rust[win]
            ncell = int(np.count_nonzero(comp))
            if ncell < min_cells:
                continue
            prev = np.unique(old_ids[win][comp | (cc[win] == i)])
            prev = [int(v) for v in prev if v > 0 and int(v) in self.defects]
            if prev:
                did = min(prev)
                d = self.defects[did]
                for other in prev:
                    if other != did:
                        o = self.defects.pop(other)
                        d.first_seen = min(d.first_seen, o.first_seen)
                        d.last_seen = max(d.last_seen, o.last_seen)
                        d.views = max(d.views, o.views)
            else:
                did = self._next_id
                self._next_id += 1
                d = Defect(id=did, surface_id=surf.id, outline_uv=Polygon(), first_seen=stamp, last_seen=stamp, views=0)
                self.defects[did] = d
                new.append(did)
            seen_now = any(np.any(m & (cc[js, is_] == i)) for js, is_, m in views)
            if seen_now:
                if d.last_view_frame != self.frames_used:
                    d.views += 1
                d.last_view_frame = self.frames_used
                d.last_seen = max(d.last_seen, stamp)
                if did not in new:
                    updated.append(did)
            d.outline_uv = surf.cells_polygon(comp, y, x)
            d.prob_sum = float(surf.prob[win][comp].sum())
            d.prob_px = int(surf.rust[win][comp].sum())
            new_ids[win][comp | (cc[win] == i)] = did
            alive.add(did)
        for did in [k for k, d in self.defects.items() if d.surface_id == surf.id and k not in alive]:
            del self.defects[did]  # outvoted: later views did not confirm it
        surf.ids = new_ids
        return new, updated

    # ------------------------------------------------------------------------------------------
    def defect_outline_map(self, d: Defect) -> np.ndarray:
        """The defect's outer outline (N, 3) in the map frame (largest part; not closed)."""
        # the cell staircase simplified (within a cell): the message's outline stays short
        poly = _largest_polygon(d.outline_uv.simplify(self.params.cell_size, preserve_topology=True))
        if poly.is_empty:
            return np.zeros((0, 3))
        ring = np.asarray(poly.exterior.coords)[:-1]
        return self.surface(d.surface_id).to_map(ring)

    def defect_centroid_map(self, d: Defect) -> np.ndarray:
        """The defect's area centroid in the map frame."""
        c = d.outline_uv.centroid
        return self.surface(d.surface_id).to_map([[c.x, c.y]])[0]

    def summary(self) -> list[dict]:
        """Every defect as plain values (id, surface, area_cm2, centroid, first/last seen, views,
        mean_probability, outline), ordered by id."""
        out = []
        for d in sorted(self.defects.values(), key=lambda d: d.id):
            out.append(
                {
                    "id": d.id,
                    "surface": d.surface_id,
                    "area_cm2": d.area_cm2,
                    "centroid": self.defect_centroid_map(d).tolist(),
                    "first_seen": d.first_seen,
                    "last_seen": d.last_seen,
                    "views": d.views,
                    "mean_probability": d.mean_probability,
                    "normal": self.surface(d.surface_id).normal.tolist(),
                    "outline": self.defect_outline_map(d).tolist(),
                }
            )
        return out
