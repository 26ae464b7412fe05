"""A DYNAMIXEL Protocol 2.0 servo bus on a real pty: ``ara-fake-dynamixel``.

ara-fake-dynamixel --link PATH --ids 1,2,3,4,5,6 [--model pro_plus] [--control FIFO] [--speed K]
                   [--initial-ticks T1,T2,...]

``PATH`` becomes a symlink to the pty's slave end: the host opens it like ``/dev/ttyUSB0`` (pyserial,
``dynamixel_sdk.PortHandler``). The bus answers PING, READ, WRITE, SYNC_READ, SYNC_WRITE and REBOOT
with status packets (CRC-16, byte stuffing), each servo with its model's control table
(``config/dynamixel_<model>.yaml``). Servo dynamics: with torque on, the present position moves to
the goal at the profile velocity (at most the model's velocity limit), like ``SimulatedArm``;
present velocity and current follow from the motion. ``--speed`` runs the servos' time faster.

Faults, as lines written to the ``--control`` FIFO (or by signal):
  drop ID | restore ID           the servo stops / resumes answering
  error ID NAME                  sets a Hardware Error Status bit (overload, overheating, input_voltage,
                                 ...) and, like the real servo's shutdown, turns its torque off
  clear ID                       clears the error (what a reboot does)
  garble N                       flips bits in the next N response bytes (SIGUSR1: 64 bytes)
  close S                        closes the port for S seconds, then opens a new pty at PATH (SIGUSR2: 2 s)
  move ID TICKS                  forces the present (and goal) position: an encoder that slipped
"""

from __future__ import annotations

import argparse
import errno
import os
import pty
import select
import signal
import subprocess
import sys
import time
import tty
from dataclasses import dataclass, field
from pathlib import Path

from .configurations import MOBILE
from .dynamixel_protocol import (
    BROADCAST_ID,
    ERR_ACCESS,
    ERR_ALERT,
    ERR_DATA_LENGTH,
    ERR_DATA_RANGE,
    ERR_INSTRUCTION,
    HW_BITS,
    INST_PING,
    INST_READ,
    INST_REBOOT,
    INST_SYNC_READ,
    INST_SYNC_WRITE,
    INST_WRITE,
    PacketReader,
    ProtocolError,
    ServoModel,
    le_bytes,
    load_model,
    status_packet,
    to_signed,
)

TABLE_SIZE = 1024  # [bytes] covers the PRO+ addresses (up to ~600)


