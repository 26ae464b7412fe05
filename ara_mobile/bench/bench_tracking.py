"""Tracking benchmark: mixed PID vs pure pursuit on every standard path, and control step time.

Runs the closed loop of ``ara-track-bench`` (simulator with slip, motor lag, encoder
quantization, gyro noise; odometry + marker fixes as feedback) at 0.1 m/s for several seeds and
prints, per path: RMS / max cross-track error, final error, time, and the ratio pure pursuit /
mixed PID (> 1: the mixed PID tracks tighter). Pure pursuit runs at its default lookahead
(0.15 m, Nav2's 1.5 s lookahead time at 0.1 m/s) and at the best lookahead of a sweep, so the
comparison is not against a strawman. Then the control step time of both controllers, and the
time of one marker localization of a 640x480 frame, all measured in this run.

    .venv/bin/python ara_mobile/bench/bench_tracking.py [--seeds 3] [--speed 0.1]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from ara_mobile.marker_localization import CameraIntrinsics, MarkerLocalizer, marker_on_surface
from ara_mobile.marker_render import look_at, render_markers
from ara_mobile.paths import STANDARD_PATHS, standard_path
from ara_mobile.pure_pursuit import PurePursuit, PurePursuitParams
from ara_mobile.tracker import MixedPidTracker
from ara_mobile.tracking_run import RunConfig, run_tracking

SWEEP = (0.03, 0.05, 0.08)  # plus the default 0.15


def _runs(path, make, seeds, speed):
    rs = [run_tracking(path, make(), RunConfig(speed=speed, seed=s)) for s in seeds]
    return {
        "rms": float(np.mean([r.rms_cross_track_m for r in rs])),
        "max": float(np.max([r.max_cross_track_m for r in rs])),
        "final": float(np.max([r.final_error_m for r in rs])),
        "time": float(np.mean([r.time_s for r in rs])),
        "done": all(r.completed for r in rs),
        "step_us": float(np.mean([r.step_time_us for r in rs])),
    }


def tracking_table(seeds, speed) -> None:
    print(f"\n## Tracking at {speed} m/s, slip + noise on, seeds {list(seeds)} (RMS averaged, max over seeds)\n")
    print("| path | controller | RMS [mm] | max [mm] | final [mm] | time [s] | done | PP/PID RMS |")
    print("|---|---|---:|---:|---:|---:|---|---:|")
    for name in STANDARD_PATHS:
        path = standard_path(name)
        pid = _runs(path, MixedPidTracker, seeds, speed)
        pp = _runs(path, PurePursuit, seeds, speed)
        sweep = {
            L: _runs(path, lambda L=L: PurePursuit(PurePursuitParams(lookahead=L)), seeds, speed)["rms"] for L in SWEEP
        }
        sweep[PurePursuitParams().lookahead] = pp["rms"]
        best_L = min(sweep, key=sweep.get)
        for label, r in (("mixed_pid", pid), ("pure_pursuit L=0.15", pp)):
            ratio = f"{pp['rms'] / pid['rms']:.2f}" if label == "mixed_pid" else ""
            print(
                f"| {name} | {label} | {r['rms'] * 1e3:.2f} | {r['max'] * 1e3:.1f} | {r['final'] * 1e3:.1f} | "
                f"{r['time']:.1f} | {r['done']} | {ratio} |"
            )
        print(
            f"| {name} | pure_pursuit best L={best_L} | {sweep[best_L] * 1e3:.2f} | | | | | "
            f"{sweep[best_L] / pid['rms']:.2f} |"
        )


def speed_table(speeds=(0.05, 0.2, 0.25), seed=1) -> None:
    print(f"\n## Other speeds (seed {seed}): RMS cross-track [mm] mixed_pid / pure_pursuit L=0.15 (ratio)\n")
    print("| speed [m/s] | " + " | ".join(STANDARD_PATHS) + " |")
    print("|---|" + "---:|" * len(STANDARD_PATHS))
    for v in speeds:
        cells = []
        for name in STANDARD_PATHS:
            path = standard_path(name)
            a = run_tracking(path, "mixed_pid", RunConfig(speed=v, seed=seed))
            b = run_tracking(path, "pure_pursuit", RunConfig(speed=v, seed=seed))
            flag = "" if a.completed and b.completed else " (!)"
            cells.append(
                f"{a.rms_cross_track_m * 1e3:.2f} / {b.rms_cross_track_m * 1e3:.2f} "
                f"({b.rms_cross_track_m / a.rms_cross_track_m:.1f}x){flag}"
            )
        print(f"| {v} | " + " | ".join(cells) + " |")


def step_times(n=4000) -> None:
    print("\n## Control step time (lemniscate, robot on the path; mean of", n, "steps)\n")
    path = standard_path("lemniscate")
    rows = []
    for label, ctrl in (("mixed_pid", MixedPidTracker()), ("pure_pursuit", PurePursuit())):
        ctrl.set_path(path, 0.1)
        s = 0.0
        t_total = 0
        for _ in range(n):
            s = min(s + 0.002, path.length - 0.2)
            x, y = path.point_at(s)
            yaw = path.heading_at(s)
            t0 = time.perf_counter_ns()
            ctrl.step(x, y + 0.002, yaw, 0.02)
            t_total += time.perf_counter_ns() - t0
        rows.append((label, t_total / n / 1e3))
    base = rows[1][1]
    print("| controller | step [us] | vs pure pursuit | vs 20 ms period |")
    print("|---|---:|---:|---:|")
    for label, us in rows:
        print(f"| {label} | {us:.1f} | {us / base:.2f} | {us / 20000.0:.4f} |")


def marker_time(n=30) -> None:
    K = np.array([[525.0, 0, 319.5], [0, 525.0, 239.5], [0, 0, 1]])
    cam = CameraIntrinsics.from_lists(K.ravel(), [0.0] * 5)
    T_base_cam = look_at((0.05, 0, 0.25), (0.3, 0, 0))
    mmap = {0: marker_on_surface(0.45, 0.06, 0.3), 1: marker_on_surface(0.45, -0.08, -0.2)}
    loc = MarkerLocalizer(mmap, 0.06, T_base_cam)
    img = render_markers(K, (640, 480), marker_on_surface(0.15, 0.0, 0.05) @ T_base_cam, mmap, 0.06, blur_sigma=1.0)
    blank = np.full_like(img, 128)
    rows = []
    for label, im in (("blank frame (detector only)", blank), ("2 markers, detect + PnP", img)):
        loc.localize(im, cam)
        t0 = time.perf_counter()
        for _ in range(n):
            est = loc.localize(im, cam)
        rows.append((label, (time.perf_counter() - t0) / n * 1e3, est))
    print("\n## Marker localization, 640x480 grey\n")
    print("| frame | time [ms] | vs blank | error [mm] |")
    print("|---|---:|---:|---:|")
    for label, ms, est in rows:
        err = "" if est is None else f"{math.hypot(est.x - 0.15, est.y) * 1e3:.2f}"
        print(f"| {label} | {ms:.2f} | {ms / rows[0][1]:.2f} | {err} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--speed", type=float, default=0.1)
    a = ap.parse_args()
    t0 = time.perf_counter()
    tracking_table(range(a.seeds), a.speed)
    speed_table()
    step_times()
    marker_time()
    print(f"\n(bench wall time {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
