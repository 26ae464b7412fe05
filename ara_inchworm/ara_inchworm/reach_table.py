"""Generating the reach table (:mod:`ara_inchworm.reach`) from the URDF with the planner's own tests.

Each cell of a family's grid (plane offset c, in-plane distance s, lateral t; see ``reach``) is a flat
foot on that plane. It is reachable when the planner finds what ``JumpPlanner.find_goals`` requires of
a goal: an IK solution of the pre-contact pose (the target lifted ``precontact_offset`` along its
normal, or, as ``JumpPlanner.plan`` when that fails, also set back ``precontact_back`` towards the
standing foot), collision-free with the planning padding, with a straight IK-tracked approach down
to contact that is collision-free (``JumpPlanner.approach_from``), seeded from ``P_CONV`` (where the
lead step starts) in the scene the ``inchworm_planner`` node builds (a plate under each foot). The yaw
of the solution found is stored: at that yaw the exact-yaw plan has a goal.

The yaw is searched where the branch of the cells solved before continues: the guessed yaw exactly,
then within ``yaw_band`` of it. Lines are solved from t = 0 outwards (there the mirror-symmetric
chain sets the foot at yaw 0), each cell guessing the yaw of the same cell on the previous plane or of
the nearest one on the line nearer t = 0. (A free-yaw solve over the whole half turn lands on
isolated far-off branches: on walls it did so on most cells of the t = 0 lines and refused the rest,
so the table refused wall footholds the planner plans.)

Budgets run on :class:`ara_inchworm.scenarios.CountingClock`, so the table is a function of the URDF,
the planner configuration and the seed, not of the machine's load. Each (c, t) line is scanned
outwards from a reachable cell until ``give_up`` unreachable cells in a row (the reachable cells of a
line form one interval: near the standing foot the feet collide, far out the chain's reach ends);
unreachable cells next to reachable ones are retried with a larger budget.
"""

from __future__ import annotations

import argparse
import math
import random
import sys
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .configurations import P_CONV
from .planner import JumpPlanner, PlannerConfig, _max_reach, precontact_pose
from .reach import FRONT, LEVEL, REAR, WALL, Family, ReachTable, family_frame, wrap_half_turn
from .robot_model import SOLE_FLIP, ArmModel, base_swapped_model, default_model, make_transform
from .scenarios import CountingClock
from .scene import plates_scene

#: The shipped grid: (standing, family) -> (c axis, s axis, t axis) [m], each (start, stop, step) or a list
#: of values (ascending). Denser near the paper's 7 cm step; the s ends are refined per line anyway.
DEFAULT_GRID = {
    (REAR, LEVEL): (
        [-0.16, -0.12, -0.09, -0.07, -0.05, -0.03, 0.0, 0.03, 0.06],
        (0.16, 0.56, 0.02),
        (-0.04, 0.04, 0.02),
    ),
    # c = -wall distance from the rear foot: 0.21-0.54 m ahead of base_link (down to the front toe at
    # the wall after an approach); t every 0.02 m (on a wall the yaw turns ~0.15 rad per 0.02 m sideways)
    (REAR, WALL): ((-0.65, -0.32, 0.03), (-0.02, 0.54, 0.04), [-0.04, -0.02, -0.01, 0.0, 0.01, 0.02, 0.04]),
    (FRONT, LEVEL): ([-0.03, 0.0, 0.03], (0.16, 0.56, 0.02), (-0.04, 0.04, 0.02)),
}


#: [rad] per family: yaw offsets from a cell's guessed yaw also tried with the planner's yaw_tolerance
#: (walls: near the planar configurations the reachable yaw band is a few hundredths of a radian wide)
YAW_WINDOWS = {WALL: (-0.3, -0.2, -0.1, 0.1, 0.2, 0.3)}


def axis(*spec) -> np.ndarray:
    """An axis from (start, stop, step) or from a list of values."""
    if len(spec) == 1:
        return np.round(np.asarray(spec[0], float), 6)
    start, stop, step = spec
    return np.round(np.arange(start, stop + step / 2, step), 6)


