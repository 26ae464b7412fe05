"""Recovery time of ArduinoLink when its fake Arduino is replaced on the same link.

Two in-process fakes on one link path, the second started the moment the first goes:

* ``hang-up``: the first closes its pty (kill -9, SIGTERM) and the second replaces the link;
* ``takeover``: the second replaces the link while the first still streams (a fast restart, an
  orphaned simulator); the first is stopped 3 s later.

Recovery = the second's start -> the first telemetry frame from it (its rear foot is off the
steel, which tells them apart). Baseline, same run: the link before the fix, emulated by turning
the identity check off (it then had only the hang-up and the silence limit). Also the cost of
one identity check (stat + realpath of the port), which the reader does every 0.1 s.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

from ara_magnet.fake_arduino import FakeArduino
from ara_magnet.link import ArduinoLink, LinkConfig

REPEATS = 5
OLD_STOP_AFTER_S = 3.0  # takeover: the old fake exits this long after the new one took the link


def recover_once(link_path: Path, scenario: str, identity_check_s: float) -> float:
    got_new = []

    def on_tel(t):
        if not t.feet[1].on_surface:
            got_new.append(time.monotonic())

    old = FakeArduino(link_path, seed=1).start()
    link = ArduinoLink(
        LinkConfig(str(link_path), backoff_min_s=0.05, backoff_max_s=0.2, identity_check_s=identity_check_s),
        on_telemetry=on_tel,
    ).start()
    new = FakeArduino(link_path, seed=2)
    new.set_surface(1, False)
    try:
        assert link.wait_connected(5.0), "no first connection"
        time.sleep(0.3)
        if scenario == "hang-up":
            old.stop()
        t0 = time.monotonic()
        new.start()
        stopped = False
        while not got_new and time.monotonic() - t0 < 10.0:
            if not stopped and time.monotonic() - t0 > OLD_STOP_AFTER_S:
                old.stop()
                stopped = True
            time.sleep(0.002)
        return (got_new[0] - t0) if got_new else float("inf")
    finally:
        link.stop()
        new.stop()
        old.stop()


def identity_cost_us(link_path: Path) -> float:
    dev = FakeArduino(link_path, seed=3).start()
    link = ArduinoLink(LinkConfig(str(link_path)))
    try:
        n = 20000
        t0 = time.perf_counter()
        for _ in range(n):
            link._identity()
        return (time.perf_counter() - t0) / n * 1e6
    finally:
        dev.stop()


def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        link_path = Path(d) / "arduino"
        rows = []
        for scenario in ("hang-up", "takeover"):
            fixed = [recover_once(link_path, scenario, 0.1) for _ in range(REPEATS)]
            base = [recover_once(link_path, scenario, float("inf")) for _ in range(REPEATS)]
            rows.append((scenario, statistics.median(fixed), max(fixed), statistics.median(base), max(base)))
        cost = identity_cost_us(link_path)
    print(
        f"load average {os.getloadavg()[0]:.1f}; {REPEATS} runs each; recovery = new fake started -> "
        f"its first telemetry frame [s]"
    )
    print("| scenario | identity check, median | max | baseline (no check), median | max | ratio baseline/fixed |")
    print("|---|---|---|---|---|---|")
    for sc, fm, fx, bm, bx in rows:
        print(f"| {sc} | {fm:.3f} | {fx:.3f} | {bm:.3f} | {bx:.3f} | {bm / fm:.1f} |")
    print(
        f"(takeover baseline: the old fake is stopped {OLD_STOP_AFTER_S:.0f} s after the new one took the link; "
        f"without that it never recovers)"
    )
    print(f"identity check (stat + realpath): {cost:.1f} us, every 0.1 s -> {cost / 1e3:.4f} % of one core")


if __name__ == "__main__":
    main()
