"""Small rigid-transform helpers (quaternions are [qx, qy, qz, qw], as in geometry_msgs).

``quat_to_matrix`` / ``matrix_to_quat`` are :mod:`ara_common.transforms` (one validation rule for
the stack; a slightly skewed matrix gives the nearest rotation's quaternion), re-exported here.
"""

from __future__ import annotations

import numpy as np
from ara_common.transforms import matrix_to_quat, quat_to_matrix

__all__ = ["RigidTransform", "frame_from_axes", "matrix_to_quat", "quat_to_matrix"]


def frame_from_axes(x_axis, z_axis) -> np.ndarray:
    """Right-handed rotation matrix with columns x, y, z; x is orthogonalised against z."""
    z = np.asarray(z_axis, dtype=np.float64)
    z = z / np.linalg.norm(z)
    x = np.asarray(x_axis, dtype=np.float64)
    x = x - np.dot(x, z) * z
    x = x / np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


class RigidTransform:
    """``p_out = R p_in + t``."""

    def __init__(self, translation, rotation_quat) -> None:
        self.t = np.asarray(translation, dtype=np.float64).reshape(3)
        self.R = quat_to_matrix(rotation_quat)

    def points(self, p: np.ndarray) -> np.ndarray:
        """Transform points ``(k, 3)`` (or one point ``(3,)``)."""
        return np.asarray(p) @ self.R.T + self.t

    def vectors(self, v: np.ndarray) -> np.ndarray:
        """Rotate direction vectors (no translation)."""
        return np.asarray(v) @ self.R.T
