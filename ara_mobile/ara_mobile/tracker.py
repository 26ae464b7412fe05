"""The paper's mixed PID path tracker (Section "Mobile transformation", Eq. 7-8), made robust.

The paper: the robot at C = (x_c, y_c, phi_c) tracks a point R = (x_r, y_r) of the path moving
with speed v_r and heading phi_r. The tracking error in the robot frame is (Eq. 7)

    e1 =  cos(phi_c) (x_r - x_c) + sin(phi_c) (y_r - y_c)
    e2 = -sin(phi_c) (x_r - x_c) + cos(phi_c) (y_r - y_c)
    e3 =  phi_r - phi_c

and the controller drives e -> 0 with two PID loops: the first on the distance to the current
tracking point (its set point is a discrete tracking position along the trajectory), the second
on the heading error atan2(y_r - y_c, x_r - x_c) - phi_c; a mixer combines the two outputs into
wheel velocities. That is what :class:`MixedPidTracker` computes, step by step.

What the paper leaves out and a robot needs (each a comment where it is done):

- Eq. 8 as printed has ``v_r cos e1`` and ``v_r sin e2``; the linearised error dynamics of
  Guo et al. (ICRA'14) have ``v_r cos e3`` and ``v_r sin e3``. Only Eq. 7 is used here.
- Tracking-point advance: R is kept a lookahead distance ahead of the robot's projection onto
  the path (searched in a window, so closed and self-crossing paths are followed lap by lap) and
  never moves past the next sharp corner or the path end until the robot has reached it.
- Turning on the spot when the tracking point is far off the heading (behind the robot, or at a
  sharp corner), with hysteresis so the robot does not dither between driving and turning; or,
  with ``behind='reverse'``, driving backwards to a tracking point behind it.
- Anti-windup: each integrator is clamped and frozen while its loop (or a wheel) is saturated.
- Output limits that keep the commanded curvature: when a wheel would exceed its speed limit both
  wheel speeds are scaled by the same factor, so the robot slows down on the same arc instead of
  leaving it (clipping one wheel alone changes omega / v and throws the robot off the path); the
  yaw-rate limit likewise scales v and omega together.
- Arrival tolerance on the path end (and an overshoot test so a robot that passes the end point
  by a few millimetres does not turn round to reach it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ara_mobile.paths import Path, PathError, wrap_angle


class TrackerError(ValueError):
    """Invalid tracker parameters, goal or inputs (non-finite pose, no path)."""


@dataclass
class PidGains:
    """Gains of one PID loop; ``i_limit`` bounds the integral's contribution to the output."""

    kp: float
    ki: float = 0.0
    kd: float = 0.0
    i_limit: float = math.inf
    d_filter_tau: float = 0.05  # [s] low-pass on the derivative (encoder / gyro noise)


class Pid:
    """PID with a clamped, conditionally-integrated integrator and a filtered derivative."""

    def __init__(self, gains: PidGains, out_min: float, out_max: float) -> None:
        self.g = gains
        self.out_min = out_min
        self.out_max = out_max
        self.reset()

    def reset(self) -> None:
        self.integral = 0.0
        self._prev_error: float | None = None
        self._d = 0.0

    def step(self, error: float, dt: float, freeze_integral: bool = False) -> tuple[float, bool]:
        """One update; returns (output clamped to [out_min, out_max], saturated)."""
        g = self.g
        if dt > 0.0 and self._prev_error is not None:
            raw = (error - self._prev_error) / dt
            a = dt / (g.d_filter_tau + dt) if g.d_filter_tau > 0.0 else 1.0
            self._d += a * (raw - self._d)
        self._prev_error = error
        i_new = self.integral
        if g.ki != 0.0 and dt > 0.0:
            i_new = self.integral + g.ki * error * dt
            if g.i_limit < math.inf:
                i_new = min(max(i_new, -g.i_limit), g.i_limit)
        u = g.kp * error + i_new + g.kd * self._d
        sat_hi, sat_lo = u > self.out_max, u < self.out_min
        # conditional integration: keep the new integral only when it does not push the output
        # further into saturation (and not while the caller reports a saturated actuator)
        if not freeze_integral and not (sat_hi and error > 0.0) and not (sat_lo and error < 0.0):
            self.integral = i_new
        u = g.kp * error + self.integral + g.kd * self._d
        clamped = min(max(u, self.out_min), self.out_max)
        return clamped, clamped != u


