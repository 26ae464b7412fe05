"""Run setup of the mission demo (no rclpy): the per-run parameter overrides for
``ara-bringup --params`` (the world, its markers for the localizer), a shortened world, and which
surface a base pose stands on.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ara_common.share import package_share

from ara_sim.demo_process import log


def surface_of(world, T: np.ndarray, tol: float = 0.02, max_tilt_deg: float = 20.0) -> str | None:
    """The surface the base stands on: its plane within ``tol`` and its normal along base z."""
    best, best_h = None, tol
    for s in world.surfaces:
        h = abs(float((T[:3, 3] - s.origin) @ s.normal))
        if h <= best_h and float(T[:3, 2] @ s.normal) >= math.cos(math.radians(max_tilt_deg)):
            best, best_h = s.name, h
    return best


def write_params_dir(out: Path, world_path: Path, world, markers: bool = True) -> Path:
    """Per-run overrides for ara-bringup --params: the world, and its ArUco markers for the
    marker localizer (odom frame = the start pose; ``markers`` False: an id the world lacks, so no
    corrections), with the camera extrinsic the sim config gives."""
    import yaml

    from ara_sim.geometry import matrix_to_quat

    d = out / "params"
    d.mkdir(parents=True, exist_ok=True)
    world_yaml = {"sim_world": {"ros__parameters": {"world_file": str(world_path)}}}
    (d / "sim_world.yaml").write_text(yaml.safe_dump(world_yaml))
    sim_cfg = package_share("ara_bringup", "config", "sim", "sim_world.yaml")
    cam = {}
    if sim_cfg.is_file():
        cam = yaml.safe_load(sim_cfg.read_text())["sim_world"]["ros__parameters"].get("camera_to_base") or {}
    # The marker map in the localizer's odom frame (= base_link at the start pose: T_start^-1
    # T_world_marker), x y z qx qy qz qw. The conventions agree as they are (checked end to end
    # on rendered frames by test/test_marker_fix_on_sim.py): ara_sim's marker frame is OpenCV's
    # (origin at the centre, x right, y up the marker image, z out of the surface), as are the
    # localizer's corners (ArUco order), and ``size`` is the black square's side (the quiet zone
    # is extra), which is what ``marker_length`` means. The 22 deg the corrected odometry once
    # steered the base off its lane came from the localizer's 6-DOF fixes of the mission camera's
    # small markers at 320 x 240 (up to 3 cm and 3 deg off, and the tracker chases a point 3 cm
    # ahead), since fixed in ara_mobile (planar solve, contour corners: within 1 mm / 0.1 deg at
    # 640 x 480, 6 mm / 0.5 deg at 320 x 240).
    # The localizer takes one marker_length and dictionary: markers of another kind than the
    # most common are left out.
    prm: dict = {}
    kinds = [(float(m.size), m.dictionary) for m in world.markers]
    if markers and kinds:
        kind = max(set(kinds), key=kinds.count)
        T_start_inv = np.linalg.inv(world.T_world_start)
        ids, poses = [], []
        for m in world.markers:
            if (float(m.size), m.dictionary) != kind:
                log(
                    f"marker {m.id} ({m.size} m, {m.dictionary}) left out of the localizer's map "
                    f"(one size and dictionary: {kind[0]} m, {kind[1]})"
                )
                continue
            T = T_start_inv @ m.T_world_marker
            ids.append(int(m.id))
            poses += [float(v) for v in T[:3, 3]] + [float(v) for v in matrix_to_quat(T[:3, :3])]
        prm.update({"marker_ids": ids, "marker_poses": poses, "marker_length": kind[0], "dictionary": kind[1]})
    else:
        # No corrections (--no-markers, or a world without markers): an id the world does not
        # have (the localizer's default map, id 0 at the origin, would misplace a world's id 0).
        prm.update({"marker_ids": [49], "marker_poses": [0.0, 0.0, -10.0, 0.0, 0.0, 0.0, 1.0]})
    if cam:
        prm["camera_to_base"] = cam
    if prm:
        (d / "marker_localizer.yaml").write_text(yaml.safe_dump({"marker_localizer": {"ros__parameters": prm}}))
    return d


def shortened_world(src: Path, out: Path, start_x: float) -> Path:
    """A copy of the world file with the robot's start moved ``start_x`` along its heading."""
    import yaml

    doc = yaml.safe_load(Path(src).read_text())
    robot = doc.get("robot") or {}
    pos = np.asarray(robot.get("position", [0.0, 0.0, 0.0]), dtype=float)
    head = np.asarray(robot.get("heading", [1.0, 0.0, 0.0]), dtype=float)
    robot["position"] = [float(v) for v in pos + start_x * head / np.linalg.norm(head)]
    doc["robot"] = robot
    doc["name"] = f"{doc.get('name', 'world')}_from_{start_x:.2f}"
    path = out / "world.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path
