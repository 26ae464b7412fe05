"""``ara-assess``: assess one point cloud file like the ``surface_assessor`` node does.

    ara-assess CLOUD [--params YAML] [--set key=value ...] [--json] [--plot OUT.png]

CLOUD (.pcd / .ply / .npy, camera frame, metres).  ``--params`` takes the node's YAML;
``--set`` overrides single parameters (``--set foot.length=0.3 --set passthrough.max=[1,1,2]``).
``--json`` prints exactly one JSON object.  Exit status: 0 assessed (any mode), 1 the cloud could
not be read or holds fewer than 3 finite points (empty, truncated, one point, all NaN), 2 bad
parameters; in both error cases a ``hold`` with the reason is still printed on stdout and one
``ara-assess: error: ...`` line on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from .assessment import Assessment, assess
from .cloud_io import CloudFormatError, load_cloud
from .params import AssessorParams, ParameterError, from_dict, load_yaml, parse_assignment


def _hold(reason: str) -> Assessment:
    a = Assessment()
    a.reason = reason
    a.timing_ms = {"total": 0.0}
    return a


def _fail(reason: str, as_json: bool, code: int) -> int:
    """A ``hold`` with the reason on stdout, one error line on stderr; the exit status."""
    _print(_hold(reason), as_json)
    print(f"ara-assess: error: {reason}", file=sys.stderr)
    return code


def _print(a: Assessment, as_json: bool) -> None:
    if as_json:
        print(json.dumps(a.as_json()))
        return
    j = a.as_json()
    print(
        f"mode: {j['mode']}  (S = {j['switch_value']}: S_pa={j['plane_available']} "
        f"S_am={j['area_available']} S_hc={j['height_available']})"
    )
    print(f"reason: {j['reason']}")
    if j["plane"]:
        pl = j["plane"]
        print(
            "plane: normal [{}] centroid [{}] inliers {}".format(
                ", ".join(f"{v:.3f}" for v in pl["normal"]),
                ", ".join(f"{v:.3f}" for v in pl["centroid"]),
                pl["inliers"],
            )
        )
        print(f"height difference: {j['height_difference']:.4f} m")
    if j["foot_pose"]:
        fp = j["foot_pose"]
        print(
            "foot pose: position [{}] orientation [{}] clearance {:.3f} m".format(
                ", ".join(f"{v:.3f}" for v in fp["position"]),
                ", ".join(f"{v:.3f}" for v in fp["orientation"]),
                a.foot_clearance,
            )
        )

    def m(v):
        return "none" if v is None else f"{v:.3f} m"

    print(f"approach distance: {m(j['approach_distance'])}  standing edge: {m(j['standing_edge_distance'])}")
    print("timing [ms]: " + ", ".join(f"{k} {v:.1f}" for k, v in j["timing_ms"].items()))


def _plane_frame(a: Assessment):
    """2-D axes on the target plane (u: base x projected onto it) so tilted planes and walls
    are drawn undistorted."""
    import numpy as np

    n = np.asarray(a.plane.normal, dtype=float)
    ref = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 0, 1.0])
    u = ref - (ref @ n) * n
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    c = np.asarray(a.plane.centroid, dtype=float)
    return lambda p: np.stack([(np.asarray(p) - c) @ u, (np.asarray(p) - c) @ v], axis=-1)


def plot(a: Assessment, path: str) -> None:
    """The target plane seen along its normal: inliers, boundary, rectangles tried, foot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 6))
    if a.plane is not None:
        to2d = _plane_frame(a)
        if a.inlier_points is not None:
            p = to2d(a.inlier_points)
            ax.scatter(p[:, 0], p[:, 1], s=0.3, c="0.6", label="plane inliers")
        if a.boundary_points is not None and len(a.boundary_points):
            b = to2d(a.boundary_points)
            ax.scatter(b[:, 0], b[:, 1], s=6, c="tab:blue", label="boundary (Alg. 1)")
        for r in a.candidate_rects:
            c = to2d(r[:4])
            ax.plot(*zip(*[*c, c[0]]), lw=0.8, c="tab:orange")
        if a.foot_corners is not None:
            c = to2d(a.foot_corners)
            ax.plot(*zip(*[*c, c[0]]), lw=2.0, c="tab:red", label="foot")
            ax.plot(*to2d(a.foot_position), "r+", ms=12)
        ax.legend(loc="best", fontsize=7)
    ax.set_aspect("equal")
    ax.set_xlabel("plane u [m] (base x projected)")
    ax.set_ylabel("plane v [m]")
    ax.set_title(f"{a.mode}: {a.reason}"[:90], fontsize=8)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="ara-assess", description=__doc__.split("\n")[1])
    ap.add_argument("cloud", help="point cloud file (.pcd, .ply, .npy), camera frame")
    ap.add_argument("--params", help="node params YAML (surface_assessor: ros__parameters:)")
    ap.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one parameter (repeatable)",
    )
    ap.add_argument("--json", action="store_true", help="print exactly one JSON object")
    ap.add_argument("--plot", metavar="OUT.png", help="write a top-view plot")
    args = ap.parse_args(argv)
    try:
        params = AssessorParams()
        if args.params:
            params = load_yaml(args.params)
        over: dict[str, Any] = dict(parse_assignment(s) for s in args.overrides)
        params = from_dict(over, params)
    except ParameterError as exc:
        return _fail(f"parameter error: {exc}", args.json, 2)
    try:
        cloud = load_cloud(args.cloud)
    except (CloudFormatError, OSError) as exc:
        return _fail(f"cannot read cloud: {exc}", args.json, 1)
    finite = int(np.count_nonzero(np.isfinite(cloud.points).all(axis=1))) if len(cloud) else 0
    if finite < 3:
        return _fail(
            f"cannot use cloud: {args.cloud}: {len(cloud)} points, {finite} finite (need at least 3)", args.json, 1
        )
    a = assess(cloud.points, params, compute_boundary=bool(args.plot))
    _print(a, args.json)
    if args.plot:
        plot(a, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
