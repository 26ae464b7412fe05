"""The reach table against JumpPlanner.plan: footholds it calls reachable are planned, ones it refuses
are not, per family (rear foot standing, base_link).

Samples (seeded) per family: N footholds the model calls reachable (at the yaw it gives) and N it
refuses within 4 cm of its border (beyond the far end, below the near end, or sideways where the
band narrows), each planned once from P_CONV in the planner node's plates scene, on the CPU clock as
the node. Prints, per family, planned / called reachable and refused / called unreachable, and the
disagreements.

Usage: bench_reach_agreement.py [N per family and kind, default 8] [seed, default 0]
"""

from __future__ import annotations

import random
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))

from test_reach import planners, plan  # noqa: E402  (the tests' goal -> tip pose, as the node builds it)

from ara_inchworm.reach import ReachModel  # noqa: E402

WALL_N = [-1.0, 0.0, 0.0]
LEVEL_N = [0.0, 0.0, 1.0]


def samples(model: ReachModel, rng: random.Random, family: str, n: int):
    """(reachable, unreachable) lists of (position, yaw, normal)."""
    ok, bad = [], []
    tries = 0
    while (len(ok) < n or len(bad) < n) and tries < 20000:
        tries += 1
        if family == "wall":
            p, nrm = [rng.uniform(0.22, 0.54), rng.uniform(-0.04, 0.04), rng.uniform(0.0, 0.55)], WALL_N
        else:
            p, nrm = [rng.uniform(0.08, 0.36), rng.uniform(-0.04, 0.04), rng.uniform(-0.12, 0.06)], LEVEL_N
        r = model.query(p, None, nrm)
        if r.reachable:
            if len(ok) < n:
                ok.append((p, r.yaw, nrm))
            continue
        if len(bad) >= n or r.family != family:
            continue
        # refused within 4 cm of a reachable point along s: near the border, where a wrong table shows
        lo, hi = model.s_limits(nrm, p)
        if np.isfinite(hi) and (0.0 < r.s - hi <= 0.04 or 0.0 < lo - r.s <= 0.04):
            # planned at the yaw of the nearest point along s the table reaches (s: up a wall, ahead on
            # a level surface, from the standing foot 0.11 m behind base_link)
            q = list(p)
            s_in = min(max(r.s, lo), hi)
            if family == "wall":
                q[2] = s_in
            else:
                q[0] = s_in - 0.11
            j = model.query(q, None, nrm)
            bad.append((p, j.yaw if j.reachable else 0.0, nrm, r.reason))
    return ok, bad


def main(argv) -> int:
    n = int(argv[0]) if argv else 8
    seed = int(argv[1]) if len(argv) > 1 else 0
    model = ReachModel.default()
    pl = planners()
    rng = random.Random(seed)
    t0, c0 = time.perf_counter(), time.process_time()
    print("family | called reachable: planned | refused near the border: not planned")
    for family in ("wall", "level"):
        ok, bad = samples(model, rng, family, n)
        planned = [plan(pl, model, p, yaw, normal=nrm, seed=1).success for p, yaw, nrm in ok]
        refused = [not plan(pl, model, p, yaw, normal=nrm, seed=1).success for p, yaw, nrm, _ in bad]
        print(f"{family} | {sum(planned)}/{len(ok)} | {sum(refused)}/{len(bad)}", flush=True)
        for (p, yaw, _), good in zip(ok, planned):
            if not good:
                print(f"  called reachable, not planned: {np.round(p, 3).tolist()} yaw {yaw:+.3f}")
        for (p, yaw, _, why), good in zip(bad, refused):
            if not good:
                print(f"  refused ({why}), planned: {np.round(p, 3).tolist()} yaw {yaw:+.3f}")
    print(f"wall {time.perf_counter() - t0:.1f} s, CPU {time.process_time() - c0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
