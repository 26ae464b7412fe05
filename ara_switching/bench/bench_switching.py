"""Benchmark: the switching state machine's cost per event, against a bare dispatch baseline.

A robot's event stream: magnet_state 125 /s (both feet, the bridge's telemetry rate), odom 50 /s,
surface assessments 5 /s, ticks 20 /s, with the mission cycling MOBILE -> ASSESS -> INCHWORM ->
MOBILE. The baseline is the least any controller must do per event in Python: dispatch on the
event type and store a field. Printed: microseconds per event, the ratio to the baseline, and the
share of one core the controller needs at the robot's event rate.
"""

from __future__ import annotations

import time

from ara_switching.switching_control import (
    Assessment,
    Foot,
    JumpFinished,
    MagnetMode,
    MagnetUpdate,
    OdomUpdate,
    SendJump,
    Start,
    SurfaceMode,
    SwitchingConfig,
    SwitchingMachine,
    Tick,
)

SECONDS = 60.0  # simulated robot time per run


def stream():
    """(kind, t, arg) for SECONDS of robot time, in time order."""
    ev = []
    for i in range(int(SECONDS * 125)):
        ev.append(("mag", i / 125.0, i % 2))
    for i in range(int(SECONDS * 50)):
        ev.append(("odom", i / 50.0, None))
    for i in range(int(SECONDS * 20)):
        ev.append(("tick", i / 20.0, None))
    for i in range(int(SECONDS * 5)):
        t = i / 5.0
        mode = SurfaceMode.INCHWORM if int(t) % 10 in (4, 5) else SurfaceMode.MOBILE
        ev.append(("assess", t, mode))
    ev.sort(key=lambda e: e[1])
    return ev


def run_machine(events) -> tuple[float, int]:
    m = SwitchingMachine(SwitchingConfig(debounce=3))
    t0 = 1000.0
    for f in Foot:
        m.handle(MagnetUpdate(t0, f, MagnetMode.UNTOUCHED, True))
    m.handle(OdomUpdate(t0))
    m.handle(Assessment(t0, t0 - 0.01, SurfaceMode.MOBILE))
    m.handle(Start(t0))
    jumps = 0
    start = time.perf_counter()
    for kind, t, arg in events:
        now = t0 + t
        if kind == "mag":
            out = m.handle(MagnetUpdate(now, arg, MagnetMode.UNTOUCHED, True))
        elif kind == "odom":
            out = m.handle(OdomUpdate(now))
        elif kind == "tick":
            out = m.handle(Tick(now))
        else:
            out = m.handle(Assessment(now, now - 0.05, arg, arg == SurfaceMode.INCHWORM, None))
        pending = list(out.commands)
        while pending:  # the fake arm finishes every jump step at once
            c = pending.pop()
            if isinstance(c, SendJump):
                jumps += 1
                pending += m.handle(JumpFinished(now, c.token, True)).commands
    return time.perf_counter() - start, jumps


def run_baseline(events) -> float:
    last = {}
    start = time.perf_counter()
    for kind, t, arg in events:
        if kind == "mag":
            e = MagnetUpdate(t, arg, MagnetMode.UNTOUCHED, True)
        elif kind == "odom":
            e = OdomUpdate(t)
        elif kind == "tick":
            e = Tick(t)
        else:
            e = Assessment(t, t, arg)
        last[type(e)] = e.now
    return time.perf_counter() - start


def main() -> None:
    events = stream()
    n = len(events)
    best_m, best_b, jumps = 1e9, 1e9, 0
    for _ in range(5):
        tm, jumps = run_machine(events)
        best_m = min(best_m, tm)
        best_b = min(best_b, run_baseline(events))
    rate = n / SECONDS
    print(
        f"switching state machine, {n} events = {SECONDS:.0f} s of robot time ({rate:.0f} events/s), "
        f"{jumps} jump steps, best of 5"
    )
    print(f"{'':28s} {'us/event':>10s} {'ratio':>8s} {'core share at robot rate':>26s}")
    for name, t in (("baseline (dispatch+store)", best_b), ("SwitchingMachine.handle", best_m)):
        us = t / n * 1e6
        print(f"{name:28s} {us:10.2f} {t / best_b:8.2f} {rate * us * 1e-6 * 100:25.3f}%")
    print(f"decision margin: one event costs {best_m / n * 1e6:.1f} us against the 500000 us staleness timeout")


if __name__ == "__main__":
    main()
