"""A fake Arduino: the firmware's logic in Python, closed around the plant, served on a pty.

:class:`FirmwareModel` mirrors ``firmware/src`` (magnet PID with anti-windup and derivative on
measurement, tilt correction, reached/stall detection, wheel loops, watchdog, interlock, the
protocol). :class:`FakeArduino` runs it in real time in a thread and speaks the protocol on a
pseudo-terminal whose slave is symlinked at ``link_path``, so the bridge opens it like a device.

Fault injection (for integration tests): :meth:`FakeArduino.drop_link`,
:meth:`FakeArduino.set_surface`, :meth:`FakeArduino.set_stall`,
:meth:`FakeArduino.set_refuse`.
"""

from __future__ import annotations

import argparse
import math
import os
import select
import signal
import sys
import threading
import time
import tty
from dataclasses import dataclass, field

from . import plant as pl
from . import protocol as p


class FakeArduinoError(RuntimeError):
    """The fake could not open its pty or create its link."""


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
TOUCH_AIM_UM = -200       # touched: PID target below the surface
INTEG_BAND_UM = 150       # integrate only within this of the setpoint
STALL_PWM = 30.0           # a stall is only suspected while driving at least this hard
STALL_WINDOW_MS = 300      # ... and the gap moved less than STALL_MOVE_UM in this window
STALL_MOVE_UM = 20
WHEEL_FF_PWM_PER_RAD_S = 255.0 / pl.WHEEL_WMAX_RAD_S  # nominal motor constant
WHEEL_MEAS_TAPS = 5        # speed from counts over 5 wheel periods (50 ms)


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
        self.wheel_target = [0.0] * 4   # rad/s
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
            f.faults = (f.faults & ~p.FOOT_FAULT_SENSOR) | (
                p.FOOT_FAULT_SENSOR if valid[0] != valid[1] else 0)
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
            return self._frame(p.MSG_HELLO_REPLY, p.encode_hello_reply(
                p.HelloReply(p.PROTO_VERSION, p.WATCHDOG_MS, p.TELEMETRY_PERIOD_MS)))
        if t == p.MSG_HEARTBEAT:
            return b''
        if t not in (p.MSG_SET_MAGNET, p.MSG_SET_WHEELS, p.MSG_PARAM_GET, p.MSG_PARAM_SET,
                     p.MSG_RESET):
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
                    p.MSG_PARAM_VALUE, p.encode_param_set(pid, self._param(pid)))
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
        return struct.unpack('<f', struct.pack('<f', getattr(self.gains, p.PARAM_NAMES[pid])))[0]

    def _set_magnet(self, fr: p.Frame) -> bytes:
        foot, mode, sp = p.decode_set_magnet(fr.payload)
        if foot > 1 or mode not in (p.MODE_UNTOUCHED, p.MODE_TOUCHED) or (
                sp != p.SETPOINT_DEFAULT and sp > p.MAX_SETPOINT_UM):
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
        feet = tuple(p.FootTelemetry(dist_um=(f.dist[0], f.dist[1]), setpoint_um=f.setpoint_um,
                                     mode=f.mode, requested_mode=f.requested, faults=f.faults,
                                     motor_out=(f.out[0], f.out[1])) for f in self.feet)
        st = self.decoder.stats
        t = p.Telemetry(t_ms=now_ms, feet=feet, encoders=tuple(self.enc),
                        gyro_z_mrad_s=self.gyro_mrad_s, accel_cm_s2=self.accel_cm_s2,
                        faults=self.faults, rx_crc_errors=st.crc_errors + st.length_errors,
                        rx_dropped_bytes=st.dropped_bytes, rx_frames=self.frames_ok)
        return self._frame(p.MSG_TELEMETRY, p.encode_telemetry(t))


