"""Process supervision for ``ara-bringup``: start, wait until up, watch, respawn, stop (no rclpy).

Every node runs in its own process group with its output in a log file. "Up" is decided by a
caller-supplied graph query (the node is in the ROS graph), never by a sleep. When a process
exits the supervisor either restarts it (``respawn``) or stops everything and says which one
died, with the last lines of its log.
"""

from __future__ import annotations

import os
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ara_common.process import escalation, stop_processes

from ara_bringup.plan import Launch


class SupervisorError(RuntimeError):
    """A node could not be started or never came up."""


@dataclass
class Running:
    launch: Launch
    proc: subprocess.Popen
    log_path: Path
    started: float
    restarts: int = 0

    def tail(self, lines: int = 15) -> str:
        try:
            text = self.log_path.read_text(errors="replace")
        except OSError as exc:
            return f"(log unreadable: {exc})"
        return "\n".join(text.splitlines()[-lines:])


class Supervisor:
    """Start a plan's launches in order and keep them running."""

    def __init__(
        self,
        launches: list[Launch],
        log_dir: Path,
        is_up: Callable[[str, str], bool],
        *,
        out: Callable[[str], None] = print,
        respawn: bool = False,
        start_timeout: float = 30.0,
        max_restarts: int = 5,
        env: dict | None = None,
    ) -> None:
        self.launches = launches
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.is_up = is_up
        self.out = out
        self.respawn = respawn
        self.start_timeout = start_timeout
        self.max_restarts = max_restarts
        # Unbuffered child output: the "last log lines" of a node that dies must be its last words.
        self.env = dict(os.environ if env is None else env, PYTHONUNBUFFERED="1", RCUTILS_LOGGING_BUFFERED_STREAM="0")
        self.running: list[Running] = []
        self.failed: Running | None = None

    # -- start ---------------------------------------------------------------------------------
    def _spawn(self, launch: Launch, restarts: int = 0) -> Running:
        log_path = self.log_dir / f"{launch.spec.name}.log"
        log = open(log_path, "ab")
        try:
            proc = subprocess.Popen(
                launch.command,
                stdout=log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                env=self.env,
                start_new_session=True,
            )
        except OSError as exc:
            raise SupervisorError(f"cannot start {launch.spec.key}: {exc}") from exc
        finally:
            log.close()
        return Running(launch, proc, log_path, time.monotonic(), restarts)

    def _up(self, r: Running) -> bool:
        if r.launch.spec.ros:
            return self.is_up(r.launch.spec.name, r.launch.namespace)
        return r.launch.ready_file is not None and r.launch.ready_file.exists()

    def _wait_up(self, r: Running, should_stop: Callable[[], bool]) -> None:
        deadline = time.monotonic() + self.start_timeout
        while True:
            if r.proc.poll() is not None:
                raise SupervisorError(
                    f"{r.launch.spec.key} exited with {r.proc.returncode} during start-up\n"
                    f"--- last lines of {r.log_path} ---\n{r.tail()}"
                )
            if self._up(r):
                return
            if should_stop():
                raise SupervisorError("stopped during start-up")
            if time.monotonic() > deadline:
                raise SupervisorError(
                    f"{r.launch.spec.key} not up within {self.start_timeout:.0f} s\n"
                    f"--- last lines of {r.log_path} ---\n{r.tail()}"
                )
            time.sleep(0.05)

    def _wait_name_free(self, launch: Launch, should_stop: Callable[[], bool]) -> None:
        """A node of this name already in the graph: another suite on this domain (two nodes of one
        name would mix two graphs), or one that has just stopped and is still leaving the graph.
        Wait up to ``start_timeout`` for it to leave; then stop and raise."""
        if not self.is_up(launch.spec.name, launch.namespace):
            return
        self.out(
            f"[ara-bringup] wait     {launch.full_name} is already in the ROS graph: waiting up to "
            f"{self.start_timeout:.0f} s for it to leave"
        )
        deadline = time.monotonic() + self.start_timeout
        while self.is_up(launch.spec.name, launch.namespace):
            if should_stop() or time.monotonic() > deadline:
                self.stop_all()
                raise SupervisorError(
                    f"{launch.full_name} is already in the ROS graph before it was started: "
                    f"another suite runs on this ROS domain (use another domain)"
                )
            time.sleep(0.1)

    def start_all(self, should_stop: Callable[[], bool] = lambda: False) -> None:
        """Start every launch in order, each waited for; on a failure stop what runs and raise."""
        for launch in self.launches:
            if launch.spec.ros:
                self._wait_name_free(launch, should_stop)
            r = self._spawn(launch)
            self.running.append(r)
            try:
                self._wait_up(r, should_stop)
            except SupervisorError:
                self.failed = r
                self.stop_all()
                raise
            self.out(
                f"[ara-bringup] up       {launch.spec.key:38s} {launch.full_name:34s} pid {r.proc.pid:<7d} "
                f"({time.monotonic() - r.started:.1f} s)"
            )

    # -- watch ---------------------------------------------------------------------------------
    def check(self, should_stop: Callable[[], bool] = lambda: False) -> bool:
        """One watch step: False when a node died and bringup must stop (it has stopped all)."""
        for i, r in enumerate(self.running):
            rc = r.proc.poll()
            if rc is None:
                continue
            key = r.launch.spec.key
            if self.respawn and r.restarts < self.max_restarts:
                self.out(f"[ara-bringup] died     {key} (exit {rc}): respawning ({r.restarts + 1}/{self.max_restarts})")
                nr = self._spawn(r.launch, r.restarts + 1)
                self.running[i] = nr
                try:
                    self._wait_up(nr, should_stop)
                except SupervisorError as exc:
                    self.out(f"[ara-bringup] respawn of {key} failed: {exc}")
                    self.failed = nr
                    self.stop_all()
                    return False
                self.out(f"[ara-bringup] respawned {key:37s} {nr.launch.full_name:34s} pid {nr.proc.pid}")
                continue
            self.failed = r
            self.out(
                f"[ara-bringup] died     {key} (exit {rc}): stopping everything\n"
                f"--- last lines of {r.log_path} ---\n{r.tail()}"
            )
            self.stop_all()
            return False
        return True

    # -- stop ----------------------------------------------------------------------------------
    def stop_all(self, timeout: float = 5.0) -> None:
        """SIGINT to every process (last started first), then SIGTERM, then SIGKILL."""
        stop_processes([r.proc for r in reversed(self.running)], escalation(timeout, 2.0, 2.0), group=True)
        stopped = [r for r in self.running if r.proc.returncode is not None]
        if stopped:
            self.out(f"[ara-bringup] stopped  {len(stopped)} process(es)")
        self.running = []