@dataclass
class CellChecker:
    """The planner's goal test for one flat foot, with a deterministic budget."""

    model: ArmModel
    config: PlannerConfig
    budget: float = 0.06  # [s] of the counting clock (about one IK restart per 0.5 ms)
    seed: int = 0
    yaw_band: float = 0.35  # [rad] how far from the guessed yaw a cell's solution may turn
    # [rad] per family: yaw offsets from the guess also tried with the planner's yaw_tolerance (walls)
    yaw_windows: dict = field(default_factory=lambda: dict(YAW_WINDOWS))

    def __post_init__(self):
        from .ik import IKSolver

        self.ik = IKSolver(self.model, clock=CountingClock())
        self.planner = JumpPlanner(self.model, self.config, ik=self.ik)
        self.j1 = self.model.link_frames(np.zeros(self.model.dof))[1][:3, 3]
        self.reach = _max_reach(self.model)

    def target(self, family: str, c: float, s: float, t: float, yaw: float = 0.0) -> np.ndarray:
        """The chain tip's pose for a foot at (c, s, t), x axis at ``yaw`` from e_s towards e_t."""
        n, es, et = family_frame(family)
        p = c * n + s * es + t * et
        x = math.cos(yaw) * es + math.sin(yaw) * et
        return make_transform(np.column_stack([x, np.cross(n, x), n]), p) @ SOLE_FLIP

    def check(
        self,
        family: str,
        c: float,
        s: float,
        t: float,
        budget: float | None = None,
        seed_q=None,
        yaw_guess: float = 0.0,
    ):
        """(reachable, yaw [rad] of the foot found, or NaN). As the planner: the yaw ``yaw_guess``
        exactly first, then within ``yaw_band`` of it; the IK starts at ``seed_q`` (default
        ``P_CONV``), then random restarts. The solution is kept in ``self.last_q``."""
        tip0 = self.target(family, c, s, t, yaw_guess)
        if np.linalg.norm(tip0[:3, 3] - self.j1) > self.reach + 1e-3:
            return False, float("nan")
        off = self.config.precontact_offset
        found = []
        rng = random.Random(zlib.crc32(f"{family} {c:.4f} {s:.4f} {t:.4f} {self.seed}".encode()))
        seed = np.array(P_CONV) if seed_q is None else np.asarray(seed_q, float)
        budget = budget or self.budget
        scenes = {}

        def attempt(yaw, tol, q0, back):
            """One goal search at ``yaw`` +- ``tol`` (the foot and its plate turned to that yaw)."""
            if yaw not in scenes:
                tip = tip0 if yaw == yaw_guess else self.target(family, c, s, t, yaw)
                scenes[yaw] = (tip, *self.planner.checkers(plates_scene(tip))[:2])
            tip, plan_c, contact_c = scenes[yaw]

            def accept(q):
                if plan_c.first_collision(q) is not None:
                    return False
                if self.planner.approach_from(q, tip, contact_c, off, back) is None:
                    return False
                found.append(np.asarray(q, float))
                return True

            self.ik.solve_many(
                precontact_pose(tip, off, back),
                1,
                seed=q0,
                yaw_tolerance=tol,
                timeout=budget / 2,
                rng=rng,
                accept=accept,
                patience=12,
            )

        # the guessed yaw exactly, as the planner's first goal search (exact-yaw IK finds the several
        # branches near the far end that a free-yaw solve misses), then a yaw within ``yaw_band`` of the
        # guess, from the continuation seed and from P_CONV. The band keeps the solution on the branch
        # the guess continues: a free-yaw solve over the whole half turn lands on isolated far-off yaws
        # (on a wall: +-1.0..1.5 rad beside cells at 0.0), which the table then interpolates across.
        tol = self.config.yaw_tolerance
        tries = [(yaw_guess, 0.0, seed)]
        if self.yaw_windows.get(family):
            tries.append((yaw_guess, tol, seed))
        tries.append((yaw_guess, self.yaw_band, seed))
        if seed_q is not None:
            tries.append((yaw_guess, self.yaw_band, np.array(P_CONV)))
        # Where the reachable yaw band is narrow (on a wall near the planar configurations, t ~ 0, low
        # down: a few hundredths of a radian, turning fast with t) the wide free-yaw solve misses it; the
        # planner, told the yaw, frees only its yaw_tolerance: so also windows of that width about the
        # guess, nearest first.
        for dy in sorted(self.yaw_windows.get(family, ()), key=abs):
            if dy != 0.0:
                tries.append((float(wrap_half_turn(yaw_guess + dy)), tol, seed))
        # as JumpPlanner.plan: the pre-contact pose along the normal, then (all of those blocked or out of
        # reach) set back ``precontact_back`` towards the standing foot, an approach from above-behind
        # (the far end of the reach on level and higher surfaces)
        for b in (0.0, self.config.precontact_back) if self.config.precontact_back > 0 else (0.0,):
            for yaw, tol_k, q0 in tries:
                if found:
                    break
                attempt(yaw, tol_k, q0, b)
        if not found:
            return False, float("nan")
        self.last_q = found[0]
        x = self.model.fk(found[0])[:3, 0]  # the tip's x = the foot's x axis
        _, es, et = family_frame(family)
        return True, float(wrap_half_turn(math.atan2(float(x @ et), float(x @ es))))


