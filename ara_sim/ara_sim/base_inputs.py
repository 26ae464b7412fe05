"""What drives and what blocks the sim's base (no rclpy): the wheel command by ``drive.source``
with its staleness timeout, the rim speeds of measured wheel joint velocities, the magnet arrays'
touched state and the arm's deviation from its folded pose.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

from ara_common.enums import MagnetMode
from ara_mobile.diff_drive_sim import wheel_speeds

#: Wheel joints of wheel_joint_states (FL FR RL RR), each side's rim speed is its two wheels' mean.
LEFT_WHEELS = ("front_left_wheel", "rear_left_wheel")
RIGHT_WHEELS = ("front_right_wheel", "rear_right_wheel")


class WheelInputError(ValueError):
    """A wheel input that cannot be used (a joint missing, a non-finite value)."""


class WheelCommand:
    """The newest wheel input of each source, and the rim speeds the plant is given now."""

    def __init__(self, source: str, track_width: float, wheel_radius: float) -> None:
        self.source = source
        self.track_width = track_width
        self.wheel_radius = wheel_radius
        self.cmd = (0.0, 0.0)  # [m/s] rim speeds of the last cmd_vel
        self.cmd_time = -math.inf
        self.measured = (0.0, 0.0)  # [m/s] rim speeds of the last wheel_joint_states
        self.measured_time = -math.inf

    def twist(self, v: float, omega: float, now: float) -> None:
        """A cmd_vel (v [m/s], omega [rad/s]) at ``now`` [s].

        Raises:
            WheelInputError: a non-finite twist; the wheels are stopped (the command is zero).
        """
        self.cmd_time = now
        if not (math.isfinite(v) and math.isfinite(omega)):
            self.cmd = (0.0, 0.0)
            raise WheelInputError(f"non-finite linear.x={v} angular.z={omega}; wheels stopped")
        self.cmd = wheel_speeds(v, omega, self.track_width)

    def joint_velocities(self, names: Sequence[str], velocities: Sequence[float], now: float) -> None:
        """A wheel_joint_states sample (joint names, [rad/s]) at ``now`` [s].

        Raises:
            WheelInputError: a wheel joint is missing (sample ignored) or a velocity is non-finite
                (the wheels are stopped).
        """
        vel = dict(zip(names, velocities))
        try:
            left = 0.5 * sum(vel[n] for n in LEFT_WHEELS)
            right = 0.5 * sum(vel[n] for n in RIGHT_WHEELS)
        except KeyError as exc:
            raise WheelInputError(
                f"wheel_joint_states without velocity of {exc} (names {list(names)}): ignored"
            ) from exc
        self.measured_time = now
        if not (math.isfinite(left) and math.isfinite(right)):
            self.measured = (0.0, 0.0)
            raise WheelInputError(f"wheel_joint_states non-finite velocity {list(velocities)}: wheels stopped")
        self.measured = (left * self.wheel_radius, right * self.wheel_radius)

    def rims(self, now: float, timeout: float) -> tuple[float, float]:
        """Rim speeds (left, right) [m/s] for the plant at ``now``: zero when the source's newest
        input is older than ``timeout`` [s], or for source ``none``."""
        if self.source == "cmd_vel":
            return self.cmd if now - self.cmd_time <= timeout else (0.0, 0.0)
        if self.source == "wheel_joint_states":
            return self.measured if now - self.measured_time <= timeout else (0.0, 0.0)
        return 0.0, 0.0


def array_touched(mode: int, gaps_mm: Sequence[float], touched_gap_mm: float) -> bool:
    """Whether a foot's magnetic array holds the steel: reported TOUCHED, or (not in FAULT) its
    mean measured gap below ``touched_gap_mm``."""
    gaps = [float(g) for g in gaps_mm]
    if mode == MagnetMode.TOUCHED:
        return True
    return (
        mode != MagnetMode.FAULT
        and len(gaps) > 0
        and all(math.isfinite(g) for g in gaps)
        and sum(gaps) / len(gaps) < touched_gap_mm
    )


def arm_deviation(positions: Sequence[float], home: Sequence[float]) -> float:
    """Largest joint deviation [rad] from the folded pose; inf for a non-finite position.

    Raises:
        ValueError: the two lengths differ.
    """
    if len(positions) != len(home):
        raise ValueError(f"joint_states has {len(positions)} positions, arm.home_positions {len(home)}: ignored")
    if not all(math.isfinite(a) for a in positions):
        return math.inf
    return max((abs(a - b) for a, b in zip(positions, home)), default=0.0)


def magnet_lock_reason(touched: Mapping[str, bool]) -> str:
    """The wheel lock reason for the feet whose arrays are touched; empty when none is."""
    feet = [name for name, t in touched.items() if t]
    return f"magnetic array touched ({', '.join(feet)})" if feet else ""
