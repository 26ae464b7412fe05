"""ara-sim: check a world file, list its markers, render a camera frame to PNG.

    ara-sim check WORLD                 validate; print surfaces, areas, markers, start pose
    ara-sim markers WORLD               marker poses (world frame) as YAML, for a marker map
    ara-sim render WORLD -o frame.png   the camera's view from the start pose (rgb + depth PNGs)
    ara-sim plot WORLD -o world.png     a 3-D figure of the structure (surfaces, holes, rust, markers)

WORLD is a path or a shipped world's name (two_slabs, step_down, ibeam).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import yaml

from ara_sim.camera import CameraError, DepthNoise, VirtualRgbdCamera
from ara_sim.geometry import GeometryError, extrinsic_transform, matrix_to_quat
from ara_sim.plot import plot_world
from ara_sim.sim_world_params import SimWorldParams
from ara_sim.world import WorldError, load_world, resolve_world


def _check(world) -> None:
    print(f"world '{world.name}': {world.description}")
    for s in world.surfaces:
        print(
            f"  surface {s.name:<14} area {s.area:6.3f} m^2  normal {np.round(s.normal, 3).tolist()}  "
            f"holes {len(s.holes)}  rust {len(s.rust)}"
        )
    for m in world.markers:
        print(
            f"  marker {m.id:3d} ({m.dictionary}) on {m.surface}  size {m.size} m  "
            f"at {np.round(m.T_world_marker[:3, 3], 3).tolist()}"
        )
    print(f"  start on '{world.start_surface}' at {np.round(world.T_world_start[:3, 3], 3).tolist()}")


def _markers(world) -> None:
    out = {"frame": "world", "markers": []}
    for m in world.markers:
        out["markers"].append(
            {
                "id": m.id,
                "dictionary": m.dictionary,
                "size": m.size,
                "position": [round(float(v), 6) for v in m.T_world_marker[:3, 3]],
                "orientation": [round(float(v), 6) for v in matrix_to_quat(m.T_world_marker[:3, :3])],
            }
        )
    print(yaml.safe_dump(out, sort_keys=False), end="")


def _render(world, out: Path, seed: int) -> None:
    import cv2

    p = SimWorldParams()
    cam = VirtualRgbdCamera(world, p.intrinsics(), DepthNoise())
    T = world.T_world_start @ extrinsic_transform(p.camera_to_base__translation, p.camera_to_base__rotation)
    frame = cam.render(T, np.random.default_rng(seed))
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR))
    depth_mm = np.nan_to_num(frame.depth * 1000.0, nan=0.0).clip(0, 65535).astype(np.uint16)
    depth_path = out.with_name(out.stem + "_depth.png")
    cv2.imwrite(str(depth_path), depth_mm)
    print(
        f"wrote {out} and {depth_path} (16-bit depth in mm); "
        f"{np.isfinite(frame.depth).mean() * 100:.1f} % of pixels have depth"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="ara-sim", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name in ("check", "markers", "render", "plot"):
        sp = sub.add_parser(name)
        sp.add_argument("world")
        if name in ("render", "plot"):
            sp.add_argument("-o", "--output", type=Path, default=Path(f"sim_{name}.png"))
        if name == "render":
            sp.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    try:
        world = load_world(resolve_world(args.world))
        if args.cmd == "check":
            _check(world)
        elif args.cmd == "markers":
            _markers(world)
        elif args.cmd == "plot":
            print(f"wrote {plot_world(world, args.output)}")
        else:
            _render(world, args.output, args.seed)
    except (WorldError, CameraError, GeometryError) as exc:
        print(f"ara-sim: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
