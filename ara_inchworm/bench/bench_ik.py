"""IK benchmark, TRAC-IK style: solve rate and time on random reachable poses (FK of random joints).

The restarting bounded solver (this package) against a single-seed KDL-style Newton-Raphson with
joint-limit clamping (ChainIkSolverPos_NR_JL, seeded at mid-range), measured in the same run on the
same poses. Both wall-clock and CPU time (``time.process_time``) are measured for every solve: this
machine is shared, and the wall clock then measures the neighbours as much as the solver. Ours runs
twice: with its 50 ms budget on the wall clock and on the CPU clock.

Usage: bench_ik.py [N=10000] [seed=0]
"""

from __future__ import annotations

import os
import random
import sys
import time

import numpy as np

from ara_inchworm.ik import IKError, IKSolver, NewtonIK, pose_error
from ara_inchworm.robot_model import default_model


def _measure(model, targets, solve) -> dict:
    wall, cpu, ok_wall, ok_cpu = [], [], 0, 0
    for t in targets:
        w0, c0 = time.perf_counter(), time.process_time()
        try:
            q = solve(t)
            good = True
        except IKError:
            q, good = None, False
        dw, dc = time.perf_counter() - w0, time.process_time() - c0
        if good:
            perr, rerr = pose_error(model, q, t)
            good = perr < 2e-4 and rerr < 2e-3
        ok_wall += good and dw <= 0.05
        ok_cpu += good and dc <= 0.05
        wall.append(dw)
        cpu.append(dc)
    wall, cpu, n = np.array(wall), np.array(cpu), len(targets)
    return {"solved_wall": ok_wall / n, "solved_cpu": ok_cpu / n,
            "median_wall_ms": float(np.median(wall) * 1e3), "median_cpu_ms": float(np.median(cpu) * 1e3),
            "p99_wall_ms": float(np.percentile(wall, 99) * 1e3), "p99_cpu_ms": float(np.percentile(cpu, 99) * 1e3)}


def run(n: int, seed: int) -> dict:
    model = default_model()
    rng = np.random.default_rng(seed)
    targets = [model.fk(q) for q in model.random_joints(rng, n)]
    out = {}
    for name, clock in (("ours, wall budget", time.perf_counter), ("ours, CPU budget", time.process_time)):
        ik = IKSolver(model, timeout=0.05, clock=clock)
        r = random.Random(seed)
        out[name] = _measure(model, targets, lambda t, ik=ik, r=r: ik.solve(t, rng=r).q)
    newton = NewtonIK(model)
    out["newton single-seed"] = _measure(model, targets, newton.solve)
    return out


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10000
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    load0 = os.getloadavg()[0]
    res = run(n, seed)
    print(f"IK on {n} random reachable poses (FK of uniform joint samples), 50 ms, seed {seed}; "
          f"load average {load0:.1f} -> {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'solver':20s} {'ok<=50ms wall':>13s} {'ok<=50ms CPU':>12s} {'med wall':>9s} {'med CPU':>8s} "
          f"{'p99 wall':>9s} {'p99 CPU':>8s}")
    for name, r in res.items():
        print(f"{name:20s} {100 * r['solved_wall']:12.2f}% {100 * r['solved_cpu']:11.2f}% {r['median_wall_ms']:7.2f}ms "
              f"{r['median_cpu_ms']:6.2f}ms {r['p99_wall_ms']:7.2f}ms {r['p99_cpu_ms']:6.2f}ms")
    a, b = res["ours, CPU budget"], res["newton single-seed"]
    print(f"ratio solve rate (CPU, 50 ms) ours/newton: {a['solved_cpu'] / max(b['solved_cpu'], 1e-9):.2f}x; "
          f"median CPU time ours/newton: {a['median_cpu_ms'] / b['median_cpu_ms']:.2f}x")


if __name__ == "__main__":
    main()