@dataclass
class TrackerParams:
    """Parameters of :class:`MixedPidTracker` (units in brackets)."""

    track_width: float = 0.30  # [m] wheel separation, for the mixer
    max_wheel_speed: float = 0.30  # [m/s] per wheel
    max_speed: float = 0.25  # [m/s] body speed limit
    max_yaw_rate: float = 1.5  # [rad/s]
    lookahead_time: float = 0.3  # [s] tracking point leads the projection by v * this ...
    min_lookahead: float = 0.03  # [m] ... but at least this
    # gains: ours (the paper gives none); see the README for why the heading loop has ki = 0
    distance_gains: PidGains = field(default_factory=lambda: PidGains(kp=4.0, ki=0.5, kd=0.0, i_limit=0.05))
    heading_gains: PidGains = field(default_factory=lambda: PidGains(kp=6.5, ki=0.0, kd=0.1, i_limit=0.3))
    arrival_tolerance: float = 0.005  # [m] at the path end
    corner_tolerance: float = 0.008  # [m] a corner counts as reached within this
    corner_angle: float = math.radians(35)  # [rad] turns sharper than this are stop-and-turn corners
    turn_in_place_angle: float = math.radians(50)  # [rad] |heading error| above this: rotate on the spot
    turn_exit_angle: float = math.radians(4)  # [rad] ... until below this
    behind: str = "turn"  # 'turn' (on the spot) or 'reverse' when the point is behind
    projection_window: float = 0.25  # [m] projection search ahead of the previous one

    def validate(self) -> None:
        """Raise :class:`TrackerError` for an unusable parameter set."""
        pos = (
            "track_width",
            "max_wheel_speed",
            "max_speed",
            "max_yaw_rate",
            "lookahead_time",
            "min_lookahead",
            "arrival_tolerance",
            "corner_tolerance",
            "projection_window",
        )
        for name in pos:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise TrackerError(f"{name} must be finite and > 0, got {v!r}")
        if not 0.0 < self.turn_exit_angle < self.turn_in_place_angle <= math.pi:
            raise TrackerError(
                f"need 0 < turn_exit_angle < turn_in_place_angle <= pi, got "
                f"{self.turn_exit_angle}, {self.turn_in_place_angle}"
            )
        if not 0.0 < self.corner_angle < math.pi:
            raise TrackerError(f"corner_angle must be in (0, pi), got {self.corner_angle}")
        if self.behind not in ("turn", "reverse"):
            raise TrackerError(f"behind must be 'turn' or 'reverse', got {self.behind!r}")
        for name in ("distance_gains", "heading_gains"):
            g = getattr(self, name)
            for k in ("kp", "ki", "kd", "i_limit", "d_filter_tau"):
                v = getattr(g, k)
                if not (v >= 0.0) or (k != "i_limit" and not math.isfinite(v)):
                    raise TrackerError(f"{name}.{k} must be >= 0 and finite, got {v!r}")
            if g.kp <= 0.0:
                raise TrackerError(f"{name}.kp must be > 0, got {g.kp}")


@dataclass
class TrackerOutput:
    """One control step: body twist, wheel speeds, errors (Eq. 7) and progress."""

    v: float = 0.0
    omega: float = 0.0
    v_left: float = 0.0
    v_right: float = 0.0
    e1: float = 0.0
    e2: float = 0.0
    e3: float = 0.0
    cross_track: float = 0.0
    progress: float = 0.0
    distance_to_end: float = 0.0
    mode: str = "idle"  # idle | track | turn | arrived
    done: bool = False
    saturated: bool = False


def mix(v: float, omega: float, track_width: float, max_wheel_speed: float) -> tuple[float, float, float, float, bool]:
    """Differential-drive mixer with curvature-preserving saturation.

    Returns (v_left, v_right, v, omega, saturated): when a wheel would exceed ``max_wheel_speed``
    both wheels are scaled by the same factor, so omega / v (the path curvature) is unchanged.
    """
    h = 0.5 * track_width
    vl, vr = v - omega * h, v + omega * h
    m = max(abs(vl), abs(vr))
    if m > max_wheel_speed:
        k = max_wheel_speed / m
        vl, vr = vl * k, vr * k
        return vl, vr, 0.5 * (vl + vr), (vr - vl) / track_width, True
    return vl, vr, v, omega, False


