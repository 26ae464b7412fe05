"""IK benchmark, TRAC-IK style: solve rate and time on random reachable poses (FK of random joints).

The restarting bounded solver (this package) against a single-seed KDL-style Newton-Raphson with
joint-limit clamping (ChainIkSolverPos_NR_JL, seeded at mid-range), measured in the same run on the
same poses. Usage: bench_ik.py [N=10000] [seed=0]
"""

from __future__ import annotations

import random
import sys
import time

import numpy as np

from ara_inchworm.ik import IKError, IKSolver, NewtonIK, pose_error
from ara_inchworm.robot_model import default_model


def run(n: int, seed: int) -> dict:
    model = default_model()
    rng = np.random.default_rng(seed)
    qs = model.random_joints(rng, n)
    targets = [model.fk(q) for q in qs]
    out = {}
    solvers = {"restarts (ours)": IKSolver(model, timeout=0.05), "newton single-seed": NewtonIK(model)}
    for name, solver in solvers.items():
        r = random.Random(seed)
        times, ok, bad = [], 0, 0
        for t in targets:
            t0 = time.perf_counter()
            try:
                q = solver.solve(t, rng=r) if isinstance(solver, IKSolver) else solver.solve(t)
                dt = time.perf_counter() - t0
                perr, rerr = pose_error(model, q.q if hasattr(q, "q") else q, t)
                if perr < 2e-4 and rerr < 2e-3 and dt <= 0.05:
                    ok += 1
                else:
                    bad += 1
            except IKError:
                dt = time.perf_counter() - t0
            times.append(dt)
        times = np.array(times)
        out[name] = {"solve_rate": ok / n, "median_ms": float(np.median(times) * 1e3),
                     "p99_ms": float(np.percentile(times, 99) * 1e3), "mean_ms": float(times.mean() * 1e3),
                     "wrong": bad}
    return out


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10000
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    res = run(n, seed)
    print(f"IK on {n} random reachable poses (FK of uniform joint samples), 50 ms budget, seed {seed}")
    print(f"{'solver':22s} {'solved<=50ms':>12s} {'median':>9s} {'p99':>9s} {'mean':>9s}")
    for name, r in res.items():
        print(f"{name:22s} {100 * r['solve_rate']:11.2f}% {r['median_ms']:7.2f}ms {r['p99_ms']:7.2f}ms "
              f"{r['mean_ms']:7.2f}ms")
    a, b = res["restarts (ours)"], res["newton single-seed"]
    print(f"ratio solve rate ours/newton: {a['solve_rate'] / max(b['solve_rate'], 1e-9):.2f}x; "
          f"median time ours/newton: {a['median_ms'] / b['median_ms']:.2f}x")


if __name__ == "__main__":
    main()
