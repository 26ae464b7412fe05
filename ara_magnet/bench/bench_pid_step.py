"""PID step response of the magnetic-array distance control: the real firmware in simavr (true
plant gap traced at 1 kHz by the harness), for the lab's gains and variations, and the Python fake.

Steps on the front array: touched 0 -> untouched 1.0 mm (lift-off), 1.0 -> 2.0 mm (custom
setpoint), 2.0 -> touched 0. t = 0 at the firmware's first motor output after the command.
Prints one table; ratios are settling times against the lab's gains (kp=40, ki=10, kd=0) on
simavr, measured in the same run.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import serial

from ara_magnet import protocol as p
from ara_magnet.fake_arduino import FakeArduino
from ara_magnet.simavr_arduino import SimavrArduino, default_elf

STEPS = [
    (p.MODE_UNTOUCHED, p.SETPOINT_DEFAULT, 1.0, 2.0),
    (p.MODE_UNTOUCHED, 2000, 2.0, 2.0),
    (p.MODE_TOUCHED, p.SETPOINT_DEFAULT, 0.0, 1.5),
]


class Client:
    def __init__(self, port):
        self.ser = serial.Serial(port, p.BAUD, timeout=0.01)
        self.dec = p.FrameDecoder()
        self.seq = p.SeqCounter()

    def cmd(self, t, payload=b"", timeout=2.0):
        s = self.seq.next()
        self.ser.write(p.encode_frame(s, t, payload))
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for fr in self.dec.feed(self.ser.read(max(1, self.ser.in_waiting))):
                if fr.type == p.MSG_ACK and fr.payload[0] == s:
                    return p.decode_ack(fr.payload)
                if fr.type == p.MSG_HELLO_REPLY and t == p.MSG_HELLO:
                    return fr
        raise TimeoutError

    def idle(self, dur, device_now=None):
        """Heartbeat for ``dur`` seconds of device time (``device_now()``), or of wall time."""
        start = device_now() if device_now else None
        end = time.monotonic() + (dur if device_now is None else 60.0 + 20 * dur)
        while time.monotonic() < end and (device_now is None or device_now() < start + dur):
            self.ser.write(p.encode_frame(self.seq.next(), p.MSG_HEARTBEAT, b""))
            t1 = time.monotonic() + 0.1
            while time.monotonic() < t1:
                self.dec.feed(self.ser.read(max(1, self.ser.in_waiting)))


def metrics(t, g, pwm, t_cmd, t_next, target, start):
    """Rise 10-90 %, overshoot, settling (+-0.05 mm and +-2 %), steady-state error, min gap after lift."""
    after = (t >= t_cmd) & (t < t_next)
    t, g, pwm = t[after], g[after], pwm[after]
    moving = np.nonzero(pwm != 0)[0]
    t0 = t[moving[0]] if len(moving) else t[0]
    tt, gg = t - t0, g
    span = target - start

    def cross(frac):
        lvl = start + frac * span
        idx = np.nonzero((gg - lvl) * np.sign(span) >= 0)[0]
        return tt[idx[0]] if len(idx) else float("nan")

    rise = cross(0.9) - cross(0.1)
    over = (np.max((gg - target) * np.sign(span)) / abs(span) * 100.0) if span else 0.0

    def settle(band):
        out = np.nonzero(np.abs(gg - target) > band)[0]
        return 0.0 if not len(out) else (tt[out[-1] + 1] if out[-1] + 1 < len(tt) else float("nan"))

    ss = float(np.mean(gg[tt >= tt[-1] - 0.3]) - target)
    lift = np.nonzero(gg > 0.2)[0]
    gmin = float(np.min(gg[lift[0] :])) if (start == 0.0 and len(lift)) else float("nan")
    return dict(
        rise=rise,
        overshoot=max(over, 0.0),
        settle=settle(0.05),
        settle2=settle(0.02 * max(abs(span), 1e-9)),
        sse=ss,
        min_gap=gmin,
    )


def run_simavr(gains, tmp):
    trace = Path(tmp) / f"trace_{gains[0]}_{gains[1]}_{gains[2]}.txt"
    link = Path(tmp) / "link_sim"
    dev = SimavrArduino(link, seed=2, trace_path=trace).start()
    try:
        c = Client(str(link))
        c.cmd(p.MSG_HELLO, p.encode_hello())
        for pid, v in zip((p.PARAM_KP, p.PARAM_KI, p.PARAM_KD), gains):
            assert c.cmd(p.MSG_PARAM_SET, p.encode_param_set(pid, v)).ok
        c.idle(0.2)
        marks = []
        for mode, sp, _target, dur in STEPS:
            marks.append(_sim_now(trace))
            assert c.cmd(p.MSG_SET_MAGNET, p.encode_set_magnet(0, mode, sp)).ok
            c.idle(dur, lambda: _sim_now(trace))
        c.ser.close()
    finally:
        dev.stop()
    d = np.loadtxt(trace)
    return [(d[:, 0], d[:, 1], d[:, 5], m) for m in marks]


def _sim_now(trace):
    # The last traced simulated time: commands are issued after it.
    with open(trace, "rb") as fh:
        fh.seek(0, os.SEEK_END)
        fh.seek(max(0, fh.tell() - 400))
        lines = fh.read().decode(errors="replace").strip().splitlines()
    for line in reversed(lines[1:]):  # the first may be cut, the last may be half written
        try:
            return float(line.split()[0])
        except (ValueError, IndexError):
            continue
    return 0.0


def run_fake(tmp):
    tr: list = []
    link = Path(tmp) / "link_fake"
    dev = FakeArduino(link, seed=2, trace=tr).start()
    try:
        c = Client(str(link))
        c.cmd(p.MSG_HELLO, p.encode_hello())
        c.idle(0.2)
        marks = []
        for mode, sp, _target, dur in STEPS:
            marks.append(tr[-1][0])
            assert c.cmd(p.MSG_SET_MAGNET, p.encode_set_magnet(0, mode, sp)).ok
            c.idle(dur, lambda: tr[-1][0])
        c.ser.close()
    finally:
        dev.stop()
    d = np.array(tr, dtype=float)
    return [(d[:, 0], d[:, 1], d[:, 3], m) for m in marks]


def main() -> int:
    if not default_elf().exists():
        print("firmware not built: run `make -C firmware all` first", file=sys.stderr)
        return 1
    variants = [
        ("simavr", (40.0, 10.0, 0.0)),
        ("simavr", (20.0, 10.0, 0.0)),
        ("simavr", (80.0, 10.0, 0.0)),
        ("simavr", (40.0, 0.0, 0.0)),
        ("simavr", (40.0, 10.0, 1.0)),
        ("fake", (40.0, 10.0, 0.0)),
    ]
    names = ["0 -> 1.0 mm (lift-off)", "1.0 -> 2.0 mm", "2.0 -> 0 (touch)"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for kind, gains in variants:
            runs = run_simavr(gains, tmp) if kind == "simavr" else run_fake(tmp)
            starts = [0.0, 1.0, 2.0]
            ends = [r[3] for r in runs[1:]] + [float("inf")]
            for (t, g, pwm, mark), end, (_mode, _sp, target, _), name, start in zip(runs, ends, STEPS, names, starts):
                rows.append((kind, gains, name, metrics(t, g, pwm, mark, end, target, start)))
    base = {r[2]: r[3]["settle"] for r in rows if r[0] == "simavr" and r[1] == (40.0, 10.0, 0.0)}
    print("PID step response of the front array (true plant gap), kp/ki/kd in PWM per mm (mm*s, mm/s)")
    print(
        f"{'device':7} {'kp/ki/kd':>12} {'step':24} {'rise[s]':>8} {'over[%]':>8} {'settle5%':>9} "
        f"{'settle2%':>9} {'sse[um]':>8} {'min gap':>8} {'settle/lab':>10}"
    )
    for kind, gains, name, m in rows:
        ratio = m["settle"] / base[name] if base[name] else float("nan")
        mg = "" if np.isnan(m["min_gap"]) else f"{m['min_gap']:.3f}"
        print(
            f"{kind:7} {'/'.join(f'{x:g}' for x in gains):>12} {name:24} {m['rise']:8.3f} {m['overshoot']:8.1f} "
            f"{m['settle']:9.3f} {m['settle2']:9.3f} {m['sse'] * 1000:8.1f} {mg:>8} {ratio:10.2f}"
        )
    print("settle5% = within +-0.05 mm for good (the issue's acceptance band); settle2% = within 2 % of the step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