@dataclass
class FakeServo:
    """One servo: its control table and the state behind the present-value registers."""

    dxl_id: int
    model: ServoModel
    position: float = 0.0  # [tick] present position, continuous
    velocity: float = 0.0  # [tick/s]
    table: bytearray = field(default_factory=lambda: bytearray(TABLE_SIZE))
    present: bool = True  # False: dropped off the bus

    def __post_init__(self) -> None:
        m = self.model
        self.set("model_number", m.model_number)
        self.set("id", self.dxl_id)
        self.set("operating_mode", 3)  # position control
        self.set("velocity_limit", m.max_velocity)
        self.set("max_position_limit", m.position_range[1])
        self.set("min_position_limit", m.position_range[0])
        self.set("shutdown", 0x34)  # overload, electrical shock, overheating: the factory default
        self.set("goal_position", int(round(self.position)))
        self.set("present_input_voltage", 240)
        self.set("present_temperature", 35)
        self._publish()

    def get(self, name: str, signed: bool = True) -> int:
        a, n = self.model.addresses[name]
        v = int.from_bytes(self.table[a : a + n], "little")
        return to_signed(v, n) if signed else v

    def set(self, name: str, value: int) -> None:
        a, n = self.model.addresses[name]
        self.table[a : a + n] = le_bytes(int(value), n)

    def torque(self) -> bool:
        return self.get("torque_enable") == 1

    def step(self, dt: float) -> None:
        """Advance the motion by ``dt`` [s] of servo time."""
        if self.torque() and self.get("hardware_error_status", signed=False) == 0:
            m = self.model
            pv = self.get("profile_velocity", signed=False)
            vmax_units = min(pv, m.max_velocity) if pv > 0 else m.max_velocity
            vmax = vmax_units * m.velocity_unit * m.position_ticks_per_rad  # [tick/s]
            err = self.get("goal_position") - self.position
            d = max(-vmax * dt, min(vmax * dt, err))
            self.position += d
            inst = d / dt if dt > 0 else 0.0
        else:
            inst = 0.0
        # the reported velocity is smoothed over ~30 ms of servo time, like a servo's own estimate: the
        # bus steps at every packet, often between a goal's arrival and the next
        self.velocity += (inst - self.velocity) * min(1.0, dt / 0.03)
        self._publish()

    def _publish(self) -> None:
        m = self.model
        self.set("present_position", int(round(self.position)))
        vel_units = self.velocity / (m.velocity_unit * m.position_ticks_per_rad)
        self.set("present_velocity", int(round(vel_units)))
        # current: a holding share with torque on, plus a share proportional to the speed
        amps = (0.4 + 0.8 * abs(vel_units) / max(m.max_velocity, 1)) if self.torque() else 0.0
        self.set("present_current", int(round(amps / m.current_unit)))
        self.set("moving", 1 if abs(self.velocity) > 1e-6 else 0)

    def write(self, addr: int, data: bytes) -> int:
        """A WRITE / SYNC_WRITE into the table: 0 or the status error number."""
        if addr < 0 or addr + len(data) > TABLE_SIZE:
            return ERR_DATA_RANGE
        m = self.model
        ga, gn = m.addresses["goal_position"]
        ta = m.addr("torque_enable")
        eeprom_end = m.addr("shutdown") + 1
        if addr < eeprom_end and self.torque():
            return ERR_ACCESS  # EEPROM is locked while the torque is on
        new = bytearray(self.table)
        new[addr : addr + len(data)] = data
        if addr <= ga < addr + len(data):
            goal = to_signed(int.from_bytes(new[ga : ga + gn], "little"), gn)
            if not (self.get("min_position_limit") <= goal <= self.get("max_position_limit")):
                return ERR_DATA_RANGE
        if addr <= ta < addr + len(data) and new[ta] == 1 and self.get("hardware_error_status", signed=False):
            return ERR_ACCESS  # a servo in shutdown keeps its torque off until rebooted
        self.table[:] = new
        return 0

    def read(self, addr: int, length: int) -> bytes | None:
        if addr < 0 or length < 0 or addr + length > TABLE_SIZE:
            return None
        return bytes(self.table[addr : addr + length])

    def error_byte(self, err: int = 0) -> int:
        return err | (ERR_ALERT if self.get("hardware_error_status", signed=False) else 0)

    def reboot(self) -> None:
        self.set("hardware_error_status", 0)
        self.set("torque_enable", 0)
        self.set("goal_position", int(round(self.position)))


