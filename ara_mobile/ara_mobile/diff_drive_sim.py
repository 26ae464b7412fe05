"""The differential-drive plant of the mobile transformation: the one wheel plant of the suite
(ara_mobile's tests and benchmarks, and ara_sim's base, which moves by :meth:`DiffDriveSim.advance`).

Models what makes tracking on a magnetic-wheel robot hard and what the real sensors report:

- motor limits and lag: each wheel follows its commanded surface speed through a first-order lag
  (time constant ``motor_time_constant``, discretised exactly: the response to a held command does
  not depend on the step size) with an acceleration limit and a speed limit;
- wheel slip: each wheel's ground speed is its surface speed times (1 - slip), slip being a mean
  plus an Ornstein-Uhlenbeck process per wheel (so the two sides differ and the robot yaws), plus
  a random lateral creep (the magnetic pull on an inclined plate drags the robot sideways);
- encoder quantization: the wheel angles are reported in whole ticks (``encoder_cpr`` per turn);
  the encoders see the wheel's rotation, not the ground motion, so slip corrupts odometry;
- gyro noise: the yaw rate is reported with white noise and a constant bias.

The pose advances along the exact arc of each integration step's speeds. :meth:`SimParams.ideal`
switches slip, noise and lag off (the kinematic model). Plain numpy; deterministic for a given seed::

    sim = DiffDriveSim(SimParams.ideal(motor_time_constant=0.05))
    motion = sim.advance(0.1, 0.1, 0.02)   # rim speeds [m/s], [s] -> body-frame BodyMotion

"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np


class SimError(ValueError):
    """Invalid simulator parameters or commands (non-finite, a non-positive time step)."""


def wheel_speeds(v: float, omega: float, track_width: float) -> tuple[float, float]:
    """Rim speeds (left, right) [m/s] of a body twist (v [m/s], omega [rad/s])."""
    h = 0.5 * track_width
    return v - omega * h, v + omega * h


@dataclass(frozen=True)
class BodyMotion:
    """Displacement of the base over one :meth:`DiffDriveSim.advance`, in the base frame at its start."""

    dx: float  # [m]
    dy: float  # [m]
    dyaw: float  # [rad]

    def as_transform(self) -> np.ndarray:
        """The 4x4 transform T_start_end of this planar motion (z along the surface normal)."""
        c, s = math.cos(self.dyaw), math.sin(self.dyaw)
        T = np.eye(4)
        T[:2, :2] = [[c, -s], [s, c]]
        T[0, 3], T[1, 3] = self.dx, self.dy
        return T


@dataclass(frozen=True)
class SimParams:
    """Plant parameters (defaults: the ARA robot in mobile transformation, magnets untouched)."""

    wheel_radius: float = 0.05  # [m]
    track_width: float = 0.30  # [m] between left and right wheel contact lines
    max_wheel_speed: float = 0.35  # [m/s] surface speed at full PWM
    max_wheel_accel: float = 1.5  # [m/s^2]
    motor_time_constant: float = 0.05  # [s] first-order lag of each wheel's speed loop
    encoder_cpr: int = 2048  # [ticks / wheel revolution]
    gyro_noise_std: float = 0.004  # [rad/s] white noise per sample
    gyro_bias: float = 0.003  # [rad/s]
    slip_mean: float = 0.03  # [-] mean longitudinal slip
    slip_std: float = 0.015  # [-] stationary std of the per-wheel slip process
    slip_tau: float = 0.8  # [s] correlation time of the slip process
    lateral_creep_std: float = 0.002  # [m/s] sideways drift (OU, same tau)
    dt: float = 0.005  # [s] integration step

    @staticmethod
    def ideal(**overrides) -> SimParams:
        """No slip, no noise, no lag: the kinematic model (for unit tests)."""
        p = SimParams(
            max_wheel_accel=1e6,
            motor_time_constant=0.0,
            encoder_cpr=1 << 30,
            gyro_noise_std=0.0,
            gyro_bias=0.0,
            slip_mean=0.0,
            slip_std=0.0,
            lateral_creep_std=0.0,
        )
        return replace(p, **overrides)

    def validate(self) -> None:
        for name in ("wheel_radius", "track_width", "max_wheel_speed", "max_wheel_accel", "dt"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise SimError(f"{name} must be finite and > 0, got {v}")
        if self.encoder_cpr < 1:
            raise SimError(f"encoder_cpr must be >= 1, got {self.encoder_cpr}")
        if not 0.0 <= self.slip_mean < 0.5:
            raise SimError(f"slip_mean must be in [0, 0.5), got {self.slip_mean}")


class DiffDriveSim:
    """Differential-drive robot on a plane with slip, motor lag, encoders and a gyro."""

    def __init__(
        self, params: SimParams | None = None, *, x: float = 0.0, y: float = 0.0, yaw: float = 0.0, seed: int = 0
    ) -> None:
        self.p = params or SimParams()
        self.p.validate()
        self.rng = np.random.default_rng(seed)
        self.x, self.y, self.yaw = float(x), float(y), float(yaw)
        self.t = 0.0
        self.wheel_speed = np.zeros(2)  # actual surface speeds [m/s] (left, right)
        self.wheel_angle = np.zeros(2)  # [rad]
        self.cmd = np.zeros(2)
        self.slip = np.full(2, self.p.slip_mean)
        self.creep = 0.0
        self.yaw_rate = 0.0

    def command_wheels(self, v_left: float, v_right: float) -> None:
        """Set the wheels' commanded surface speeds [m/s]; clipped to the motor limit."""
        if not (math.isfinite(v_left) and math.isfinite(v_right)):
            raise SimError(f"non-finite wheel command ({v_left}, {v_right})")
        lim = self.p.max_wheel_speed
        self.cmd[:] = (min(max(v_left, -lim), lim), min(max(v_right, -lim), lim))

    def command_twist(self, v: float, omega: float) -> None:
        """Set a body twist (v [m/s], omega [rad/s]) through the wheel mixer."""
        self.command_wheels(*wheel_speeds(v, omega, self.p.track_width))

    def stop(self) -> None:
        """Stop both wheels at once (a stall: the wheels are blocked)."""
        self.wheel_speed[:] = 0.0
        self.yaw_rate = 0.0

    def advance(self, v_left: float, v_right: float, duration: float) -> BodyMotion:
        """Command the rim speeds [m/s], step ``duration`` [s], return the motion in the base frame.

        Raises :class:`SimError` for a non-finite command or a non-positive / non-finite duration;
        the plant's state is then unchanged.
        """
        if not (math.isfinite(duration) and duration > 0.0):
            raise SimError(f"time step must be finite and positive, got {duration}")
        self.command_wheels(v_left, v_right)
        x0, y0, yaw0 = self.x, self.y, self.yaw
        self.step(duration)
        c, s = math.cos(yaw0), math.sin(yaw0)
        ex, ey = self.x - x0, self.y - y0
        dyaw = (self.yaw - yaw0 + math.pi) % (2.0 * math.pi) - math.pi
        return BodyMotion(dx=c * ex + s * ey, dy=-s * ex + c * ey, dyaw=dyaw)

    def step(self, duration: float) -> None:
        """Advance the plant by ``duration`` seconds (in steps of ``params.dt``)."""
        p = self.p
        n = max(1, int(round(duration / p.dt)))
        dt = duration / n
        tau = p.motor_time_constant
        lag = 1.0 if tau <= 0.0 else -math.expm1(-dt / tau)  # exact first-order step
        a_max = p.max_wheel_accel * dt
        vmax = p.max_wheel_speed
        ou_a = math.exp(-dt / p.slip_tau) if p.slip_tau > 0 else 0.0
        ou_b = math.sqrt(max(0.0, 1.0 - ou_a * ou_a))
        # scalars, not numpy: a 2-vector costs more in numpy call overhead than it saves
        wl, wr = float(self.wheel_speed[0]), float(self.wheel_speed[1])
        cl, cr = float(self.cmd[0]), float(self.cmd[1])
        sl, sr = float(self.slip[0]), float(self.slip[1])
        creep = self.creep
        x, y, yaw = self.x, self.y, self.yaw
        al, ar = float(self.wheel_angle[0]), float(self.wheel_angle[1])
        noise = self.rng.standard_normal((n, 3)) if (p.slip_std > 0.0 or p.lateral_creep_std > 0.0) else None
        w = self.yaw_rate
        for k in range(n):
            dl = min(max((cl - wl) * lag, -a_max), a_max)
            dr = min(max((cr - wr) * lag, -a_max), a_max)
            wl = min(max(wl + dl, -vmax), vmax)
            wr = min(max(wr + dr, -vmax), vmax)
            if noise is not None:
                nk = noise[k]
                sl = min(max(p.slip_mean + ou_a * (sl - p.slip_mean) + ou_b * p.slip_std * nk[0], 0.0), 0.5)
                sr = min(max(p.slip_mean + ou_a * (sr - p.slip_mean) + ou_b * p.slip_std * nk[1], 0.0), 0.5)
                creep = ou_a * creep + ou_b * p.lateral_creep_std * nk[2]
            gl = wl * (1.0 - sl)
            gr = wr * (1.0 - sr)
            v = 0.5 * (gl + gr)
            w = (gr - gl) / p.track_width
            half = 0.5 * w * dt
            c, s = math.cos(yaw + half), math.sin(yaw + half)
            chord = v * (math.sin(half) / half if abs(half) > 1e-9 else 1.0)  # the arc's chord per second
            x += (chord * c - creep * s) * dt
            y += (chord * s + creep * c) * dt
            yaw = (yaw + w * dt + math.pi) % (2.0 * math.pi) - math.pi
            al += wl / p.wheel_radius * dt
            ar += wr / p.wheel_radius * dt
        self.wheel_speed[:] = (wl, wr)
        self.slip[:] = (sl, sr)
        self.wheel_angle[:] = (al, ar)
        self.creep = creep
        self.x, self.y, self.yaw = x, y, yaw
        self.yaw_rate = w
        self.t += n * dt

    def encoders(self) -> tuple[float, float]:
        """Wheel angles [rad] (left, right), quantized to whole encoder ticks."""
        q = 2.0 * math.pi / self.p.encoder_cpr
        return float(np.floor(self.wheel_angle[0] / q) * q), float(np.floor(self.wheel_angle[1] / q) * q)

    def gyro(self) -> float:
        """Measured yaw rate [rad/s] (bias + white noise)."""
        return self.yaw_rate + self.p.gyro_bias + self.p.gyro_noise_std * float(self.rng.standard_normal())

    @property
    def pose(self) -> tuple[float, float, float]:
        """True pose (x [m], y [m], yaw [rad])."""
        return self.x, self.y, self.yaw
