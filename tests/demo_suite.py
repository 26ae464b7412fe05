"""A running ``ara-bringup --sim`` suite for the demo tests, and one ``ara-demo --attach`` run on it.

Bring-up is the slow part (~25 s), so a test module brings one suite up for all its tests; each
test then runs ``ara-demo --attach``, which resets the mission (abort -> IDLE, base back to the
start) and runs one mission. Two suites must never run at once (same node names, same domain):
each module's suite is stopped when the module ends.
"""

from __future__ import annotations

import contextlib
import json
import re
import subprocess
import sys
import time
from pathlib import Path

from ara_harness import repo_root, stop_process, wait_until

ROOT = repo_root()
BIN = Path(sys.executable).parent
sys.path.insert(0, str(ROOT / "ara_sim"))
from ara_sim.demo_report import validate_report  # noqa: E402
from ara_sim.demo_setup import shortened_world, write_params_dir  # noqa: E402
from ara_sim.world import load_world, resolve_world  # noqa: E402


@contextlib.contextmanager
def demo_suite(d: Path, world: str, start_x: float):
    """ara-bringup --sim on ``world`` with the start moved ``start_x`` ahead; yields (world path, fake
    Arduino pid, bring-up log). The arm driver runs its simulated time 3x faster (sim_speed)."""
    world_path = shortened_world(resolve_world(world), d, start_x)
    params = write_params_dir(d, world_path, load_world(world_path))
    (params / "arm_driver.yaml").write_text("arm_driver:\n  ros__parameters:\n    sim_speed: 3.0\n")
    log = d / "bringup.log"
    out = open(log, "w")
    proc = subprocess.Popen(
        [
            str(BIN / "ara-bringup"),
            "--sim",
            "--params",
            str(params),
            "--log-dir",
            str(d / "logs"),
            "--start-timeout",
            "60",
        ],
        stdout=out,
        stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        end = time.monotonic() + 150
        text = ""
        while time.monotonic() < end and proc.poll() is None:
            text = log.read_text()
            if re.search(r"all \d+ up", text):
                break
            time.sleep(0.5)
        assert re.search(r"all \d+ up", text), f"suite did not come up:\n{text[-3000:]}"
        pid = int(re.search(r"ara-fake-arduino\s+.*pid (\d+)", text).group(1))
        yield world_path, pid, log
    finally:
        stop_process(proc, grace=30, kill_wait=10)
        out.close()


def demo(suite, out: Path, *extra: str, timeout: float = 120) -> tuple[int, dict, str]:
    """One ``ara-demo --attach`` run on ``suite``: (exit code, report.json, printed text)."""
    world_path, pid, log = suite
    cmd = [
        str(BIN / "ara-demo"),
        "--attach",
        "--world",
        str(world_path),
        "--out",
        str(out),
        "--bringup-log",
        str(log),
        *extra,
    ]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    text = p.stdout + p.stderr
    return p.returncode, read_report(out, text), text


def read_report(out: Path, text: str) -> dict:
    """OUT/report.json, which every run must leave, validated."""
    assert (out / "report.json").is_file(), text[-3000:]
    doc = json.loads((out / "report.json").read_text())
    validate_report(doc)
    return doc


class DemoRun:
    """One ``ara-demo --attach`` run in the background (to act on it while it runs)."""

    def __init__(self, suite, out: Path, *extra: str) -> None:
        world_path, pid, log = suite
        out.mkdir(parents=True, exist_ok=True)
        self.out = out
        self.log_path = out / "demo.out"
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(
            [
                str(BIN / "ara-demo"),
                "--attach",
                "--world",
                str(world_path),
                "--out",
                str(out),
                "--bringup-log",
                str(log),
                *extra,
            ],
            stdout=self._log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            text=True,
        )

    def text(self) -> str:
        return self.log_path.read_text()

    def wait_for(self, line: str, timeout: float = 90) -> None:
        """Until the run printed ``line`` (fails early, with its output, if it ended first)."""

        def seen() -> bool:
            text = self.text()
            assert line in text or self.proc.poll() is None, f"ended before '{line}':\n{text[-3000:]}"
            return line in text

        try:
            wait_until(seen, timeout, interval=0.2)
        except TimeoutError as exc:
            raise AssertionError(f"no '{line}' within {timeout:.0f} s:\n{self.text()[-3000:]}") from exc

    def finish(self, timeout: float = 120) -> tuple[int, dict, str]:
        """Wait for the end: (exit code, report.json, printed text)."""
        try:
            self.proc.wait(timeout)
        finally:
            if self.proc.poll() is None:
                stop_process(self.proc, grace=30)
            self._log.close()
        text = self.text()
        return self.proc.returncode, read_report(self.out, text), text
