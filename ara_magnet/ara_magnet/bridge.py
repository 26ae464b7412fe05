"""The bridge's logic between ROS and the link: kinematics, interlock, confirmed magnet commands.

Plain Python, no rclpy: :class:`MagnetBridge` keeps the latest telemetry, converts body twists
to wheel speeds (differential drive, both feet's wheels on a side turn together), derives the
wheel joint states, and runs a magnet command to its confirmation: the command is acknowledged
by the firmware *and* telemetry received after that acknowledgement reports the mode reached.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from dataclasses import dataclass

from . import protocol as p
from .link import ArduinoLink, LinkError

VELOCITY_FRAMES = 5  # wheel speed differenced over 5 telemetry frames (80 ms)
WHEEL_NAMES = ("front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel")


class BridgeError(ValueError):
    """A request the bridge refuses before it reaches the firmware (bad argument)."""


@dataclass
class Geometry:
    wheel_radius_m: float = 0.05
    track_m: float = 0.30
    max_wheel_speed_rad_s: float = 10.0


def twist_to_wheels(v: float, w: float, geom: Geometry) -> tuple[float, float, float, float]:
    """Body velocity (v [m/s], yaw rate w [rad/s]) -> wheel speeds FL FR RL RR [rad/s].

    When a wheel would exceed ``max_wheel_speed_rad_s`` all four are scaled down together, so
    the path's curvature is kept (clipping one side alone would turn the robot off its path).
    """
    if not (math.isfinite(v) and math.isfinite(w)):
        raise BridgeError(f"non-finite twist v={v} w={w}")
    left = (v - w * geom.track_m / 2.0) / geom.wheel_radius_m
    right = (v + w * geom.track_m / 2.0) / geom.wheel_radius_m
    peak = max(abs(left), abs(right))
    if peak > geom.max_wheel_speed_rad_s:
        k = geom.max_wheel_speed_rad_s / peak
        left, right = left * k, right * k
    return (left, right, left, right)


@dataclass
class FootView:
    """One foot's state in SI units, as published in ara_msgs/MagnetState."""

    foot: int
    mode: int
    requested_mode: int
    distance_mm: tuple[float, float]
    setpoint_mm: float
    on_surface: bool
    fault: str


def foot_view(foot: int, ft: p.FootTelemetry, link_up: bool = True) -> FootView:
    """Convert a telemetry foot record; a down link reports FAULT 'link lost'."""
    dist = tuple(float("nan") if d == p.DIST_INVALID else d / 1000.0 for d in ft.dist_um)
    faults = []
    if ft.faults & p.FOOT_FAULT_STALL:
        faults.append("stall")
    if ft.faults & p.FOOT_FAULT_SENSOR:
        faults.append("sensor disagreement")
    if ft.faults & p.FOOT_FAULT_INJECTED:
        faults.append("injected")
    mode = ft.mode
    if not link_up:
        faults.append("link lost")
        mode = p.MODE_FAULT
    req = ft.requested_mode if ft.requested_mode != p.MODE_NONE else mode
    return FootView(
        foot=foot,
        mode=mode,
        requested_mode=req,
        distance_mm=dist,
        setpoint_mm=ft.setpoint_um / 1000.0,
        on_surface=ft.on_surface,
        fault=", ".join(faults),
    )


@dataclass
class MagnetResult:
    success: bool
    message: str
    state: FootView | None


