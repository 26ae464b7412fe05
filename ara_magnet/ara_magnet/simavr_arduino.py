"""Run the real firmware ELF in the simavr harness (``firmware/build/ara_sim``) behind a pty.

Same interface as :class:`~ara_magnet.fake_arduino.FakeArduino` (``start``/``stop``,
``drop_link``, ``set_surface``, ``set_stall``), so tests and the CLI treat both alike. The
harness is a separate C process; its stdin takes the fault commands, its stdout says
``READY <pty>`` once the link exists.
"""

from __future__ import annotations

import os
import select
import subprocess
import threading
import time
from collections import deque
from pathlib import Path


class SimavrError(RuntimeError):
    """The harness binary or the ELF is missing, or the harness did not come up."""


def firmware_dir() -> Path:
    """``$ARA_FIRMWARE_DIR`` or the repository's ``firmware/`` (source checkout / editable install)."""
    env = os.environ.get("ARA_FIRMWARE_DIR")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2] / "firmware"


def default_elf() -> Path:
    return firmware_dir() / "build" / "ara_firmware.elf"


def default_sim_binary() -> Path:
    return firmware_dir() / "build" / "ara_sim"


class SimavrArduino:
    """The firmware in simavr, its UART0 on a pty symlinked at ``link_path``."""

    def __init__(
        self,
        link_path: str | os.PathLike,
        elf: str | os.PathLike | None = None,
        seed: int = 0,
        sim_binary: str | os.PathLike | None = None,
        trace_path: str | os.PathLike | None = None,
        start_timeout: float = 10.0,
    ) -> None:
        self.link_path = os.fspath(link_path)
        self.elf = Path(elf) if elf else default_elf()
        self.sim_binary = Path(sim_binary) if sim_binary else self.elf.parent / "ara_sim"
        if not self.sim_binary.exists():
            self.sim_binary = default_sim_binary()
        self.seed = seed
        self.trace_path = trace_path
        self.start_timeout = start_timeout
        self.proc: subprocess.Popen | None = None
        self.slave_name = ""
        self.output: deque[str] = deque(maxlen=200)

    def start(self) -> SimavrArduino:
        for f in (self.elf, self.sim_binary):
            if not f.exists():
                raise SimavrError(f"{f} does not exist: build it with `make -C firmware all`")
        cmd = [str(self.sim_binary), "--link", self.link_path, "--seed", str(self.seed)]
        if self.trace_path:
            cmd += ["--trace", os.fspath(self.trace_path)]
        cmd.append(str(self.elf))
        self.proc = subprocess.Popen(
            cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, bufsize=0
        )
        end = time.monotonic() + self.start_timeout
        buf = b""
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                raise SimavrError(f"ara_sim exited with {self.proc.returncode}: {buf.decode(errors='replace')}")
            r, _, _ = select.select([self.proc.stdout], [], [], 0.1)
            if r:
                chunk = os.read(self.proc.stdout.fileno(), 4096)
                buf += chunk
                for line in buf.decode(errors="replace").splitlines():
                    if line.startswith("READY "):
                        self.slave_name = line.split(None, 1)[1].strip()
                        # Keep reading its output, or a full pipe would block the simulation.
                        self._drain = threading.Thread(target=self._drain_output, daemon=True)
                        self._drain.start()
                        return self
        self.stop()
        raise SimavrError(f"ara_sim not ready in {self.start_timeout} s: {buf.decode(errors='replace')}")

    def _drain_output(self) -> None:
        proc = self.proc
        if proc is None:
            return
        try:
            for line in iter(proc.stdout.readline, b""):
                self.output.append(line.decode(errors="replace").rstrip())
        except (OSError, ValueError):
            pass

    def _cmd(self, line: str) -> None:
        if self.proc is None or self.proc.poll() is not None:
            raise SimavrError("ara_sim is not running")
        self.proc.stdin.write((line + "\n").encode())
        self.proc.stdin.flush()

    def drop_link(self, duration_s: float = 1.0) -> None:
        """Close the pty (the link vanishes) and open a new one after ``duration_s``."""
        self._cmd(f"drop {int(duration_s * 1000)}")

    def set_surface(self, foot: int, on: bool) -> None:
        self._cmd(f"surface {int(foot)} {int(bool(on))}")

    def set_stall(self, foot: int, on: bool) -> None:
        self._cmd(f"stall {int(foot)} {int(bool(on))}")

    def stop(self) -> None:
        proc, self.proc = self.proc, None
        if proc is None:
            return
        try:
            if proc.poll() is None:
                proc.stdin.write(b"quit\n")
                proc.stdin.flush()
                proc.wait(timeout=2.0)
        except (BrokenPipeError, OSError, subprocess.TimeoutExpired):
            proc.terminate()
            try:
                proc.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        for stream in (proc.stdin, proc.stdout):
            try:
                stream.close()
            except OSError:
                pass

    def __enter__(self) -> SimavrArduino:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
