"""Start a node as its own process, the way ``ros2 run <pkg> <exe> --ros-args ...`` would."""

from __future__ import annotations

import os
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Iterable, Mapping

from ara_common.process import escalation, stop_processes


class NodeStartError(RuntimeError):
    """A node process exited, or never appeared in the ROS graph; carries its log tail."""


def find_executable(executable: str) -> list[str]:
    """The command line that runs ``executable``.

    A path ending in ``.py`` runs with this interpreter; a bare name is a console script in this
    interpreter's ``bin`` folder (the venv's, where ``make setup`` installs every node).
    """
    if executable.endswith(".py"):
        path = Path(executable)
        if not path.is_file():
            raise FileNotFoundError(f"no such node script: {executable}")
        return [sys.executable, str(path)]
    script = Path(sys.executable).parent / executable
    if not script.is_file():
        raise FileNotFoundError(
            f"no executable '{executable}' in {script.parent}: is its package installed (make setup)?"
        )
    return [str(script)]


def _param_value(value) -> str:
    # ROS parses -p values as YAML: lists and strings survive a YAML dump of one item.
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_param_value(v) for v in value) + "]"
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    return repr(value)


def ros_args(
    *,
    name: str | None = None,
    namespace: str | None = None,
    params: Mapping[str, object] | None = None,
    params_file: str | os.PathLike | None = None,
    remaps: Mapping[str, str] | None = None,
) -> list[str]:
    """The ``--ros-args`` part of a node's command line."""
    args: list[str] = ["--ros-args"]
    if name:
        args += ["-r", f"__node:={name}"]
    if namespace:
        args += ["-r", f"__ns:={namespace}"]
    if params_file:
        args += ["--params-file", str(params_file)]
    for key, value in (params or {}).items():
        args += ["-p", f"{key}:={_param_value(value)}"]
    for src, dst in (remaps or {}).items():
        args += ["-r", f"{src}:={dst}"]
    return args


def stop_process(proc: subprocess.Popen, grace: float = 5.0, kill_wait: float = 5.0) -> int | None:
    """Stop a plain process (not a :class:`NodeProcess`): SIGINT, its clean shutdown, then
    SIGKILL after ``grace`` seconds. Returns its exit code (None if it outlived the kill too)."""
    return stop_processes([proc], ((signal.SIGINT, grace), (signal.SIGKILL, kill_wait)), group=False)[0]


class NodeProcess:
    """One node in its own process; its stdout and stderr go to a log file.

    Use as a context manager or call :meth:`stop`; stopping is SIGINT (a clean rclpy shutdown),
    then SIGTERM, then SIGKILL.
    """

    def __init__(
        self,
        executable: str,
        *,
        name: str | None = None,
        namespace: str | None = None,
        params: Mapping[str, object] | None = None,
        params_file: str | os.PathLike | None = None,
        remaps: Mapping[str, str] | None = None,
        args: Iterable[str] = (),
        env: Mapping[str, str] | None = None,
        log_dir: str | os.PathLike | None = None,
    ) -> None:
        self.executable = executable
        self.name = name or Path(executable).stem
        self.namespace = namespace or "/"
        self.command = (
            find_executable(executable)
            + list(args)
            + ros_args(name=name, namespace=namespace, params=params, params_file=params_file, remaps=remaps)
        )
        log_dir = Path(log_dir or os.environ.get("ARA_TEST_LOG_DIR") or tempfile.gettempdir())
        log_dir.mkdir(parents=True, exist_ok=True)
        self.log_path = log_dir / f"{self.name}-{time.monotonic_ns()}.log"
        self._log = open(self.log_path, "wb")
        full_env = dict(os.environ)
        full_env.update(env or {})
        self.proc = subprocess.Popen(
            self.command,
            stdout=self._log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=full_env,
            start_new_session=True,  # its own process group: a stop reaches its children too
        )

    @property
    def pid(self) -> int:
        return self.proc.pid

    def alive(self) -> bool:
        return self.proc.poll() is None

    def output(self) -> str:
        """Everything the process printed so far."""
        self._log.flush()
        return self.log_path.read_text(errors="replace")

    def tail(self, lines: int = 30) -> str:
        return "\n".join(self.output().splitlines()[-lines:])

    def describe(self) -> str:
        state = "running" if self.alive() else f"exited with {self.proc.returncode}"
        return (
            f"node '{self.name}' ({state}): {shlex.join(self.command)}\n"
            f"--- last lines of {self.log_path} ---\n{self.tail()}"
        )

    def _signal(self, sig: int) -> None:
        try:
            os.killpg(self.proc.pid, sig)
        except ProcessLookupError:
            pass

    def stop(self, timeout: float = 5.0) -> int | None:
        """Stop the process (and its group: a node's own helpers go too) and return its exit code."""
        stop_processes([self.proc], escalation(timeout, 2.0, 2.0), group=True)
        if not self._log.closed:
            self._log.close()
        return self.proc.returncode

    def kill(self) -> None:
        """Kill it at once, as a crash would (for fault-injection tests)."""
        self._signal(signal.SIGKILL)
        self.proc.wait(5)

    def __enter__(self) -> "NodeProcess":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
