"""The defect map scored against known rust (the simulator's painted patches).

A truth patch is *in view* when at least ``in_view_fraction`` of it lies in the inspected area of
the map surface on its plane, and *counts* when it is also at least ``min_width`` across (the
smaller side of its minimum rotated rectangle). It is *detected* when a defect of that surface
overlaps it; its area and centroid errors are those of the union of the defects overlapping it,
against the part of the patch that was inspected. A defect that overlaps no patch (grown by
``match_margin``) is a false defect; one whose area lies mostly off the steel is off-steel.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.ops import unary_union

from .defect_map import DefectMap, surface_frame


@dataclass(frozen=True)
class TruthPatch:
    """A known rust patch: its outline (N, 3) in the map frame."""

    name: str
    ring: np.ndarray


@dataclass
class PatchScore:
    name: str
    surface: str | None
    width_cm: float
    in_view: float
    counts: bool
    detected: bool
    area_true_cm2: float
    area_cm2: float
    area_error: float  # relative, NaN when not detected
    centroid_error_cm: float
    defects: list[int] = field(default_factory=list)


@dataclass
class MapScore:
    patches: list[PatchScore]
    detected_fraction: float  # of the counted patches (NaN when none counts)
    max_area_error: float
    max_centroid_error_cm: float
    false_defects: list[int]
    false_per_m2: float
    off_steel: list[int]
    inspected_m2: float
    defects: int

    def meets(self, detected=0.90, area_error=0.20, centroid_cm=3.0, false_per_m2=1.0) -> bool:
        """The issue's goals: detection, area and centroid errors, false and off-steel defects."""
        ok = not math.isnan(self.detected_fraction) and self.detected_fraction >= detected
        ok &= self.max_area_error <= area_error and self.max_centroid_error_cm <= centroid_cm
        return bool(ok and self.false_per_m2 <= false_per_m2 and not self.off_steel)


def _min_width(poly: Polygon) -> float:
    rect = shapely.minimum_rotated_rectangle(poly)
    xy = np.asarray(rect.exterior.coords)[:4]
    sides = np.linalg.norm(np.diff(np.vstack([xy, xy[:1]]), axis=0), axis=1)
    return float(sides.min())


def score_map(
    dmap: DefectMap,
    truth: list[TruthPatch],
    on_steel: Callable[[np.ndarray], np.ndarray],
    min_width: float = 0.03,
    in_view_fraction: float = 0.9,
    match_margin: float = 0.005,
    plane_tolerance: float = 0.02,
) -> MapScore:
    """Score ``dmap`` against ``truth`` (see the module docstring). ``on_steel(points (N, 3))``
    says which map-frame points lie on the structure's steel."""
    used: set[int] = set()
    scores: list[PatchScore] = []
    for p in truth:
        ring = np.asarray(p.ring, dtype=float)
        # The patch's own plane normal (Newell): the map surface must be parallel and through it.
        nrm = np.zeros(3)
        for a, b in zip(ring, np.roll(ring, -1, axis=0)):
            nrm += np.cross(a, b)
        nrm /= np.linalg.norm(nrm) or 1.0
        surf = None
        for s in dmap.surfaces:
            if abs(float(nrm @ s.normal)) >= math.cos(math.radians(10.0)) and np.all(
                np.abs(ring @ s.normal + s.d) <= plane_tolerance
            ):
                surf = s
                break
        if surf is None:
            _, u, v = surface_frame(nrm, ring[0])
            poly2 = Polygon(np.stack([(ring - ring[0]) @ u, (ring - ring[0]) @ v], axis=1))
            scores.append(
                PatchScore(
                    p.name, None, 100 * _min_width(poly2), 0.0, False, False, poly2.area * 1e4, 0.0, math.nan, math.nan
                )
            )
            continue
        poly = shapely.make_valid(Polygon(surf.to_uv(ring)))
        seen = poly.intersection(surf.inspected)
        frac = seen.area / poly.area if poly.area > 0 else 0.0
        width = _min_width(poly)
        counts = frac >= in_view_fraction and width >= min_width
        hits = [
            d
            for d in dmap.defects.values()
            if d.surface_id == surf.id and d.outline_uv.intersects(poly.buffer(match_margin))
        ]
        used.update(d.id for d in hits)
        ps = PatchScore(
            p.name,
            surf.id,
            100 * width,
            frac,
            counts,
            bool(hits),
            seen.area * 1e4,
            0.0,
            math.nan,
            math.nan,
            sorted(d.id for d in hits),
        )
        if hits and seen.area > 0:
            u = unary_union([d.outline_uv for d in hits])
            ps.area_cm2 = u.area * 1e4
            ps.area_error = abs(u.area - seen.area) / seen.area
            ps.centroid_error_cm = 100 * math.dist((u.centroid.x, u.centroid.y), (seen.centroid.x, seen.centroid.y))
        scores.append(ps)
    counted = [s for s in scores if s.counts]
    det = [s for s in counted if s.detected]
    false = sorted(d for d in dmap.defects if d not in used)
    off = []
    for d in dmap.defects.values():
        surf = dmap.surface(d.surface_id)
        poly = d.outline_uv
        # Sample the outline's area on a grid: a defect mostly off the steel is off-steel.
        minx, miny, maxx, maxy = poly.bounds
        step = max(min(maxx - minx, maxy - miny) / 8, 1e-3)
        gx, gy = np.meshgrid(np.arange(minx + step / 2, maxx, step), np.arange(miny + step / 2, maxy, step))
        pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
        inside = shapely.contains_xy(poly, pts[:, 0], pts[:, 1])
        if not inside.any():
            c = poly.representative_point()
            pts, inside = np.array([[c.x, c.y]]), np.array([True])
        onst = on_steel(surf.to_map(pts[inside]))
        if onst.mean() < 0.5:
            off.append(d.id)
    area = dmap.inspected_area_m2
    return MapScore(
        patches=scores,
        detected_fraction=len(det) / len(counted) if counted else math.nan,
        max_area_error=max((s.area_error for s in det), default=0.0),
        max_centroid_error_cm=max((s.centroid_error_cm for s in det), default=0.0),
        false_defects=false,
        false_per_m2=len(false) / area if area > 0 else 0.0,
        off_steel=sorted(off),
        inspected_m2=area,
        defects=len(dmap.defects),
    )
