"""The arm driver's core: trajectory intake, a backend interface, a simulated backend.

``ArmBackend`` is what a hardware driver implements (read the joint positions, command targets). The
lab's Dynamixel servos take positions in ticks, ``rad * 500000 / pi`` (``rad_to_ticks``); a Dynamixel
backend would convert with these and write over its bus. ``SimulatedArm`` follows the commanded
positions with the joint velocity limits, so a trajectory that asks for too much lags instead of
teleporting. ``TrajectoryFollower`` plays a validated trajectory onto a backend.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from .trajectory import Trajectory

TICKS_PER_RAD = 500000.0 / math.pi


class TrajectoryRejected(ValueError):
    """An incoming trajectory is unusable (unknown joints, non-finite, unordered times, out of limits)."""


def rad_to_ticks(rad) -> np.ndarray:
    """Joint angle [rad] -> Dynamixel position ticks (the lab's scale, rad * 500000 / pi), rounded."""
    return np.rint(np.asarray(rad, float) * TICKS_PER_RAD).astype(np.int64)


def ticks_to_rad(ticks) -> np.ndarray:
    return np.asarray(ticks, float) / TICKS_PER_RAD


class ArmBackend(ABC):
    """A joint-position-controlled arm."""

    joint_names: list[str]

    @abstractmethod
    def read(self) -> np.ndarray:
        """Measured joint positions [rad], in ``joint_names`` order."""

    @abstractmethod
    def command(self, positions: np.ndarray) -> None:
        """Set the joint position targets [rad]."""

    def step(self, dt: float) -> None:  # noqa: B027 - hardware moves by itself; the simulation needs time
        """Advance a simulated backend by ``dt`` [s] (no-op for hardware)."""


class SimulatedArm(ArmBackend):
    """Moves each joint towards its target at most at its velocity limit."""

    def __init__(self, joint_names, lower, upper, max_velocity, initial=None):
        self.joint_names = list(joint_names)
        self.lower = np.asarray(lower, float)
        self.upper = np.asarray(upper, float)
        self.vmax = np.broadcast_to(np.asarray(max_velocity, float), (len(self.joint_names),)).copy()
        self._q = np.zeros(len(self.joint_names)) if initial is None else np.asarray(initial, float).copy()
        self._q = np.clip(self._q, self.lower, self.upper)
        self._target = self._q.copy()

    def read(self) -> np.ndarray:
        return self._q.copy()

    def command(self, positions) -> None:
        self._target = np.clip(np.asarray(positions, float), self.lower, self.upper)

    def step(self, dt: float) -> None:
        d = np.clip(self._target - self._q, -self.vmax * dt, self.vmax * dt)
        self._q = self._q + d


@dataclass
class Limits:
    names: list[str]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray


def accept_trajectory(
    names, positions, times, limits: Limits, current=None, start_tolerance: float = 0.05, velocity_margin: float = 1.05
) -> Trajectory:
    """Validate a trajectory message's content and reorder it to ``limits.names``.

    Raises TrajectoryRejected with the reason: unknown or missing joints, non-finite values, times not
    strictly increasing, positions out of limits, speeds over ``velocity_margin`` x the limits, or a
    first point more than ``start_tolerance`` [rad] away from ``current`` (a jump the arm cannot make).
    """
    names = list(names)
    if sorted(names) != sorted(limits.names) or len(set(names)) != len(names):
        raise TrajectoryRejected(f"joint names {names} do not match {limits.names}")
    order = [names.index(n) for n in limits.names]
    p = np.asarray(positions, float)
    t = np.asarray(times, float)
    if p.ndim != 2 or p.shape[0] == 0 or p.shape[1] != len(names) or len(t) != len(p):
        raise TrajectoryRejected(f"positions shape {p.shape} / {len(t)} times do not fit {len(names)} joints")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(t))):
        raise TrajectoryRejected("non-finite position or time")
    if t[0] < 0 or np.any(np.diff(t) <= 0):
        raise TrajectoryRejected("time_from_start must be >= 0 and strictly increasing")
    p = p[:, order]
    if np.any(p < limits.lower - 1e-6) or np.any(p > limits.upper + 1e-6):
        i, j = np.argwhere((p < limits.lower - 1e-6) | (p > limits.upper + 1e-6))[0]
        raise TrajectoryRejected(f"point {i}: {limits.names[j]} = {p[i, j]:.4f} rad outside its limits")
    if len(p) > 1:
        speed = np.abs(np.diff(p, axis=0)) / np.diff(t)[:, None]
        worst = float(np.max(speed / limits.velocity))
        if worst > velocity_margin:
            raise TrajectoryRejected(f"joint speed {worst:.2f} x the velocity limit")
    if current is not None and np.max(np.abs(p[0] - np.asarray(current, float))) > start_tolerance:
        raise TrajectoryRejected(f"first point is {np.max(np.abs(p[0] - current)):.3f} rad from the current position")
    if t[0] > 0:  # the trajectory starts later: hold the current position until then
        base = p[0] if current is None else np.asarray(current, float)
        p = np.vstack([base, p])
        t = np.concatenate([[0.0], t])
    return Trajectory(list(limits.names), p, t)


class TrajectoryFollower:
    """Plays a trajectory on a backend: ``update(dt)`` advances time and commands the sampled target."""

    def __init__(self, backend: ArmBackend, tolerance: float = 0.01):
        self.backend = backend
        self.tolerance = tolerance
        self.trajectory: Trajectory | None = None
        self.t = 0.0

    def start(self, traj: Trajectory) -> None:
        self.trajectory = traj
        self.t = 0.0

    def stop(self) -> None:
        """Hold where the arm is now."""
        self.trajectory = None
        self.backend.command(self.backend.read())

    @property
    def active(self) -> bool:
        return self.trajectory is not None

    def update(self, dt: float) -> bool:
        """Advance by ``dt`` [s]; returns True when the running trajectory has just finished."""
        if self.trajectory is not None:
            self.t += dt
            self.backend.command(self.trajectory.sample(self.t))
        self.backend.step(dt)
        if self.trajectory is not None and self.t >= self.trajectory.duration:
            err = np.max(np.abs(self.backend.read() - self.trajectory.positions[-1]))
            if err <= self.tolerance:
                self.trajectory = None
                return True
        return False
