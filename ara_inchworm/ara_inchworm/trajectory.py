"""Joint trajectories: densification, time parameterisation within velocity/acceleration limits, checks.

The time parameterisation is a forward/backward pass over the arc length of the piecewise-linear
joint path (the classic two-pass method, exact for straight segments): along a segment with unit
direction u the path speed is bounded by ``min_j vmax_j / |u_j|`` and its acceleration by
``min_j amax_j / |u_j|``. Straight segments cannot turn a corner at speed, so the path speed at a
waypoint where the direction changes is limited such that the jump in each joint's velocity stays below
``corner_velocity_jump`` (a few hundredths of rad/s: the servos' position loops absorb that; a real
blend would need a curved path, which would leave the collision-checked lines).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


class TrajectoryError(ValueError):
    """A trajectory violates its limits, is not strictly timed, or has bad numbers."""


@dataclass
class Trajectory:
    """Positions [n x dof] at strictly increasing times [n] (the first 0), with velocities [n x dof]."""

    joint_names: list[str]
    positions: np.ndarray
    times: np.ndarray
    velocities: np.ndarray | None = None
    labels: list[str] = field(default_factory=list)  # per point: 'departure', 'transit', 'approach', ...

    @property
    def duration(self) -> float:
        return float(self.times[-1]) if len(self.times) else 0.0

    def to_dict(self) -> dict:
        """The ``ara-plan-jump`` JSON form."""
        return {
            "joint_names": list(self.joint_names),
            "points": [
                {"positions": [float(v) for v in p], "time_from_start": float(t)}
                for p, t in zip(self.positions, self.times)
            ],
        }

    def sample(self, t: float) -> np.ndarray:
        """Linear interpolation of the positions at time ``t`` (clamped to the ends)."""
        if t <= self.times[0]:
            return self.positions[0].copy()
        if t >= self.times[-1]:
            return self.positions[-1].copy()
        i = int(np.searchsorted(self.times, t)) - 1
        a = (t - self.times[i]) / (self.times[i + 1] - self.times[i])
        return self.positions[i] + a * (self.positions[i + 1] - self.positions[i])

    def path_length(self) -> float:
        """Joint-space length [rad] (sum of Euclidean segment lengths)."""
        if len(self.positions) < 2:
            return 0.0
        return float(np.sum(np.linalg.norm(np.diff(self.positions, axis=0), axis=1)))


def densify(points, max_step: float) -> tuple[np.ndarray, list[int]]:
    """Insert points on every straight segment so no joint moves more than ``max_step`` [rad] between points.

    Returns (points, index in the output of each input point).
    """
    pts = [np.asarray(p, float) for p in points]
    out = [pts[0]]
    idx = [0]
    for a, b in zip(pts[:-1], pts[1:]):
        n = max(1, int(math.ceil(float(np.max(np.abs(b - a))) / max_step - 1e-9)))
        for k in range(1, n + 1):
            out.append(a + (b - a) * (k / n))
        idx.append(len(out) - 1)
    return np.array(out), idx


def remove_duplicates(points, eps: float = 1e-9) -> np.ndarray:
    pts = [np.asarray(points[0], float)]
    for p in points[1:]:
        p = np.asarray(p, float)
        if np.max(np.abs(p - pts[-1])) > eps:
            pts.append(p)
    return np.array(pts)


def time_parameterize(
    points, max_velocity, max_acceleration, corner_velocity_jump: float = 0.02, joint_names=None, labels=None
) -> Trajectory:
    """Time the piecewise-linear path through ``points`` (starting and ending at rest).

    Args:
        points: [n x dof] waypoints (duplicates are dropped).
        max_velocity, max_acceleration: per-joint limits [rad/s], [rad/s^2] (scalars broadcast).
        corner_velocity_jump: [rad/s] allowed per-joint velocity jump at a direction change.
    """
    pts = np.asarray(points, float)
    if pts.ndim != 2 or len(pts) == 0 or not np.all(np.isfinite(pts)):
        raise TrajectoryError("trajectory points must be a non-empty finite n x dof array")
    keep = [0]
    for i in range(1, len(pts)):
        if np.max(np.abs(pts[i] - pts[keep[-1]])) > 1e-9:
            keep.append(i)
    pts = pts[keep]
    labels = [labels[i] for i in keep] if labels is not None else []
    dof = pts.shape[1]
    vmax = np.broadcast_to(np.asarray(max_velocity, float), (dof,))
    amax = np.broadcast_to(np.asarray(max_acceleration, float), (dof,))
    if np.any(vmax <= 0) or np.any(amax <= 0):
        raise TrajectoryError("velocity and acceleration limits must be positive")
    names = list(joint_names) if joint_names is not None else [f"j{i}" for i in range(dof)]
    n = len(pts)
    if n == 1:
        return Trajectory(names, pts, np.zeros(1), np.zeros((1, dof)), labels)
    seg = np.diff(pts, axis=0)
    length = np.linalg.norm(seg, axis=1)
    u = seg / length[:, None]
    with np.errstate(divide="ignore"):
        v_seg = np.min(vmax / np.abs(u), axis=1)  # path-speed limit per segment
        a_seg = np.min(amax / np.abs(u), axis=1)
    # Path-speed cap at the waypoints: rest at both ends, corner limit inside.
    cap = np.zeros(n)
    for i in range(1, n - 1):
        du = np.abs(u[i] - u[i - 1])
        with np.errstate(divide="ignore"):
            corner = np.min(np.where(du > 1e-12, corner_velocity_jump / np.maximum(du, 1e-300), np.inf))
        cap[i] = min(v_seg[i - 1], v_seg[i], corner)
    # Forward pass (acceleration), backward pass (deceleration).
    v = cap.copy()
    for i in range(1, n):
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2 * a_seg[i - 1] * length[i - 1]))
    for i in range(n - 2, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2 * a_seg[i] * length[i]))
    times = np.zeros(n)
    for i in range(n - 1):
        vs, ve, vm, a, d = v[i], v[i + 1], v_seg[i], a_seg[i], length[i]
        # Trapezoid on this segment: accelerate from vs, cruise at most vm, decelerate to ve.
        peak = math.sqrt(max(0.0, (2 * a * d + vs * vs + ve * ve) / 2))
        if peak <= vm:
            t = (peak - vs) / a + (peak - ve) / a
        else:
            d_acc = (vm * vm - vs * vs) / (2 * a)
            d_dec = (vm * vm - ve * ve) / (2 * a)
            t = (vm - vs) / a + (vm - ve) / a + (d - d_acc - d_dec) / vm
        times[i + 1] = times[i] + max(t, 1e-6)
    vel = np.zeros((n, dof))
    for i in range(1, n - 1):
        vel[i] = v[i] * 0.5 * (u[i - 1] + u[i])
    return Trajectory(names, pts, times, vel, labels)


def check_trajectory(traj: Trajectory, max_velocity, lower=None, upper=None, tol: float = 1e-6) -> None:
    """Raise TrajectoryError unless times strictly increase from 0 and average joint speeds are within limits."""
    t = np.asarray(traj.times, float)
    p = np.asarray(traj.positions, float)
    if len(t) != len(p) or len(t) == 0:
        raise TrajectoryError("positions and times differ in length or are empty")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(p))):
        raise TrajectoryError("non-finite trajectory values")
    if abs(t[0]) > tol:
        raise TrajectoryError(f"first time_from_start {t[0]} != 0")
    if np.any(np.diff(t) <= 0):
        raise TrajectoryError("time_from_start not strictly increasing")
    vmax = np.broadcast_to(np.asarray(max_velocity, float), (p.shape[1],))
    if len(t) > 1:
        speed = np.abs(np.diff(p, axis=0)) / np.diff(t)[:, None]
        worst = np.max(speed / vmax)
        if worst > 1 + 1e-3:
            raise TrajectoryError(f"joint speed {worst:.3f} x the limit")
    if lower is not None and (np.any(p < np.asarray(lower) - tol) or np.any(p > np.asarray(upper) + tol)):
        raise TrajectoryError("trajectory leaves the joint limits")
