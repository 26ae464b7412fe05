"""ara-fake-arduino as users and the other packages' integration tests run it: a process."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import serial

from ara_magnet import protocol as p
from ara_magnet.simavr_arduino import default_elf

EXE = Path(sys.executable).parent / "ara-fake-arduino"


def start(link: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [str(EXE), "--link", str(link), "--seed", "4", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def wait_link(link: Path, proc: subprocess.Popen, timeout: float) -> float:
    t0 = time.monotonic()
    while not (link.is_symlink() and Path(os.readlink(link)).exists() and os.readlink(link).startswith("/dev/pts/")):
        assert proc.poll() is None, proc.stdout.read()
        assert time.monotonic() - t0 < timeout, "link never appeared"
        time.sleep(0.005)
    return time.monotonic() - t0


def hello(link: Path) -> p.HelloReply:
    with serial.Serial(str(link), p.BAUD, timeout=0.05) as ser:
        ser.write(p.encode_frame(1, p.MSG_HELLO, p.encode_hello()))
        dec = p.FrameDecoder()
        end = time.monotonic() + 5.0
        while time.monotonic() < end:
            for fr in dec.feed(ser.read(256)):
                if fr.type == p.MSG_HELLO_REPLY:
                    return p.decode_hello_reply(fr.payload)
    raise TimeoutError("no hello reply")


@pytest.mark.parametrize("kind", ["fake", "simavr"])
def test_cli_serves_replaces_stale_link_and_cleans_up(tmp_path, kind):
    link = tmp_path / "arduino"
    link.symlink_to("/dev/pts/does-not-exist")  # a stale link from a crashed run
    extra = ("--simavr", str(default_elf())) if kind == "simavr" else ()
    proc = start(link, *extra)
    try:
        took = wait_link(link, proc, 10.0)
        # The target is < 1 s (bench_link.py measures it); interpreter start-up on a machine
        # at load 10 can eat most of that, so the test only guards against a gross regression.
        if kind == "fake":
            assert took < 3.0, f"fake took {took:.2f} s to start"
        assert hello(link).version == p.PROTO_VERSION
    finally:
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=10)
    assert proc.returncode == 0, out
    assert f"serving on {link}" in out
    assert not link.exists() and not link.is_symlink()


def test_cli_refuses_a_bad_link_path(tmp_path):
    proc = start(tmp_path / "no" / "such" / "dir" / "link")
    out, _ = proc.communicate(timeout=10)
    assert proc.returncode == 1 and "cannot create link" in out
