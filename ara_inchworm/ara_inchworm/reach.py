"""Where the arm can set a flat foot: a precomputed reach table and its query (plain NumPy).

The table (``data/reach_table.npz``, regenerated from the URDF by ``ara-reach-table``, see
:mod:`ara_inchworm.reach_table`) holds, for each standing foot and surface family, on a grid of plane
offset ``c``, in-plane distance ``s`` and lateral offset ``t``: whether the planner finds a pre-contact
pose with a collision-free straight approach there (its own ``find_goals`` test, from ``P_CONV``, in the
scene the ``inchworm_planner`` node builds), and the foot yaw it reached. Coordinates are those of the
standing foot's URDF frame (the arm reaches towards its -x):

- family ``level`` (normal within ``tilt_tolerance`` of the standing sole's z): ``n = +z``,
  ``c`` = height of the foot above the standing sole, ``s`` = distance ahead (the reach direction);
- family ``wall`` (a surface facing the robot): ``n = +x_urdf``, ``c = n . p`` = minus the distance of
  the wall ahead, ``s`` = height of the foot on it.

In both, ``t`` is lateral (``e_t = n x e_s``) and the yaw of a foot is the angle of its x axis
(perception's ``foot.length``) from ``e_s`` towards ``e_t``, modulo pi (the foot is symmetric). On
this chain the lateral offset and the yaw of a flat foot are coupled: at each (c, s, t) one yaw band
is reachable, and the planner frees the yaw only within its ``yaw_tolerance`` (0.05 rad), so a
foothold is reachable when its yaw lies within ``yaw_tolerance - yaw_margin`` of the table's yaw there.

Each (c, t) line's reachable run of s is stored with its ends refined between the grid cells; a query
is reachable when it lies within the run shrunk by ``margin`` on every bracketing line (and on the
lines within ``margin`` laterally), no grid cell of the run next to it is unreachable, and the yaws of
the cells around it lie on one IK branch (within ``yaw_branch``; the yaw is interpolated modulo pi);
otherwise the result says why (``"beyond reach 0.432 m at dz -0.070 m"``, in the standing foot's frame).
Importing this module pulls NumPy only: perception queries it per assessment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .paths import share_path

REAR, FRONT = "rear", "front"
LEVEL, WALL = "level", "wall"
#: The table shipped with the package (in a source tree or an installed share/ara_inchworm/data).
DEFAULT_TABLE = "reach_table.npz"

# Family frames in the standing foot's URDF frame: (normal n, in-plane e_s); e_t = n x e_s.
FAMILY_AXES = {
    LEVEL: (np.array([0.0, 0.0, 1.0]), np.array([-1.0, 0.0, 0.0])),
    WALL: (np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])),
}


class ReachError(ValueError):
    """The reach table is missing or malformed, or a query is not well formed."""


def family_frame(family: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(n, e_s, e_t) of a surface family in the standing foot's URDF frame."""
    n, es = FAMILY_AXES[family]
    return n, es, np.cross(n, es)


def urdf_in_foot(standing: str) -> np.ndarray:
    """Rotation of the standing foot's URDF frame in its robot-aligned frame (x forward, z up).

    The rear foot's URDF x points backwards (the arm reaches forwards), the front foot's forwards."""
    return np.diag([-1.0, -1.0, 1.0]) if standing == REAR else np.eye(3)


def wrap_half_turn(a):
    """Angle(s) wrapped to [-pi/2, pi/2): the foot rectangle is the same turned by pi."""
    return (np.asarray(a, float) + math.pi / 2) % math.pi - math.pi / 2


@dataclass
class Family:
    """One grid of the table: axes (ascending) and per cell reachability and yaw [rad]."""

    c: np.ndarray
    s: np.ndarray
    t: np.ndarray
    reach: np.ndarray  # (len c, len s, len t) bool
    yaw: np.ndarray  # (len c, len s, len t) float, NaN where not reachable
    s_near: np.ndarray  # (len c, len t) [m] nearest reachable s of each line, refined (NaN: none)
    s_far: np.ndarray  # (len c, len t) [m] furthest reachable s of each line, refined (NaN: none)


