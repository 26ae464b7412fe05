"""Reach-aware foothold choice: a foothold the arm reaches from here, or after the shortest approach.

The foothold search (``foothold``) finds the placement of most clearance, wherever it is; the arm
reaches only a band ahead of the robot, at one yaw per position (``ara_inchworm.reach``: on this chain
the sideways offset and the yaw of a flat foot are coupled). Among the placements with the required
clearance this module picks, on the target plane's occupancy raster:

1. one the arm reaches now (rear foot standing, mobile configuration), at the yaw the arm reaches
   there; of those, the one of most clearance (first among those whose clearance lets the foot turn
   by the reach model's yaw tolerance: the jump's free yaw is bounded by the clearance);
2. otherwise the one that becomes reachable after the shortest straight approach along base +x,
   at most ``standing_edge_distance - wheel_contact_x - edge_margin`` (the front wheels stay on the
   measured standing surface with a margin); ``approach_distance`` is that distance;
3. otherwise none (``approach_distance`` NaN): the reason is the reach model's for the placement of
   most clearance.

``standing_edge_distance`` is where the measured standing surface ends ahead of the wheels (on the
lines y = +-wheel_contact_y, from the first measured cell along +x): its edge or the end of the view,
whichever comes first (the wheels may only go onto steel that was measured).

Plain NumPy on a raster and a precomputed reach table: no planner, no rclpy at import.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .foothold import Raster, rect_clearance


class ReachChoiceError(ValueError):
    """The reach table cannot be loaded or the parameters are unusable."""


@dataclass
class PlaneFrame:
    """A plane's coordinates in base_link: ``p = origin + u * a + v * b`` for plane coordinates (a, b)."""

    origin: np.ndarray
    u: np.ndarray
    v: np.ndarray
    normal: np.ndarray

    @classmethod
    def from_plane(cls, plane, cam) -> PlaneFrame:
        """From a ``plane.Plane`` (camera frame) and the camera -> base_link ``RigidTransform``."""
        return cls(cam.points(plane.centroid), cam.vectors(plane.u), cam.vectors(plane.v), cam.vectors(plane.normal))

    def to_base(self, uv: np.ndarray) -> np.ndarray:
        uv = np.atleast_2d(uv)
        return self.origin + uv[:, :1] * self.u + uv[:, 1:2] * self.v

    def to_uv(self, p: np.ndarray) -> np.ndarray:
        d = np.atleast_2d(p) - self.origin
        return np.stack([d @ self.u, d @ self.v], axis=1)


@dataclass
class ReachSettings:
    """The ``reach.*`` parameters (units as named)."""

    margin: float = 0.005  # [m] kept from the reachable region's border
    yaw_tolerance: float = 0.05  # [rad] the planner's free yaw
    foot_separation: float = 0.22  # [m] feet distance in the mobile configuration
    wheel_contact_x: float = 0.17  # [m] front wheel contacts ahead of base_link
    wheel_contact_y: float = 0.10  # [m] wheel contacts either side of base_link
    edge_margin: float = 0.01  # [m] front wheels stop this short of the standing surface's edge
    approach_step: float = 0.005  # [m] resolution of the approach distance
    candidate_step: float = 0.005  # [m] spacing of the foot centres tried
    table: str = ""  # reach table (.npz); empty: the one installed with ara_inchworm


@dataclass
class ReachChoice:
    """The chosen placement (plane coordinates) or why there is none."""

    found: bool
    approach_distance: float  # [m] 0 now, > 0 after that approach, NaN none
    reason: str
    center_uv: np.ndarray | None = None
    theta_uv: float = float("nan")  # [rad] foot x axis angle from the plane's u axis
    clearance: float = float("nan")
    yaw: float = float("nan")  # [rad] the foot's yaw in base_link (reach convention) where it lands
    tried: int = 0


@lru_cache(maxsize=4)
def reach_model(table: str, margin: float, yaw_tolerance: float, foot_separation: float):
    """The (cached) reach model: loaded once per table file and settings."""
    try:
        from ara_inchworm.reach import ReachError, ReachModel, ReachTable
    except ImportError as exc:  # a broken install: say what is missing
        raise ReachChoiceError(f"ara_inchworm (the reach model) is not importable: {exc}") from exc
    try:
        return ReachModel(
            ReachTable.load(table or None), foot_separation=foot_separation, margin=margin, yaw_tolerance=yaw_tolerance
        )
    except ReachError as exc:
        raise ReachChoiceError(str(exc)) from exc


