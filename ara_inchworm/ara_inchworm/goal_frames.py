"""Frames of an InchwormJump goal (no rclpy): physical <-> model joints, the feet's frames in
base_link, and the goal's target as the chain tip's pose in the standing sole (URDF base) frame.

- The URDF base is the standing foot's sole. The physical joint order (``joint_states``) is the
  URDF's with the REAR foot as the base; when the FRONT foot stands, the joints are mapped through
  the chain's symmetry (:func:`ara_inchworm.robot_model.swap_base`) both ways.
- A target may be given in ``foot_front`` / ``foot_rear`` (robot-aligned: x forward, z up, at the
  foot's sole; it must be the standing foot's frame) or ``base_link`` (the robot base in the mobile
  configuration, midway between the feet, ``foot_separation`` apart). With the ``surface_normal``
  convention the pose's z is the surface normal, as for a standing foot; ``tip`` takes the chain
  tip's convention (z out of the sole, into the surface).
"""

from __future__ import annotations

import math

import numpy as np

from ara_inchworm.jump_sequence import FRONT, REAR
from ara_inchworm.robot_model import SOLE_FLIP, ArmModel, make_transform, pose_to_matrix, rpy_to_matrix, swap_base

FOOT_FRAMES = {FRONT: "foot_front", REAR: "foot_rear"}


class GoalError(ValueError):
    """A goal cannot be executed as given (unknown frame, bad pose, no joint states, bad bound)."""


def to_model(model: ArmModel, q_phys, standing: int) -> np.ndarray:
    """Physical joints (REAR = URDF base) -> model joints with ``standing`` as the base."""
    return np.asarray(q_phys, float) if standing == REAR else swap_base(model, q_phys)


def to_physical(model: ArmModel, q_model, standing: int) -> np.ndarray:
    """Model joints with ``standing`` as the base -> physical joints (the inverse of :func:`to_model`)."""
    return np.asarray(q_model, float) if standing == REAR else swap_base(model, q_model)


def velocities_to_physical(v, standing: int) -> np.ndarray:
    """Joint velocities map like positions without the offsets (swap_base is affine, its linear
    part a reversal)."""
    v = np.asarray(v, float)
    return v if standing == REAR else v[::-1]


def foot_frame(foot: int, foot_separation: float) -> np.ndarray:
    """Robot-aligned foot frame (x forward, z up) in base_link for the mobile configuration."""
    x = 0.5 * foot_separation * (1 if foot == FRONT else -1)
    return make_transform(np.eye(3), [x, 0, 0])


def urdf_base_in_foot(standing: int) -> np.ndarray:
    """The URDF base (standing sole) in the standing foot's robot-aligned frame."""
    # The arm reaches towards the URDF's -x: the rear foot's URDF x points backwards, the front one's forwards.
    return make_transform(rpy_to_matrix(0, 0, math.pi if standing == REAR else 0.0), [0, 0, 0])


def target_in_model(
    position, orientation, frame_id: str, standing: int, foot_separation: float, convention: str = "surface_normal"
) -> np.ndarray:
    """The goal's target pose (``position`` xyz, ``orientation`` xyzw in ``frame_id``) as the chain
    tip's pose in the standing sole (URDF) frame.

    Raises:
        GoalError: a bad pose, the moving foot's own frame or an unknown frame.
    """
    try:
        t = pose_to_matrix(list(position), list(orientation))
    except ValueError as exc:
        raise GoalError(f"target_foot_pose: {exc}") from exc
    frame = frame_id.lstrip("/")
    if frame in ("", FOOT_FRAMES[standing]):
        in_foot = t
    elif frame == "base_link":
        in_foot = np.linalg.inv(foot_frame(standing, foot_separation)) @ t
    elif frame == FOOT_FRAMES[1 - standing]:
        raise GoalError(
            f"target_foot_pose is in {frame}, the moving foot's own frame; give it in "
            f"{FOOT_FRAMES[standing]} or base_link"
        )
    else:
        raise GoalError(f"target_foot_pose frame {frame!r} unknown (foot_front, foot_rear, base_link)")
    tip = np.linalg.inv(urdf_base_in_foot(standing)) @ in_foot
    if convention == "surface_normal":
        tip = tip @ SOLE_FLIP  # z of the surface normal -> the tip's z into the surface
    return tip


def goal_yaw_tolerance(goal_bound: float, parameter: float) -> float:
    """The free yaw [rad] a goal may use: the parameter, or less when the goal bounds it (0: no
    bound; the switching controller bounds it by the clearance perception measured).

    Raises:
        GoalError: a negative or non-finite bound.
    """
    g = float(goal_bound)
    if not math.isfinite(g) or g < 0.0:
        raise GoalError(f"yaw_tolerance must be >= 0 rad (0: the planner's parameter), got {g}")
    return parameter if g == 0.0 else min(parameter, g)


def path_in_foot(model: ArmModel, positions, standing: int) -> np.ndarray:
    """(N, 3) tip positions of a model-joint path in the standing foot's robot-aligned frame."""
    to_foot = urdf_base_in_foot(standing)
    return np.array([(to_foot @ model.fk(q))[:3, 3] for q in positions]).reshape(-1, 3)