@dataclass
class ReachTable:
    """The reach table: families keyed ``(standing, family)`` and what it was generated with."""

    families: dict[tuple[str, str], Family]
    meta: dict = field(default_factory=dict)

    def save(self, path: str | Path) -> None:
        arrays = {}
        for (st, fam), f in self.families.items():
            for k in ("c", "s", "t", "reach", "yaw", "s_near", "s_far"):
                arrays[f"{st}.{fam}.{k}"] = getattr(f, k)
        arrays["meta"] = np.array(repr(self.meta))
        np.savez_compressed(path, **arrays)

    @classmethod
    def load(cls, path: str | Path | None = None) -> ReachTable:
        """Read a table (default: the one shipped with the package). Raises ReachError."""
        p = Path(path) if path is not None else share_path("data", DEFAULT_TABLE)
        try:
            with np.load(p, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except (OSError, ValueError) as exc:
            raise ReachError(f"cannot read the reach table {p}: {exc} (regenerate it with ara-reach-table)") from exc
        fams = {}
        for key in data:
            parts = key.split(".")
            if len(parts) == 3 and parts[2] == "reach":
                st, fam = parts[0], parts[1]
                try:
                    f = Family(
                        *(np.asarray(data[f"{st}.{fam}.{k}"]) for k in ("c", "s", "t")),
                        data[key].astype(bool),
                        data[f"{st}.{fam}.yaw"].astype(float),
                        data[f"{st}.{fam}.s_near"].astype(float),
                        data[f"{st}.{fam}.s_far"].astype(float),
                    )
                except KeyError as exc:
                    raise ReachError(f"reach table {p}: {key} without {exc}") from exc
                if (
                    f.reach.shape != (len(f.c), len(f.s), len(f.t))
                    or f.yaw.shape != f.reach.shape
                    or f.s_far.shape != (len(f.c), len(f.t))
                    or f.s_near.shape != f.s_far.shape
                ):
                    raise ReachError(f"reach table {p}: {st}.{fam} arrays disagree in shape")
                fams[(st, fam)] = f
        if not fams:
            raise ReachError(f"reach table {p} holds no family")
        meta = {}
        if "meta" in data:
            try:
                import ast

                meta = ast.literal_eval(str(data["meta"]))
            except (ValueError, SyntaxError):
                meta = {}
        return cls(fams, meta)


@dataclass
class ReachResult:
    """Outcome of one query: ``reachable``, the reason when not, and what the table says there."""

    reachable: bool
    reason: str
    yaw: float = float("nan")  # [rad] the yaw the arm reaches at this point (frame of the query)
    family: str = ""
    c: float = float("nan")  # [m] the plane's offset in the family's coordinates (height / wall distance)
    s: float = float("nan")  # [m]
    t: float = float("nan")  # [m]
    s_max: float = float("nan")  # [m] furthest reachable s at this (c, t), NaN if none


@dataclass
class ReachModel:
    """Queries of a :class:`ReachTable` for a foot on a plane given in ``base_link`` or a foot frame.

    ``foot_separation`` [m] places the feet at -/+ half of it on base_link's x (the mobile
    configuration); ``margin`` [m] is kept from the reachable region's border in s and t;
    ``yaw_tolerance`` [rad] is the planner's free yaw, ``yaw_margin`` [rad] kept inside it;
    ``tilt_tolerance`` [rad] is how far a plane's normal may be from a family's; ``yaw_branch`` [rad] is
    the largest spread of the yaws of the cells around a point that still counts as one IK branch (a
    wider one: no yaw in between is known to be reachable).
    """

    table: ReachTable
    foot_separation: float = 0.22
    margin: float = 0.005
    yaw_tolerance: float = 0.05
    yaw_margin: float = 0.01
    tilt_tolerance: float = math.radians(15.0)
    yaw_branch: float = 0.5  # [rad] largest yaw spread of the cells around a point on one IK branch

    @classmethod
    def default(cls, **kw) -> ReachModel:
        """The model of the table shipped with the package."""
        return cls(ReachTable.load(), **kw)

    def __post_init__(self):
        for name in ("foot_separation", "margin", "yaw_tolerance", "yaw_margin", "tilt_tolerance", "yaw_branch"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ReachError(f"{name} must be a finite number >= 0, got {v!r}")
        # per (c, t) line: the reachable run [near, far] shrunk by the margin, and taken over the lines
        # within the margin laterally (a point counts when its neighbours within the margin do)
        self._lines = {}
        for key, f in self.table.families.items():
            kt = _cells(f.t, self.margin)
            near = _spread(f.s_near, kt, np.maximum) + self.margin
            far = _spread(f.s_far, kt, np.minimum) - self.margin
            any_cell = f.reach.any(axis=1)
            first = np.where(any_cell, f.reach.argmax(axis=1), -1)
            last = np.where(any_cell, len(f.s) - 1 - f.reach[:, ::-1, :].argmax(axis=1), -1)
            self._lines[key] = (near, far, first, last)

    # ---- frames -------------------------------------------------------------------------------------
    def to_urdf(self, points, standing: str = REAR, frame: str = "base_link") -> np.ndarray:
        """Points (N, 3) or vectors in ``frame`` (``base_link`` or ``foot``: the standing foot's
        robot-aligned sole frame) -> the standing foot's URDF frame."""
        p = np.asarray(points, float)
        r = urdf_in_foot(standing)
        if frame == "base_link":
            x0 = 0.5 * self.foot_separation * (-1.0 if standing == REAR else 1.0)
            p = p - np.array([x0, 0.0, 0.0])
        elif frame != "foot":
            raise ReachError(f"frame must be 'base_link' or 'foot', got {frame!r}")
        return p @ r  # r is its own transpose: foot -> urdf is r^T

    def family_coords(self, positions, family: str, standing: str = REAR, frame: str = "base_link"):
        """(c, s, t, in_table): the points' coordinates along ``family``'s axes (normal, reach
        direction, lateral) and whether each lies inside the family's grid. A point outside the grid
        is never reachable (``evaluate`` says so too, at more cost)."""
        f = self.table.families[(standing, family)]
        n, es, et = family_frame(family)
        pu = self.to_urdf(np.atleast_2d(np.asarray(positions, float)), standing, frame)
        c, s, t = pu @ n, pu @ es, pu @ et
        inside = (c >= f.c[0]) & (c <= f.c[-1]) & (t >= f.t[0]) & (t <= f.t[-1]) & (s >= f.s[0]) & (s <= f.s[-1])
        return c, s, t, inside

    def _vec_to_urdf(self, v, standing: str) -> np.ndarray:
        return np.asarray(v, float) @ urdf_in_foot(standing)

    def family_axes_in(self, normal, standing: str = REAR, frame: str = "base_link"):
        """(family, e_s, e_t) of the plane with ``normal`` (in ``frame``), the yaw reference axes
        expressed in ``frame`` and projected onto the plane; (None, None, None) outside the families."""
        n_in = np.asarray(normal, float)
        n_in = n_in / np.linalg.norm(n_in)
        fam = self.family_of(self._vec_to_urdf(n_in, standing), standing)
        if fam is None:
            return None, None, None
        _, es, _ = family_frame(fam)
        r = urdf_in_foot(standing)
        es_f = r @ es  # URDF -> foot / base_link (parallel axes)
        es_f = es_f - n_in * float(es_f @ n_in)
        es_f /= np.linalg.norm(es_f)
        return fam, es_f, np.cross(n_in, es_f)

    def yaw_of(self, x_axis, normal, standing: str = REAR, frame: str = "base_link") -> float:
        """The yaw (this module's convention) of a foot whose x axis is ``x_axis`` on the plane."""
        fam, es, et = self.family_axes_in(normal, standing, frame)
        if fam is None:
            return float("nan")
        x = np.asarray(x_axis, float)
        return float(wrap_half_turn(math.atan2(float(x @ et), float(x @ es))))

    def axis_of(self, yaw: float, normal, standing: str = REAR, frame: str = "base_link") -> np.ndarray | None:
        """The x axis (unit, in ``frame``) of a foot at ``yaw`` on the plane with ``normal``."""
        fam, es, et = self.family_axes_in(normal, standing, frame)
        if fam is None:
            return None
        return math.cos(yaw) * es + math.sin(yaw) * et

    def family_of(self, normal_urdf: np.ndarray, standing: str) -> str | None:
        """The family whose normal lies within ``tilt_tolerance`` of ``normal_urdf`` (or None)."""
        n = np.asarray(normal_urdf, float)
        n = n / np.linalg.norm(n)
        for fam in (LEVEL, WALL):
            if (standing, fam) not in self.table.families:
                continue
            if float(n @ FAMILY_AXES[fam][0]) >= math.cos(self.tilt_tolerance):
                return fam
        return None

    # ---- queries ------------------------------------------------------------------------------------
    def query(self, position, yaw: float | None, normal, standing: str = REAR, frame: str = "base_link") -> ReachResult:
        """Whether a flat foot centred at ``position`` (on the plane with ``normal``, both in ``frame``)
        with its x axis at ``yaw`` can be set there; ``yaw`` None: at whatever yaw the arm reaches.

        ``yaw`` is measured about the normal from the reach direction (base +x for the rear foot
        standing on a level plane, up on a wall) towards normal x that direction, modulo pi.
        """
        p = np.asarray(position, float).reshape(1, 3)
        if not np.all(np.isfinite(p)):
            raise ReachError(f"position {position!r} is not 3 finite numbers")
        y = None if yaw is None else np.array([float(yaw)])
        res = self.query_many(p, y, normal, standing, frame)
        return res[0]

    def query_many(self, positions, yaws, normal, standing: str = REAR, frame: str = "base_link") -> list[ReachResult]:
        """:meth:`query` for N positions (N, 3) on one plane; ``yaws`` (N,) or None."""
        ok, yaw_c, info = self.evaluate(positions, normal, standing, frame)
        out = []
        for i in range(len(ok)):
            fam, c, s, t, smax, why = (v[i] if isinstance(v, (list, np.ndarray)) else v for v in info)
            if not ok[i]:
                out.append(ReachResult(False, why, float("nan"), fam, c, s, t, smax))
                continue
            if yaws is not None:
                dy = float(wrap_half_turn(float(yaws[i]) - yaw_c[i]))
                lim = self.yaw_tolerance - self.yaw_margin
                if abs(dy) > lim:
                    off, ref = self._ref(standing, frame)
                    why = (
                        f"yaw {float(wrap_half_turn(yaws[i])):+.3f} rad: at {_where(fam, c, s, t, off, ref)} "
                        f"the arm sets a foot at yaw {yaw_c[i]:+.3f} +- {lim:.3f} rad"
                    )
                    out.append(ReachResult(False, why, float(yaw_c[i]), fam, c, s, t, smax))
                    continue
            out.append(ReachResult(True, "reachable", float(yaw_c[i]), fam, c, s, t, smax))
        return out

    def evaluate(self, positions, normal, standing: str = REAR, frame: str = "base_link", reasons: bool = True):
        """Vectorised core of the queries: (reachable (N,) bool, yaw there (N,) [rad] in the query's
        convention, info) where info = (family, c, s, t, s_max, reason) with per-point arrays/lists
        (``reasons`` False: s_max and the reasons are not computed, info holds NaN / empty strings)."""
        if standing not in (REAR, FRONT):
            raise ReachError(f"standing must be {REAR!r} or {FRONT!r}, got {standing!r}")
        pts = np.atleast_2d(np.asarray(positions, float))
        n_in = np.asarray(normal, float)
        if pts.shape[1] != 3 or n_in.shape != (3,) or not np.all(np.isfinite(n_in)) or np.linalg.norm(n_in) < 1e-9:
            raise ReachError(f"need positions (N, 3) and a non-zero normal (3,), got {pts.shape} and {n_in!r}")
        n_count = len(pts)
        pu = self.to_urdf(pts, standing, frame)
        nu = self._vec_to_urdf(n_in / np.linalg.norm(n_in), standing)
        nan = np.full(n_count, np.nan)
        fam = self.family_of(nu, standing)
        if fam is None:
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(nu[2])))))
            why = (
                f"surface tilted {tilt:.0f} deg from the standing sole: the arm's reach table covers level "
                f"(+-{math.degrees(self.tilt_tolerance):.0f} deg) and facing-wall surfaces"
            )
            return np.zeros(n_count, bool), nan, (fam or "", nan, nan, nan, nan, [why] * n_count)
        f = self.table.families[(standing, fam)]
        n, es, et = family_frame(fam)
        c, s, t = pu @ n, pu @ es, pu @ et
        near, far, first, last = self._lines[(standing, fam)]
        ok = (c >= f.c[0]) & (c <= f.c[-1]) & (t >= f.t[0]) & (t <= f.t[-1])
        yaw = np.zeros(n_count)
        wsum = np.zeros(n_count)
        # the yaws around the point, unwrapped against the first one (modulo pi); cells on different IK
        # branches (a spread beyond ``yaw_branch``) give no yaw the arm reaches in between
        y_ref = np.full(n_count, np.nan)
        y_lo = np.full(n_count, np.inf)
        y_hi = np.full(n_count, -np.inf)
        ic, wc = _bracket(f.c, c)
        it, wt = _bracket(f.t, t)
        js, ws = _bracket(f.s, s)
        for dc in (0, 1):
            for dt in (0, 1):
                a, k = np.minimum(ic + dc, len(f.c) - 1), np.minimum(it + dt, len(f.t) - 1)
                w = (wc if dc else 1 - wc) * (wt if dt else 1 - wt)
                used = w > 1e-9
                lo, hi = near[a, k], far[a, k]
                line_ok = (s >= lo) & (s <= hi)  # NaN (no run): False
                # cells inside the line's run must be reachable (a gap in the run)
                j0, j1 = js, js + 1
                f0, l0 = first[a, k], last[a, k]
                for jj in (j0, j1):
                    inside_run = (jj >= f0) & (jj <= l0)
                    line_ok &= ~inside_run | f.reach[a, np.clip(jj, 0, len(f.s) - 1), k]
                ok &= line_ok | ~used
                # the yaw along the line, cells clamped into the run (the refined ends beyond them)
                ja = np.clip(j0, np.maximum(f0, 0), np.maximum(l0, 0))
                jb = np.clip(j1, np.maximum(f0, 0), np.maximum(l0, 0))
                ya, yb = f.yaw[a, ja, k], f.yaw[a, jb, k]
                ya = np.where(np.isfinite(ya), ya, yb)
                yb = np.where(np.isfinite(yb), yb, ya)
                dab = wrap_half_turn(yb - ya)
                y = ya + dab * np.where(ja == jb, 0.0, ws)
                good = used & np.isfinite(y)
                y_ref = np.where(np.isnan(y_ref) & good, y, y_ref)
                y = np.where(good, y_ref + wrap_half_turn(y - y_ref), 0.0)
                for v in (ya, yb):
                    vv = np.where(good & np.isfinite(v), y_ref + wrap_half_turn(v - y_ref), np.nan)
                    y_lo = np.where(np.isfinite(vv), np.minimum(y_lo, vv), y_lo)
                    y_hi = np.where(np.isfinite(vv), np.maximum(y_hi, vv), y_hi)
                yaw += np.where(good, y * w, 0.0)
                wsum += np.where(good, w, 0.0)
        branch_jump = (y_hi - y_lo) > self.yaw_branch
        ok &= ~branch_jump
        # e_s and e_t are physical directions: the table's yaw is the query's (see family_axes_in)
        yaw = np.where(wsum > 0, wrap_half_turn(yaw / np.maximum(wsum, 1e-12)), np.nan)
        inside = (c >= f.c[0]) & (c <= f.c[-1]) & (t >= f.t[0]) & (t <= f.t[-1])
        if not reasons:
            return ok, yaw, (fam, c, s, t, nan, [""] * n_count)
        lines = self._lines[(standing, fam)]
        smax = self._s_max(f, lines, c, t)
        off, ref = self._ref(standing, frame)
        why = []
        for i in range(n_count):
            if ok[i]:
                why.append("reachable")
                continue
            if branch_jump[i] and inside[i] and math.isfinite(smax[i]) and smax[i] >= s[i]:
                why.append(
                    f"{_where(fam, c[i], s[i], t[i], off, ref)}: the arm's foot yaw changes branch here "
                    f"({y_lo[i]:+.2f}..{y_hi[i]:+.2f} rad in the reach table's cells around it)"
                )
                continue
            why.append(self._reason(fam, f, lines, c[i], s[i], t[i], smax[i], inside[i], off, ref))
        return ok, yaw, (fam, c, s, t, smax, why)

    def s_limits(self, normal, position, standing: str = REAR, frame: str = "base_link") -> tuple[float, float]:
        """(nearest, furthest) reachable s [m] (with the margin) at the plane and lateral offset of
        ``position``; NaN, NaN when none."""
        _, _, (fam, c, s, t, smax, _) = self.evaluate(
            np.asarray(position, float).reshape(1, 3), normal, standing, frame
        )
        if not fam:
            return float("nan"), float("nan")
        lo = self._s_edge(self.table.families[(standing, fam)], self._lines[(standing, fam)], c, t, last=False)
        return float(lo[0]), float(smax[0])

    # ---- helpers ----------------------------------------------------------------------------------------
    def _ref(self, standing: str, frame: str) -> tuple[float, str]:
        """How far the frame's origin lies behind the standing foot along the reach direction, its name."""
        if frame == "base_link":
            return 0.5 * self.foot_separation, "base_link"
        return 0.0, f"the {standing} foot"

    def _s_max(self, f: Family, lines, c, t) -> np.ndarray:
        return self._s_edge(f, lines, c, t, last=True)

    def _s_edge(self, f: Family, lines, c, t, last: bool) -> np.ndarray:
        """The margin-shrunk end of the reachable run at (c, t): the worst of the bracketing lines."""
        near, far, _, _ = lines
        c = np.atleast_1d(c)
        t = np.atleast_1d(t)
        ic, wc = _bracket(f.c, c)
        it, wt = _bracket(f.t, t)
        out = np.full(len(c), np.nan)
        for i in range(len(c)):
            if not (f.c[0] <= c[i] <= f.c[-1] and f.t[0] <= t[i] <= f.t[-1]):
                continue
            vals = []
            for dc in (0, 1):
                for dt in (0, 1):
                    w = (wc[i] if dc else 1 - wc[i]) * (wt[i] if dt else 1 - wt[i])
                    if w > 1e-9:
                        vals.append(
                            (far if last else near)[min(ic[i] + dc, len(f.c) - 1), min(it[i] + dt, len(f.t) - 1)]
                        )
            vals = np.array(vals)
            if np.all(np.isfinite(vals)):
                out[i] = vals.min() if last else vals.max()
        return out

    def _reason(self, fam, f, lines, c, s, t, smax, inside, off: float = 0.0, ref: str = "the standing foot") -> str:
        """Why (c, s, t) is not reachable; distances ahead are given from ``ref``, ``off`` [m] behind the
        standing foot along the reach direction (base_link: half the feet's separation)."""
        where = _where(fam, c, s, t, off, ref)
        if not (f.c[0] <= c <= f.c[-1]):
            if fam == LEVEL:
                return f"{where}: dz {c:+.3f} m is outside the reach table's [{f.c[0]:+.3f}, {f.c[-1]:+.3f}] m"
            return (
                f"{where}: a wall {-c - off:.3f} m ahead is outside the reach table's "
                f"{-f.c[-1] - off:.3f}-{-f.c[0] - off:.3f} m"
            )
        if not (f.t[0] <= t <= f.t[-1]):
            return f"{where}: lateral offset {t:+.3f} m beyond the reach table's +-{f.t[-1]:.3f} m"
        if not math.isfinite(smax):
            return f"{where}: the arm sets no foot at this {'height' if fam == LEVEL else 'wall'} and lateral offset"
        smin = float(self._s_edge(f, lines, c, t, last=False)[0])
        if fam == LEVEL:
            if s > smax:
                return (
                    f"beyond reach {smax - off:.3f} m at dz {c:+.3f} m (foot {s - off:.3f} m ahead of {ref}, "
                    f"lateral {t:+.3f} m, margin {self.margin:.3f} m)"
                )
            if s < smin:
                return f"{where}: too close, the arm sets a foot from {smin - off:.3f} m ahead"
        else:
            if s > smax:
                return f"{where}: beyond reach, up to {smax:.3f} m high on this wall (margin {self.margin:.3f} m)"
            if s < smin:
                return f"{where}: too low, from {smin:.3f} m high on this wall"
        return f"{where}: not reachable (a gap in the reach table within the margin {self.margin:.3f} m)"


