"""Latency per stage of the surface assessment, previous pipeline vs new, on one core.

Frame: the robot on steel, the standing plate ending ahead and a plate 4-12 cm below (the
paper's step) crossed by specular stripes, with clutter and 3 % dropouts
(``synthetic.steel_scene('step_down')``), rendered by a 640 x 480 Xtion-like camera with
the pass-through widened to 0.3-1.2 m depth so that ~300k points survive it.  The same frames
go through

* previous  voxel grid (Open3D, 5 mm) + Open3D RANSAC on all voxels, unmeasured = edge
            (``voxel_size: 0.005, ransac.sample_points: 0, foothold.max_gap: 0``);
* new       the defaults: no voxel grid, RANSAC on a 4096-point subsample with one
            vectorised inlier test at full resolution, gap bridging;
* paper     the defaults with ``area.method: paper`` (Algorithm 1 + 2, the baseline method),
* +reach    the defaults with the reach-aware foothold choice on (the node's default
            ``reach.method``; the others run with ``reach.method: none``: the pipeline up to the
            foothold search),

organized (as the camera publishes it) and shuffled (an unorganized cloud).  Then the
scaling at 75k / 300k / 1.2M points (same view, resolution changed).  Wall time
(``timing_ms.total``) and this process's CPU time (``time.process_time``: on a shared
machine the wall time includes waiting for a core); medians.  Printed, never asserted.
Run: ``nice .venv/bin/python ara_perception/bench/bench_latency.py`` (``BENCH_REPS``, 15;
about a minute on a 2-core machine).
"""

from __future__ import annotations

import os

# one core: must be set before numpy / Open3D start their thread pools
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from ara_perception import plane  # noqa: E402
from ara_perception.assessment import assess  # noqa: E402
from ara_perception.geometry import RigidTransform  # noqa: E402
from ara_perception.params import AssessorParams, from_dict  # noqa: E402
from ara_perception.synthetic import render_depth, steel_scene  # noqa: E402

REPS = int(os.environ.get("BENCH_REPS", "15"))
STAGES = ("finite", "passthrough", "voxel", "planes", "height", "boundary", "area", "reach", "total")
WIDE = {"passthrough.min": [-1.0, -1.0, 0.3], "passthrough.max": [1.0, 1.0, 1.2]}
VARIANTS = {
    "previous": WIDE | {"voxel_size": 0.005, "ransac.sample_points": 0, "foothold.max_gap": 0.0},
    "new": WIDE,
    "paper": WIDE | {"area.method": "paper"},
    "+reach": WIDE,
}


def params(values: dict, reach: bool = False) -> AssessorParams:
    if reach:  # the node's default reach.method
        return from_dict(values)
    try:  # the pipeline up to the foothold search (not a reach-aware choice)
        return from_dict(values | {"reach.method": "none"})
    except Exception:  # noqa: BLE001 - no reach parameters in this version
        return from_dict(values)


def scene(width: int, height: int, seed: int = 0) -> np.ndarray:
    p = AssessorParams()
    cam = RigidTransform(p.camera_to_base_translation, p.camera_to_base_rotation)
    f = 570.3 * width / 640
    s = steel_scene("step_down", np.random.default_rng(seed))
    return render_depth(
        s.surfaces, cam, width=width, height=height, fx=f, fy=f, rng=np.random.default_rng(seed), dropout=0.03
    )


def run(points, p, reps):
    """Medians over ``reps`` runs: per stage wall and CPU, total CPU; and the answers."""
    assess(points, p)  # warm-up
    wall = {s: [] for s in STAGES}
    cpu = {s: [] for s in STAGES}
    answers = set()
    for _ in range(reps):
        c0 = time.process_time()
        a = assess(points, p)
        c1 = time.process_time()
        for s in STAGES:
            wall[s].append(a.timing_ms.get(s, 0.0))
            cpu[s].append(a.cpu_ms.get(s, 0.0) if s != "total" else (c1 - c0) * 1e3)
        foot = None if a.foot_position is None else tuple(round(float(v), 2) for v in a.foot_position)
        answers.add((a.mode, foot))
    med_cpu = {s: statistics.median(v) for s, v in cpu.items()}
    med_cpu["min_total"] = min(cpu["total"])  # the least disturbed run: closest to an idle core
    return ({s: statistics.median(v) for s, v in wall.items()}, med_cpu, answers)


