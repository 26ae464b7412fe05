"""Foothold accuracy: ``area.method`` paper (Algorithm 2) vs footprint, on generated scenes.

Each scene is one steel shape (plate, L, T, plate with holes, notched plate, narrow flange, two
plates with a gap) of random size, on a plane at 0.5-0.7 m in front of the camera, tilted up
to 40 deg and turned at random, sampled like a depth sensor (1.5-3 mm spacing, 1.5 mm noise,
2 % dropouts).  The truth comes from the analytic shape:

* feasible:   a random pose search on the exact shape finds a foot with >= 2 cm clearance;
* infeasible: the shape's largest inscribed circle is smaller than the foot's (no fit at all);
* marginal:   neither (counted for safety, not for recall).

unsafe = a returned foot rectangle that leaves the true surface by more than 5 mm anywhere
(a gap between two plates narrower than ``foothold.max_gap`` is surface: bridged by design).
recall = feasible scenes where a foot was returned.  Figures printed, never asserted.
Run: ``.venv/bin/python ara_perception/bench/bench_foothold.py`` (BENCH_SCENES to change 300).
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections import defaultdict  # noqa: E402

import numpy as np  # noqa: E402

from ara_perception.assessment import assess  # noqa: E402
from ara_perception.foothold import rect_samples  # noqa: E402
from ara_perception.geometry import RigidTransform, quat_to_matrix  # noqa: E402
from ara_perception.params import from_dict  # noqa: E402
from ara_perception.synthetic import GroundTruth, Shape, Surface, sample_surface  # noqa: E402

N_SCENES = int(os.environ.get("BENCH_SCENES", "300"))
L, W = 0.24, 0.28
UNSAFE_M = 0.005


def make_shape(kind: str, rng: np.random.Generator) -> Shape:
    u = rng.uniform
    if kind == "plate":
        return Shape([(0, 0, u(0.18, 0.6), u(0.18, 0.6))])
    if kind == "L":
        a, b = u(0.12, 0.4), u(0.12, 0.4)
        la, lb = u(0.4, 0.7), u(0.4, 0.7)
        return Shape([(0, 0, la, a), (0, 0, b, lb)])
    if kind == "T":
        bw, sw = u(0.1, 0.35), u(0.1, 0.35)
        return Shape([(0, 0.5, 0.6, 0.5 + bw), (0.3 - sw / 2, 0, 0.3 + sw / 2, 0.5 + bw)])
    if kind == "holes":
        s = u(0.4, 0.8)
        holes = [(u(0.1, s - 0.1), u(0.1, s - 0.1), u(0.02, 0.1)) for _ in range(int(rng.integers(1, 4)))]
        return Shape([(0, 0, s, s)], circles=holes)
    if kind == "notch":
        lx, ly = u(0.4, 0.8), u(0.3, 0.5)
        nw, depth = u(0.03, 0.15), u(0.1, ly)
        x0 = u(0.1, lx - 0.1 - nw)
        return Shape([(0, 0, lx, ly)], cutouts=[(x0, -0.1, x0 + nw, depth)])
    if kind == "flange":
        return Shape([(0, 0, 1.0, u(0.08, 0.3))])
    if kind == "gap":
        a, b, g = u(0.1, 0.3), u(0.1, 0.3), u(0.01, 0.06)
        return Shape([(0, 0, a, 0.5), (a + g, 0, a + g + b, 0.5)])
    raise ValueError(kind)


KINDS = ("plate", "L", "T", "holes", "notch", "flange", "gap")


def _params(values: dict):
    try:  # the footprint search's choice, not a reach-aware one (when configured)
        return from_dict(values | {"reach.method": "none"})
    except Exception:  # noqa: BLE001 - no reach parameters in this version
        return from_dict(values)


def bridged(shape: Shape, kind: str, max_gap: float) -> Shape:
    """The surface a foot may use: a gap between two plates narrower than ``foothold.max_gap``
    is bridged by design (the other shapes' holes and notches are >= 2 cm)."""
    if kind == "gap" and shape.rects[1][0] - shape.rects[0][2] < max_gap:
        return Shape([(0, 0, shape.rects[1][2], 0.5)])
    return shape


def place(shape: Shape, rng: np.random.Generator) -> Surface:
    """The shape on a plane in the camera frame, facing the camera, tilted and turned."""
    tilt = math.radians(rng.uniform(0, 40))
    az = rng.uniform(0, 2 * math.pi)
    n = np.array([math.sin(tilt) * math.cos(az), math.sin(tilt) * math.sin(az), -math.cos(tilt)])
    ref = np.array([1.0, 0, 0])
    e1 = ref - (ref @ n) * n
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    yaw = rng.uniform(0, 2 * math.pi)
    uu = math.cos(yaw) * e1 + math.sin(yaw) * e2
    vv = np.cross(n, uu)  # u x v = n: the shape's normal faces the camera
    u0, v0, u1, v1 = shape.bounds()
    centre = np.array([0.0, 0.0, rng.uniform(0.5, 0.7)])
    origin = centre - uu * (u0 + u1) / 2 - vv * (v0 + v1) / 2
    return Surface(shape, origin, uu, vv)


def off_surface(a, surf: Surface, gt: GroundTruth, cam: RigidTransform) -> float:
    """[m] furthest a returned foot rectangle gets from the true surface."""
    r_cam = cam.R.T @ quat_to_matrix(a.foot_orientation)
    c_cam = cam.R.T @ (a.foot_position - cam.t)
    loc = rect_samples([0.0, 0.0], 0.0, L, W, 0.002)
    pts = c_cam + loc[:, :1] * r_cam[:, 0] + loc[:, 1:] * r_cam[:, 1]
    uv, off = surf.to_local(pts)
    return float(np.sqrt(gt.outside_distance(uv) ** 2 + off**2).max())


def main() -> int:
    rng = np.random.default_rng(2024)
    wide = {"passthrough.min": [-3, -3, 0], "passthrough.max": [3, 3, 3]}
    methods = {"paper": _params(wide | {"area.method": "paper"}), "footprint": _params(wide)}
    max_gap = methods["footprint"].foothold_max_gap
    cam = RigidTransform(methods["paper"].camera_to_base_translation, methods["paper"].camera_to_base_rotation)
    stats = {m: defaultdict(lambda: defaultdict(int)) for m in methods}
    labels = defaultdict(lambda: defaultdict(int))
    worst = {m: 0.0 for m in methods}
    times = {m: [] for m in methods}
    t_start = time.perf_counter()
    for i in range(N_SCENES):
        kind = KINDS[i % len(KINDS)]
        shape = make_shape(kind, rng)
        surf = place(shape, rng)
        gt = GroundTruth(bridged(shape, kind, max_gap), res=0.002)
        if gt.max_inscribed_radius() < min(L, W) / 2 - 0.003:
            label = "infeasible"
        elif gt.witness(L, W, rng) >= 0.02:
            label = "feasible"
        else:
            label = "marginal"
        labels[kind][label] += 1
        labels["all"][label] += 1
        pts = sample_surface(surf, rng.uniform(0.0015, 0.003), rng)
        for m, params in methods.items():
            t0 = time.perf_counter()
            a = assess(pts, params)
            times[m].append((time.perf_counter() - t0) * 1e3)
            for key in (kind, "all"):
                s = stats[m][key]
                if a.area_available:
                    s["accepted"] += 1
                    s[f"accepted_{label}"] += 1
                    off = off_surface(a, surf, gt, cam)
                    worst[m] = max(worst[m], off)
                    if off > UNSAFE_M:
                        s["unsafe"] += 1
    elapsed = time.perf_counter() - t_start
    print(
        f"{N_SCENES} scenes, foot {L} x {W} m, unsafe = > {UNSAFE_M * 1000:.0f} mm off the "
        f"true surface ({elapsed:.0f} s)\n"
    )
    hdr = f"{'shape':<8}{'feas':>5}{'infs':>5}{'marg':>5} | " + " | ".join(f"{m:^27}" for m in methods)
    print(hdr)
    print(f"{'':<23} | " + " | ".join(f"{'recall':>9}{'unsafe':>9}{'acc.inf':>9}" for _ in methods))
    for key in (*KINDS, "all"):
        lab = labels[key]
        row = f"{key:<8}{lab['feasible']:>5}{lab['infeasible']:>5}{lab['marginal']:>5} | "
        cells = []
        for m in methods:
            s = stats[m][key]
            rec = f"{100 * s['accepted_feasible'] / lab['feasible']:.0f}%" if lab["feasible"] else "-"
            cells.append(f"{rec:>9}{s['unsafe']:>4}/{s['accepted']:<4}{s['accepted_infeasible']:>9}")
        print(row + " | ".join(cells))
    print()
    for m in methods:
        s = stats[m]["all"]
        lab = labels["all"]
        print(
            f"{m:<10} recall {100 * s['accepted_feasible'] / max(lab['feasible'], 1):5.1f} % "
            f"of {lab['feasible']} feasible, unsafe feet {s['unsafe']} of {s['accepted']} "
            f"returned, worst {worst[m] * 1000:.1f} mm off, median {np.median(times[m]):.1f} "
            f"ms/scene"
        )
    up, uf = stats["paper"]["all"]["unsafe"], stats["footprint"]["all"]["unsafe"]
    print(f"unsafe feet paper / footprint: {up} / {uf}" + (f" (footprint avoids all {up})" if uf == 0 else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
