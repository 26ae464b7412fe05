"""Stopping child processes: SIGINT (a node's clean shutdown), then SIGTERM, then SIGKILL.

Used by the bringup supervisor, the mission demo and the test harness, so that every stop escalates
the same way and every child group is reaped.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from typing import Iterable, Sequence

#: (signal, seconds to wait after it) of a stop: a clean shutdown first, then harder.
DEFAULT_ESCALATION: tuple[tuple[int, float], ...] = (
    (signal.SIGINT, 5.0),
    (signal.SIGTERM, 2.0),
    (signal.SIGKILL, 2.0),
)


def send_signal(proc: subprocess.Popen, sig: int, *, group: bool = True) -> None:
    """Send ``sig`` to ``proc`` (its whole process group when ``group``, for children started with
    ``start_new_session=True``; a process that leads no group gets the signal alone); a process
    that is already gone is ignored."""
    try:
        if group and proc.poll() is None and os.getpgid(proc.pid) != proc.pid:
            group = False  # not a group leader: killpg would reach nobody (or the wrong group)
        if group:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
    except (ProcessLookupError, PermissionError):
        pass


def escalation(grace: float, term_wait: float = 2.0, kill_wait: float = 2.0) -> tuple[tuple[int, float], ...]:
    """The SIGINT -> SIGTERM -> SIGKILL steps with these waits [s]."""
    return ((signal.SIGINT, grace), (signal.SIGTERM, term_wait), (signal.SIGKILL, kill_wait))


def stop_processes(
    procs: Iterable[subprocess.Popen],
    steps: Sequence[tuple[int, float]] = DEFAULT_ESCALATION,
    *,
    group: bool = True,
    poll_s: float = 0.05,
) -> list[int | None]:
    """Stop every process in ``procs`` together: each step's signal to all still running, then wait
    up to its time for them to exit. Finally the groups get SIGKILL (helpers a child left behind).

    Returns the exit codes in the order given (None for one that outlived the last step).
    """
    procs = list(procs)
    alive = [p for p in procs if p.poll() is None]
    for sig, wait in steps:
        if not alive:
            break
        for p in alive:
            send_signal(p, sig, group=group)
        deadline = time.monotonic() + wait
        while alive and time.monotonic() < deadline:
            alive = [p for p in alive if p.poll() is None]
            if alive:
                time.sleep(poll_s)
        alive = [p for p in alive if p.poll() is None]
    if group:
        for p in procs:
            send_signal(p, signal.SIGKILL, group=True)
    for p in procs:
        if p.poll() is None:
            try:
                p.wait(0.5)
            except subprocess.TimeoutExpired:
                pass
    return [p.returncode for p in procs]


def stop_process(
    proc: subprocess.Popen, steps: Sequence[tuple[int, float]] = DEFAULT_ESCALATION, *, group: bool = True
) -> int | None:
    """:func:`stop_processes` for one process; returns its exit code."""
    return stop_processes([proc], steps, group=group)[0]


__all__ = ["DEFAULT_ESCALATION", "escalation", "send_signal", "stop_process", "stop_processes"]
