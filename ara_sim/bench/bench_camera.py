"""Benchmark of the virtual RGB-D camera (640x480) on the shipped worlds, on one core.

Baseline, measured in the same run: the plain exact ray caster (``render_reference``: unit rays
in float64, the exact polygon test for every pixel and surface, no raster, no culling).
Prints per-world timings, the frame rate the node can sustain, and the speed-up over the baseline.
Run: .venv/bin/python ara_sim/bench/bench_camera.py [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core, as the node gets

import numpy as np  # noqa: E402

from ara_sim.camera import CameraIntrinsics, DepthNoise, VirtualRgbdCamera  # noqa: E402
from ara_sim.geometry import extrinsic_transform  # noqa: E402
from ara_sim.sim_world_node import SimWorldParams, pack_pointcloud2  # noqa: E402
from ara_sim.world import load_world, resolve_world  # noqa: E402


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times) * 1e3, float(np.median(times)) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--baseline-repeat", type=int, default=2)
    args = ap.parse_args()
    from std_msgs.msg import Header

    p = SimWorldParams()
    T_base_cam = extrinsic_transform(p.camera_to_base__translation, p.camera_to_base__rotation)
    print("virtual Xtion 640x480, start pose of each world, one thread")
    print(f"{'world':<10} {'surf':>4} {'paint ms':>9} {'render ms':>10} {'(median)':>9} {'no-noise ms':>12} "
          f"{'still ms':>9} {'pack ms':>8} {'max Hz':>7} {'baseline ms':>12} {'speed-up':>9}")
    for name in ("two_slabs", "step_down", "ibeam"):
        world = load_world(resolve_world(name))
        t0 = time.perf_counter()
        cam = VirtualRgbdCamera(world, CameraIntrinsics(), DepthNoise())
        paint_ms = (time.perf_counter() - t0) * 1e3
        T = world.T_world_start @ T_base_cam
        rng = np.random.default_rng(0)
        cam.render(T, rng)  # warm-up
        # A new pose every frame (the robot driving): defeats the still-pose geometry cache.
        poses = [T.copy() for _ in range(args.repeat)]
        for i, P in enumerate(poses):
            P[0, 3] += 1e-4 * (i + 1)
        it = iter(poses * 2)
        best, med = best_of(lambda c=cam, r=rng, i=it: c.render(next(i), r), args.repeat)
        still, _ = best_of(lambda c=cam, t=T, r=rng: c.render(t, r), args.repeat)
        it2 = iter(poses * 2)
        clean, _ = best_of(lambda c=cam, i=it2: c.render(next(i), noise=False), args.repeat)
        xyz = cam.render(T, rng).xyz
        pack, _ = best_of(lambda x=xyz: pack_pointcloud2(x, Header(frame_id="cam")), args.repeat)
        base, _ = best_of(lambda c=cam, t=T: c.render_reference(t), args.baseline_repeat)
        hz = 1e3 / (med + pack)
        print(f"{name:<10} {len(world.surfaces):>4} {paint_ms:>9.0f} {best:>10.1f} {med:>9.1f} {clean:>12.1f} "
              f"{still:>9.1f} {pack:>8.1f} {hz:>7.1f} {base:>12.0f} {base / best:>8.1f}x")
    print("render: best of N, a new pose each frame; still: the same pose again (geometry cached, new noise);")
    print("max Hz = 1000 / (median render + PointCloud2 packing); the node's default rate is 5 Hz;")
    print("speed-up = exact reference caster (baseline, no raster, no culling) / render, both with this run's load.")


if __name__ == "__main__":
    main()
