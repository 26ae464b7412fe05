"""Wheel odometry fused with the IMU yaw rate, corrected by ArUco marker fixes.

The paper: "The robot's position and orientation feedback is read by the encoders and IMU
sensors", and the robot "is localized by aruco marker" (ground truth). Here:

- distance travelled comes from the wheel encoders (mean of the two sides);
- heading change is a weighted blend of the gyro's yaw rate and the encoders' differential
  (``gyro_weight`` = 1: gyro only). On magnetic wheels the sides slip unequally, so the encoder
  differential yaws wrongly; the gyro does not see slip, only its own bias, which is estimated
  while the encoders report standstill;
- a marker fix (a base pose in the odom frame, with its image time stamp) pulls the estimate
  toward the measurement with gain ``marker_gain``. The fix is compared with the odometry pose
  *at the image time* (a short pose history is kept), so camera latency does not turn motion into
  a false correction; fixes further than ``marker_gate`` from the estimate are refused as
  outliers (a misdetected or mis-mapped marker) after the first one has been accepted.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from dataclasses import dataclass

from ara_mobile.paths import wrap_angle


class OdometryError(ValueError):
    """Invalid odometry parameters or measurements (non-finite, time going backwards)."""


@dataclass
class OdometryParams:
    """Parameters of :class:`WheelImuOdometry` (units in brackets)."""

    wheel_radius: float = 0.05  # [m]
    track_width: float = 0.30  # [m]
    gyro_weight: float = 1.0  # [-] 1 = heading from the gyro, 0 = from the encoders
    gyro_timeout: float = 0.1  # [s] an older gyro sample is not used (encoders only)
    bias_rate: float = 0.02  # [-] per-sample gain of the gyro bias estimate at standstill
    marker_gain: float = 0.5  # [-] fraction of the marker innovation applied per fix
    marker_gate: float = 0.25  # [m] innovations larger than this are refused (after the first fix)
    marker_yaw_gate: float = 0.5  # [rad]
    history: float = 2.0  # [s] pose history for latency-compensated fixes
    max_dt: float = 0.5  # [s] a longer gap between wheel samples: gyro not trusted over it
    distance_variance: float = 1e-4  # [m^2 / m] position variance growth per metre travelled
    yaw_variance: float = 1e-4  # [rad^2 / rad] heading variance growth per radian turned

    def validate(self) -> None:
        for name in (
            "wheel_radius",
            "track_width",
            "gyro_timeout",
            "history",
            "max_dt",
            "marker_gate",
            "marker_yaw_gate",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise OdometryError(f"{name} must be finite and > 0, got {v!r}")
        for name in ("gyro_weight", "marker_gain", "bias_rate"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v <= 1.0):
                raise OdometryError(f"{name} must be in [0, 1], got {v!r}")


@dataclass
class MarkerCorrection:
    """Outcome of one marker fix."""

    accepted: bool
    reason: str
    dx: float = 0.0
    dy: float = 0.0
    dyaw: float = 0.0


class WheelImuOdometry:
    """Planar dead reckoning from wheel angles and gyro yaw rate, with marker corrections."""

    def __init__(self, params: OdometryParams | None = None, x: float = 0.0, y: float = 0.0, yaw: float = 0.0):
        self.p = params or OdometryParams()
        self.p.validate()
        self.reset(x, y, yaw)

    def reset(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> None:
        """Restart at the given pose (clears the history, keeps the gyro bias)."""
        self.x, self.y, self.yaw = float(x), float(y), float(yaw)
        self.v = 0.0
        self.omega = 0.0
        self._t: float | None = None
        self._wheels: tuple[float, float] | None = None
        self._gyro: tuple[float, float] | None = None  # (t, rate) of the newest sample
        # recent gyro samples in time order: a wheel interval integrates the samples of that interval
        self._gyro_buf: deque = deque()
        self._hist: deque = deque()
        self._hist_t: deque = deque()
        self.var_xy = 0.0
        self.var_yaw = 0.0
        self.localized = False
        self.gaps = 0  # wheel gaps longer than max_dt integrated so far (diagnostics)
        if not hasattr(self, "gyro_bias"):
            self.gyro_bias = 0.0

    @property
    def stamp(self) -> float | None:
        """Time [s] of the last integrated wheel sample."""
        return self._t

    def update_gyro(self, t: float, yaw_rate: float) -> None:
        """Store the latest gyro yaw rate [rad/s] (used by the next wheel update)."""
        if not (math.isfinite(t) and math.isfinite(yaw_rate)):
            raise OdometryError(f"non-finite gyro sample t={t} rate={yaw_rate}")
        t, yaw_rate = float(t), float(yaw_rate)
        if self._gyro is not None and t <= self._gyro[0]:
            return  # out of order or repeated: the newer samples already cover that time
        self._gyro = (t, yaw_rate)
        self._gyro_buf.append(self._gyro)
        while self._gyro_buf and self._gyro_buf[0][0] < t - max(1.0, 2.0 * self.p.max_dt):
            self._gyro_buf.popleft()

    def _gyro_rate(self, t0: float, t1: float) -> float | None:
        """Mean gyro rate over the wheel interval (t0, t1]: the samples stamped in it; else the sample
        nearest to the interval, if within ``gyro_timeout`` of it; else None (encoders only).

        The newest sample alone is wrong whenever the two streams arrive out of step (a busy executor
        delivers the gyro in bursts ahead of the wheels): a turn's rate was then applied to the
        wheel interval after it (measured offline: 0.4 s bursts gave 5.7 deg and 24 mm of error on
        an L path, against 0.7 deg / 1.7 mm in step).
        """
        inside = [r for ts, r in self._gyro_buf if t0 < ts <= t1]
        if inside:
            return sum(inside) / len(inside)
        best = None
        for ts, r in self._gyro_buf:
            d = t0 - ts if ts <= t0 else ts - t1
            if best is None or d < best[0]:
                best = (d, r)
        if best is not None and best[0] <= self.p.gyro_timeout:
            return best[1]
        return None

    def update_wheels(self, t: float, left: float, right: float) -> None:
        """Integrate one wheel sample: time [s], mean wheel angle [rad] of the left and right side."""
        if not all(math.isfinite(v) for v in (t, left, right)):
            raise OdometryError(f"non-finite wheel sample t={t} left={left} right={right}")
        if self._t is None or self._wheels is None:
            self._t, self._wheels = float(t), (float(left), float(right))
            self._remember()
            return
        t_prev = self._t
        dt = t - self._t
        if dt < 0.0:
            raise OdometryError(f"wheel sample time went backwards by {-dt:.3f} s")
        if dt == 0.0:
            return
        p = self.p
        dl = (left - self._wheels[0]) * p.wheel_radius
        dr = (right - self._wheels[1]) * p.wheel_radius
        self._t, self._wheels = float(t), (float(left), float(right))
        ds = 0.5 * (dl + dr)
        dyaw_enc = (dr - dl) / p.track_width
        dyaw = dyaw_enc
        g = self._gyro_rate(t_prev, t) if p.gyro_weight > 0.0 else None
        # a gap (dropped link, stalled bridge): the wheel angles are cumulative, so the distance is
        # still known and is integrated; one gyro sample cannot stand for the whole gap, so the
        # heading change comes from the encoders and the variance grows
        self.gaps += dt > p.max_dt
        if dt > p.max_dt:
            self.var_yaw += p.yaw_variance * 10.0 * abs(dyaw_enc)
        elif g is not None:
            if dl == 0.0 and dr == 0.0:
                # standstill by the encoders: the gyro reads its bias (and noise)
                self.gyro_bias += p.bias_rate * (g - self.gyro_bias)
            rate = g - self.gyro_bias
            dyaw = p.gyro_weight * rate * dt + (1.0 - p.gyro_weight) * dyaw_enc
            if dl == 0.0 and dr == 0.0:
                dyaw = 0.0  # wheels still: do not integrate gyro noise into heading
        mid = self.yaw + 0.5 * dyaw
        # exact for a constant-curvature step: the chord of the arc, along the mid heading
        chord = ds * (math.sin(0.5 * dyaw) / (0.5 * dyaw) if abs(dyaw) > 1e-9 else 1.0)
        self.x += chord * math.cos(mid)
        self.y += chord * math.sin(mid)
        self.yaw = wrap_angle(self.yaw + dyaw)
        self.v = ds / dt
        self.omega = dyaw / dt
        self.var_xy += p.distance_variance * abs(ds)
        self.var_yaw += p.yaw_variance * abs(dyaw) + 1e-8 * dt
        self._remember()

    def _remember(self) -> None:
        self._hist_t.append(self._t)
        self._hist.append((self.x, self.y, self.yaw))
        while self._hist_t and self._hist_t[0] < self._t - self.p.history:
            self._hist_t.popleft()
            self._hist.popleft()

    def pose_at(self, t: float) -> tuple[float, float, float] | None:
        """The estimate at a past time (interpolated), or None outside the kept history."""
        if not self._hist_t or t < self._hist_t[0]:
            return None
        if t >= self._hist_t[-1]:
            return self._hist[-1]
        ts = list(self._hist_t)
        i = bisect.bisect_right(ts, t)
        t0, t1 = ts[i - 1], ts[i]
        a, b = self._hist[i - 1], self._hist[i]
        f = (t - t0) / (t1 - t0) if t1 > t0 else 0.0
        return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), wrap_angle(a[2] + f * wrap_angle(b[2] - a[2])))

    def correct(self, t: float, x: float, y: float, yaw: float) -> MarkerCorrection:
        """Apply a marker fix of the base pose (odom frame) taken at time ``t``."""
        if not all(math.isfinite(v) for v in (t, x, y, yaw)):
            raise OdometryError(f"non-finite marker fix t={t} x={x} y={y} yaw={yaw}")
        if not self.localized or self._t is None:
            # the first fix defines where the robot is: take it whole
            self.x, self.y, self.yaw = float(x), float(y), float(yaw)
            self._hist.clear()
            self._hist_t.clear()
            if self._t is not None:
                self._remember()
            self.localized = True
            self.var_xy = self.var_yaw = 0.0
            return MarkerCorrection(True, "first fix")
        then = self.pose_at(t)
        if then is None:
            return MarkerCorrection(False, f"fix at t={t:.3f} is older than the {self.p.history:.1f} s history")
        ex, ey, eyaw = x - then[0], y - then[1], wrap_angle(yaw - then[2])
        if math.hypot(ex, ey) > self.p.marker_gate or abs(eyaw) > self.p.marker_yaw_gate:
            return MarkerCorrection(
                False, f"innovation ({ex:.3f} m, {ey:.3f} m, {eyaw:.3f} rad) beyond the gate", ex, ey, eyaw
            )
        k = self.p.marker_gain
        dx, dy, dyaw = k * ex, k * ey, k * eyaw
        self.x += dx
        self.y += dy
        self.yaw = wrap_angle(self.yaw + dyaw)
        # shift the history too, so the next (possibly older) fix is compared consistently
        self._hist = deque((hx + dx, hy + dy, wrap_angle(hyaw + dyaw)) for hx, hy, hyaw in self._hist)
        self.var_xy *= 1.0 - k
        self.var_yaw *= 1.0 - k
        return MarkerCorrection(True, "applied", dx, dy, dyaw)
