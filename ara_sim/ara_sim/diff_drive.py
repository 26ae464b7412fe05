"""The wheel plant of the mobile transformation: a differential drive on the standing surface.

The paper's robot drives on the two wheel sides of its feet (the unicycle model it takes from
Guo et al.); the plant here is what the sim moves when wheel speeds are commanded, by
ara_magnet's fake Arduino later or directly in tests::

    base = DiffDriveBase(DiffDriveParams())
    motion = base.step(v_left=0.1, v_right=0.1, dt=0.02)   # [m/s], [s]
    motion.dx, motion.dy, motion.dyaw                      # body-frame displacement

Each side's motor follows its command with a first-order lag and saturates at the motor's top
speed; the pose change over a step is the exact arc of the averaged wheel speeds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class DriveError(ValueError):
    """A wheel command or time step the plant refuses (non-finite, negative dt)."""


@dataclass(frozen=True)
class DiffDriveParams:
    """Geometry and motor model of the wheel base."""

    track_width: float = 0.20  # [m] distance between the left and right wheel lines
    wheel_radius: float = 0.025  # [m]
    max_wheel_speed: float = 0.30  # [m/s] motor saturation (rim speed)
    motor_time_constant: float = 0.05  # [s] first-order lag of each side; 0 = ideal

    def validate(self) -> None:
        """Raise :class:`DriveError` for a geometry the plant cannot integrate."""
        for name, lo in (("track_width", 1e-3), ("wheel_radius", 1e-3), ("max_wheel_speed", 1e-3),
                         ("motor_time_constant", 0.0)):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= lo):
                raise DriveError(f"{name} = {v} must be finite and >= {lo}")


@dataclass(frozen=True)
class BodyMotion:
    """Displacement of the base over one step, in the base frame at the step's start."""

    dx: float  # [m]
    dy: float  # [m]
    dyaw: float  # [rad]
    v: float  # [m/s] forward speed at the end of the step
    omega: float  # [rad/s] yaw rate at the end of the step

    def as_transform(self) -> np.ndarray:
        """The 4x4 transform T_start_end of this planar motion (z along the surface normal)."""
        c, s = math.cos(self.dyaw), math.sin(self.dyaw)
        T = np.eye(4)
        T[:2, :2] = [[c, -s], [s, c]]
        T[0, 3], T[1, 3] = self.dx, self.dy
        return T


class DiffDriveBase:
    """Wheel speeds in, planar body motion out; keeps each side's speed and wheel angle."""

    def __init__(self, params: DiffDriveParams | None = None) -> None:
        self.params = params or DiffDriveParams()
        self.params.validate()
        self.v_left = 0.0  # [m/s] actual rim speeds
        self.v_right = 0.0
        self.angle_left = 0.0  # [rad] wheel angles (what an encoder counts)
        self.angle_right = 0.0

    def stop(self) -> None:
        """Stop both sides at once (a stall: the wheels are blocked)."""
        self.v_left = self.v_right = 0.0

    def _follow(self, actual: float, command: float, dt: float) -> tuple[float, float]:
        """(speed at the end of the step, mean speed over it) of one side's first-order motor."""
        p = self.params
        command = max(-p.max_wheel_speed, min(p.max_wheel_speed, command))
        if p.motor_time_constant <= 0.0:
            return command, command
        tau = p.motor_time_constant
        decay = math.exp(-dt / tau)
        end = command + (actual - command) * decay
        mean = command + (actual - command) * (tau / dt) * (1.0 - decay)  # exact integral of the lag
        return end, mean

    def step(self, v_left: float, v_right: float, dt: float) -> BodyMotion:
        """Advance the plant by ``dt`` [s] with the commanded rim speeds [m/s] of each side.

        Raises :class:`DriveError` for a non-finite command or a non-positive / non-finite dt;
        the plant's state is then unchanged.
        """
        if not (math.isfinite(v_left) and math.isfinite(v_right)):
            raise DriveError(f"wheel command must be finite, got v_left={v_left} v_right={v_right}")
        if not (math.isfinite(dt) and dt > 0.0):
            raise DriveError(f"time step must be finite and positive, got dt={dt}")
        vl1, vl = self._follow(self.v_left, v_left, dt)
        vr1, vr = self._follow(self.v_right, v_right, dt)
        # The exact mean speeds over the step, then the exact arc at that rate.
        v = 0.5 * (vl + vr)
        w = (vr - vl) / self.params.track_width
        dyaw = w * dt
        if abs(dyaw) < 1e-9:
            dx, dy = v * dt, 0.0
        else:
            r = v / w
            dx, dy = r * math.sin(dyaw), r * (1.0 - math.cos(dyaw))
        self.v_left, self.v_right = vl1, vr1
        self.angle_left += vl * dt / self.params.wheel_radius
        self.angle_right += vr * dt / self.params.wheel_radius
        return BodyMotion(dx=dx, dy=dy, dyaw=dyaw, v=0.5 * (vl1 + vr1), omega=(vr1 - vl1) / self.params.track_width)

    @staticmethod
    def wheel_speeds(v: float, omega: float, track_width: float) -> tuple[float, float]:
        """Rim speeds (left, right) [m/s] of a body twist (v [m/s], omega [rad/s])."""
        return v - 0.5 * omega * track_width, v + 0.5 * omega * track_width