class FakeArduino:
    """Serve :class:`FirmwareModel` + :class:`~ara_magnet.plant.RobotPlant` on a pty at ``link_path``.

    ``start()`` returns once the link exists (a few ms); ``stop()`` closes the pty and removes the
    link. Thread-safe fault hooks: :meth:`drop_link`, :meth:`set_surface`, :meth:`set_stall`,
    :meth:`set_refuse`. ``trace`` (a list) receives ``(t_s, gap_front_mm, gap_rear_mm, pwm_front_0,
    pwm_front_1)`` samples of the true plant state every PID tick when given.
    """

    def __init__(self, link_path: str | os.PathLike, seed: int = 0, trace: list | None = None) -> None:
        self.link_path = os.fspath(link_path)
        self.fw = FirmwareModel()
        self.plant = pl.RobotPlant(seed)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._master = -1
        self._slave = -1
        self._link_down_until = 0.0
        self.trace = trace
        self.links_opened = 0
        self._dev_ms = 0

    # ---- lifecycle -------------------------------------------------------------------------
    def start(self) -> FakeArduino:
        self._open_pty()
        self._thread = threading.Thread(target=self._run, name='fake-arduino', daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._close_pty()

    def __enter__(self) -> FakeArduino:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    @property
    def slave_name(self) -> str:
        return self._slave_name

    # ---- fault hooks ---------------------------------------------------------------------------
    def drop_link(self, duration_s: float = 1.0) -> None:
        """Close the pty (the port vanishes, the link is removed) and reopen a new one later."""
        with self._lock:
            self._close_pty()
            self._link_down_until = time.monotonic() + duration_s

    def set_surface(self, foot: int, on: bool) -> None:
        """Put foot ``foot`` over steel or not (its sensors read out of range when not)."""
        with self._lock:
            self.plant.arrays[foot].on_surface = bool(on)

    def set_stall(self, foot: int, on: bool) -> None:
        """Jam the foot's lead screws (the firmware should detect the stall)."""
        with self._lock:
            self.plant.arrays[foot].stalled = bool(on)

    def set_refuse(self, foot: int, on: bool) -> None:
        """Make the firmware refuse every magnet command for ``foot`` with ACK_FAULT."""
        with self._lock:
            self.fw.feet[foot].refuse = bool(on)

    def gap_mm(self, foot: int) -> float:
        """True mean gap of the plant (not the measurement)."""
        with self._lock:
            return sum(self.plant.arrays[foot].gap_mm) / 2.0

    # ---- pty ---------------------------------------------------------------------------------
    def _open_pty(self) -> None:
        try:
            master, slave = os.openpty()
        except OSError as exc:
            raise FakeArduinoError(f'cannot open a pty: {exc}') from exc
        tty.setraw(slave)
        os.set_blocking(master, False)
        self._master, self._slave = master, slave
        self._slave_name = os.ttyname(slave)
        tmp = f'{self.link_path}.tmp{os.getpid()}'
        try:
            if os.path.lexists(tmp):
                os.unlink(tmp)
            os.symlink(self._slave_name, tmp)
            os.replace(tmp, self.link_path)  # atomic: replaces a stale link too
        except OSError as exc:
            self._close_pty()
            raise FakeArduinoError(f'cannot create link {self.link_path}: {exc}') from exc
        self.fw.decoder = p.FrameDecoder()
        self.links_opened += 1

    def _close_pty(self) -> None:
        try:
            if os.path.islink(self.link_path) and os.readlink(self.link_path) == getattr(
                    self, '_slave_name', None):
                os.unlink(self.link_path)
        except OSError:
            pass
        for fd in (self._master, self._slave):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self._master = self._slave = -1

    def _write(self, data: bytes) -> None:
        if self._master < 0 or not data:
            return
        try:
            os.write(self._master, data)
        except (BlockingIOError, OSError):
            # Nobody reads (buffer full): the byte stream is lossy like a real UART overrun.
            pass

    # ---- real-time loop ---------------------------------------------------------------------
    def _run(self) -> None:
        period = p.PID_PERIOD_US / 1e6
        next_t = time.monotonic()
        tick = 0
        sub = p.PID_PERIOD_US // pl.DT_US
        while not self._stop.is_set():
            now = time.monotonic()
            wait = next_t - now
            if wait > 0:
                fds = [self._master] if self._master >= 0 else []
                if fds:
                    try:
                        r, _, _ = select.select(fds, [], [], wait)
                    except (OSError, ValueError):
                        r = []
                    if r:
                        self._read(now)
                    continue
                time.sleep(wait)
                continue
            # Fall behind by more than 50 ms (machine busy): skip ahead rather than burst.
            if now - next_t > 0.05:
                next_t = now
            next_t += period
            with self._lock:
                self._read(now)
                self._tick(tick, sub)
                if self._master < 0 and self._link_down_until and now >= self._link_down_until:
                    self._link_down_until = 0.0
                    self._open_pty()
            tick += 1

    def _now_ms(self) -> int:
        # Device time: the ticks actually run. When the machine starves this thread the fake
        # skips ticks, and its clock (t_ms, the watchdog) slows with its control, as simavr's does.
        return self._dev_ms

    def _read(self, now: float) -> None:
        if self._master < 0:
            return
        try:
            data = os.read(self._master, 4096)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            return
        if data:
            self._write(self.fw.receive(data, self._now_ms()))

    def _tick(self, tick: int, sub: int) -> None:
        fw, plant = self.fw, self.plant
        now_ms = tick * p.PID_PERIOD_US // 1000
        self._dev_ms = now_ms
        # Sample the sensors as the firmware's ADC does, then run its PID, then the plant.
        for f, a in zip(fw.feet, plant.arrays):
            f.dist = [pl.counts_to_um(pl.adc_counts(a.sensor_mv(s, plant.rng))) for s in range(2)]
        fw.tick_pid(p.PID_PERIOD_US // 1000)
        if tick % (p.WHEEL_PERIOD_MS * 1000 // p.PID_PERIOD_US) == 0:
            fw.tick_wheels()
        dt = pl.DT_US / 1e6
        for _ in range(sub):
            plant.step([tuple(f.out) for f in fw.feet], fw.wheel_out, dt)
        fw.enc = [w.counts for w in plant.wheels]
        fw.gyro_mrad_s = int(round((plant.gyro_mv() - p.GYRO_MV_AT_0) * p.GYRO_URAD_S_PER_MV / 1000))
        fw.accel_cm_s2 = tuple(int(round((mv - p.ACC_MV_AT_0) * p.ACC_UM_S2_PER_MV / 10000))
                               for mv in plant.accel_mv())
        fw.check_watchdog(self._now_ms())
        if self.trace is not None:
            self.trace.append((now_ms / 1000.0, sum(plant.arrays[0].gap_mm) / 2,
                               sum(plant.arrays[1].gap_mm) / 2, fw.feet[0].out[0], fw.feet[0].out[1]))
        if now_ms % p.TELEMETRY_PERIOD_MS == 0:
            self._write(fw.telemetry(self._now_ms()))


def main(argv: list[str] | None = None) -> int:
    """``ara-fake-arduino --link PATH [--simavr FIRMWARE.elf] [--seed S]``: serve until stopped.

    Fault hooks for integration runs (``ara-demo --fault``), by signal so that a supervised
    process needs no extra channel: SIGUSR1 drops the link for ``--drop-duration`` s, SIGUSR2
    toggles refusing the magnet commands of ``--refuse-foot``.
    """
    ap = argparse.ArgumentParser(prog='ara-fake-arduino', description=(
        'Serve a fake ARA Arduino (Python firmware model) or the real firmware in simavr on a '
        'pty, symlinked at --link.'))
    ap.add_argument('--link', required=True, help='path of the symlink to create (replaced if stale)')
    ap.add_argument('--simavr', metavar='FIRMWARE.elf', default=None,
                    help='run this firmware ELF in the simavr harness instead of the Python fake')
    ap.add_argument('--seed', type=int, default=0, help='sensor-noise seed')
    ap.add_argument('--off-surface', type=int, action='append', default=[], metavar='FOOT',
                    help='start with this foot (0 front, 1 rear) off the steel')
    ap.add_argument('--drop-duration', type=float, default=2.0, metavar='S',
                    help='[s] SIGUSR1 drops the serial link (the pty vanishes) for this long')
    ap.add_argument('--refuse-foot', type=int, default=1, choices=(0, 1), metavar='FOOT',
                    help='SIGUSR2 toggles refusing every magnet command of this foot (default 1, rear)')
    args = ap.parse_args(argv)
    stop = threading.Event()
    pending: list[int] = []  # fault signals, acted on in the loop below (not inside the handler)

    def _on_signal(signum, frame):  # noqa: ARG001
        stop.set()

    def _on_fault(signum, frame):  # noqa: ARG001
        pending.append(signum)

    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    signal.signal(signal.SIGUSR1, _on_fault)
    signal.signal(signal.SIGUSR2, _on_fault)
    from .simavr_arduino import SimavrArduino, SimavrError
    try:
        if args.simavr:
            dev = SimavrArduino(args.link, args.simavr, seed=args.seed)
        else:
            dev = FakeArduino(args.link, seed=args.seed)
        dev.start()
    except (FakeArduinoError, SimavrError, OSError) as exc:
        print(f'ara-fake-arduino: {exc}', file=sys.stderr)
        return 1
    for foot in args.off_surface:
        dev.set_surface(foot, False)
    print(f'ara-fake-arduino: serving on {args.link}', flush=True)
    refusing = False
    try:
        while not stop.wait(0.05):
            while pending:
                sig = pending.pop(0)
                if sig == signal.SIGUSR1 and hasattr(dev, 'drop_link'):
                    dev.drop_link(args.drop_duration)
                    print(f'ara-fake-arduino: link dropped for {args.drop_duration:.1f} s (SIGUSR1)', flush=True)
                elif sig == signal.SIGUSR2 and hasattr(dev, 'set_refuse'):
                    refusing = not refusing
                    dev.set_refuse(args.refuse_foot, refusing)
                    print(f'ara-fake-arduino: foot {args.refuse_foot} magnet commands '
                          f'{"refused" if refusing else "accepted"} (SIGUSR2)', flush=True)
                else:
                    print(f'ara-fake-arduino: signal {sig} has no fault hook on this device', flush=True)
    finally:
        dev.stop()
    return 0


if __name__ == '__main__':
    sys.exit(main())
