"""Footholds and modes on bare steel as a depth camera sees it: previous vs new pipeline.

Scenes (``synthetic.steel_scene``): the robot on a plate that continues (mobile), ends at a
step down / up onto another plate (inchworm), onto a plate with real holes, or onto a flange
too narrow for the foot (hold).  Every plate is crossed by 4-6 roughly parallel specular dropout stripes
6-15 mm wide and may carry clutter (boxes 2-6 cm, 1-3 cm high); 3 % of the pixels drop out.
Even scenes: the organized 640 x 480 frame; odd scenes: a sparse unorganized cloud (30 % of
the points at random, shuffled, 1 % NaN rows: ~3 mm random spacing).

Truth from a clean render (no noise, dropouts or stripes; clutter occludes) inside the
pass-through: a plate is *clearly feasible* when an independent random pose search on what
the camera could see of it finds a foot with >= 2 cm clearance, *infeasible* when its
largest inscribed circle is smaller than the foot's.  Expected mode: mobile when the
standing plate is clearly feasible; inchworm when it is infeasible and the next plate is
clearly feasible; hold when both are infeasible; other scenes are marginal (not scored).
unsafe = a returned foot leaving the true steel (clutter cut out) by > 5 mm anywhere.
Figures printed, never asserted.  Run: ``.venv/bin/python ara_perception/bench/bench_steel.py``
(``BENCH_SCENES``, default 100).
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import sys  # noqa: E402
import time  # noqa: E402
from collections import defaultdict  # noqa: E402

import numpy as np  # noqa: E402

from ara_perception.assessment import assess  # noqa: E402
from ara_perception.foothold import rect_samples  # noqa: E402
from ara_perception.geometry import RigidTransform, quat_to_matrix  # noqa: E402
from ara_perception.params import from_dict  # noqa: E402
from ara_perception.synthetic import (  # noqa: E402
    GroundTruth,
    Shape,
    render_depth,
    steel_scene,
    visible_truth,
)

N_SCENES = int(os.environ.get("BENCH_SCENES", "100"))
KINDS = ("flat", "step_down", "step_up", "holes", "flange")
L, W = 0.24, 0.28
UNSAFE_M = 0.005
CLEAR = 0.02  # [m] clearance of a clearly feasible foot
WIDE = {"passthrough.min": [-1.0, -1.0, 0.3], "passthrough.max": [1.0, 1.0, 1.2]}
# the pipeline before: voxel grid + Open3D RANSAC, unmeasured = edge
PREVIOUS = WIDE | {"voxel_size": 0.005, "ransac.sample_points": 0, "foothold.max_gap": 0.0}


def _params(values: dict):
    try:  # a reach-aware choice may be configured: this benchmark measures the footholds
        return from_dict(values | {"reach.method": "none"})
    except Exception:  # noqa: BLE001 - no reach parameters in this version
        return from_dict(values)


def frame(scene, cam, rng, sparse: bool) -> np.ndarray:
    pts = render_depth(scene.surfaces, cam, rng=rng, dropout=0.03)
    if not sparse:
        return pts
    keep = pts[np.isfinite(pts).all(1)]
    keep = keep[rng.random(len(keep)) < 0.3]
    keep = keep[rng.permutation(len(keep))]
    keep[rng.random(len(keep)) < 0.01] = np.nan
    return keep


def label(gt: GroundTruth, rng) -> str:
    if gt.max_inscribed_radius() < min(L, W) / 2 - 0.003:
        return "infeasible"
    return "feasible" if gt.witness(L, W, rng, need=CLEAR) >= CLEAR else "marginal"


def off_steel(a, scene, cam: RigidTransform) -> tuple[float, int]:
    """[m] how far the returned foot leaves the steel of the plate it stands on, and which."""
    r = quat_to_matrix(a.foot_orientation)
    loc = rect_samples([0.0, 0.0], 0.0, L, W, 0.002)
    pts = a.foot_position + loc[:, :1] * r[:, 0] + loc[:, 1:] * r[:, 1]
    k = int(np.argmin([abs(a.foot_position[2] - p.origin[2]) for p in scene.plates]))
    uv, off = scene.plates[k].to_local(pts)
    # the steel around the foot only (a raster of the whole plate would be millions of cells)
    lo, hi = uv.min(0) - 0.3, uv.max(0) + 0.3
    steel = scene.steel[k]
    rects = [
        (max(a, lo[0]), max(b, lo[1]), min(c, hi[0]), min(d, hi[1]))
        for a, b, c, d in steel.rects
        if a < hi[0] and c > lo[0] and b < hi[1] and d > lo[1]
    ]
    if not rects:
        return float("inf"), k
    gt = GroundTruth(Shape(rects, steel.circles, steel.cutouts), res=0.002)
    return float(np.sqrt(gt.outside_distance(uv) ** 2 + off**2).max()), k


def main() -> int:
    rng = np.random.default_rng(13)
    methods = {"previous": _params(PREVIOUS), "new": _params(WIDE)}
    p0 = methods["new"]
    cam = RigidTransform(p0.camera_to_base_translation, p0.camera_to_base_rotation)
    stats = {m: defaultdict(lambda: defaultdict(int)) for m in methods}
    counts = defaultdict(lambda: defaultdict(int))
    worst = dict.fromkeys(methods, 0.0)
    times = {m: [] for m in methods}
    t_start = time.perf_counter()
    for i in range(N_SCENES):
        kind = KINDS[i % len(KINDS)]
        scene = steel_scene(kind, rng)
        truth = visible_truth(scene, cam, np.array(p0.passthrough_min), np.array(p0.passthrough_max))
        labels = [label(gt, rng) for gt in truth]
        if labels[0] == "feasible":
            expect, target = "mobile", 0
        elif labels[0] == "infeasible" and len(labels) > 1 and labels[1] == "feasible":
            expect, target = "inchworm", 1
        elif labels[0] == "infeasible" and all(lb == "infeasible" for lb in labels):
            expect, target = "hold", None
        else:
            expect, target = None, None
        sparse = bool(i % 2)
        if os.environ.get("BENCH_VERBOSE"):
            print(i, kind, labels, expect)
        pts = frame(scene, cam, rng, sparse)
        variant = "sparse" if sparse else "dense"
        for key in (kind, variant, "all"):
            counts[key]["scenes"] += 1
            counts[key]["scored"] += expect is not None
            counts[key]["feasible"] += target is not None
        for m, params in methods.items():
            c0 = time.process_time()
            a = assess(pts, params)
            times[m].append((time.process_time() - c0) * 1e3)
            on = None
            if a.area_available:
                off, on = off_steel(a, scene, cam)
                worst[m] = max(worst[m], off)
            if os.environ.get("BENCH_VERBOSE"):
                print("   ", m, a.mode, on, a.reason[:150])
            for key in (kind, variant, "all"):
                s = stats[m][key]
                if a.area_available:
                    s["returned"] += 1
                    s["unsafe"] += off > UNSAFE_M
                if target is not None and a.area_available and on == target:
                    s["found"] += 1
                if expect is not None:
                    s["mode_ok"] += a.mode == expect
    elapsed = time.perf_counter() - t_start
    print(
        f"{N_SCENES} scenes (dense organized 640 x 480 / sparse unorganized alternate), "
        f"stripes 6-15 mm, clutter, 3 % dropouts; foot {L} x {W} m ({elapsed:.0f} s)\n"
    )
    print(f"{'scenes':<10}{'n':>4}{'feas':>5}{'scored':>7} | " + " | ".join(f"{m:^30}" for m in methods))
    print(f"{'':<26} | " + " | ".join(f"{'found':>9}{'modes':>9}{'unsafe':>12}" for _ in methods))
    for key in (*KINDS, "dense", "sparse", "all"):
        c = counts[key]
        row = f"{key:<10}{c['scenes']:>4}{c['feasible']:>5}{c['scored']:>7} | "
        cells = []
        for m in methods:
            s = stats[m][key]
            found = f"{100 * s['found'] / c['feasible']:.0f}%" if c["feasible"] else "-"
            modes = f"{100 * s['mode_ok'] / c['scored']:.0f}%" if c["scored"] else "-"
            cells.append(f"{found:>9}{modes:>9}{s['unsafe']:>6}/{s['returned']:<5}")
        print(row + " | ".join(cells))
    print()
    c = counts["all"]
    for m in methods:
        s = stats[m]["all"]
        print(
            f"{m:<9} foothold on {100 * s['found'] / max(c['feasible'], 1):5.1f} % of "
            f"{c['feasible']} clearly feasible targets, modes right "
            f"{100 * s['mode_ok'] / max(c['scored'], 1):5.1f} % "
            f"of {c['scored']}, unsafe feet {s['unsafe']} of {s['returned']} (worst "
            f"{worst[m] * 1000:.1f} mm off), median CPU {np.median(times[m]):.1f} ms/frame"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