def _where(fam, c, s, t, off: float = 0.0, ref: str = "the standing foot") -> str:
    if fam == LEVEL:
        return f"foot {s - off:.3f} m ahead of {ref}, lateral {t:+.3f} m, dz {c:+.3f} m"
    return f"foot {s:.3f} m up a wall {-c - off:.3f} m ahead of {ref}, lateral {t:+.3f} m"


def _cells(axis: np.ndarray, margin: float) -> int:
    """Neighbouring lines wholly within ``margin`` (a point between two lines already takes the worse)."""
    if len(axis) < 2:
        return 0
    step = float(np.min(np.diff(axis)))
    return int(math.floor(margin / step + 1e-9)) if step > 0 else 0


def _spread(a: np.ndarray, k: int, op) -> np.ndarray:
    """``op`` (np.maximum / np.minimum) of each (c, t) value with its neighbours within k along t;
    NaN spreads (a line next to one with no run has none either)."""
    out = a.copy()
    for d in range(1, k + 1):
        out[:, d:] = op(out[:, d:], a[:, :-d])
        out[:, :-d] = op(out[:, :-d], a[:, d:])
    return out


def _bracket(axis: np.ndarray, v: np.ndarray):
    """Lower cell index and weight of the upper one for linear interpolation (clamped to the axis)."""
    v = np.asarray(v, float)
    if len(axis) == 1:
        return np.zeros(v.shape, int), np.zeros(v.shape)
    i = np.clip(np.searchsorted(axis, v, side="right") - 1, 0, len(axis) - 2)
    w = np.clip((v - axis[i]) / (axis[i + 1] - axis[i]), 0.0, 1.0)
    return i, np.where(np.isfinite(w), w, 0.0)


__all__ = [
    "FRONT",
    "LEVEL",
    "REAR",
    "WALL",
    "Family",
    "ReachError",
    "ReachModel",
    "ReachResult",
    "ReachTable",
    "family_frame",
    "urdf_in_foot",
    "wrap_half_turn",
]
