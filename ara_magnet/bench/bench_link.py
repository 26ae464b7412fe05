"""Link figures over the pty for the Python fake (the baseline) and the real firmware in simavr:
command -> ACK round trip, command -> confirmed magnet mode (through ArduinoLink + MagnetBridge,
motion included), and the telemetry rate and inter-arrival jitter. Ratios simavr / fake, same run.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from ara_magnet import protocol as p
from ara_magnet.bridge import Geometry, MagnetBridge
from ara_magnet.fake_arduino import FakeArduino
from ara_magnet.link import ArduinoLink, LinkConfig
from ara_magnet.simavr_arduino import SimavrArduino, default_elf

N_ACK = 200


def pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def measure(dev_factory, link_path):
    dev = dev_factory().start()
    arrivals: list[float] = []
    fw_ms: list[int] = []
    bridge: MagnetBridge | None = None

    def on_tel(t):
        arrivals.append(time.monotonic())
        fw_ms.append(t.t_ms)
        if bridge is not None:
            bridge.on_telemetry(t)

    link = ArduinoLink(LinkConfig(str(link_path)), on_telemetry=on_tel)
    bridge = MagnetBridge(link, Geometry())
    try:
        t0 = time.monotonic()
        link.start()
        assert link.wait_connected(10.0)
        connect = time.monotonic() - t0
        time.sleep(0.3)
        rtt = []
        for _ in range(N_ACK):
            t1 = time.perf_counter()
            link.command(p.MSG_SET_WHEELS, p.encode_set_wheels((0, 0, 0, 0)))
            rtt.append((time.perf_counter() - t1) * 1000.0)
        confirmed = {p.MODE_UNTOUCHED: [], p.MODE_TOUCHED: []}
        for _ in range(3):
            for mode in (p.MODE_UNTOUCHED, p.MODE_TOUCHED):
                t1 = time.perf_counter()
                r = bridge.set_magnet(p.FOOT_FRONT, mode, timeout_s=30.0)
                assert r.success, r.message
                confirmed[mode].append(time.perf_counter() - t1)
        arrivals.clear()
        fw_ms.clear()
        gaps0 = link.stats.telemetry_seq_gaps
        time.sleep(3.0)
        dts = [(b - a) * 1000.0 for a, b in zip(arrivals, arrivals[1:])]
        rate = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
        return dict(
            connect_ms=connect * 1000.0,
            rtt_med=statistics.median(rtt),
            rtt_p95=pct(rtt, 0.95),
            rtt_max=max(rtt),
            untouch_s=statistics.median(confirmed[p.MODE_UNTOUCHED]),
            touch_s=statistics.median(confirmed[p.MODE_TOUCHED]),
            rate=rate,
            jitter_p95=pct(dts, 0.95),
            seq_gaps=link.stats.telemetry_seq_gaps - gaps0,
            clock=(fw_ms[-1] - fw_ms[0]) / 1000.0 / (arrivals[-1] - arrivals[0]),
        )
    finally:
        link.stop()
        dev.stop()


def cli_start(tmp: str, extra: tuple[str, ...]) -> float:
    """Seconds from spawning ``ara-fake-arduino`` to its link answering a HELLO."""
    import signal
    import subprocess

    import serial

    link = Path(tmp) / "cli_link"
    exe = Path(sys.executable).parent / "ara-fake-arduino"
    t0 = time.monotonic()
    proc = subprocess.Popen(
        [str(exe), "--link", str(link), *extra], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        while not link.exists():
            time.sleep(0.002)
        with serial.Serial(str(link), p.BAUD, timeout=0.01) as ser:
            ser.write(p.encode_frame(1, p.MSG_HELLO, p.encode_hello()))
            dec = p.FrameDecoder()
            while not any(f.type == p.MSG_HELLO_REPLY for f in dec.feed(ser.read(256))):
                pass
        return time.monotonic() - t0
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=10)


def main() -> int:
    print(f"load average at start: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as tmp:
        lp = Path(tmp) / "link"
        rows = [("fake", measure(lambda: FakeArduino(lp, seed=1), lp))]
        if default_elf().exists():
            rows.append(("simavr", measure(lambda: SimavrArduino(lp, seed=1), lp)))
        else:
            print("firmware not built: simavr row left out (make -C firmware all)", file=sys.stderr)
        rows[0][1]["cli_ms"] = 1000.0 * cli_start(tmp, ())
        if len(rows) > 1:
            rows[1][1]["cli_ms"] = 1000.0 * cli_start(tmp, ("--simavr", str(default_elf())))
    base = rows[0][1]
    cols = [
        ("cli_ms", "CLI start -> HELLO [ms]", ".0f"),
        ("connect_ms", "connect [ms]", ".1f"),
        ("rtt_med", "ack rtt med [ms]", ".2f"),
        ("rtt_p95", "ack rtt p95 [ms]", ".2f"),
        ("rtt_max", "ack rtt max [ms]", ".2f"),
        ("untouch_s", "confirmed untouched [s]", ".3f"),
        ("touch_s", "confirmed touched [s]", ".3f"),
        ("rate", "telemetry [Hz]", ".1f"),
        ("jitter_p95", "telemetry dt p95 [ms]", ".1f"),
        ("seq_gaps", "lost frames (3 s)", "d"),
        ("clock", "device s per wall s", ".3f"),
    ]
    print(f"{'metric':26}" + "".join(f"{k:>12}" for k, _ in rows) + f"{'ratio':>10}")
    for key, name, fmt in cols:
        vals = [r[key] for _, r in rows]
        ratio = (vals[-1] / base[key]) if len(vals) > 1 and base[key] else float("nan")
        print(f"{name:26}" + "".join(f"{v:>12{fmt}}" for v in vals) + f"{ratio:>10.2f}")
    print(
        f"ack rtt over {N_ACK} SET_WHEELS commands; confirmed = ACK + telemetry reporting the mode reached "
        "(median of 3, motion of 1 mm included); ratio = simavr / fake"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
