"""Latency per stage of the surface assessment on organized depth frames (one core).

Scene: the robot on steel, the standing surface ending 0.2 m ahead and a wide plate 7 cm
below (the paper's step), rendered by a 640 x 480 Xtion-like camera (~300k points with
dropouts).  Three variants are timed in the same run:

* footprint   the default pipeline (``area.method: footprint``), no boundary needed;
* paper+fast  ``area.method: paper`` with the hull-based Algorithm 1;
* paper+naive ``area.method: paper`` with the literal all-pairs Algorithm 1 (the baseline).

Then the scaling of the default pipeline at 75k / 300k / 1.2M points (same field of view).
Figures are printed, never asserted.  Run: ``.venv/bin/python ara_perception/bench/bench_latency.py``.
"""

from __future__ import annotations

import os

# one core: must be set before numpy / Open3D start their thread pools
for _v in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_v, '1')

import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from ara_perception.assessment import assess  # noqa: E402
from ara_perception.geometry import RigidTransform  # noqa: E402
from ara_perception.params import AssessorParams, from_dict  # noqa: E402
from ara_perception.synthetic import Shape, base_surface, render_depth  # noqa: E402

REPS = int(os.environ.get('BENCH_REPS', '15'))
STAGES = ('finite', 'passthrough', 'voxel', 'planes', 'height', 'boundary', 'area', 'total')


def scene(width: int, height: int, seed: int = 0) -> np.ndarray:
    p = AssessorParams()
    cam = RigidTransform(p.camera_to_base_translation, p.camera_to_base_rotation)
    f = 570.3 * width / 640
    return render_depth([base_surface(Shape([(-0.5, -2, 0.2, 2)])),
                         base_surface(Shape([(0.2, -2, 3, 2)]), -0.07)], cam, width=width,
                        height=height, fx=f, fy=f, rng=np.random.default_rng(seed))


def run(points, params, reps, **kw):
    assess(points, params, **kw)  # warm-up
    rows = {s: [] for s in (*STAGES, 'cpu')}
    cpu_rows = {s: [] for s in STAGES}
    modes = set()
    for _ in range(reps):
        c0 = time.process_time()
        t0 = time.perf_counter()
        a = assess(points, params, **kw)
        wall = (time.perf_counter() - t0) * 1e3
        rows['cpu'].append((time.process_time() - c0) * 1e3)
        modes.add(a.mode)
        for s in STAGES:
            rows[s].append(a.timing_ms.get(s, 0.0) if s != 'total' else wall)
            cpu_rows[s].append(a.cpu_ms.get(s, 0.0))
    med = {s: statistics.median(v) for s, v in rows.items()}
    med |= {f'cpu_{s}': statistics.median(v) for s, v in cpu_rows.items()}
    return med, modes


def main() -> int:
    pts = scene(640, 480)
    n_valid = int(np.isfinite(pts).all(axis=1).sum())
    print(f'frame 640 x 480: {len(pts)} points, {n_valid} valid; median of {REPS} runs, '
          f'1 thread (OMP_NUM_THREADS={os.environ["OMP_NUM_THREADS"]})\n')
    variants = {
        'footprint': (AssessorParams(), {}),
        'paper+fast': (from_dict({'area.method': 'paper'}), {}),
        'paper+naive': (from_dict({'area.method': 'paper'}), {'naive_boundary': True}),
    }
    res = {}
    for name, (params, kw) in variants.items():
        reps = REPS if name != 'paper+naive' else max(3, REPS // 5)
        res[name] = run(pts, params, reps, **kw)
    print(f'{"stage [ms]":<12}' + ''.join(f'{n + " wall":>20}{"cpu":>8}' for n in variants))
    for s in STAGES:
        print(f'{s:<12}' + ''.join(f'{res[n][0][s]:>20.2f}{res[n][0]["cpu_" + s]:>8.2f}'
                                    for n in variants))
    print(f'{"mode":<12}' + ''.join(f'{"/".join(sorted(res[n][1])):>28}' for n in variants))
    for key, what in (('boundary', 'wall'), ('cpu_boundary', 'cpu')):
        base_b, fast_b = res['paper+naive'][0][key], res['paper+fast'][0][key]
        print(f'{"" if what == "cpu" else chr(10)}Algorithm 1 speed-up ({what}, naive all-pairs '
              f'/ hull): {base_b / max(fast_b, 1e-9):.1f}x ({base_b:.1f} ms -> {fast_b:.2f} ms)')
    for n in ('footprint', 'paper+fast'):
        print(f'total speed-up {n} vs paper+naive: wall '
              f'{res["paper+naive"][0]["total"] / res[n][0]["total"]:.1f}x, cpu '
              f'{res["paper+naive"][0]["cpu"] / res[n][0]["cpu"]:.1f}x')
    goal, cpu = res['footprint'][0]['total'], res['footprint'][0]['cpu']
    print(f'default pipeline: {goal:.1f} ms wall, {cpu:.1f} ms CPU (one thread; wall includes '
          f'waiting for a core on a shared machine; goal <= 30 ms: '
          f'{"met" if cpu <= 30 else "NOT met"} in CPU time)\n')

    print('scaling of the default pipeline (same view, resolution changed):')
    print(f'{"resolution":<12}{"points":>10}{"valid":>10}{"wall [ms]":>11}{"cpu [ms]":>10}'
          f'{"cpu us/pt":>10}{"cpu vs 300k":>12}')
    ref = None
    rows = []
    for w, h in ((320, 240), (640, 480), (1280, 960)):
        p = scene(w, h)
        t, _ = run(p, AssessorParams(), max(3, REPS // 3))
        rows.append((w, h, p, t['total'], t['cpu']))
        if w == 640:
            ref = t['cpu']
    for w, h, p, t, c in rows:
        print(f'{f"{w}x{h}":<12}{len(p):>10}{int(np.isfinite(p).all(1).sum()):>10}{t:>11.1f}'
              f'{c:>10.1f}{c * 1e3 / len(p):>10.3f}{c / ref:>12.2f}')
    print('(linear scaling would be 0.25 / 1.00 / 4.00)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