class MixedPidTracker:
    """Mixed PID trajectory tracker (paper Eq. 7 + two PID loops + mixer).

    Usage: ``set_path(path, speed)``, then ``step(x, y, yaw, dt)`` every control period with the
    odometry pose; feed ``v_left`` / ``v_right`` (or ``v`` / ``omega``) to the wheels until
    ``done``.
    """

    name = "mixed_pid"

    def __init__(self, params: TrackerParams | None = None) -> None:
        self.p = params or TrackerParams()
        self.p.validate()
        self.path: Path | None = None
        self.speed = 0.0
        self._dist_pid = Pid(self.p.distance_gains, 0.0, self.p.max_speed)
        # unbounded here: the yaw-rate limit is applied with v, keeping the curvature (step)
        self._head_pid = Pid(self.p.heading_gains, -math.inf, math.inf)
        self._stops: list[float] = []
        self.reset()

    def reset(self) -> None:
        """Forget the progress along the path (keeps the path)."""
        self._s_proj = 0.0
        self._s_target = 0.0
        self._stop_idx = 0
        self._turning = False
        self._done = False
        self._wheel_saturated = False
        self._dist_pid.reset()
        self._head_pid.reset()

    def set_path(self, path: Path, speed: float) -> None:
        """Start tracking ``path`` at cruise ``speed`` [m/s] (0 < speed <= max_speed)."""
        if not isinstance(path, Path):
            raise TrackerError(f"expected a Path, got {type(path).__name__}")
        if not (math.isfinite(speed) and 0.0 < speed <= self.p.max_speed):
            raise TrackerError(f"speed must be in (0, {self.p.max_speed}] m/s, got {speed}")
        self.path = path
        self.speed = float(speed)
        self._dist_pid.out_max = self.speed
        self._stops = [s for s in path.corners(self.p.corner_angle) if 0.0 < s < path.length] + [path.length]
        self.reset()

    @property
    def lookahead(self) -> float:
        return max(self.p.min_lookahead, self.speed * self.p.lookahead_time)

    def step(self, x: float, y: float, yaw: float, dt: float) -> TrackerOutput:
        """One control step from the current pose estimate (odom frame) and the period dt [s]."""
        if self.path is None:
            raise TrackerError("no path: call set_path first")
        if not all(math.isfinite(v) for v in (x, y, yaw, dt)) or dt < 0.0:
            raise TrackerError(f"invalid tracker input x={x} y={y} yaw={yaw} dt={dt}")
        p = self.p
        path = self.path
        try:
            proj = path.project((x, y), s_hint=self._s_proj, behind=0.05, ahead=p.projection_window)
        except PathError as exc:  # pragma: no cover - finite inputs are checked above
            raise TrackerError(str(exc)) from exc
        self._s_proj = max(self._s_proj - 0.05, proj.s)
        out = TrackerOutput(cross_track=proj.cross_track, progress=min(1.0, proj.s / path.length))
        if self._done:
            out.mode, out.done = "arrived", True
            out.distance_to_end = math.hypot(path.end[0] - x, path.end[1] - y)
            return out

        # --- tracking-point advance: lead the projection, but stop at the next corner / the end
        stop_s = self._stops[self._stop_idx]
        if self._stop_idx < len(self._stops) - 1:
            sx, sy = path.point_at(stop_s)
            if math.hypot(sx - x, sy - y) < p.corner_tolerance or self._s_proj > stop_s + p.corner_tolerance:
                self._stop_idx += 1
                stop_s = self._stops[self._stop_idx]
                self._dist_pid.reset()
        self._s_target = min(max(self._s_target, self._s_proj + self.lookahead), stop_s)
        xr, yr = path.point_at(self._s_target)
        phi_r = path.heading_at(self._s_target)

        # --- Eq. 7: tracking error in the robot frame
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = xr - x, yr - y
        e1 = c * dx + s * dy
        e2 = -s * dx + c * dy
        e3 = wrap_angle(phi_r - yaw)
        dist = math.hypot(e1, e2)
        out.e1, out.e2, out.e3 = e1, e2, e3
        out.distance_to_end = math.hypot(path.end[0] - x, path.end[1] - y)

        at_end = self._stop_idx == len(self._stops) - 1 and self._s_target >= path.length - 1e-9
        if at_end and (dist < p.arrival_tolerance or (e1 < 0.0 and dist < 3.0 * p.arrival_tolerance)):
            # second clause: passed the end point by a hair; turning round for it would be worse
            self._done = True
            out.mode, out.done = "arrived", True
            return out

        # heading error to the tracking point: atan2(y_r - y_c, x_r - x_c) - phi_c (paper, loop 2)
        alpha = math.atan2(e2, e1)
        direction = 1.0
        if p.behind == "reverse" and abs(alpha) > 0.5 * math.pi:
            direction = -1.0
            alpha = wrap_angle(alpha + math.pi)

        # --- turn on the spot (with hysteresis) when the point is far off the heading
        if self._turning:
            if abs(alpha) < p.turn_exit_angle:
                self._turning = False
                self._head_pid.reset()
        elif abs(alpha) > p.turn_in_place_angle:
            self._turning = True
            self._head_pid.reset()

        # --- loop 1: distance to the tracking point -> forward speed
        if self._turning:
            v = 0.0
            self._dist_pid.reset()
        else:
            v, _ = self._dist_pid.step(dist, dt)
            # the speed that actually closes the distance is v cos(alpha): do not drive on
            # while pointing away from the tracking point
            v *= max(0.0, math.cos(alpha))
        # --- loop 2: heading error -> yaw rate
        # (integrator frozen while the mixer saturated a wheel last step: anti-windup on the actuator)
        omega, _ = self._head_pid.step(alpha, dt, freeze_integral=self._wheel_saturated or self._turning)
        # yaw-rate limit on the same arc: scale v with omega (clipping omega alone would widen it)
        yaw_sat = abs(omega) > p.max_yaw_rate
        if yaw_sat:
            k = p.max_yaw_rate / abs(omega)
            v *= k
            omega *= k
        # --- mixer
        vl, vr, v_out, w_out, sat = mix(direction * v, omega, p.track_width, p.max_wheel_speed)
        sat = sat or yaw_sat
        self._wheel_saturated = sat
        out.v, out.omega, out.v_left, out.v_right, out.saturated = v_out, w_out, vl, vr, sat
        out.mode = "turn" if self._turning else "track"
        return out
