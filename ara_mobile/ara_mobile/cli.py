"""``ara-track-bench``: one closed-loop tracking run on the simulator, metrics as JSON.

    ara-track-bench (--path line|square|circle|lemniscate | --path-file XY.csv) [--speed V]
                    [--seed S] [--controller mixed_pid|pure_pursuit] [--no-noise] --json

XY.csv: two columns x,y [m], no header; the robot starts at the first point facing the second.
Prints {"rms_cross_track_m", "max_cross_track_m", "final_error_m", "time_s", "completed"}.
Exit status 0 when the run completed, 1 when it did not, 2 on bad arguments / path file.
"""

from __future__ import annotations

import argparse
import json
import sys

from ara_mobile.paths import STANDARD_PATHS, PathError, load_xy_csv, standard_path
from ara_mobile.tracker import TrackerError
from ara_mobile.tracking_run import CONTROLLERS, RunConfig, run_tracking


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="ara-track-bench", description=__doc__.split("\n\n")[0])
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--path", choices=STANDARD_PATHS, help="a standard path")
    src.add_argument("--path-file", help="CSV of x,y [m] rows, no header")
    ap.add_argument("--speed", type=float, default=0.1, help="cruise speed [m/s] (default 0.1)")
    ap.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    ap.add_argument("--controller", choices=CONTROLLERS, default="mixed_pid")
    ap.add_argument("--no-noise", action="store_true", help="ideal plant: no slip, lag or sensor noise")
    ap.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        path = standard_path(args.path) if args.path else load_xy_csv(args.path_file)
        res = run_tracking(path, args.controller, RunConfig(speed=args.speed, seed=args.seed, noise=not args.no_noise))
    except (PathError, TrackerError) as exc:
        print(f"ara-track-bench: {exc}", file=sys.stderr)
        return 2
    m = res.metrics()
    if args.json:
        print(json.dumps(m))
    else:
        for k, v in m.items():
            print(f"{k:20s} {v}")
    return 0 if res.completed else 1


if __name__ == "__main__":
    sys.exit(main())
