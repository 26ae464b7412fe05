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
from ara_sim.sim_world_node import pack_pointcloud2  # noqa: E402
from ara_sim.sim_world_params import SimWorldParams  # noqa: E402
from ara_sim.world import load_world, resolve_world  # noqa: E402


def best_of(fn, repeat: int) -> tuple[float, float, float]:
    """(best wall ms, median wall ms, best CPU ms) of ``repeat`` calls. CPU time (this process's)
    is what one core costs even when other jobs share the machine; wall time is what the node sees."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return min(wall) * 1e3, float(np.median(wall)) * 1e3, min(cpu) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--baseline-repeat", type=int, default=2)
    args = ap.parse_args()
    from std_msgs.msg import Header

    p = SimWorldParams()
    T_base_cam = extrinsic_transform(p.camera_to_base__translation, p.camera_to_base__rotation)
    print("virtual Xtion 640x480, start pose of each world, one thread")
    print(
        f"{'world':<10} {'surf':>4} {'paint ms':>9} {'render ms':>10} {'(median)':>9} {'cpu ms':>7} "
        f"{'no-noise':>9} {'still':>6} {'pack':>5} {'Hz wall':>8} {'Hz core':>8} {'base ms':>8} {'base cpu':>9} "
        f"{'speed-up':>9}"
    )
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
        best, med, cpu = best_of(lambda c=cam, r=rng, i=it: c.render(next(i), r), args.repeat)
        still, _, _ = best_of(lambda c=cam, t=T, r=rng: c.render(t, r), args.repeat)
        it2 = iter(poses * 2)
        clean, _, _ = best_of(lambda c=cam, i=it2: c.render(next(i), noise=False), args.repeat)
        xyz = cam.render(T, rng).xyz
        pack, _, pack_cpu = best_of(lambda x=xyz: pack_pointcloud2(x, Header(frame_id="cam")), args.repeat)
        base, _, base_cpu = best_of(lambda c=cam, t=T: c.render_reference(t), args.baseline_repeat)
        hz = 1e3 / (med + pack)
        hz_core = 1e3 / (cpu + pack_cpu)
        print(
            f"{name:<10} {len(world.surfaces):>4} {paint_ms:>9.0f} {best:>10.1f} {med:>9.1f} {cpu:>7.1f} "
            f"{clean:>9.1f} {still:>6.1f} {pack:>5.1f} {hz:>8.1f} {hz_core:>8.1f} {base:>8.0f} {base_cpu:>9.0f} "
            f"{base_cpu / cpu:>8.1f}x"
        )
    print("render: wall ms, best and median of N, a new pose each frame; cpu: best CPU ms of this process;")
    print("no-noise / still (same pose again: geometry cached, new noise) / pack (PointCloud2): best wall ms;")
    print("Hz wall = 1000 / (median render + pack) under this run's load; Hz core = 1000 / (cpu + pack cpu): one core")
    print("to itself. Node default: 5 Hz. speed-up = CPU of the exact reference caster (baseline: float64 unit rays,")
    print("exact polygon test of every pixel and surface, no raster, no culling) / CPU of render, same run.")


if __name__ == "__main__":
    main()
