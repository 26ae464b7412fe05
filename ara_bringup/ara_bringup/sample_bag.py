"""Make the small sample bag shipped in ``ara_bringup/data/sample_bag`` (synthetic, deterministic).

It looks like a recording of the lab's robot: topic ``/camera/depth_registered/points``, frame
``camera_depth_optical_frame``, PointCloud2 with x, y, z float32 (unorganized), 5 Hz. The camera
sits where ``surface_assessor``'s default extrinsic puts it (0.5 m up, 60 deg down, p_base =
R p_cam + t). The scene: ``mobile_s`` seconds over a flat plate at the standing height (drive
on), then ``step_s`` seconds where the plate ahead is 7 cm lower (the paper's Fig. 12b step: worm
onto it). Depth noise 1 mm, seeded.

    python -m ara_bringup.sample_bag OUT [--mobile-s 3] [--step-s 4] [--rate 5] [--organized --rgb]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from ara_common.transforms import quat_to_matrix

from ara_bringup.bag import BagWriter, typestore

TOPIC = "/camera/depth_registered/points"
FRAME = "camera_depth_optical_frame"
CAM_T = np.array([0.10, 0.0, 0.50])
CAM_Q = (0.6830127, -0.6830127, 0.1830127, -0.1830127)  # x, y, z, w (camera -> base)
STEP_DOWN = 0.07  # [m] the paper's d = 7 cm lower surface


def render(
    height: float,
    rng: np.random.Generator,
    width: int = 220,
    rows: int = 165,
    fov_deg=(58.0, 45.0),
    depth_range=(0.49, 0.73),
    noise: float = 0.001,
) -> np.ndarray:
    """Ray-cast a ``rows`` x ``width`` depth camera onto the plane z = ``height`` (base frame).

    Returns an organized (rows, width, 3) float32 array in the camera frame, NaN where a ray
    misses the plane or falls outside ``depth_range`` (like a real sensor's invalid pixels).
    """
    R = quat_to_matrix(CAM_Q)
    tx = math.tan(math.radians(fov_deg[0]) / 2)
    ty = math.tan(math.radians(fov_deg[1]) / 2)
    u = np.linspace(-tx, tx, width)
    v = np.linspace(-ty, ty, rows)
    uu, vv = np.meshgrid(u, v)
    rays = np.stack([uu, vv, np.ones_like(uu)], -1)  # camera frame, z = 1
    d_base = rays @ R.T
    # camera origin in base is CAM_T; hit: CAM_T.z + s * d.z = height
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (height - CAM_T[2]) / d_base[..., 2]
    z = s + rng.normal(0.0, noise, s.shape)  # ray z component is 1: s is the depth
    ok = (s > 0) & (z >= depth_range[0]) & (z <= depth_range[1])
    pts = rays * z[..., None]
    pts[~ok] = np.nan
    return pts.astype(np.float32)


def pointcloud2(points: np.ndarray, stamp_ns: int, organized: bool, rgb: bool):
    """A rosbags PointCloud2 (x, y, z [, rgb] float32) from an organized (H, W, 3) array."""
    ts = typestore()
    PointCloud2 = ts.types["sensor_msgs/msg/PointCloud2"]
    PointField = ts.types["sensor_msgs/msg/PointField"]
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    if not organized:
        flat = points.reshape(-1, 3)
        points = flat[np.isfinite(flat).all(1)][None]
    h, w = points.shape[:2]
    names = ["x", "y", "z"] + (["rgb"] if rgb else [])
    cols = [points[..., 0], points[..., 1], points[..., 2]]
    if rgb:
        grey = np.full((h, w), (120 << 16) | (110 << 8) | 100, dtype=np.uint32).view(np.float32)
        cols.append(grey)
    arr = np.stack(cols, -1).astype(np.float32)
    fields = [PointField(name=n, offset=4 * i, datatype=7, count=1) for i, n in enumerate(names)]
    return PointCloud2(
        header=Header(stamp=Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), frame_id=FRAME),
        height=h,
        width=w,
        fields=fields,
        is_bigendian=False,
        point_step=4 * len(names),
        row_step=4 * len(names) * w,
        data=np.frombuffer(arr.tobytes(), dtype=np.uint8),
        is_dense=not organized,
    )


def make_sample_bag(
    out: str | Path,
    *,
    mobile_s: float = 3.0,
    step_s: float = 4.0,
    rate: float = 5.0,
    organized: bool = False,
    rgb: bool = False,
    seed: int = 7,
    t0_ns: int = 1_700_000_000 * 10**9,
) -> Path:
    """Write the bag; returns its path. Timestamps start at ``t0_ns`` (a fixed, past date)."""
    rng = np.random.default_rng(seed)
    n_mobile = int(round(mobile_s * rate))
    n_step = int(round(step_s * rate))
    with BagWriter(out) as w:
        for i in range(n_mobile + n_step):
            t = t0_ns + int(i * 1e9 / rate)
            height = 0.0 if i < n_mobile else -STEP_DOWN
            msg = pointcloud2(render(height, rng), t, organized, rgb)
            w.write_message(TOPIC, "sensor_msgs/msg/PointCloud2", t, msg)
    return Path(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ara_bringup.sample_bag", description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--mobile-s", type=float, default=3.0)
    ap.add_argument("--step-s", type=float, default=4.0)
    ap.add_argument("--rate", type=float, default=5.0)
    ap.add_argument("--organized", action="store_true")
    ap.add_argument("--rgb", action="store_true")
    a = ap.parse_args(argv)
    p = make_sample_bag(a.out, mobile_s=a.mobile_s, step_s=a.step_s, rate=a.rate, organized=a.organized, rgb=a.rgb)
    print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