def standing_edge_distance(raster: Raster, frame: PlaneFrame, wheel_y: float, max_x: float = 5.0) -> float:
    """[m] along base +x from base_link to where the measured surface ends on the wheel lines
    (y = +-``wheel_y``), from the first measured cell on; NaN when a line meets no measured cell."""
    step = raster.cell * 0.5
    xs = np.arange(0.0, max_x, step)
    out = []
    for y in (wheel_y, -wheel_y):
        # the line on the plane under base (x, y): move along the plane's own direction of base +x
        p0 = _on_plane(frame, np.array([0.0, y, 0.0]))
        ex = np.array([1.0, 0.0, 0.0]) - frame.normal * float(frame.normal[0])
        n = np.linalg.norm(ex)
        if n < 0.3:  # a plane steeper than ~70 deg: no wheel line on it
            return float("nan")
        ex /= n
        pts = p0 + xs[:, None] * ex
        occ = raster.is_occupied(frame.to_uv(pts))
        idx = np.flatnonzero(occ)
        if idx.size == 0:
            return float("nan")
        first = idx[0]
        gaps = np.flatnonzero(~occ[first:])
        end = first + (gaps[0] if gaps.size else len(occ) - first)
        out.append(float(pts[end - 1] @ np.array([1.0, 0.0, 0.0])))
    return min(out)


def _on_plane(frame: PlaneFrame, p: np.ndarray) -> np.ndarray:
    """The point of the plane below/above ``p`` along base z (or the nearest one for a steep plane)."""
    n = frame.normal
    d = float((frame.origin - p) @ n)
    if abs(n[2]) > 0.3:
        return p + np.array([0.0, 0.0, d / n[2]])
    return p + n * d


def _coarse_clearance(
    raster: Raster, centers: np.ndarray, thetas: np.ndarray, length: float, width: float
) -> np.ndarray:
    """A quick clearance [m] of many rectangles, the EDT at samples one cell apart less the raster's
    discretisation: optimistic by at most what lies between the samples; the chosen ones are verified
    exactly (``foothold.rect_clearance``)."""
    spacing = raster.cell
    nl = max(2, int(math.ceil(length / spacing)) + 1)
    nw = max(2, int(math.ceil(width / spacing)) + 1)
    a, b = np.meshgrid(np.linspace(-length / 2, length / 2, nl), np.linspace(-width / 2, width / 2, nw))
    a, b = a.ravel(), b.ravel()
    c, s = np.cos(thetas)[:, None], np.sin(thetas)[:, None]
    u = centers[:, :1] + a * c - b * s
    v = centers[:, 1:2] + a * s + b * c
    col = np.rint((u - raster.origin[0]) / raster.cell).astype(np.intp)
    row = np.rint((v - raster.origin[1]) / raster.cell).astype(np.intp)
    h, w = raster.edt.shape
    inside = (col >= 0) & (col < w) & (row >= 0) & (row < h)
    # one gather from the EDT where measured, -1 where not (and outside the raster)
    value = np.where(raster.occupied, raster.edt, -1.0).ravel()
    e = np.where(inside, value[np.where(inside, row * w + col, 0)], -1.0)
    return e.min(axis=1) - raster.cell * (math.sqrt(0.5) + 0.5)


