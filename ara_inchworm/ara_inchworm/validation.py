"""Independent checks of a planned jump trajectory (used by the tests, the CLI self-check and the benchmark)."""

from __future__ import annotations

import math

import numpy as np

from .collision import CollisionChecker
from .ik import pose_error
from .robot_model import ArmModel
from .scene import Scene
from .trajectory import Trajectory, TrajectoryError, check_trajectory


def validate_jump(
    model: ArmModel,
    scene: Scene,
    traj: Trajectory,
    target: np.ndarray,
    start=None,
    resolution: float = 0.005,
    contact_tail: float = 0.06,
    position_tol: float = 0.01,
    angle_tol: float = math.radians(3.0),
) -> list[str]:
    """Everything wrong with ``traj`` (an empty list when it is valid).

    - starts at ``start``; times strictly increasing from 0; joint speeds within the URDF limits;
    - every straight joint-space line between consecutive points collision-free at ``resolution`` [rad]
      with unpadded shapes; the moving foot may touch a surface only within ``contact_tail`` [m] of the
      target (the approach) or of the start (lifting off a surface);
    - the last point within ``position_tol`` [m] and ``angle_tol`` [rad] of the target (or its 180 deg twin).
    """
    errors: list[str] = []
    p = np.asarray(traj.positions, float)
    if len(p) == 0:
        return ["empty trajectory"]
    try:
        check_trajectory(traj, model.velocity, model.lower, model.upper)
    except TrajectoryError as exc:
        errors.append(str(exc))
    if start is not None and np.max(np.abs(p[0] - np.asarray(start, float))) > 1e-6:
        errors.append("trajectory does not start at the start joints")
    strict = CollisionChecker(model, scene)
    touch = CollisionChecker(model, scene, allow_contact=("standing_surface", "target_surface"))
    p_start = model.fk(p[0])[:3, 3]
    p_end = target[:3, 3]
    for i in range(len(p) - 1):
        a, b = p[i], p[i + 1]
        n = max(1, int(math.ceil(float(np.max(np.abs(b - a))) / resolution)))
        for k in range(0, n + 1):
            q = a + (b - a) * (k / n)
            if strict.is_valid(q):
                continue
            tip = model.fk(q)[:3, 3]
            near = min(np.linalg.norm(tip - p_end), np.linalg.norm(tip - p_start)) <= contact_tail
            if near and touch.is_valid(q):
                continue
            hit = strict.first_collision(q) or ("joint limits", "")
            errors.append(f"segment {i} collides at fraction {k / n:.2f}: {hit[0]} with {hit[1]}")
            break
        if len(errors) > 5:
            break
    perr, rerr = pose_error(model, p[-1], target)
    if perr > position_tol or rerr > angle_tol:
        errors.append(f"last point {perr * 1e3:.1f} mm / {math.degrees(rerr):.2f} deg from the target")
    return errors