def generate_family(
    checker: CellChecker,
    family: str,
    c_ax,
    s_ax,
    t_ax,
    give_up: int = 2,
    probes: int = 8,
    refine: float = 0.005,
    log=None,
) -> Family:
    """One family's grid (see the module docstring).

    Each (c, t) line is probed for a reachable cell near the previous line's (every second cell outwards,
    ``probes`` at most), then scanned both ways from it until ``give_up`` unreachable cells in a row: the
    reachable cells of a line form one interval but for gaps shorter than ``give_up`` cells."""
    reach = np.zeros((len(c_ax), len(s_ax), len(t_ax)), bool)
    yaw = np.full(reach.shape, np.nan)
    checked = np.zeros(reach.shape, bool)
    guess = len(s_ax) // 2

    sol = {}  # a cell's IK solution: the seed of its neighbours' (continuation reaches the run's ends)
    # Lines are solved from t = 0 outwards: there the mirror-symmetric chain sets a flat foot at yaw 0
    # (the planar configurations), and the yaw of the lines beside it continues from that branch.
    k_mid = int(np.argmin(np.abs(np.asarray(t_ax, float))))
    k_order = sorted(range(len(t_ax)), key=lambda k: (abs(k - k_mid), k))

    def guess_yaw(i, j, k):
        """The yaw the cell's branch is expected at: that of the same cell on the previous plane, else of
        the nearest solved cell on the line nearer t = 0 (scaled by t: the yaw is odd in t), else 0."""
        if (i - 1, j, k) in sol:
            return float(yaw[i - 1, j, k])
        if k != k_mid:
            kin = k - 1 if k > k_mid else k + 1
            done = [jj for jj in range(len(s_ax)) if (i, jj, kin) in sol]
            if done:
                jj = min(done, key=lambda v: abs(v - j))
                y = float(yaw[i, jj, kin])
                t_in, t_k = float(t_ax[kin]), float(t_ax[k])
                return y * t_k / t_in if abs(t_in) > 1e-9 else y
        return 0.0

    def look(i, j, k, budget=None, seed_q=None, yaw_guess=0.0):
        if not checked[i, j, k]:
            checked[i, j, k] = True
            reach[i, j, k], yaw[i, j, k] = checker.check(
                family, float(c_ax[i]), float(s_ax[j]), float(t_ax[k]), budget, seed_q, yaw_guess
            )
            if reach[i, j, k]:
                sol[(i, j, k)] = checker.last_q
        return reach[i, j, k]

    for i in range(len(c_ax)):
        for k in k_order:
            order = sorted(range(len(s_ax)), key=lambda j: (abs(j - guess), j))
            seeds = [j for j in order if (j - guess) % 2 == 0][:probes]
            j0 = next((j for j in seeds if look(i, j, k, yaw_guess=guess_yaw(i, j, k))), None)
            if j0 is None:
                continue
            for step in (1, -1):
                misses, j = 0, j0 + step
                q, y = sol[(i, j0, k)], yaw[i, j0, k]
                while 0 <= j < len(s_ax) and misses < give_up:
                    if look(i, j, k, seed_q=q, yaw_guess=y):
                        misses, q, y = 0, sol[(i, j, k)], yaw[i, j, k]
                    else:
                        misses += 1
                    j += step
            js = np.flatnonzero(reach[i, :, k])
            guess = int(round(0.5 * (js[0] + js[-1])))
        if log:
            js = np.flatnonzero(reach[i].any(axis=1))
            span = f", s {s_ax[js[0]]:.2f}..{s_ax[js[-1]]:.2f} m" if js.size else ""
            log(f"  {family} c={c_ax[i]:+.2f}: {int(reach[i].sum())} of {reach[i].size} cells reachable{span}")
    # second look, twice the budget, at unreachable cells beside reachable ones (a short budget's miss)
    for i, j, k in np.argwhere(~reach):
        nb = [
            (i, jj, kk)
            for jj in range(max(j - 1, 0), j + 2)
            for kk in range(max(k - 1, 0), k + 2)
            if (i, jj, kk) in sol
        ]
        if nb:
            checked[i, j, k] = False
            look(i, j, k, budget=2 * checker.budget, seed_q=sol[nb[0]], yaw_guess=float(yaw[nb[0]]))
    # the ends of each line's reachable run, refined by bisection between its last (first) reachable cell
    # and the next one out to ``refine`` [m]
    s_near = np.full((len(c_ax), len(t_ax)), np.nan)
    s_far = np.full((len(c_ax), len(t_ax)), np.nan)
    for i in range(len(c_ax)):
        for k in range(len(t_ax)):
            js = np.flatnonzero(reach[i, :, k])
            if js.size == 0:
                continue
            for out, j, step in ((s_far, js[-1], 1), (s_near, js[0], -1)):
                ok_s = float(s_ax[j])
                q, y = sol.get((i, j, k)), float(yaw[i, j, k])
                if 0 <= j + step < len(s_ax):
                    bad_s = float(s_ax[j + step])
                    while abs(bad_s - ok_s) > refine + 1e-9:
                        mid = 0.5 * (ok_s + bad_s)
                        ok, y_mid = checker.check(
                            family, float(c_ax[i]), mid, float(t_ax[k]), 2 * checker.budget, seed_q=q, yaw_guess=y
                        )
                        if ok:
                            ok_s, q, y = mid, checker.last_q, y_mid
                        else:
                            bad_s = mid
                out[i, k] = ok_s
    return Family(np.asarray(c_ax, float), np.asarray(s_ax, float), np.asarray(t_ax, float), reach, yaw, s_near, s_far)