class FakeBus:
    """The servos behind one pty, and the packet handling (usable without the pty, for tests)."""

    def __init__(self, ids, model: ServoModel, initial_ticks=None, speed: float = 1.0):
        self.model = model
        self.speed = speed
        init = list(initial_ticks) if initial_ticks is not None else [0] * len(ids)
        self.servos = {i: FakeServo(i, model, float(t)) for i, t in zip(ids, init)}
        for s in self.servos.values():
            s.set("goal_position", int(round(s.position)))
            s._publish()
        self.reader = PacketReader()
        self.garble_left = 0
        self.packets = 0
        self._t = time.monotonic()

    def advance(self) -> None:
        now = time.monotonic()
        dt = min(now - self._t, 0.2) * self.speed
        self._t = now
        if dt > 0:
            for s in self.servos.values():
                s.step(dt)

    def handle(self, data: bytes) -> bytes:
        """Bytes from the host -> the bytes the bus answers (status packets, possibly garbled)."""
        self.advance()
        out = bytearray()
        for p in self.reader.feed(data):
            self.packets += 1
            out += self._dispatch(p)
        if self.garble_left > 0 and out:
            n = min(self.garble_left, len(out))
            for k in range(n):
                out[k] ^= 0x5A
            self.garble_left -= n
        return bytes(out)

    def _alive(self, dxl_id):
        s = self.servos.get(dxl_id)
        return s if (s is not None and s.present) else None

    def _dispatch(self, p) -> bytes:
        if p.inst == INST_SYNC_WRITE and p.dxl_id == BROADCAST_ID:
            if len(p.params) < 4:
                return b""
            addr = p.params[0] | (p.params[1] << 8)
            n = p.params[2] | (p.params[3] << 8)
            blob = p.params[4:]
            for k in range(0, len(blob) - n + 1, n + 1):
                s = self._alive(blob[k])
                if s is not None:
                    s.write(addr, blob[k + 1 : k + 1 + n])
            return b""  # no status for a broadcast
        if p.inst == INST_SYNC_READ and p.dxl_id == BROADCAST_ID:
            if len(p.params) < 4:
                return b""
            addr = p.params[0] | (p.params[1] << 8)
            n = p.params[2] | (p.params[3] << 8)
            out = bytearray()
            for dxl_id in p.params[4:]:  # each servo answers in the order of the request
                s = self._alive(dxl_id)
                if s is None:
                    continue
                data = s.read(addr, n)
                out += status_packet(dxl_id, s.error_byte(ERR_DATA_RANGE if data is None else 0), data or b"")
            return bytes(out)
        s = self._alive(p.dxl_id)
        if s is None:
            return b""
        if p.inst == INST_PING:
            mn = s.get("model_number", signed=False)
            return status_packet(s.dxl_id, s.error_byte(), bytes([mn & 0xFF, mn >> 8, 1]))
        if p.inst == INST_READ:
            if len(p.params) != 4:
                return status_packet(s.dxl_id, s.error_byte(ERR_DATA_LENGTH))
            addr = p.params[0] | (p.params[1] << 8)
            n = p.params[2] | (p.params[3] << 8)
            data = s.read(addr, n)
            if data is None:
                return status_packet(s.dxl_id, s.error_byte(ERR_DATA_RANGE))
            return status_packet(s.dxl_id, s.error_byte(), data)
        if p.inst == INST_WRITE:
            if len(p.params) < 3:
                return status_packet(s.dxl_id, s.error_byte(ERR_DATA_LENGTH))
            addr = p.params[0] | (p.params[1] << 8)
            return status_packet(s.dxl_id, s.error_byte(s.write(addr, p.params[2:])))
        if p.inst == INST_REBOOT:
            s.reboot()
            return status_packet(s.dxl_id, 0)
        return status_packet(s.dxl_id, s.error_byte(ERR_INSTRUCTION))

    # ---- faults ---------------------------------------------------------------------------------------------
    def control(self, line: str) -> str:
        """Apply one control command (see the module docstring); returns what was done, or raises ValueError."""
        parts = line.split()
        if not parts:
            return ""
        cmd, args = parts[0], parts[1:]

        def servo():
            try:
                return self.servos[int(args[0])]
            except (IndexError, ValueError, KeyError):
                raise ValueError(f"{cmd}: no servo {args[:1]} on this bus (ids {sorted(self.servos)})") from None

        if cmd == "drop":
            servo().present = False
        elif cmd == "restore":
            servo().present = True
        elif cmd == "error":
            s = servo()
            if len(args) < 2 or args[1] not in HW_BITS:
                raise ValueError(f"error ID NAME: NAME one of {sorted(HW_BITS)}")
            s.set("hardware_error_status", s.get("hardware_error_status", signed=False) | HW_BITS[args[1]])
            s.set("torque_enable", 0)  # shutdown
        elif cmd == "clear":
            servo().reboot()
        elif cmd == "garble":
            self.garble_left += int(args[0]) if args else 64
        elif cmd == "move":  # the encoder reads elsewhere (pushed, slipped): present and goal both jump there
            s = servo()
            s.position = float(int(args[1]))
            s.set("goal_position", int(args[1]))
            s._publish()
        elif cmd == "close":
            float(args[0]) if args else 2.0
        else:
            raise ValueError(f"unknown command {cmd!r}")
        return line.strip()