class MagnetBridge:
    """Telemetry cache + confirmed magnet commands + wheel kinematics over an :class:`ArduinoLink`."""

    def __init__(self, link: ArduinoLink, geom: Geometry, stale_s: float = 0.5) -> None:
        self.link = link
        self.geom = geom
        self.stale_s = stale_s
        self._cv = threading.Condition()
        self._tel: p.Telemetry | None = None
        self._tel_count = 0
        self._tel_time = 0.0
        self._tel_epoch = -1  # link.session when the cached telemetry arrived
        self._enc_hist: deque[tuple[tuple[int, ...], int]] = deque(maxlen=VELOCITY_FRAMES + 1)
        self.wheel_velocity = [0.0] * 4

    # ---- telemetry ----------------------------------------------------------------------
    def on_telemetry(self, tel: p.Telemetry) -> None:
        """Feed one telemetry frame (called from the link's reader thread)."""
        # Speed over the last few frames: one frame (16 ms) holds only ~3 counts at 3 rad/s.
        hist = self._enc_hist
        if hist and ((tel.t_ms - hist[-1][1]) & 0xFFFFFFFF) > 1000:
            hist.clear()  # a gap (reconnect, firmware reset): do not difference across it
        hist.append((tel.encoders, tel.t_ms))
        if len(hist) >= 2:
            enc0, t0 = hist[0]
            dt = ((tel.t_ms - t0) & 0xFFFFFFFF) / 1000.0
            if dt > 0:
                k = 2.0 * math.pi / p.ENCODER_CPR / dt
                self.wheel_velocity = [(a - b) * k for a, b in zip(tel.encoders, enc0)]
        with self._cv:
            self._tel = tel
            self._tel_count += 1
            self._tel_time = time.monotonic()
            self._tel_epoch = self.link.session
            self._cv.notify_all()

    @property
    def telemetry(self) -> p.Telemetry | None:
        return self._tel

    def fresh(self) -> bool:
        """Telemetry younger than ``stale_s`` *from the current connection*.

        Frames from before a loss describe a device that may have been replaced or reset (a
        new fake on the same link starts with both feet touched): after a reconnect, nothing
        is fresh until the new device has spoken.
        """
        return (
            self._tel is not None
            and self.link.connected
            and self._tel_epoch == self.link.session
            and time.monotonic() - self._tel_time < self.stale_s
        )

    def wheel_positions(self) -> list[float]:
        tel = self._tel
        if tel is None:
            return [0.0] * 4
        return [c * 2.0 * math.pi / p.ENCODER_CPR for c in tel.encoders]

    # ---- wheels ----------------------------------------------------------------------------
    def set_twist(self, v: float, w: float) -> tuple[float, float, float, float]:
        wheels = twist_to_wheels(v, w, self.geom)
        # Fire and forget: refreshed every period anyway, and a lost one is replaced by the next.
        self.link.send(p.MSG_SET_WHEELS, p.encode_set_wheels(tuple(x * 1000.0 for x in wheels)))
        return wheels

    # ---- magnets ---------------------------------------------------------------------------
    def host_interlock(self, foot: int, setpoint_um: int) -> str:
        """The host's copy of the firmware's interlock; returns the refusal reason or ''."""
        if setpoint_um == 0:
            return ""
        tel = self._tel
        if tel is None or not self.fresh():
            return "interlock (host): no fresh telemetry, cannot confirm the partner foot"
        partner = tel.feet[1 - foot]
        if not partner.on_surface:
            return (
                f"interlock (host): partner foot {1 - foot} is not on a surface "
                f"(sensors {partner.dist_um}); releasing foot {foot} would drop the robot"
            )
        return ""

    def set_magnet(self, foot: int, mode: int, setpoint_mm: float = -1.0, timeout_s: float = 5.0) -> MagnetResult:
        """Command ``foot`` to ``mode`` and wait until the firmware reports it reached."""
        if foot not in (p.FOOT_FRONT, p.FOOT_REAR):
            raise BridgeError(f"foot {foot} is neither FRONT (0) nor REAR (1)")
        if mode not in (p.MODE_UNTOUCHED, p.MODE_TOUCHED):
            raise BridgeError(f"mode {mode} is neither UNTOUCHED (0) nor TOUCHED (1)")
        if not math.isfinite(setpoint_mm) or setpoint_mm > p.MAX_SETPOINT_UM / 1000.0:
            raise BridgeError(f"setpoint {setpoint_mm} mm is not in [0, {p.MAX_SETPOINT_UM / 1000.0}]")
        if setpoint_mm < 0:
            sp_um = p.UNTOUCHED_SETPOINT_UM if mode == p.MODE_UNTOUCHED else p.TOUCHED_SETPOINT_UM
        else:
            sp_um = int(round(setpoint_mm * 1000.0))
        if mode == p.MODE_TOUCHED and sp_um != 0:
            raise BridgeError("TOUCHED means 0 mm: give UNTOUCHED with a custom setpoint instead")
        if mode == p.MODE_UNTOUCHED and sp_um == 0:
            raise BridgeError("an UNTOUCHED setpoint of 0 mm is TOUCHED: ask for TOUCHED")
        if not self.link.connected:
            # Nothing is sent, so nothing moves: a magnet never changes state on a dead link.
            why = self.link.stats.last_loss or self.link.stats.last_error or "not connected yet"
            return MagnetResult(False, f"link down ({why}): command not sent, magnets unchanged", self.view(foot))
        reason = self.host_interlock(foot, sp_um)
        if reason:
            return MagnetResult(False, reason, self.view(foot))
        try:
            self.link.command(p.MSG_SET_MAGNET, p.encode_set_magnet(foot, mode, sp_um))
        except LinkError as exc:
            return MagnetResult(False, str(exc), self.view(foot))
        with self._cv:
            start = self._tel_count
        end = time.monotonic() + timeout_s
        with self._cv:
            while True:
                tel = self._tel
                if tel is not None and self._tel_count > start:
                    ft = tel.feet[foot]
                    if ft.requested_mode == mode and ft.setpoint_um == sp_um:
                        if ft.mode == mode:
                            return MagnetResult(True, f"{p.MODE_NAMES[mode]} reached", self.view(foot))
                        if ft.mode == p.MODE_FAULT:
                            return MagnetResult(
                                False, f"fault: {foot_view(foot, ft).fault or 'array fault'}", self.view(foot)
                            )
                    else:
                        # Someone else commanded this foot meanwhile (or the firmware rebooted).
                        return MagnetResult(False, "superseded: the foot was commanded elsewhere", self.view(foot))
                if not self.link.connected:
                    return MagnetResult(False, "link down while waiting for the mode", self.view(foot))
                left = end - time.monotonic()
                if left <= 0:
                    return MagnetResult(
                        False, f"timeout: {p.MODE_NAMES[mode]} not reached in {timeout_s} s", self.view(foot)
                    )
                self._cv.wait(min(left, 0.1))

    def view(self, foot: int) -> FootView | None:
        tel = self._tel
        if tel is None:
            return None
        return foot_view(foot, tel.feet[foot], self.link.connected)
