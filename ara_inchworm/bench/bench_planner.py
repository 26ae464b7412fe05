"""Jump planning benchmark: RRTConnect once (the lab's approach) vs the full planner (ara-worm-bench).

Usage: bench_planner.py [scenarios=60] [seed=0] [near_contact=0.3]. ``full_without_start_fix`` is
the full planner before start-state fixing, on the same scenarios in the same run. Prints the table
and the ratios; the JSON form is ``ara-worm-bench --scenarios N --seed S --json``.
"""

from __future__ import annotations

import sys

from ara_inchworm.cli import run_benchmark


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 60
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    near = float(sys.argv[3]) if len(sys.argv) > 3 else 0.3
    res = run_benchmark(n, seed, near_contact=near)
    print(f"{n} random jump scenarios, seed {seed}: {res['kinds']}")
    print(f"load average at the end: {res['load_average']:.1f} (2 cores, shared)")
    print(f"starts: {res['starts']}")
    print(
        f"{'method':22s} {'success':>8s} {'hard':>8s} {'near':>8s} {'median':>8s} {'p95':>8s} {'medCPU':>8s} "
        f"{'p95CPU':>8s} {'path':>7s} {'invalid':>7s}"
    )
    for key in ("full", "full_without_start_fix", "rrtconnect_once"):
        s = res[key]
        h = s["hard"]
        nc = s["near_contact"]
        print(
            f"{key:22s} {100 * (s['success_rate'] or 0):7.1f}% {100 * (h['success_rate'] or 0):7.1f}% "
            f"{100 * (nc['success_rate'] or 0):7.1f}% "
            f"{s['median_time_s']:7.3f}s {s['p95_time_s']:7.3f}s {s['median_cpu_time_s']:7.3f}s "
            f"{s['p95_cpu_time_s']:7.3f}s {s['mean_path_length_rad'] or 0:6.2f} {s['invalid_trajectories']:7d}"
        )
    f, o, b = res["full"], res["rrtconnect_once"], res["full_without_start_fix"]
    print(f"solvable {f['solvable']} of {f['scenarios']}, hard {f['hard']['solvable']}")
    print(
        f"ratio success full/once: {(f['success_rate'] or 0) / max(o['success_rate'] or 0, 1e-9):.3f}x; "
        f"median time full/once: {f['median_time_s'] / o['median_time_s']:.2f}x; "
        f"near-contact success with/without start fixing: {_pct(f['near_contact'])} / {_pct(b['near_contact'])}"
    )
    print("failures:", {k: res[k]["reasons"] for k in ("full", "full_without_start_fix", "rrtconnect_once")})


def _pct(s) -> str:
    return "n/a" if s["success_rate"] is None else f"{100 * s['success_rate']:.1f} % of {s['solvable']}"


if __name__ == "__main__":
    main()