class PtyLink:
    """The pty whose slave is linked at ``path``; ``reopen`` makes a new one (the port came back)."""

    def __init__(self, path: str):
        self.path = path
        self.master = -1
        self.slave = -1
        self.open()

    def open(self) -> None:
        self.master, self.slave = pty.openpty()
        tty.setraw(self.master)
        tty.setraw(self.slave)
        name = os.ttyname(self.slave)
        tmp = f"{self.path}.tmp{os.getpid()}"
        if os.path.lexists(tmp):
            os.unlink(tmp)
        os.symlink(name, tmp)
        os.replace(tmp, self.path)  # atomic: a reader never sees the link missing while it is open

    def close(self) -> None:
        for fd in (self.master, self.slave):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self.master = self.slave = -1
        if os.path.lexists(self.path):
            os.unlink(self.path)


class FakeDynamixelProcess:
    """``ara-fake-dynamixel`` as a child process (tests, ``ara-bringup --fake-dynamixel``).

    ``link`` is the port to open; ``send(line)`` writes a fault command to its control FIFO.
    """

    def __init__(
        self,
        link,
        control=None,
        ids=(1, 2, 3, 4, 5, 6),
        model: str = "pro_plus",
        speed: float = 1.0,
        initial_ticks=None,
        log_path=None,
        timeout: float = 20.0,
    ):
        self.link = str(link)
        self.control = str(control) if control else self.link + ".control"
        self.log_path = Path(log_path) if log_path else Path(self.link + ".log")
        self._log = open(self.log_path, "w")  # noqa: SIM115 - closed in stop()
        cmd = [
            sys.executable,
            "-m",
            "ara_inchworm.fake_dynamixel",
            "--link",
            self.link,
            "--ids",
            ",".join(str(int(i)) for i in ids),
            "--model",
            model,
            "--control",
            self.control,
            "--speed",
            str(speed),
        ]
        if initial_ticks is not None:
            cmd.append("--initial-ticks=" + ",".join(str(int(t)) for t in initial_ticks))
        self.proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + timeout
        while not (os.path.exists(self.link) and os.path.exists(self.control)):
            if self.proc.poll() is not None:
                self._log.close()
                raise RuntimeError(f"ara-fake-dynamixel exited ({self.proc.returncode}): {self.log_path.read_text()}")
            if time.monotonic() > deadline:
                self.stop()
                raise RuntimeError(f"ara-fake-dynamixel made no pty at {self.link} within {timeout:.0f} s")
            time.sleep(0.02)

    def send(self, line: str) -> None:
        """One fault command (see the module docstring)."""
        with open(self.control, "w") as f:
            f.write(line.strip() + "\n")

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, grace: float = 5.0) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(grace)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(grace)
        if not self._log.closed:
            self._log.close()


