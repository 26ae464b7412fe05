"""The planning scene of one jump stage (no rclpy): the plate under the standing foot, the plate
under the target and the configured obstacles, all in the standing sole (URDF base) frame."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ara_inchworm.robot_model import make_transform
from ara_inchworm.scene import Box, Scene


def obstacle_boxes(flat: Sequence[float]) -> list[Box]:
    """Boxes of a flat parameter list, 10 numbers each: center xyz, quaternion xyzw, size xyz.

    Raises:
        ValueError: a malformed box (Box.from_dict's reason, a trailing partial box too).
    """
    out = []
    for i in range(0, len(flat), 10):
        v = list(flat[i : i + 10])
        out.append(Box.from_dict({"center": v[0:3], "orientation": v[3:7], "size": v[7:10]}, f"obstacle_{i // 10}"))
    return out


def jump_scene(
    standing_size: Sequence[float], target_size: Sequence[float], obstacles: list[Box], target_tip: np.ndarray | None
) -> Scene:
    """The scene of a stage: the standing plate (``standing_size`` lx, ly, thickness [m]) under the
    base foot's sole; the target plate (``target_size``) under ``target_tip`` (the chain tip's goal
    pose, z into the surface), or a copy of the standing plate when the stage has no tip target
    (P_conv); ``obstacles``."""
    sx, sy, st = standing_size
    standing = Box(make_transform(np.eye(3), [0, 0, -st / 2]), np.array([sx, sy, st]), "standing_surface")
    if target_tip is None:
        target_surface = Box(standing.pose.copy(), standing.size.copy(), "target_surface")
    else:
        tx, ty, tt = target_size
        normal = -target_tip[:3, 2]
        target_surface = Box.surface(
            target_tip[:3, 3], normal, (tx, ty), tt, yaw_axis=target_tip[:3, 0], name="target_surface"
        )
    return Scene(standing, target_surface, obstacles)
