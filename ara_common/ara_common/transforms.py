"""Rigid transforms and quaternions on :mod:`scipy.spatial.transform`.

Quaternions are ``(x, y, z, w)``, the order of ``geometry_msgs/Quaternion``. Homogeneous
transforms are 4x4 numpy arrays; ``T_a_b`` maps points of frame b into frame a
(``p_a = T_a_b @ p_b``).

One validation rule for every quaternion that enters the stack (:func:`unit_quaternion`): four
finite numbers whose norm is 1 within :data:`NORM_TOLERANCE`; such a quaternion is normalised,
anything else (zero, a wrong element order, a typo) raises :class:`QuaternionError`. Rounding in a
YAML file or a message passes; a quaternion that is not a rotation never silently becomes one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

#: A quaternion whose norm differs from 1 by more than this is refused, not normalised.
NORM_TOLERANCE = 0.01


class TransformError(ValueError):
    """A transform, rotation or quaternion that cannot be used (non-finite, degenerate, wrong shape)."""


class QuaternionError(TransformError):
    """A quaternion that is not a rotation: not 4 finite numbers, or its norm is not 1 (see :data:`NORM_TOLERANCE`)."""


def _as_xyzw(q: Any) -> np.ndarray:
    # A message (geometry_msgs/Quaternion or anything with x, y, z, w) or a sequence of 4.
    if all(hasattr(q, k) for k in ("x", "y", "z", "w")):
        q = (q.x, q.y, q.z, q.w)
    try:
        arr = np.asarray(q, dtype=float)
    except (TypeError, ValueError) as exc:
        raise QuaternionError(f"quaternion must be 4 numbers [qx, qy, qz, qw], got {q!r}") from exc
    return arr


def unit_quaternion(q: Any) -> np.ndarray:
    """``q`` as a unit quaternion ``[x, y, z, w]`` (float array), by the one validation rule.

    ``q`` is a sequence of four numbers or an object with ``x, y, z, w`` attributes.

    Raises:
        QuaternionError: not four finite numbers, or the norm is not 1 within :data:`NORM_TOLERANCE`
            (the zero quaternion included).
    """
    arr = _as_xyzw(q)
    if arr.shape != (4,) or not np.all(np.isfinite(arr)):
        raise QuaternionError(f"quaternion must be 4 finite numbers [qx, qy, qz, qw], got {arr.tolist()}")
    norm = float(np.linalg.norm(arr))
    if abs(norm - 1.0) > NORM_TOLERANCE:
        raise QuaternionError(f"quaternion {arr.tolist()} has norm {norm:.4f}, not 1 (the order is [qx, qy, qz, qw])")
    return arr / norm


def _rotation_matrix(R: Any) -> np.ndarray:
    m = np.asarray(R, dtype=float)
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise TransformError(f"rotation must be a finite 3x3 matrix, got shape {m.shape}")
    if np.linalg.det(m) <= 0.0:
        raise TransformError(f"matrix with determinant {np.linalg.det(m):.4f} is not a rotation")
    return m


def quat_to_matrix(q: Any) -> np.ndarray:
    """3x3 rotation matrix of the quaternion ``q`` = (x, y, z, w); raises :class:`QuaternionError`."""
    return Rotation.from_quat(unit_quaternion(q)).as_matrix()


def matrix_to_quat(R: Any) -> np.ndarray:
    """Unit quaternion ``[x, y, z, w]`` with ``w >= 0`` of a rotation matrix.

    A slightly non-orthonormal matrix gives the quaternion of the nearest rotation.

    Raises:
        TransformError: not a finite 3x3 matrix, or a reflection / singular matrix.
    """
    q = Rotation.from_matrix(_rotation_matrix(R)).as_quat(canonical=True)
    return q / np.linalg.norm(q)


def make_transform(R: Any, t: Any) -> np.ndarray:
    """4x4 homogeneous transform from a 3x3 rotation matrix and a translation of 3."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=float).reshape(3, 3)
    T[:3, 3] = np.asarray(t, dtype=float).reshape(3)
    return T


def pose_to_matrix(position: Any, orientation: Any) -> np.ndarray:
    """4x4 transform of a position (3 numbers or an object with x, y, z) and a quaternion.

    Raises:
        TransformError: a non-finite position; :class:`QuaternionError` for a bad orientation.
    """
    if all(hasattr(position, k) for k in ("x", "y", "z")):
        position = (position.x, position.y, position.z)
    p = np.asarray(position, dtype=float).reshape(-1)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise TransformError(f"position must be 3 finite numbers [m], got {p.tolist()}")
    return make_transform(quat_to_matrix(orientation), p)


def matrix_to_pose(T: Any) -> tuple[np.ndarray, np.ndarray]:
    """(position [3], quaternion [x, y, z, w] with w >= 0) of a 4x4 rigid transform."""
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise TransformError(f"transform must be 4x4, got shape {T.shape}")
    return T[:3, 3].copy(), matrix_to_quat(T[:3, :3])


def invert_transform(T: Any) -> np.ndarray:
    """Inverse of a rigid 4x4 transform (``R^T, -R^T t``)."""
    T = np.asarray(T, dtype=float)
    R = T[:3, :3]
    return make_transform(R.T, -R.T @ T[:3, 3])


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation of URDF ``rpy``: ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (fixed axes x, y, z)."""
    return Rotation.from_euler("xyz", [roll, pitch, yaw]).as_matrix()


def axis_angle_matrix(axis: Any, angle: float) -> np.ndarray:
    """Rotation by ``angle`` [rad] about ``axis`` (normalised; a zero axis raises :class:`TransformError`)."""
    a = np.asarray(axis, dtype=float).reshape(-1)
    n = float(np.linalg.norm(a)) if a.shape == (3,) else 0.0
    if not (math.isfinite(n) and n > 1e-12 and math.isfinite(angle)):
        raise TransformError(f"rotation axis must be 3 finite numbers, not zero, and the angle finite: {a}, {angle}")
    return Rotation.from_rotvec(a / n * angle).as_matrix()


def yaw_from_quaternion(q: Any) -> float:
    """Heading [rad] in (-pi, pi]: the rotation about z of ``q`` (x, y, z, w) as z-y-x Euler angles.

    ``q`` is a sequence of four numbers or an object with ``x, y, z, w``; it passes
    :func:`unit_quaternion` first (raises :class:`QuaternionError`).
    """
    x, y, z, w = unit_quaternion(q)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of a pure rotation by ``yaw`` [rad] about z; ``w >= 0``."""
    if not math.isfinite(yaw):
        raise TransformError(f"yaw must be finite, got {yaw!r}")
    yaw = math.remainder(yaw, 2.0 * math.pi)  # (-pi, pi]: keeps w = cos(yaw / 2) >= 0
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def yaw_matrix(yaw: float) -> np.ndarray:
    """3x3 rotation by ``yaw`` [rad] about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


__all__ = [
    "NORM_TOLERANCE",
    "QuaternionError",
    "TransformError",
    "axis_angle_matrix",
    "invert_transform",
    "make_transform",
    "matrix_to_pose",
    "matrix_to_quat",
    "pose_to_matrix",
    "quat_to_matrix",
    "rpy_to_matrix",
    "unit_quaternion",
    "yaw_from_quaternion",
    "yaw_matrix",
    "yaw_to_quaternion",
]
