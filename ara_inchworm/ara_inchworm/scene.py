"""The jump scene: the standing and target surfaces and the obstacles, as oriented boxes.

All in the standing foot's sole frame (the URDF root), metres. A box's +z face is its surface. The JSON
form is the one ``ara-plan-jump`` reads (``{"center", "orientation", "size"}`` per box).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .robot_model import make_transform, matrix_to_quat, pose_to_matrix, quat_to_matrix


class SceneError(ValueError):
    """A scene (file or dict) is malformed: a missing key, a non-finite number, a degenerate box."""


@dataclass
class Box:
    """An oriented box; ``pose`` is its centre's 4x4 pose, ``size`` its full extents (lx, ly, lz)."""

    pose: np.ndarray
    size: np.ndarray
    name: str = ""

    @classmethod
    def from_dict(cls, d: dict, name: str = "") -> Box:
        try:
            center = [float(v) for v in d["center"]]
            orient = [float(v) for v in d.get("orientation", [0, 0, 0, 1])]
            size = np.array([float(v) for v in d["size"]])
        except (KeyError, TypeError, ValueError) as exc:
            raise SceneError(f"box {name or '?'}: {exc!r} in {d!r}") from exc
        if len(center) != 3 or len(orient) != 4 or size.shape != (3,):
            raise SceneError(f"box {name}: center needs 3, orientation 4, size 3 numbers")
        if not (np.all(np.isfinite(center)) and np.all(np.isfinite(orient)) and np.all(np.isfinite(size))):
            raise SceneError(f"box {name}: non-finite number in {d!r}")
        if np.any(size <= 0):
            raise SceneError(f"box {name}: size {size.tolist()} must be positive")
        try:
            pose = pose_to_matrix(center, orient)
        except ValueError as exc:
            raise SceneError(f"box {name}: {exc}") from exc
        return cls(pose, size, name)

    def to_dict(self) -> dict:
        return {
            "center": self.pose[:3, 3].tolist(),
            "orientation": matrix_to_quat(self.pose[:3, :3]).tolist(),
            "size": self.size.tolist(),
        }

    @property
    def normal(self) -> np.ndarray:
        """The surface (+z face) normal."""
        return self.pose[:3, 2].copy()

    @property
    def top_center(self) -> np.ndarray:
        return self.pose[:3, 3] + self.pose[:3, 2] * 0.5 * self.size[2]

    def lowered(self, depth: float) -> Box:
        """The same box with its +z face moved ``depth`` into the box (to allow touching contact)."""
        pose = self.pose.copy()
        pose[:3, 3] -= self.pose[:3, 2] * 0.5 * depth
        size = self.size.copy()
        size[2] = max(size[2] - depth, 1e-4)
        return Box(pose, size, self.name)

    @staticmethod
    def surface(top_center, normal, size_xy=(0.5, 0.5), thickness=0.02, yaw_axis=None, name="") -> Box:
        """A plate whose +z face, centred at ``top_center``, has normal ``normal``."""
        n = np.asarray(normal, float)
        n = n / np.linalg.norm(n)
        ref = (
            np.asarray(yaw_axis, float)
            if yaw_axis is not None
            else (np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0]))
        )
        x = ref - n * (ref @ n)
        x /= np.linalg.norm(x)
        y = np.cross(n, x)
        r = np.column_stack([x, y, n])
        c = np.asarray(top_center, float) - n * 0.5 * thickness
        return Box(make_transform(r, c), np.array([size_xy[0], size_xy[1], thickness]), name)