def _family_job(args):
    model, standing, family, config, budget, axes, verbose = args
    t0 = time.process_time()
    checker = CellChecker(base_swapped_model(model) if standing == FRONT else model, config, budget)
    log = (lambda m: print(m, file=sys.stderr, flush=True)) if verbose else None
    f = generate_family(checker, family, *(axis(*a) if isinstance(a, tuple) else axis(a) for a in axes), log=log)
    return (standing, family), f, time.process_time() - t0


def generate(
    model: ArmModel | None = None,
    config: PlannerConfig | None = None,
    grid=None,
    budget: float = 0.06,
    log=None,
    jobs: int = 1,
) -> ReachTable:
    """The whole table (both standing feet: the front one plans in the base-swapped model); ``jobs``
    families at a time in separate processes."""
    model = model or default_model()
    config = config or PlannerConfig()
    grid = grid or DEFAULT_GRID
    work = [(model, st, fam, config, budget, axes, log is not None) for (st, fam), axes in grid.items()]
    fams = {}
    cpu = 0.0
    if jobs > 1 and len(work) > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=min(jobs, len(work))) as ex:
            results = list(ex.map(_family_job, work))
    else:
        results = [_family_job(w) for w in work]
    for key, f, c in results:
        fams[key] = f
        cpu += c
    meta = {
        "precontact_offset": config.precontact_offset,
        "precontact_back": config.precontact_back,
        "yaw_band": CellChecker.yaw_band,
        "yaw_windows": {k: list(v) for k, v in YAW_WINDOWS.items()},
        "padding": config.padding,
        "approach_step": config.approach_step,
        "budget": budget,
        "start": "P_CONV",
        "cpu_s": round(cpu, 1),
        "grid": {f"{a}.{b}": [list(x) for x in v] for (a, b), v in grid.items()},
    }
    return ReachTable(fams, meta)


def summary(table: ReachTable, half_separation: float = 0.11) -> list[str]:
    """Markdown rows of each family's reachable runs (refined ends, no margin) on the lines t = 0 and
    t = +-0.04 m: a level surface's distance ahead of base_link (rear foot standing) or of the standing
    foot (front), a wall's height range."""
    rows = []
    for (st, fam), f in table.families.items():
        ks = [int(np.argmin(np.abs(f.t - v))) for v in (0.0, -0.04, 0.04)]
        off = half_separation if st == REAR else 0.0
        if fam == LEVEL:
            ref = "base_link" if st == REAR else "the standing foot"
            head = f"| {st}.{fam} dz [m] | ahead of {ref} at t = 0 [m] | at t = -0.04 | at t = +0.04 |"
        else:
            head = (
                "| rear.wall: wall ahead of base_link [m] | height on it at t = 0 [m] | at t = -0.04 | at t = +0.04 |"
            )
        rows += [head, "|---|---|---|---|"]
        for i, c in enumerate(f.c):
            cells = []
            for k in ks:
                lo, hi = f.s_near[i, k], f.s_far[i, k]
                if not np.isfinite(lo):
                    cells.append("-")
                elif fam == LEVEL:
                    cells.append(f"{lo - off:.3f}-{hi - off:.3f}")
                else:
                    cells.append(f"{lo:.3f}-{hi:.3f}")
            key = f"{c:+.2f}" if fam == LEVEL else f"{-c - off:.2f}"
            rows.append(f"| {key} | " + " | ".join(cells) + " |")
        rows.append("")
    return rows


