"""Classic pure pursuit (Coulter 1992), the baseline Nav2's regulated pure pursuit builds on.

The lookahead point is where a circle of radius L around the robot meets the path ahead of the
robot's projection; the commanded curvature is kappa = 2 y_L / L^2 (y_L: the point's lateral
offset in the robot frame) at the cruise speed. Same mixer and limits as the mixed PID tracker,
so the benchmark compares the control laws, not the actuator handling. No regulation terms
(curvature / proximity speed scaling, rotate-to-heading): those are Nav2's additions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ara_mobile.paths import Path
from ara_mobile.tracker import TrackerError, TrackerOutput, mix


@dataclass
class PurePursuitParams:
    """Parameters of :class:`PurePursuit` (units in brackets)."""

    track_width: float = 0.30  # [m]
    max_wheel_speed: float = 0.30  # [m/s]
    max_speed: float = 0.25  # [m/s]
    max_yaw_rate: float = 1.5  # [rad/s]
    lookahead: float = 0.15  # [m] (Nav2's 1.5 s lookahead time at 0.1 m/s)
    arrival_tolerance: float = 0.005  # [m]
    projection_window: float = 0.5  # [m]

    def validate(self) -> None:
        for name, v in vars(self).items():
            if not (math.isfinite(v) and v > 0.0):
                raise TrackerError(f"{name} must be finite and > 0, got {v!r}")


class PurePursuit:
    """Pure-pursuit path follower with the same interface as :class:`MixedPidTracker`."""

    name = "pure_pursuit"

    def __init__(self, params: PurePursuitParams | None = None) -> None:
        self.p = params or PurePursuitParams()
        self.p.validate()
        self.path: Path | None = None
        self.speed = 0.0
        self.reset()

    def reset(self) -> None:
        self._s_proj = 0.0
        self._done = False

    def set_path(self, path: Path, speed: float) -> None:
        if not (math.isfinite(speed) and 0.0 < speed <= self.p.max_speed):
            raise TrackerError(f"speed must be in (0, {self.p.max_speed}] m/s, got {speed}")
        self.path = path
        self.speed = float(speed)
        self.reset()

    def _lookahead_s(self, x: float, y: float) -> float:
        """Arc length of the first path point at distance >= L from the robot, past the projection."""
        path = self.path
        L = self.p.lookahead
        step = 0.01
        s_prev = self._s_proj
        s = s_prev
        while s < path.length:
            s = min(s + step, path.length)
            px, py = path.point_at(s)
            if math.hypot(px - x, py - y) >= L:
                lo, hi = s_prev, s
                for _ in range(12):  # bisection to the circle crossing
                    mid = 0.5 * (lo + hi)
                    mx, my = path.point_at(mid)
                    if math.hypot(mx - x, my - y) >= L:
                        hi = mid
                    else:
                        lo = mid
                return hi
            s_prev = s
        return path.length

    def step(self, x: float, y: float, yaw: float, dt: float) -> TrackerOutput:
        if self.path is None:
            raise TrackerError("no path: call set_path first")
        if not all(math.isfinite(v) for v in (x, y, yaw, dt)):
            raise TrackerError(f"invalid input x={x} y={y} yaw={yaw} dt={dt}")
        path = self.path
        proj = path.project((x, y), s_hint=self._s_proj, ahead=self.p.projection_window)
        self._s_proj = max(self._s_proj, proj.s)
        out = TrackerOutput(cross_track=proj.cross_track, progress=min(1.0, proj.s / path.length))
        dend = math.hypot(path.end[0] - x, path.end[1] - y)
        out.distance_to_end = dend
        s_l = self._lookahead_s(x, y)
        if self._done or (s_l >= path.length and (dend < self.p.arrival_tolerance)):
            self._done = True
            out.mode, out.done = "arrived", True
            return out
        lx, ly = path.point_at(s_l)
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = lx - x, ly - y
        xl = c * dx + s * dy
        yl = -s * dx + c * dy
        if s_l >= path.length and xl < 0.0 and dend < 3.0 * self.p.arrival_tolerance:
            self._done = True
            out.mode, out.done = "arrived", True
            return out
        d2 = max(xl * xl + yl * yl, 1e-9)
        kappa = 2.0 * yl / d2
        v = self.speed
        omega = max(-self.p.max_yaw_rate, min(self.p.max_yaw_rate, v * kappa))
        if abs(v * kappa) > self.p.max_yaw_rate:
            v = omega / kappa  # keep the curvature when the yaw rate limit bites
        vl, vr, v, omega, sat = mix(v, omega, self.p.track_width, self.p.max_wheel_speed)
        out.v, out.omega, out.v_left, out.v_right, out.saturated = v, omega, vl, vr, sat
        out.e1, out.e2 = xl, yl
        out.mode = "track"
        return out
