"""The firmware's logic in Python (no I/O): :class:`FirmwareModel` mirrors ``firmware/src`` (magnet
PID with anti-windup and derivative on measurement, tilt correction, reached/stall detection, wheel
loops, watchdog, interlock, the protocol), clocked by its tick methods and closed around
:class:`~ara_magnet.plant.RobotPlant` by :class:`~ara_magnet.fake_arduino.FakeArduino`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from . import plant as pl
from . import protocol as p


@dataclass
class PidGains:
    kp: float = 40.0
    ki: float = 10.0
    kd: float = 0.0
    tilt_kp: float = 60.0
    wheel_kp: float = 10.0
    wheel_ki: float = 40.0
    deadband_pwm: float = 8.0


OUT_MAX = 255.0
TOUCH_AIM_UM = -200  # touched: PID target below the surface
INTEG_BAND_UM = 150  # integrate only within this of the setpoint
STALL_PWM = 30.0  # a stall is only suspected while driving at least this hard
STALL_WINDOW_MS = 300  # ... and the gap moved less than STALL_MOVE_UM in this window
STALL_MOVE_UM = 20
WHEEL_FF_PWM_PER_RAD_S = 255.0 / pl.WHEEL_WMAX_RAD_S  # nominal motor constant
WHEEL_MEAS_TAPS = 5  # speed from counts over 5 wheel periods (50 ms)


@dataclass
class FootController:
    """One array's controller state, as in the firmware's ``Foot`` struct."""

    mode: int = p.MODE_MOVING
    requested: int = p.MODE_NONE
    setpoint_um: int = 0
    integ: float = 0.0
    prev_mean: float | None = None
    hold_ms: int = 0
    faults: int = 0
    stall_latched: bool = False
    stall_ref_um: float = 0.0
    stall_ms: int = 0
    out: list[int] = field(default_factory=lambda: [0, 0])
    dist: list[int] = field(default_factory=lambda: [p.DIST_INVALID, p.DIST_INVALID])
    refuse: bool = False  # test hook: answer every SET_MAGNET with ACK_FAULT

    @property
    def on_surface(self) -> bool:
        return p.DIST_INVALID not in self.dist


class FirmwareModel:
    """The firmware's logic, clocked by :meth:`tick_pid` (every 2 ms) and :meth:`tick_ms`."""

    def __init__(self) -> None:
        self.gains = PidGains()
        self.feet = [FootController(), FootController()]
        self.wheel_target = [0.0] * 4  # rad/s
        self.wheel_integ = [0.0] * 4
        self.wheel_out = [0] * 4
        self.enc = [0] * 4
        self.enc_hist: list[list[int]] = [[0] * WHEEL_MEAS_TAPS for _ in range(4)]
        self.hello = False
        self.last_rx_ms = 0
        self.faults = p.FAULT_NO_HELLO
        self.gyro_mrad_s = 0
        self.accel_cm_s2 = (0, 0, 0)
        self.decoder = p.FrameDecoder()
        self.tx_seq = 0
        self.frames_ok = 0

    # ---- control ----------------------------------------------------------------------
    def tick_pid(self, dt_ms: int = 2) -> None:
        """One magnet PID period for both feet (the distances were sampled into ``dist``)."""
        g = self.gains
        dt = dt_ms / 1000.0
        for f in self.feet:
            valid = [d != p.DIST_INVALID for d in f.dist]
            f.faults = (f.faults & ~p.FOOT_FAULT_SENSOR) | (p.FOOT_FAULT_SENSOR if valid[0] != valid[1] else 0)
            if f.stall_latched:
                f.out = [0, 0]
                f.mode = p.MODE_FAULT
                continue
            mean = 0.5 * (f.dist[0] + f.dist[1]) if all(valid) else None
            if f.requested == p.MODE_NONE:
                f.out = [0, 0]
                if mean is not None:
                    f.mode = p.MODE_TOUCHED if mean < p.TOUCH_TOL_UM else p.MODE_MOVING
                continue
            if mean is None:
                # No measurement (foot in the air or a sensor lost): hold still, keep the mode,
                # restart the PID cleanly when the surface is back.
                f.out = [0, 0]
                f.integ = 0.0
                f.prev_mean = None
                f.hold_ms = 0
                f.stall_ms = 0
                continue
            sp = f.setpoint_um
            touched_goal = f.requested == p.MODE_TOUCHED and sp == 0
            # Touching aims below the surface so the array is pressed onto the hard stop
            # rather than creeping onto it inside the motor's deadband.
            err_mm = ((TOUCH_AIM_UM if touched_goal else sp) - mean) / 1000.0
            if touched_goal:
                # Keep pressing until the array has sat on the steel for the hold time; then the
                # self-locking screws hold without current. Leave TOUCHED only well above the
                # tolerance (hysteresis against sensor noise).
                if f.mode == p.MODE_TOUCHED and mean < 4 * p.TOUCH_TOL_UM:
                    f.out = [0, 0]
                    f.integ = 0.0
                    f.prev_mean = mean
                    f.stall_ms = 0
                    continue
                if mean < p.TOUCH_TOL_UM:
                    f.hold_ms += dt_ms
                    if f.hold_ms >= p.REACHED_HOLD_MS:
                        f.mode = p.MODE_TOUCHED
                        f.out = [0, 0]
                        f.integ = 0.0
                        f.prev_mean = mean
                        f.stall_ms = 0
                        continue
                else:
                    f.hold_ms = 0
                f.mode = p.MODE_MOVING
            deriv = 0.0 if f.prev_mean is None else -g.kd * (mean - f.prev_mean) / 1000.0 / dt
            f.prev_mean = mean
            u_unsat = g.kp * err_mm + f.integ + deriv
            # Anti-windup: integrate only near the setpoint (integral separation: during a
            # 1 mm travel the integral would otherwise wind up and overshoot for seconds, the
            # lab's slow integral pole) and never while saturated in the error's sign.
            saturated = abs(u_unsat) >= OUT_MAX and (u_unsat > 0) == (err_mm > 0)
            if abs(err_mm) * 1000.0 < INTEG_BAND_UM and not saturated:
                f.integ = min(max(f.integ + g.ki * err_mm * dt, -OUT_MAX), OUT_MAX)
            u = min(max(g.kp * err_mm + f.integ + deriv, -OUT_MAX), OUT_MAX)
            tilt = g.tilt_kp * (f.dist[1] - f.dist[0]) / 1000.0
            outs = []
            for t in (tilt, -tilt):
                v = u + t
                if abs(v) < 1.0:
                    v = 0.0
                else:
                    # Deadband compensation: the motor does not move below its static friction.
                    v = math.copysign(g.deadband_pwm + abs(v) * (OUT_MAX - g.deadband_pwm) / OUT_MAX, v)
                outs.append(int(min(max(v, -OUT_MAX), OUT_MAX)))
            f.out = outs
            if touched_goal:
                pass  # TOUCHED is detected above, while pressing
            elif abs(sp - mean) <= p.REACHED_TOL_UM:
                f.hold_ms += dt_ms
                if f.hold_ms >= p.REACHED_HOLD_MS:
                    f.mode = f.requested
            else:
                f.hold_ms = 0
                if f.mode != f.requested or abs(sp - mean) > 4 * p.REACHED_TOL_UM:
                    f.mode = p.MODE_MOVING
            # Stall: driving hard and not moving.
            if max(abs(o) for o in outs) >= STALL_PWM:
                if f.stall_ms == 0:
                    f.stall_ref_um = mean
                f.stall_ms += dt_ms
                if f.stall_ms >= STALL_WINDOW_MS:
                    if abs(mean - f.stall_ref_um) < STALL_MOVE_UM:
                        f.stall_latched = True
                        f.faults |= p.FOOT_FAULT_STALL
                        f.out = [0, 0]
                        f.mode = p.MODE_FAULT
                    f.stall_ms = 0
            else:
                f.stall_ms = 0

    def tick_wheels(self, dt_ms: int = p.WHEEL_PERIOD_MS) -> None:
        """Wheel velocity loops: feed-forward + PI on the speed measured over 50 ms."""
        g = self.gains
        dt = dt_ms / 1000.0
        for w in range(4):
            h = self.enc_hist[w]
            h.pop(0)
            h.append(self.enc[w])
            meas = (h[-1] - h[0]) * 2.0 * math.pi / p.ENCODER_CPR / (dt * (WHEEL_MEAS_TAPS - 1))
            tgt = self.wheel_target[w]
            if tgt == 0.0:
                self.wheel_integ[w] = 0.0
                self.wheel_out[w] = 0
                continue
            e = tgt - meas
            self.wheel_integ[w] = min(max(self.wheel_integ[w] + g.wheel_ki * e * dt, -100.0), 100.0)
            u = WHEEL_FF_PWM_PER_RAD_S * tgt + g.wheel_kp * e + self.wheel_integ[w]
            self.wheel_out[w] = int(min(max(u, -OUT_MAX), OUT_MAX))

    def check_watchdog(self, now_ms: int) -> None:
        if now_ms - self.last_rx_ms > p.WATCHDOG_MS:
            if any(self.wheel_target):
                self.wheel_target = [0.0] * 4
            self.faults |= p.FAULT_WATCHDOG

    # ---- protocol ------------------------------------------------------------------------
    def _frame(self, msg_type: int, payload: bytes) -> bytes:
        self.tx_seq = (self.tx_seq + 1) & 0xFF
        return p.encode_frame(self.tx_seq, msg_type, payload)

    def _ack(self, fr: p.Frame, status: int, detail: int = 0) -> bytes:
        return self._frame(p.MSG_ACK, p.encode_ack(p.Ack(fr.seq, fr.type, status, detail)))

    def receive(self, data: bytes, now_ms: int) -> bytes:
        """Feed received bytes; returns the reply bytes to send."""
        out = bytearray()
        for fr in self.decoder.feed(data):
            self.frames_ok += 1
            self.last_rx_ms = now_ms
            self.faults &= ~p.FAULT_WATCHDOG
            out += self._handle(fr)
        return bytes(out)

    def _handle(self, fr: p.Frame) -> bytes:
        t = fr.type
        if t == p.MSG_HELLO:
            if len(fr.payload) != 1 or fr.payload[0] != p.PROTO_VERSION:
                return self._ack(fr, p.ACK_BAD_VERSION, p.PROTO_VERSION)
            self.hello = True
            self.faults &= ~p.FAULT_NO_HELLO
            return self._frame(
                p.MSG_HELLO_REPLY,
                p.encode_hello_reply(p.HelloReply(p.PROTO_VERSION, p.WATCHDOG_MS, p.TELEMETRY_PERIOD_MS)),
            )
        if t == p.MSG_HEARTBEAT:
            return b""
        if t not in (p.MSG_SET_MAGNET, p.MSG_SET_WHEELS, p.MSG_PARAM_GET, p.MSG_PARAM_SET, p.MSG_RESET):
            return self._ack(fr, p.ACK_UNKNOWN_TYPE)
        if not self.hello:
            return self._ack(fr, p.ACK_NO_HELLO)
        try:
            if t == p.MSG_SET_MAGNET:
                return self._set_magnet(fr)
            if t == p.MSG_SET_WHEELS:
                vals = p.decode_set_wheels(fr.payload)
                self.wheel_target = [v / 1000.0 for v in vals]
                return self._ack(fr, p.ACK_OK)
            if t == p.MSG_PARAM_GET:
                if len(fr.payload) != 1 or fr.payload[0] >= p.PARAM_COUNT:
                    return self._ack(fr, p.ACK_BAD_ARG)
                pid = fr.payload[0]
                return self._frame(p.MSG_PARAM_VALUE, p.encode_param_set(pid, self._param(pid)))
            if t == p.MSG_PARAM_SET:
                pid, value = p.decode_param(fr.payload)
                if pid >= p.PARAM_COUNT or not math.isfinite(value) or value < 0 or value > 1000:
                    return self._ack(fr, p.ACK_BAD_ARG)
                setattr(self.gains, p.PARAM_NAMES[pid], float(value))
                return self._ack(fr, p.ACK_OK) + self._frame(
                    p.MSG_PARAM_VALUE, p.encode_param_set(pid, self._param(pid))
                )
            # RESET: faults, counters and wheels; the magnets keep their state.
            self.wheel_target = [0.0] * 4
            for f in self.feet:
                f.stall_latched = False
                f.faults = 0
            self.decoder.stats = p.DecoderStats()
            self.frames_ok = 0
            return self._ack(fr, p.ACK_OK)
        except p.ProtocolError:
            return self._ack(fr, p.ACK_BAD_ARG)

    def _param(self, pid: int) -> float:
        import struct

        # Round-trip through float32, as the AVR stores it.
        return struct.unpack("<f", struct.pack("<f", getattr(self.gains, p.PARAM_NAMES[pid])))[0]

    def _set_magnet(self, fr: p.Frame) -> bytes:
        foot, mode, sp = p.decode_set_magnet(fr.payload)
        if (
            foot > 1
            or mode not in (p.MODE_UNTOUCHED, p.MODE_TOUCHED)
            or (sp != p.SETPOINT_DEFAULT and sp > p.MAX_SETPOINT_UM)
        ):
            return self._ack(fr, p.ACK_BAD_ARG)
        if sp == p.SETPOINT_DEFAULT:
            sp = p.UNTOUCHED_SETPOINT_UM if mode == p.MODE_UNTOUCHED else p.TOUCHED_SETPOINT_UM
        f = self.feet[foot]
        if f.refuse:
            return self._ack(fr, p.ACK_FAULT, p.FOOT_FAULT_INJECTED)
        partner = self.feet[1 - foot]
        if sp > 0 and not partner.on_surface:
            # Never lift the only foot on the steel off it.
            return self._ack(fr, p.ACK_INTERLOCK, foot)
        if f.requested != mode or f.setpoint_um != sp:
            f.hold_ms = 0
            f.mode = p.MODE_MOVING
        f.requested = mode
        f.setpoint_um = sp
        f.stall_latched = False
        f.stall_ms = 0
        f.faults &= ~p.FOOT_FAULT_STALL
        return self._ack(fr, p.ACK_OK)

    def telemetry(self, now_ms: int) -> bytes:
        feet = tuple(
            p.FootTelemetry(
                dist_um=(f.dist[0], f.dist[1]),
                setpoint_um=f.setpoint_um,
                mode=f.mode,
                requested_mode=f.requested,
                faults=f.faults,
                motor_out=(f.out[0], f.out[1]),
            )
            for f in self.feet
        )
        st = self.decoder.stats
        t = p.Telemetry(
            t_ms=now_ms,
            feet=feet,
            encoders=tuple(self.enc),
            gyro_z_mrad_s=self.gyro_mrad_s,
            accel_cm_s2=self.accel_cm_s2,
            faults=self.faults,
            rx_crc_errors=st.crc_errors + st.length_errors,
            rx_dropped_bytes=st.dropped_bytes,
            rx_frames=self.frames_ok,
        )
        return self._frame(p.MSG_TELEMETRY, p.encode_telemetry(t))