@dataclass
class Scene:
    """Surfaces, obstacles, the target foot pose and the start joints of one jump."""

    standing_surface: Box
    target_surface: Box
    obstacles: list[Box] = field(default_factory=list)
    target_foot_pose: np.ndarray | None = None  # 4x4, the moving foot's sole frame
    start_joints: np.ndarray | None = None

    def boxes(self) -> list[Box]:
        return [self.standing_surface, self.target_surface, *self.obstacles]

    @classmethod
    def from_dict(cls, d: dict) -> Scene:
        """Parse the ``ara-plan-jump`` scene dict (see the package README). Raises SceneError."""
        if not isinstance(d, dict):
            raise SceneError("scene must be a JSON object")
        for key in ("standing_surface", "target_surface"):
            if key not in d:
                raise SceneError(f"scene lacks {key!r}")
        standing = Box.from_dict(d["standing_surface"], "standing_surface")
        target = Box.from_dict(d["target_surface"], "target_surface")
        obstacles = [Box.from_dict(o, f"obstacle_{i}") for i, o in enumerate(d.get("obstacles", []) or [])]
        tfp = None
        if d.get("target_foot_pose") is not None:
            t = d["target_foot_pose"]
            try:
                tfp = pose_to_matrix(t["position"], t["orientation"])
            except (KeyError, TypeError, ValueError) as exc:
                raise SceneError(f"target_foot_pose: {exc}") from exc
        start = None
        if d.get("start_joints") is not None:
            try:
                start = np.array([float(v) for v in d["start_joints"]])
            except (TypeError, ValueError) as exc:
                raise SceneError(f"start_joints: {exc}") from exc
            if start.shape != (6,) or not np.all(np.isfinite(start)):
                raise SceneError(f"start_joints must be 6 finite numbers, got {d['start_joints']!r}")
        return cls(standing, target, obstacles, tfp, start)

    @classmethod
    def load(cls, path: str | Path) -> Scene:
        try:
            text = Path(path).read_text()
        except OSError as exc:
            raise SceneError(f"cannot read scene {path}: {exc}") from exc
        try:
            return cls.from_dict(json.loads(text))
        except json.JSONDecodeError as exc:
            raise SceneError(f"scene {path} is not JSON: {exc}") from exc

    def to_dict(self) -> dict:
        d = {
            "standing_surface": self.standing_surface.to_dict(),
            "target_surface": self.target_surface.to_dict(),
            "obstacles": [o.to_dict() for o in self.obstacles],
        }
        if self.target_foot_pose is not None:
            d["target_foot_pose"] = {
                "position": self.target_foot_pose[:3, 3].tolist(),
                "orientation": matrix_to_quat(self.target_foot_pose[:3, :3]).tolist(),
            }
        if self.start_joints is not None:
            d["start_joints"] = [float(v) for v in self.start_joints]
        return d


def default_standing_surface(size_xy=(1.0, 1.0), thickness=0.02) -> Box:
    """A plate under the standing foot: its top face is the sole plane z = 0."""
    return Box(
        make_transform(np.eye(3), [0.0, 0.0, -0.5 * thickness]),
        np.array([size_xy[0], size_xy[1], thickness]),
        "standing_surface",
    )


def plates_scene(
    target_tip: np.ndarray | None, standing_size=(0.3, 0.4, 0.02), target_size=(0.4, 0.4, 0.02), obstacles=()
) -> Scene:
    """The ``inchworm_planner`` node's scene: a plate under the standing foot (its top the sole plane),
    a plate under the target tip pose (or, None, a second copy of the standing plate), ``obstacles``."""
    sx, sy, st = standing_size
    standing = Box(make_transform(np.eye(3), [0, 0, -st / 2]), np.array([sx, sy, st], float), "standing_surface")
    if target_tip is None:
        target = Box(standing.pose.copy(), standing.size.copy(), "target_surface")
    else:
        tx, ty, tt = target_size
        target = Box.surface(
            target_tip[:3, 3], -target_tip[:3, 2], (tx, ty), tt, yaw_axis=target_tip[:3, 0], name="target_surface"
        )
    return Scene(standing, target, list(obstacles))


def foot_on_surface_pose(position, normal, yaw: float = 0.0) -> np.ndarray:
    """Tip (moving sole) pose for a foot lying flat at ``position`` on a surface with ``normal``.

    The tip's z points out of the sole, i.e. into the surface (-normal). ``yaw`` turns the foot about
    the normal. With normal +z and yaw 0 the orientation is (0, 1, 0, 0).
    """
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    z = -n
    ref = np.array([-1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 0, 1.0])
    x = ref - z * (ref @ z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    r = np.column_stack([x, y, z])
    c, s = math.cos(yaw), math.sin(yaw)
    r = r @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return make_transform(r, np.asarray(position, float))


__all__ = [
    "Box",
    "Scene",
    "SceneError",
    "default_standing_surface",
    "foot_on_surface_pose",
    "plates_scene",
    "quat_to_matrix",
]
