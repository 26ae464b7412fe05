"""The robot's low-level plant: magnetic-array lead screws, distance sensors, wheels, encoders, IMU.

The same model, with the same constants (``firmware/sim/plant.h``), closes the loop around the
real firmware in simavr (``firmware/sim/ara_sim.c``) and around the fake Arduino here. Inputs are
signed PWM duties (-255..255, positive lifts an array / drives a wheel forward); outputs are the
analog voltages the firmware's ADC reads and the encoder counts.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

from . import protocol as p

DT_US = 100
GAP_MAX_MM = 6.0
SCREW_VMAX_MM_S = 30.0
MOTOR_TAU_S = 0.015
DEADBAND_PWM = 8.0
SIDE1_GAIN = 0.9
PULL_FACTOR = 0.3
PULL_LENGTH_MM = 0.3
SENSOR_NOISE_MV = 3.0
INITIAL_GAP_MM = 0.0
WHEEL_WMAX_RAD_S = 12.0
WHEEL_TAU_S = 0.05
WHEEL_RADIUS_M = 0.05
TRACK_M = 0.30
GRAVITY_M_S2 = 9.81


def _effective(pwm: float) -> float:
    """Fraction of full speed a PWM duty gives, after the motor's static-friction deadband."""
    a = abs(pwm)
    if a <= DEADBAND_PWM:
        return 0.0
    return math.copysign(min(a, 255.0) - DEADBAND_PWM, pwm) / (255.0 - DEADBAND_PWM)


@dataclass
class ArrayPlant:
    """One foot's magnetic array: two lead screws (one per side) and their gap sensors."""

    gap_mm: list[float] = field(default_factory=lambda: [INITIAL_GAP_MM, INITIAL_GAP_MM])
    vel_mm_s: list[float] = field(default_factory=lambda: [0.0, 0.0])
    on_surface: bool = True
    stalled: bool = False

    def step(self, pwm: tuple[float, float], dt: float) -> None:
        """Advance by ``dt`` seconds with the two side motors at ``pwm``."""
        for s in range(2):
            gain = 1.0 if s == 0 else SIDE1_GAIN
            target = SCREW_VMAX_MM_S * gain * _effective(pwm[s])
            if target > 0.0:
                # The magnet pulls the array towards the steel: lifting off is slower.
                target *= 1.0 - PULL_FACTOR * math.exp(-self.gap_mm[s] / PULL_LENGTH_MM)
            if self.stalled:
                target = 0.0
                self.vel_mm_s[s] = 0.0
            self.vel_mm_s[s] += (target - self.vel_mm_s[s]) * min(1.0, dt / MOTOR_TAU_S)
            g = self.gap_mm[s] + self.vel_mm_s[s] * dt
            if g <= 0.0 or g >= GAP_MAX_MM:
                g = min(max(g, 0.0), GAP_MAX_MM)
                self.vel_mm_s[s] = 0.0
            self.gap_mm[s] = g

    def sensor_mv(self, side: int, rng: random.Random) -> float:
        """The side sensor's output voltage: linear in the gap, noisy; out of range off steel."""
        if not self.on_surface:
            return float(p.DIST_OOR_MV + 50)
        mv = p.DIST_MV_AT_0 + self.gap_mm[side] * p.DIST_UV_PER_UM + rng.gauss(0.0, SENSOR_NOISE_MV)
        return min(max(mv, 0.0), 5000.0)


@dataclass
class WheelPlant:
    """One wheel: first-order motor, integrated angle, quadrature encoder counts."""

    omega: float = 0.0
    angle: float = 0.0

    def step(self, pwm: float, dt: float) -> None:
        target = WHEEL_WMAX_RAD_S * _effective(pwm)
        self.omega += (target - self.omega) * min(1.0, dt / WHEEL_TAU_S)
        self.angle += self.omega * dt

    @property
    def counts(self) -> int:
        return math.floor(self.angle * p.ENCODER_CPR / (2.0 * math.pi))


class RobotPlant:
    """Both arrays, four wheels (FL FR RL RR) and an analog IMU (gyro z, accelerometer)."""

    def __init__(self, seed: int = 0) -> None:
        self.rng = random.Random(seed)
        self.arrays = [ArrayPlant(), ArrayPlant()]
        self.wheels = [WheelPlant() for _ in range(4)]

    def step(self, array_pwm: list[tuple[float, float]], wheel_pwm: list[float], dt: float) -> None:
        for a, u in zip(self.arrays, array_pwm):
            a.step(u, dt)
        for w, u in zip(self.wheels, wheel_pwm):
            w.step(u, dt)

    def yaw_rate(self) -> float:
        """Body yaw rate of a differential drive from the mean left / right wheel speeds."""
        left = 0.5 * (self.wheels[0].omega + self.wheels[2].omega)
        right = 0.5 * (self.wheels[1].omega + self.wheels[3].omega)
        return WHEEL_RADIUS_M * (right - left) / TRACK_M

    def gyro_mv(self) -> float:
        return p.GYRO_MV_AT_0 + self.yaw_rate() * 1e6 / p.GYRO_URAD_S_PER_MV

    def accel_mv(self) -> tuple[float, float, float]:
        z = p.ACC_MV_AT_0 + GRAVITY_M_S2 * 1e6 / p.ACC_UM_S2_PER_MV
        return (float(p.ACC_MV_AT_0), float(p.ACC_MV_AT_0), z)


def adc_counts(mv: float) -> int:
    """The 10-bit ADC's reading of ``mv`` against a 5 V reference (what analogRead returns)."""
    return max(0, min(1023, int(mv * 1024 / 5000)))


def counts_to_um(counts: int) -> int:
    """Distance in micrometres from an ADC reading, or DIST_INVALID when out of range.

    Integer arithmetic exactly as the firmware does it (1 count = 78125/16 uV, no overflow in
    32 bits).
    """
    uv = counts * 78125 // 16
    if uv >= p.DIST_OOR_MV * 1000:
        return p.DIST_INVALID
    um = (uv - p.DIST_MV_AT_0 * 1000) // (p.DIST_UV_PER_UM)
    return max(0, um)