def main(argv=None) -> int:
    """``ara-reach-table``: regenerate the reach table from the URDF."""
    ap = argparse.ArgumentParser(prog="ara-reach-table", description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=None, help="output .npz (default: the package's data/reach_table.npz)")
    ap.add_argument("--urdf", default=None, help="URDF (default: the package's urdf/ara.urdf)")
    ap.add_argument("--budget", type=float, default=0.06, help="IK budget per cell [s of the counting clock]")
    ap.add_argument("--quick", action="store_true", help="a coarse grid (tests, a first look)")
    ap.add_argument("--jobs", type=int, default=1, help="families generated at a time (processes)")
    ap.add_argument(
        "--family",
        action="append",
        default=None,
        metavar="STANDING.FAMILY",
        help="generate only this family (rear.level, rear.wall, front.level); repeatable",
    )
    ap.add_argument(
        "--update",
        action="store_true",
        help="keep the other families of the existing --out table, replace the generated ones",
    )
    ap.add_argument("--precontact-offset", type=float, default=None, help="[m] the planner's pre-contact offset")
    ap.add_argument(
        "--show", action="store_true", help="print the --out table's reachable runs (markdown), generate nothing"
    )
    args = ap.parse_args(argv)
    if args.show:
        from .reach import ReachError

        try:
            table = ReachTable.load(args.out)
        except ReachError as exc:
            print(f"ara-reach-table: {exc}", file=sys.stderr)
            return 2
        print("\n".join(summary(table)))
        print(f"generated with {table.meta}")
        return 0
    from .robot_model import ArmModel, UrdfError

    try:
        model = ArmModel.from_urdf(args.urdf) if args.urdf else default_model()
    except UrdfError as exc:
        print(f"ara-reach-table: {exc}", file=sys.stderr)
        return 2
    if not (args.budget > 0 and math.isfinite(args.budget)):
        print(f"ara-reach-table: --budget must be > 0, got {args.budget}", file=sys.stderr)
        return 2
    config = PlannerConfig()
    if args.precontact_offset is not None:
        if not (0.005 <= args.precontact_offset <= 0.2):
            print("ara-reach-table: --precontact-offset must be in [0.005, 0.2] m", file=sys.stderr)
            return 2
        config.precontact_offset = args.precontact_offset
    grid = None
    if args.quick:
        grid = {(REAR, LEVEL): ((-0.08, 0.0, 0.04), (0.30, 0.50, 0.04), (0.0, 0.0, 0.02))}
    if args.family:
        keys = {f"{a}.{b}": (a, b) for a, b in DEFAULT_GRID}
        bad = [f for f in args.family if f not in keys]
        if bad:
            print(f"ara-reach-table: unknown --family {bad} (one of {sorted(keys)})", file=sys.stderr)
            return 2
        grid = {keys[f]: DEFAULT_GRID[keys[f]] for f in args.family}
    from .paths import PACKAGE_ROOT

    out = Path(args.out) if args.out else PACKAGE_ROOT / "data" / "reach_table.npz"
    t0 = time.perf_counter()
    if args.jobs < 1:
        print(f"ara-reach-table: --jobs must be >= 1, got {args.jobs}", file=sys.stderr)
        return 2
    table = generate(
        model, config, grid, args.budget, log=lambda m: print(m, file=sys.stderr, flush=True), jobs=args.jobs
    )
    if args.update and out.exists():
        from .reach import ReachError

        try:
            old = ReachTable.load(out)
        except ReachError as exc:
            print(f"ara-reach-table: --update: {exc}", file=sys.stderr)
            return 2
        meta = {**old.meta, **table.meta, "cpu_s": round(old.meta.get("cpu_s", 0.0) + table.meta["cpu_s"], 1)}
        meta["grid"] = {**old.meta.get("grid", {}), **table.meta["grid"]}
        table = ReachTable({**old.families, **table.families}, meta)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        table.save(out)
    except OSError as exc:
        print(f"ara-reach-table: cannot write {out}: {exc}", file=sys.stderr)
        return 2
    n = sum(int(f.reach.sum()) for f in table.families.values())
    cells = sum(f.reach.size for f in table.families.values())
    print(
        f"wrote {out}: {n} of {cells} cells reachable, {time.perf_counter() - t0:.1f} s wall, "
        f"{table.meta['cpu_s']} s CPU"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
