"""Fixtures of ara_magnet's tests: a device (the fake, or the firmware in simavr) on a pty."""

from __future__ import annotations

import os
import time

import pytest
import serial

from ara_magnet import protocol as p
from ara_magnet.fake_arduino import FakeArduino
from ara_magnet.simavr_arduino import SimavrArduino, default_elf, default_sim_binary


def simavr_built() -> bool:
    return default_elf().exists() and default_sim_binary().exists()


@pytest.fixture(params=["fake", "simavr"])
def device(request, tmp_path):
    """A running device behind ``tmp_path/link``; the firmware build must exist for simavr."""
    link = tmp_path / "link"
    if request.param == "fake":
        dev = FakeArduino(link, seed=3)
    else:
        assert simavr_built(), "firmware/build missing: `make -C firmware all` (make setup runs it)"
        dev = SimavrArduino(link, seed=3)
    dev.kind = request.param
    dev.start()
    try:
        yield dev
    finally:
        dev.stop()


class RawClient:
    """A bare protocol client for conformance tests: no heartbeat unless asked, full control."""

    def __init__(self, port: str) -> None:
        self.ser = serial.Serial(port, p.BAUD, timeout=0.01)
        self.ser.reset_input_buffer()
        self.dec = p.FrameDecoder()
        self.seq = p.SeqCounter()
        self.telemetry: list[tuple[float, p.Telemetry]] = []
        self.frames: list[p.Frame] = []
        self.last_tx = 0.0

    def close(self) -> None:
        self.ser.close()

    def write(self, raw: bytes) -> None:
        self.ser.write(raw)

    def send(self, msg_type: int, payload: bytes = b"") -> int:
        seq = self.seq.next()
        self.ser.write(p.encode_frame(seq, msg_type, payload))
        self.last_tx = time.monotonic()
        return seq

    def pump(self, duration: float = 0.0) -> None:
        end = time.monotonic() + duration
        while True:
            data = self.ser.read(max(1, self.ser.in_waiting))
            for fr in self.dec.feed(data):
                if fr.type == p.MSG_TELEMETRY:
                    self.telemetry.append((time.monotonic(), p.decode_telemetry(fr.payload)))
                else:
                    self.frames.append(fr)
            if time.monotonic() >= end:
                return

    def wait_frame(self, pred, timeout: float = 2.0) -> p.Frame:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for i, fr in enumerate(self.frames):
                if pred(fr):
                    return self.frames.pop(i)
            self.pump(0.01)
        raise TimeoutError("no matching frame")

    def command(self, msg_type: int, payload: bytes = b"", timeout: float = 2.0) -> p.Ack:
        seq = self.send(msg_type, payload)
        fr = self.wait_frame(lambda f: f.type == p.MSG_ACK and f.payload[0] == seq, timeout)
        return p.decode_ack(fr.payload)

    def hello(self) -> p.HelloReply:
        self.send(p.MSG_HELLO, p.encode_hello())
        return p.decode_hello_reply(self.wait_frame(lambda f: f.type == p.MSG_HELLO_REPLY).payload)

    def wait_telemetry(self, pred, timeout: float, heartbeat: bool = True) -> p.Telemetry:
        """Wait for telemetry (received from now on) satisfying ``pred``; heartbeats meanwhile.

        ``timeout`` counts *device* time (the firmware's t_ms): on this shared machine simavr can
        fall behind the wall clock, and the behaviour under test runs on the device's clock. The
        wall clock only caps the wait (8x, at least 10 s) so a dead device still fails the test.
        """
        start = len(self.telemetry)
        t_start = None
        wall_end = time.monotonic() + max(10.0, 8.0 * timeout)
        last_hb = 0.0
        while time.monotonic() < wall_end:
            if heartbeat and time.monotonic() - last_hb > 0.1:
                self.send(p.MSG_HEARTBEAT)
                last_hb = time.monotonic()
            self.pump(0.01)
            for _, t in self.telemetry[start:]:
                if t_start is None:
                    t_start = t.t_ms
                if pred(t):
                    return t
                if t.t_ms - t_start > timeout * 1000.0:
                    raise TimeoutError(f"telemetry condition not met in {timeout} s of device time")
            start = len(self.telemetry)
        raise TimeoutError("telemetry condition not met (wall-clock cap)")


@pytest.fixture
def client(device):
    c = RawClient(os.fspath(device.link_path))
    try:
        yield c
    finally:
        c.close()


@pytest.fixture
def make_client():
    made = []

    def _make(port: str) -> RawClient:
        c = RawClient(port)
        made.append(c)
        return c

    yield _make
    for c in made:
        c.close()