def main() -> int:
    w0, c0 = time.perf_counter(), time.process_time()
    pts = scene(640, 480)
    sh = pts[np.random.default_rng(1).permutation(len(pts))]
    p_new = params(VARIANTS["new"])
    inside = plane.passthrough(pts, p_new.passthrough_min, p_new.passthrough_max).shape[0]
    print(
        f"frame 640 x 480: {len(pts)} points, {int(np.isfinite(pts).all(1).sum())} valid, "
        f"{inside} inside the pass-through; median of {REPS} runs, 1 thread "
        f"(OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}), load average "
        f"{os.getloadavg()[0]:.1f}\n"
    )
    res = {}
    for name, values in VARIANTS.items():
        for order, cloud in (("organized", pts), ("shuffled", sh)):
            if name in ("paper", "+reach") and order == "shuffled":
                continue
            res[(name, order)] = run(cloud, params(values, reach=name == "+reach"), REPS)
    cols = list(res)
    print(f"{'stage [ms]':<12}" + "".join(f"{n[:8] + ' ' + o[:4]:>20}" for n, o in cols))
    print(f"{'':<12}" + "".join(f"{'wall / cpu':>20}" for _ in cols))
    for s in STAGES:
        print(f"{s:<12}" + "".join(f"{res[c][0][s]:>12.1f} /{res[c][1][s]:>6.1f}" for c in cols))
    print(f"{'cpu fastest':<12}" + "".join(f"{res[c][1]['min_total']:>20.1f}" for c in cols))
    for c in cols:
        print(f"answer {c[0]} {c[1]}: " + "; ".join(f"{m} foot {f}" for m, f in sorted(res[c][2], key=str)))
    print()
    for order in ("organized", "shuffled"):
        old, new = res[("previous", order)], res[("new", order)]
        print(
            f"{order:<10} previous / new: wall {old[0]['total'] / new[0]['total']:.2f}x "
            f"({old[0]['total']:.1f} -> {new[0]['total']:.1f} ms), cpu "
            f"{old[1]['total'] / new[1]['total']:.2f}x ({old[1]['total']:.1f} -> "
            f"{new[1]['total']:.1f} ms); same answers organized / shuffled: "
            f"{res[('new', 'organized')][2] == res[('new', 'shuffled')][2]}"
        )
    new = res[("new", "organized")]
    print(
        f"new pipeline, {inside} points in the pass-through: timing_ms.total median "
        f"{new[0]['total']:.1f} ms wall, {new[1]['total']:.1f} ms CPU, fastest run "
        f"{new[1]['min_total']:.1f} ms CPU (goal <= 30 ms: "
        f"{'met' if new[1]['total'] <= 30 else 'NOT met'} in CPU time, "
        f"{'met' if new[0]['total'] <= 30 else 'not met'} in wall time at this load)\n"
    )

    print("scaling (same view, resolution changed; organized; medians):")
    print(
        f"{'resolution':<12}{'points':>9}{'in box':>9}{'previous wall/cpu':>20}"
        f"{'new wall/cpu':>16}{'cpu ratio':>10}{'new cpu vs 300k':>16}"
    )
    rows = []
    for w, h in ((320, 240), (640, 480), (1280, 960)):
        q = scene(w, h)
        n_in = plane.passthrough(q, p_new.passthrough_min, p_new.passthrough_max).shape[0]
        reps = max(3, REPS // 3)
        o = run(q, params(VARIANTS["previous"]), reps)
        n = run(q, p_new, reps)
        rows.append((w, h, len(q), n_in, o, n))
    ref = rows[1][5][1]["total"]
    for w, h, n_pts, n_in, o, n in rows:
        print(
            f"{f'{w}x{h}':<12}{n_pts:>9}{n_in:>9}{o[0]['total']:>12.1f} /{o[1]['total']:>6.1f}"
            f"{n[0]['total']:>9.1f} /{n[1]['total']:>5.1f}{o[1]['total'] / n[1]['total']:>9.2f}x"
            f"{n[1]['total'] / ref:>16.2f}"
        )
    print("(linear scaling would be 0.25 / 1.00 / 4.00)")
    print(f"\nbenchmark run: {time.perf_counter() - w0:.0f} s wall, {time.process_time() - c0:.0f} s CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
