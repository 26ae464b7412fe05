"""The demo's processes (no rclpy): its log line, a child process with its output on a queue,
the output folder's lock, and what ``ara-bringup`` reports of the nodes it brought up."""

from __future__ import annotations

import fcntl
import os
import queue
import re
import signal
import subprocess
import threading
import time
from pathlib import Path

UP_RE = re.compile(r"\bup\s+(\S+)\s+.*pid (\d+)")
UP_NAME_RE = re.compile(r"\bup\s+\S+\s+(/\S*)\s+pid \d+")


def log(msg: str) -> None:
    print(f"[ara-demo {time.strftime('%H:%M:%S')}] {msg}", flush=True)


class Process:
    """A child process in its own session whose output lines go to a queue (and a log file)."""

    def __init__(self, name: str, cmd: list[str], log_path: Path, env: dict | None = None) -> None:
        self.name = name
        self.lines: queue.Queue[str] = queue.Queue()
        self._log = open(log_path, "w")
        self.proc = subprocess.Popen(
            cmd,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            text=True,
            bufsize=1,
            start_new_session=True,
            env=env,
        )
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self) -> None:
        for line in self.proc.stdout:
            self._log.write(line)
            self._log.flush()
            self.lines.put(line.rstrip("\n"))

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, timeout: float = 20.0) -> int | None:
        """SIGINT (a clean stop: bringup stops its nodes, the recorder closes its bag), then harder."""
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            if self.proc.poll() is not None:
                break
            try:
                os.killpg(self.proc.pid, sig) if sig == signal.SIGKILL else self.proc.send_signal(sig)
            except ProcessLookupError:
                break
            try:
                self.proc.wait(wait)
            except subprocess.TimeoutExpired:
                continue
        return self.proc.poll()


def lock_output(out: Path):
    """An flock on OUT/.ara-demo.lock (held while this run lives: two runs never write one OUT);
    None when another run holds it."""
    f = open(out / ".ara-demo.lock", "w")
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.close()
        return None
    return f


def read_up_lines(lines, pids: dict, names: list) -> None:
    """ara-bringup's "up" lines: each node's pid (by key) and graph name."""
    for line in lines:
        m = UP_RE.search(line)
        if m:
            pids[m.group(1)] = int(m.group(2))
        m = UP_NAME_RE.search(line)
        if m and m.group(1) not in names:
            names.append(m.group(1))