def choose(
    raster: Raster,
    frame: PlaneFrame,
    length: float,
    width: float,
    min_clearance: float,
    model,
    max_approach: float,
    settings: ReachSettings,
    fallback_uv=None,
    fallback_theta: float | None = None,
    verify: int = 6,
) -> ReachChoice:
    """The reach-aware placement on ``raster`` (see the module docstring).

    ``model``: an ``ara_inchworm.reach.ReachModel``; ``max_approach`` [m] (NaN or < 0: none allowed);
    ``fallback_uv`` / ``fallback_theta``: the placement of most clearance, whose reach reason is given
    when nothing is reachable.
    """
    n = frame.normal / np.linalg.norm(frame.normal)
    half_min = 0.5 * min(length, width) + min_clearance
    k = max(1, int(round(settings.candidate_step / raster.cell)))
    rows, cols = np.nonzero(raster.edt >= half_min)
    sel = (rows % k == 0) & (cols % k == 0)
    rows, cols = rows[sel], cols[sel]
    if rows.size == 0:
        return ReachChoice(
            False, float("nan"), f"no {length} x {width} m foot fits with clearance >= {min_clearance} m"
        )
    uv = raster.origin + np.stack([cols, rows], axis=1) * raster.cell
    pts = frame.to_base(uv)
    fam, es, et = model.family_axes_in(n)
    if fam is None:
        r = model.query(pts[0], None, n)
        return ReachChoice(False, float("nan"), r.reason)
    dmax = max_approach if (math.isfinite(max_approach) and max_approach > 0) else 0.0
    here = None  # the evaluation at d = 0, when already made
    if fam == "level":
        # only centres the arm can reach after an approach of at most dmax (cheap: the table's s range)
        _, s_all, _, in_table = model.family_coords(pts, fam)
        near = s_all - dmax <= float(model.table.families[("rear", fam)].s[-1])
        uv, pts, in_table = uv[near], pts[near], in_table[near]
        # reachable now: only centres inside the table's grid can be (evaluate is per point)
        ok0, yaw0 = np.zeros(len(pts), bool), np.full(len(pts), np.nan)
        box = np.flatnonzero(in_table)
        if box.size:
            ok0[box], yaw0[box], _ = model.evaluate(pts[box], n, reasons=False)
        here = (ok0, yaw0)
    au, av = float(es @ frame.u), float(es @ frame.v)
    bu, bv = float(et @ frame.u), float(et @ frame.v)
    ds = np.arange(0.0, dmax + 1e-9, settings.approach_step)
    tried = 0
    # The planner is handed a free yaw of clearance / (half the foot's diagonal) (the switching controller
    # keeps the turned foot on the checked surface); the reach table's yaw is good to the planner's
    # yaw_tolerance less the model's yaw_margin. First a placement whose clearance allows that much
    # turning, then (none, now or after any approach) one that just fits.
    r_foot = 0.5 * math.hypot(length, width)
    yaw_clear = max(0.0, settings.yaw_tolerance - getattr(model, "yaw_margin", 0.0)) * r_foot
    seen: dict[float, tuple] = {}  # per approach distance: (idx, yaw, theta, clr), for both passes

    def reached(d: float):
        if d not in seen:
            if d == 0.0 and here is not None:
                ok, yaw = here
            else:
                ok, yaw, _ = model.evaluate(pts - np.array([d, 0.0, 0.0]), n, reasons=False)
            idx = np.flatnonzero(ok)
            # the foot's x axis at the reached yaw, in plane coordinates (e_s, e_t lie in the plane)
            cy, sy = np.cos(yaw[idx]), np.sin(yaw[idx])
            theta = np.arctan2(cy * av + sy * bv, cy * au + sy * bu)
            seen[d] = (idx, yaw, theta, _coarse_clearance(raster, uv[idx], theta, length, width))
        return seen[d]

    for need in dict.fromkeys((max(min_clearance, yaw_clear), min_clearance)):
        for d in ds if len(pts) else ():
            d = float(d)
            idx, yaw, theta, clr = reached(d)
            if idx.size == 0:
                continue
            order = np.argsort(-clr)
            for j in order[:verify]:
                if clr[j] < need:
                    break
                tried += 1
                exact = rect_clearance(raster, uv[idx[j]], float(theta[j]), length, width)
                if exact >= need:
                    return ReachChoice(
                        True,
                        float(d),
                        "reachable now" if d == 0 else f"reachable after a {d:.3f} m approach",
                        uv[idx[j]].copy(),
                        float(theta[j]),
                        float(exact),
                        float(yaw[idx[j]]),
                        tried,
                    )
    # nothing: the reason at the foot centre nearest ahead (laterally within the table's range if any),
    # after the whole allowed approach; else that of the placement of most clearance
    all_uv = raster.origin + np.stack([cols, rows], axis=1) * raster.cell
    all_pts = frame.to_base(all_uv) - np.array([dmax, 0.0, 0.0])
    if len(all_pts):
        central = np.abs(all_pts[:, 1]) <= 0.03
        pick = np.flatnonzero(central) if central.any() else np.arange(len(all_pts))
        r = model.query(all_pts[pick[int(np.argmin(all_pts[pick, 0]))]], None, n)
    else:
        p0 = frame.to_base(np.asarray(fallback_uv))[0]
        x = math.cos(fallback_theta or 0.0) * frame.u + math.sin(fallback_theta or 0.0) * frame.v
        r = model.query(p0, model.yaw_of(x, n), n)
    where = f"even after an approach of {dmax:.3f} m" if dmax > 0 else "and no approach allowed"
    return ReachChoice(False, float("nan"), f"no foothold the arm reaches {where}: {r.reason}", tried=tried)


