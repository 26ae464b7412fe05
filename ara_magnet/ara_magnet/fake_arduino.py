"""A fake Arduino: the firmware's logic in Python, closed around the plant, served on a pty.

:class:`FakeArduino` runs :class:`~ara_magnet.firmware_model.FirmwareModel` (the firmware's logic,
``firmware/src`` mirrored) in real time in a thread and speaks the protocol on a pseudo-terminal
whose slave is symlinked at ``link_path``, so the bridge opens it like a device.

Fault injection (for integration tests): :meth:`FakeArduino.drop_link`,
:meth:`FakeArduino.set_surface`, :meth:`FakeArduino.set_stall`,
:meth:`FakeArduino.set_refuse`.
"""

from __future__ import annotations

import argparse
import os
import select
import signal
import sys
import threading
import time
import tty

from . import plant as pl
from . import protocol as p
from .firmware_model import FirmwareModel


class FakeArduinoError(RuntimeError):
    """The fake could not open its pty or create its link."""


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
        self._thread = threading.Thread(target=self._run, name="fake-arduino", daemon=True)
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
            raise FakeArduinoError(f"cannot open a pty: {exc}") from exc
        tty.setraw(slave)
        os.set_blocking(master, False)
        self._master, self._slave = master, slave
        self._slave_name = os.ttyname(slave)
        tmp = f"{self.link_path}.tmp{os.getpid()}"
        try:
            if os.path.lexists(tmp):
                os.unlink(tmp)
            os.symlink(self._slave_name, tmp)
            os.replace(tmp, self.link_path)  # atomic: replaces a stale link too
        except OSError as exc:
            self._close_pty()
            raise FakeArduinoError(f"cannot create link {self.link_path}: {exc}") from exc
        self.fw.decoder = p.FrameDecoder()
        self.links_opened += 1

    def _close_pty(self) -> None:
        try:
            if os.path.islink(self.link_path) and os.readlink(self.link_path) == getattr(self, "_slave_name", None):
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
        fw.accel_cm_s2 = tuple(int(round((mv - p.ACC_MV_AT_0) * p.ACC_UM_S2_PER_MV / 10000)) for mv in plant.accel_mv())
        fw.check_watchdog(self._now_ms())
        if self.trace is not None:
            self.trace.append(
                (
                    now_ms / 1000.0,
                    sum(plant.arrays[0].gap_mm) / 2,
                    sum(plant.arrays[1].gap_mm) / 2,
                    fw.feet[0].out[0],
                    fw.feet[0].out[1],
                )
            )
        if now_ms % p.TELEMETRY_PERIOD_MS == 0:
            self._write(fw.telemetry(self._now_ms()))


def main(argv: list[str] | None = None) -> int:
    """``ara-fake-arduino --link PATH [--simavr FIRMWARE.elf] [--seed S]``: serve until stopped.

    Fault hooks for integration runs (``ara-demo --fault``), by signal so that a supervised
    process needs no extra channel: SIGUSR1 drops the link for ``--drop-duration`` s, SIGUSR2
    toggles refusing the magnet commands of ``--refuse-foot``.
    """
    ap = argparse.ArgumentParser(
        prog="ara-fake-arduino",
        description=(
            "Serve a fake ARA Arduino (Python firmware model) or the real firmware in simavr on a "
            "pty, symlinked at --link."
        ),
    )
    ap.add_argument("--link", required=True, help="path of the symlink to create (replaced if stale)")
    ap.add_argument(
        "--simavr",
        metavar="FIRMWARE.elf",
        default=None,
        help="run this firmware ELF in the simavr harness instead of the Python fake",
    )
    ap.add_argument("--seed", type=int, default=0, help="sensor-noise seed")
    ap.add_argument(
        "--off-surface",
        type=int,
        action="append",
        default=[],
        metavar="FOOT",
        help="start with this foot (0 front, 1 rear) off the steel",
    )
    ap.add_argument(
        "--drop-duration",
        type=float,
        default=2.0,
        metavar="S",
        help="[s] SIGUSR1 drops the serial link (the pty vanishes) for this long",
    )
    ap.add_argument(
        "--refuse-foot",
        type=int,
        default=1,
        choices=(0, 1),
        metavar="FOOT",
        help="SIGUSR2 toggles refusing every magnet command of this foot (default 1, rear)",
    )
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
        print(f"ara-fake-arduino: {exc}", file=sys.stderr)
        return 1
    for foot in args.off_surface:
        dev.set_surface(foot, False)
    print(f"ara-fake-arduino: serving on {args.link}", flush=True)
    refusing = False
    try:
        while not stop.wait(0.05):
            while pending:
                sig = pending.pop(0)
                if sig == signal.SIGUSR1 and hasattr(dev, "drop_link"):
                    dev.drop_link(args.drop_duration)
                    print(f"ara-fake-arduino: link dropped for {args.drop_duration:.1f} s (SIGUSR1)", flush=True)
                elif sig == signal.SIGUSR2 and hasattr(dev, "set_refuse"):
                    refusing = not refusing
                    dev.set_refuse(args.refuse_foot, refusing)
                    print(
                        f"ara-fake-arduino: foot {args.refuse_foot} magnet commands "
                        f"{'refused' if refusing else 'accepted'} (SIGUSR2)",
                        flush=True,
                    )
                else:
                    print(f"ara-fake-arduino: signal {sig} has no fault hook on this device", flush=True)
    finally:
        dev.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
