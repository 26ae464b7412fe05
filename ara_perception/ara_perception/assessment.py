"""The switching control's surface assessment: S = S_pa * S_am * S_hc and the mode.

Pipeline (camera frame until the end): finite points -> pass-through box -> voxel grid ->
planes extracted in turn (RANSAC) -> per plane: height/tilt check (S_hc), foothold
(``footprint``) or Algorithm 1 + 2 (``paper``) -> decision.  Poses and planes are reported in
base_link (``p_base = R p_cam + t``).

Target plane rule (the paper assumes a single plane; real scenes hold several):
  1. drivable planes (S_hc true) first, then the others; within each group, more inliers first;
  2. the first plane on which a foot fits is the target: drivable -> ``mobile``, otherwise
     ``inchworm`` (worm onto it);
  3. no plane holds a foot -> ``hold``, the largest plane is reported as the target.
So the robot keeps driving while the surface it stands on continues with room for a foot, and
only worms when it must.  The other planes are reported in ``other_planes``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import area, boundary, foothold, plane, reach_choice
from .geometry import RigidTransform, frame_from_axes, matrix_to_quat
from .height import HeightResult, height_check
from .params import AssessorParams

MOBILE, INCHWORM, HOLD = "mobile", "inchworm", "hold"
_OCCUPANCY_POINTS = 80000  # points rasterised for the footprint search (at most ~), baseline
_OCCUPANCY_POINTS_FULL = 120000  # the same without the voxel grid (a few per cell)
_FOREIGN_POINTS = 20000  # off-plane points projected onto the raster (at most ~)


@dataclass
class PlaneReport:
    """A plane in base_link."""

    normal: np.ndarray
    centroid: np.ndarray
    inliers: int
    height_difference: float
    tilt_deg: float

    def as_dict(self) -> dict[str, Any]:
        return {
            "normal": [float(v) for v in self.normal],
            "centroid": [float(v) for v in self.centroid],
            "inliers": int(self.inliers),
        }


@dataclass
class Assessment:
    """Result of :func:`assess` (base_link unless noted)."""

    plane_available: bool = False
    area_available: bool = False
    height_available: bool = False
    mode: str = HOLD
    reason: str = ""
    foot_position: np.ndarray | None = None
    foot_orientation: np.ndarray | None = None  # [qx, qy, qz, qw]
    foot_clearance: float = float("nan")
    foot_corners: np.ndarray | None = None  # (4, 3)
    approach_distance: float = float("nan")  # [m] drive along +x before the arm reaches the foot (reach_choice)
    standing_edge_distance: float = float("nan")  # [m] along +x to the measured standing surface's end
    plane: PlaneReport | None = None
    other_planes: list[PlaneReport] = field(default_factory=list)
    input_points: int = 0
    dropped_points: int = 0
    timing_ms: dict[str, float] = field(default_factory=dict)
    cpu_ms: dict[str, float] = field(default_factory=dict)  # process CPU time per stage
    # for markers / plots (base_link)
    inlier_points: np.ndarray | None = None
    boundary_points: np.ndarray | None = None
    candidate_rects: list[np.ndarray] = field(default_factory=list)

    @property
    def switch_value(self) -> bool:
        return bool(self.plane_available and self.area_available and self.height_available)

    @property
    def plane_count(self) -> int:
        return (1 if self.plane is not None else 0) + len(self.other_planes)

    @property
    def height_difference(self) -> float | None:
        return None if self.plane is None else float(self.plane.height_difference)

    def as_json(self) -> dict[str, Any]:
        """The ``ara-assess --json`` object."""
        pose = None
        if self.foot_position is not None:
            pose = {
                "position": [float(v) for v in self.foot_position],
                "orientation": [float(v) for v in self.foot_orientation],
            }
        return {
            "plane_available": bool(self.plane_available),
            "area_available": bool(self.area_available),
            "height_available": bool(self.height_available),
            "switch_value": self.switch_value,
            "mode": self.mode,
            "foot_pose": pose,
            "plane": None if self.plane is None else self.plane.as_dict(),
            "height_difference": self.height_difference,
            "foot_clearance": _num(self.foot_clearance),
            "approach_distance": _num(self.approach_distance),
            "standing_edge_distance": _num(self.standing_edge_distance),
            "reason": self.reason,
            "timing_ms": {k: round(float(v), 3) for k, v in self.timing_ms.items()},
        }


def _num(v: float) -> float | None:
    """A float for JSON: NaN (unknown / none) is null."""
    return float(v) if np.isfinite(v) else None


@dataclass
class _Eval:
    plane: plane.Plane
    height: HeightResult
    report: PlaneReport
    placement: area.FootPlacement | None = None
    rects: list[np.ndarray] = field(default_factory=list)
    boundary: np.ndarray | None = None
    area_reason: str = ""
    raster: Any = None  # the footprint search's occupancy raster (reach_choice)


class _Timer:
    """Wall time per stage (reported) and this process's CPU time per stage (benchmarks: on a
    shared machine wall time includes waiting for a core)."""

    def __init__(self) -> None:
        self.t = time.perf_counter()
        self.c = time.process_time()
        self.ms: dict[str, float] = {}
        self.cpu: dict[str, float] = {}

    def lap(self, name: str) -> None:
        now, cnow = time.perf_counter(), time.process_time()
        self.ms[name] = self.ms.get(name, 0.0) + (now - self.t) * 1e3
        self.cpu[name] = self.cpu.get(name, 0.0) + (cnow - self.c) * 1e3
        self.t, self.c = now, cnow


def _boundary(pl: plane.Plane, p: AssessorParams, naive: bool = False) -> np.ndarray:
    # slices along the sensor frame's axes, as the paper's xy / yz / zx planes; "furthest"
    # measured in the fitted plane's coordinates (removes the depth noise across the plane)
    fn = boundary.boundary_indices_naive if naive else boundary.boundary_indices
    idx = fn(pl.points, p.boundary_slice_width, coords=pl.to_plane_coords(pl.points))
    return pl.points[idx]


def assess(
    points: np.ndarray,
    params: AssessorParams | None = None,
    compute_boundary: bool = False,
    naive_boundary: bool = False,
) -> Assessment:
    """Assess one cloud (``(N, 3)`` camera frame, NaN/inf allowed).

    Never raises for bad data: an empty, all-NaN, degenerate or plane-less cloud gives
    ``mode == 'hold'`` with the reason.  ``compute_boundary`` also runs Algorithm 1 on the
    target plane for visualisation (always run for ``area.method: paper``).
    """
    p = params or AssessorParams()
    tm = _Timer()
    t0 = tm.t
    out = Assessment()
    cam = RigidTransform(p.camera_to_base_translation, p.camera_to_base_rotation)
    pts_in = np.asarray(points)
    if pts_in.ndim != 2 or pts_in.shape[1] != 3:
        out.reason = f"cloud must be N x 3, got shape {pts_in.shape}"
        out.timing_ms = {"total": (time.perf_counter() - t0) * 1e3}
        return out
    out.input_points = int(pts_in.shape[0])
    # the points as (3, N) rows x, y, z from here on: every per-point pass reads contiguous
    # memory (the transposing copy is the only pass over the (N, 3) input)
    cols = plane.columns(pts_in)
    out.dropped_points = plane.count_invalid(pts_in, cols)
    tm.lap("finite")
    box_t = plane.passthrough_t(cols, p.passthrough_min, p.passthrough_max)
    del cols
    box = box_t.T  # (M, 3) view, for the voxel grid / Open3D baseline only
    tm.lap("passthrough")
    try:
        if box_t.shape[1] < 3:
            raise plane.PlaneError(
                f"{box_t.shape[1]} valid points in the pass-through box (of {out.input_points}, "
                f"{out.dropped_points} NaN/inf): need at least 3"
            )
        down = plane.voxel_downsample(box, p.voxel_size) if p.voxel_size > 0 else box
        tm.lap("voxel")
        if p.ransac_sample_points > 0 and p.voxel_size <= 0:
            planes = plane.extract_planes_sampled_t(
                box_t,
                p.ransac_distance_threshold,
                p.ransac_iterations,
                p.ransac_seed,
                p.plane_max_planes,
                p.plane_min_remaining_ratio,
                p.plane_min_inliers,
                p.ransac_sample_points,
            )
        elif p.ransac_sample_points > 0:
            planes = plane.extract_planes_sampled(
                down,
                p.ransac_distance_threshold,
                p.ransac_iterations,
                p.ransac_seed,
                p.plane_max_planes,
                p.plane_min_remaining_ratio,
                p.plane_min_inliers,
                p.ransac_sample_points,
            )
        else:
            planes = plane.extract_planes(
                down,
                p.ransac_distance_threshold,
                p.ransac_iterations,
                p.ransac_seed,
                p.plane_max_planes,
                p.plane_min_remaining_ratio,
                p.plane_min_inliers,
            )
        tm.lap("planes")
    except plane.PlaneError as exc:
        out.reason = f"no plane: {exc}"
        out.timing_ms = tm.ms | {"total": (time.perf_counter() - t0) * 1e3}
        return out
    if not planes:
        out.reason = f"no plane with >= {p.plane_min_inliers} inliers among {down.shape[0]} downsampled points"
        out.timing_ms = tm.ms | {"total": (time.perf_counter() - t0) * 1e3}
        return out
    out.plane_available = True

    evals = []
    for pl in planes:
        c_b = cam.points(pl.centroid)
        n_b = cam.vectors(pl.normal)
        h = height_check(c_b, n_b, p.height_base_height, p.height_tolerance, p.height_max_tilt_deg)
        evals.append(_Eval(pl, h, PlaneReport(n_b, c_b, pl.inlier_count, h.height_difference, h.tilt_deg)))
    tm.lap("height")
    order = sorted(range(len(evals)), key=lambda i: (not evals[i].height.available, -evals[i].plane.inlier_count))
    target = None
    for i in order:
        ev = evals[i]
        _area(ev, box_t, p, tm, naive_boundary)
        if ev.placement is not None:
            target = ev
            break
    if target is None:
        target = max(evals, key=lambda e: e.plane.inlier_count)
    out.plane = target.report
    out.other_planes = [e.report for e in evals if e is not target]
    out.height_available = target.height.available
    out.area_available = target.placement is not None
    if compute_boundary and target.boundary is None:
        target.boundary = _boundary(target.plane, p, naive_boundary)
        tm.lap("boundary")
    if out.area_available:
        fp = target.placement
        out.foot_position = cam.points(fp.position)
        out.foot_orientation = matrix_to_quat(cam.R @ fp.rotation)
        out.foot_corners = cam.points(fp.corners)
        out.foot_clearance = fp.clearance
    if out.switch_value:
        out.mode = MOBILE
        out.reason = f"drivable: {target.height.reason}; foot fits ({_clearance_text(out.foot_clearance)})"
    elif out.area_available:
        out.mode = INCHWORM
        out.reason = (
            f"not drivable ({target.height.reason}) but a foot fits ({_clearance_text(out.foot_clearance)}): inch-worm"
        )
    else:
        out.mode = HOLD
        out.reason = f"no foothold on {len(evals)} plane(s): {target.area_reason}"
    reach_choice.apply(out, target, evals, cam, p, tm)
    out.inlier_points = cam.points(target.plane.points)
    if target.boundary is not None:
        out.boundary_points = cam.points(target.boundary)
    out.candidate_rects = [cam.points(r) for r in target.rects]
    out.timing_ms = tm.ms | {"total": (time.perf_counter() - t0) * 1e3}
    out.cpu_ms = tm.cpu | {"total": sum(tm.cpu.values())}
    return out


def _clearance_text(c: float) -> str:
    return "clearance unknown" if not np.isfinite(c) else f"clearance {c * 100:.1f} cm"


def _area(ev: _Eval, box_t: np.ndarray, p: AssessorParams, tm: _Timer, naive_boundary: bool = False) -> None:
    pl = ev.plane
    if p.area_method == "paper":
        ev.boundary = _boundary(pl, p, naive_boundary)
        tm.lap("boundary")
        try:
            placement, rects = area.paper_area_check(
                ev.boundary,
                pl.centroid,
                pl.normal,
                p.foot_length,
                p.foot_width,
                p.area_tolerance,
                p.area_candidates,
                p.area_neighbors,
            )
        except area.AreaError as exc:
            ev.area_reason = str(exc)
            tm.lap("area")
            return
        ev.placement, ev.rects = placement, rects
        if placement is None:
            ev.area_reason = (
                f"none of {len(rects)} rectangles passed the paper check "
                f"(n={p.area_candidates}, m={p.area_neighbors}, "
                f"t={p.area_tolerance})"
            )
        tm.lap("area")
        return
    # footprint: the full-resolution points on this plane are the measured surface (denser
    # than the voxel centroids, whose spacing on an oblique plane leaves spurious empty
    # cells), evenly thinned when there are many; the other points seen over the plane
    # (clutter, a surface below seen through a hole) mark cells that are never bridged
    if pl.index is not None and p.voxel_size <= 0:
        # selected among the full-resolution points already (a point nearer an earlier
        # plane stays off this one: foreign)
        idx = pl.index
        near_mask = np.zeros(box_t.shape[1], dtype=bool)
        near_mask[idx] = True
    else:
        near_mask = np.abs(pl.normal @ box_t + pl.offset) <= p.ransac_distance_threshold
        idx = np.flatnonzero(near_mask)
    cap = _OCCUPANCY_POINTS if p.voxel_size > 0 else _OCCUPANCY_POINTS_FULL
    sub = idx[:: max(1, idx.size // cap)]
    if sub.size >= pl.points.shape[0]:
        uv = pl.to_plane_coords_t(np.take(box_t, sub, axis=1))
    else:
        uv = pl.to_plane_coords(pl.points)
    foreign_uv = None
    if p.foothold_max_gap > 0:
        far = np.flatnonzero(~near_mask)
        foreign_uv = pl.to_plane_coords_t(np.take(box_t, far[:: max(1, far.size // _FOREIGN_POINTS)], axis=1))
    try:
        fh, ev.raster = foothold.find_foothold(
            uv,
            p.foot_length,
            p.foot_width,
            p.foothold_cell_size,
            p.foothold_yaw_step_deg,
            p.foothold_min_clearance,
            p.foothold_fill_cells,
            max_gap=p.foothold_max_gap,
            foreign_uv=foreign_uv,
        )
    except foothold.FootholdError as exc:
        ev.area_reason = str(exc)
        tm.lap("area")
        return
    if fh is None:
        ev.area_reason = (
            f"no {p.foot_length} x {p.foot_width} m rectangle fits wholly on "
            f"the measured surface with clearance >= {p.foothold_min_clearance} m"
        )
        tm.lap("area")
        return
    c, s = np.cos(fh.yaw), np.sin(fh.yaw)
    x_axis = c * pl.u + s * pl.v
    rot = frame_from_axes(x_axis, pl.normal)
    center = pl.from_plane_coords(fh.center_uv)[0]
    ev.placement = area.FootPlacement(
        center, rot, area.rectangle_corners(center, rot, p.foot_length, p.foot_width), fh.clearance
    )
    for cuv, yaw, _ in fh.candidates:
        cc, ss = np.cos(yaw), np.sin(yaw)
        r = frame_from_axes(cc * pl.u + ss * pl.v, pl.normal)
        ev.rects.append(area.rectangle_corners(pl.from_plane_coords(cuv)[0], r, p.foot_length, p.foot_width))
    tm.lap("area")