def apply(out, target, evals, cam, p, tm=None) -> None:
    """The assessment's reach step (called by ``assessment.assess`` once the mode is decided).

    Fills ``out.standing_edge_distance`` (from the drivable plane of most inliers) and
    ``out.approach_distance``; in ``inchworm`` mode replaces the placement of most clearance by the
    reach-aware one, or turns the mode to ``hold`` with the reach model's reason. ``mobile``: 0 (the
    robot drives on, nothing to approach); ``hold``: NaN. ``reach.method: none``: the placement of most
    clearance, approach 0 in ``inchworm`` mode (no reach check).
    """
    from .area import rectangle_corners
    from .assessment import HOLD, INCHWORM, MOBILE
    from .geometry import frame_from_axes, matrix_to_quat

    nan = float("nan")
    out.approach_distance = nan
    out.standing_edge_distance = nan
    stand = [e for e in evals if e.height.available and getattr(e, "raster", None) is not None]
    if stand:
        s = max(stand, key=lambda e: e.plane.inlier_count)
        out.standing_edge_distance = standing_edge_distance(
            s.raster, PlaneFrame.from_plane(s.plane, cam), p.reach_wheel_contact_y
        )
    if out.mode == MOBILE or (out.mode == INCHWORM and p.reach_method == "none"):
        out.approach_distance = 0.0
    if out.mode != INCHWORM or p.reach_method == "none":
        return
    settings = ReachSettings(
        p.reach_margin,
        p.reach_yaw_tolerance,
        p.reach_foot_separation,
        p.reach_wheel_contact_x,
        p.reach_wheel_contact_y,
        p.reach_edge_margin,
        p.reach_approach_step,
        p.reach_candidate_step,
        p.reach_table,
    )
    try:
        model = reach_model(settings.table, settings.margin, settings.yaw_tolerance, settings.foot_separation)
    except ReachChoiceError as exc:
        out.mode = HOLD
        out.reason = f"{out.reason}; but the arm's reach is unknown ({exc}): hold"
        return
    frame = PlaneFrame.from_plane(target.plane, cam)
    edge = out.standing_edge_distance
    max_app = edge - settings.wheel_contact_x - settings.edge_margin if math.isfinite(edge) else 0.0
    fp = target.placement
    raster = getattr(target, "raster", None)
    x_cam = fp.rotation[:, 0]
    fb_uv = target.plane.to_plane_coords(fp.position[None, :])[0]
    fb_theta = math.atan2(float(x_cam @ target.plane.v), float(x_cam @ target.plane.u))
    if raster is None:  # area.method paper: no raster to search; its own placement, checked
        n = frame.normal
        r = model.query(frame.to_base(fb_uv)[0], model.yaw_of(cam.vectors(x_cam), n), n)
        choice = ReachChoice(
            r.reachable,
            0.0 if r.reachable else nan,
            "reachable now" if r.reachable else f"the paper placement is out of reach: {r.reason}",
        )
    else:
        choice = choose(
            raster,
            frame,
            p.foot_length,
            p.foot_width,
            p.foothold_min_clearance,
            model,
            max_app,
            settings,
            fallback_uv=fb_uv,
            fallback_theta=fb_theta,
        )
    if tm is not None:
        tm.lap("reach")
    if not choice.found:
        out.mode = HOLD
        edge_txt = "not measured" if not math.isfinite(edge) else f"{edge:.3f} m ahead"
        out.reason = f"a foot fits but {choice.reason} (standing edge {edge_txt}): hold"
        return
    out.approach_distance = choice.approach_distance
    if choice.center_uv is not None:
        center = frame.to_base(choice.center_uv)[0]
        x = math.cos(choice.theta_uv) * frame.u + math.sin(choice.theta_uv) * frame.v
        rot = frame_from_axes(x, frame.normal)
        out.foot_position = center
        out.foot_orientation = matrix_to_quat(rot)
        out.foot_corners = rectangle_corners(center, rot, p.foot_length, p.foot_width)
        out.foot_clearance = choice.clearance
    out.reason = f"{out.reason}; {choice.reason}"


__all__ = [
    "PlaneFrame",
    "ReachChoice",
    "ReachChoiceError",
    "ReachSettings",
    "apply",
    "choose",
    "reach_model",
    "standing_edge_distance",
]
