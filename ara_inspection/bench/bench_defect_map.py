"""Benchmark: the defect map of simulated surveys scored against the worlds' painted rust.

    .venv/bin/python ara_inspection/bench/bench_defect_map.py [--worlds two_slabs step_down ibeam] [--step 0.05]

The simulated camera (mission mount) drives straight ahead from each world's start (two_slabs to
the wall, step_down to the step, ibeam to the gap); every frame goes through the deployed map
pipeline (registration on the steel, the shipped net, the vote map). Scored per world: patches
>= 3 cm across and >= 90 % in view detected, area and centroid errors of the detected ones, false
defects per m2 of inspected steel, defects off the steel, rust pixels left on the background.
Rows: the shipped configuration; the naive baseline (every pixel of the image inspected and
mapped at the inspector's 0.5 threshold, no marker mask, one vote is enough) measured in the
same run; the shipped one with the markers inspected; with a 2 mm/frame odometry random walk.
Goals: detected >= 90 %, area error <= 20 %, centroid error <= 3 cm, <= 1 false / m2, 0 off steel.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from ara_inspection.defect_map import DefectMapParams
from ara_inspection.inspector import CorrosionInspector
from ara_inspection.sim_survey import drive_poses, survey
from ara_inspection.steel_registration import RegistrationParams

STOPS = {"two_slabs": 0.8, "step_down": 0.5, "ibeam": 0.6}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--worlds", nargs="+", default=list(STOPS))
    ap.add_argument("--step", type=float, default=0.05, help="[m] between frames")
    args = ap.parse_args(argv)
    from ara_sim.world import load_world, resolve_world

    torch.set_num_threads(1)
    insp = CorrosionInspector()
    # Naive: the whole frame is "steel" (tolerance beyond the scene), mapped at the net's threshold.
    naive = dict(
        registration=RegistrationParams(
            tolerance=0.2, fit_tolerance=0.2, max_depth=20.0, close_px=0, core_fraction=0.0, max_planes=1
        ),
        map_threshold=0.5,
        markers="",
        map_params=DefectMapParams(min_vote=0.01),
    )
    configs = [
        ("shipped", {}),
        ("naive baseline", naive),
        ("markers inspected", dict(markers="")),
        ("odometry drift 2 mm/frame", dict(pose_noise=0.002)),
    ]
    print(
        f"{'world':10s} {'configuration':27s} {'frames':>6s} {'counted':>7s} {'detected':>8s} {'area err':>8s} "
        f"{'centr cm':>8s} {'false/m2':>8s} {'off':>4s} {'bg px':>7s} {'ms/frame':>8s} {'meets':>5s}"
    )
    for name in args.worlds:
        w = load_world(resolve_world(name))
        poses = drive_poses(w, 0.0, STOPS.get(name, 0.6), args.step)
        for label, kw in configs:
            kw = dict(kw)
            t0, c0 = time.perf_counter(), time.process_time()
            r = survey(w, poses, inspector=insp, seed=1, **kw)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            s = r.score
            counted = sum(p.counts for p in s.patches)
            print(
                f"{name:10s} {label:27s} {r.frames:6d} {counted:7d} {100 * s.detected_fraction:7.0f}% "
                f"{100 * s.max_area_error:7.1f}% {s.max_centroid_error_cm:8.2f} {s.false_per_m2:8.2f} "
                f"{len(s.off_steel):4d} {r.background_rust_px:7d} {np.median(r.frame_ms):8.0f} "
                f"{'yes' if s.meets() else 'no':>5s}   (wall {wall:.1f} s, cpu {cpu:.1f} s)",
                flush=True,
            )
    print(
        "goals: detected >= 90 %, area error <= 20 %, centroid <= 3 cm, <= 1 false defect / m2, 0 off steel; "
        "ms/frame = median per frame (registration + net + map), one torch thread"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