def run(args) -> int:
    try:
        model = load_model(args.model)
    except ProtocolError as exc:
        print(f"ara-fake-dynamixel: {exc}", file=sys.stderr)
        return 2
    try:
        ids = [int(v) for v in args.ids.split(",") if v.strip()]
        ticks = [int(v) for v in args.initial_ticks.split(",")] if args.initial_ticks else None
    except ValueError:
        print(
            f"ara-fake-dynamixel: --ids / --initial-ticks must be comma-separated integers, got {args.ids!r} "
            f"/ {args.initial_ticks!r}",
            file=sys.stderr,
        )
        return 2
    if not ids or len(set(ids)) != len(ids) or any(not 0 <= i < BROADCAST_ID for i in ids):
        print(f"ara-fake-dynamixel: --ids must be distinct ids in 0..253, got {args.ids!r}", file=sys.stderr)
        return 2
    if ticks is not None and len(ticks) != len(ids):
        print("ara-fake-dynamixel: --initial-ticks needs one value per id", file=sys.stderr)
        return 2
    if not 0.1 <= args.speed <= 50:
        print("ara-fake-dynamixel: --speed must be in [0.1, 50]", file=sys.stderr)
        return 2
    if ticks is None and len(ids) == len(MOBILE):  # the arm's rest pose, as SimulatedArm starts
        ticks = [round(v * model.position_ticks_per_rad) for v in MOBILE]
    bus = FakeBus(ids, model, ticks, args.speed)
    link = PtyLink(args.link)
    ctl = None
    if args.control:
        if not os.path.exists(args.control):
            os.mkfifo(args.control)
        ctl = os.open(args.control, os.O_RDONLY | os.O_NONBLOCK)
    flags = {"stop": False, "garble": 0, "close": 0.0}

    def on_signal(sig, _frame):
        if sig == signal.SIGUSR1:
            flags["garble"] += 64
        elif sig == signal.SIGUSR2:
            flags["close"] = 2.0
        else:
            flags["stop"] = True

    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGUSR1, signal.SIGUSR2):
        signal.signal(sig, on_signal)
    print(
        f"ara-fake-dynamixel: {len(ids)} x {model.name} (ids {ids}) on {args.link} -> {os.ttyname(link.slave)}",
        flush=True,
    )
    ctl_buf = b""
    closed_until = 0.0
    try:
        while not flags["stop"]:
            if flags["garble"]:
                bus.garble_left += flags["garble"]
                flags["garble"] = 0
            if flags["close"] and link.master >= 0:
                closed_until = time.monotonic() + flags["close"]
                flags["close"] = 0.0
                link.close()
                print(f"ara-fake-dynamixel: port closed for {closed_until - time.monotonic():.1f} s", flush=True)
            if link.master < 0 and time.monotonic() >= closed_until:
                link.open()
                print(f"ara-fake-dynamixel: port open again -> {os.ttyname(link.slave)}", flush=True)
            fds = [fd for fd in (link.master, ctl) if fd is not None and fd >= 0]
            try:
                ready, _, _ = select.select(fds, [], [], 0.01)
            except InterruptedError:
                continue
            bus.advance()
            if link.master >= 0 and link.master in ready:
                try:
                    data = os.read(link.master, 4096)
                except OSError as exc:
                    if exc.errno in (errno.EIO, errno.EAGAIN):
                        data = b""
                    else:
                        raise
                if data:
                    reply = bus.handle(data)
                    if reply:
                        os.write(link.master, reply)
            if ctl is not None and ctl in ready:
                chunk = os.read(ctl, 4096)
                if not chunk:  # every writer closed: reopen so the next writer is heard
                    os.close(ctl)
                    ctl = os.open(args.control, os.O_RDONLY | os.O_NONBLOCK)
                ctl_buf += chunk
                while b"\n" in ctl_buf:
                    line, ctl_buf = ctl_buf.split(b"\n", 1)
                    text = line.decode(errors="replace").strip()
                    try:
                        if text.startswith("close"):
                            parts = text.split()
                            flags["close"] = float(parts[1]) if len(parts) > 1 else 2.0
                            done = text
                        else:
                            done = bus.control(text)
                    except ValueError as exc:
                        print(f"ara-fake-dynamixel: control {text!r} refused: {exc}", flush=True)
                        continue
                    if done:
                        print(f"ara-fake-dynamixel: control: {done}", flush=True)
    finally:
        link.close()
        if ctl is not None:
            os.close(ctl)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="ara-fake-dynamixel", description="DYNAMIXEL Protocol 2.0 servo bus on a pty")
    ap.add_argument("--link", required=True, help="path of the symlink to the pty (the port the host opens)")
    ap.add_argument("--ids", default="1,2,3,4,5,6", help="servo ids, comma-separated")
    ap.add_argument("--model", default="pro_plus", help="control table: config/dynamixel_<model>.yaml")
    ap.add_argument("--control", help="FIFO for fault commands (created when missing)")
    ap.add_argument("--speed", type=float, default=1.0, help="servo time per wall-clock time")
    ap.add_argument(
        "--initial-ticks",
        help="present positions [tick], one per id (default for 6 ids: the "
        "mobile configuration at direction +1, zero offset 0)",
    )
    args = ap.parse_args(argv)
    return run(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
