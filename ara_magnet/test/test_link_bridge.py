"""ArduinoLink and MagnetBridge (plain Python) against a scripted device on a pty: garbage,
malformed frames, a wrong version, silence, refusals; and the bridge's kinematics and checks."""

from __future__ import annotations

import math
import os
import threading
import time
import tty

import pytest

from ara_magnet import protocol as p
from ara_magnet.bridge import BridgeError, Geometry, MagnetBridge, foot_view, twist_to_wheels
from ara_magnet.link import AckTimeout, ArduinoLink, CommandRefused, LinkConfig


def telemetry(t_ms: int, on_surface=(True, True), req=((p.MODE_NONE, 0), (p.MODE_NONE, 0)), enc=0) -> bytes:
    # A foot with a pending command reports MOVING forever: this device never gets anywhere.
    feet = tuple(p.FootTelemetry(dist_um=(0, 0) if on else (p.DIST_INVALID, p.DIST_INVALID), setpoint_um=r[1],
                                 mode=p.MODE_TOUCHED if r[0] == p.MODE_NONE else p.MODE_MOVING,
                                 requested_mode=r[0], faults=0, motor_out=(0, 0))
                 for on, r in zip(on_surface, req))
    return p.encode_telemetry(p.Telemetry(t_ms, feet, (enc, enc, enc, enc), 0, (0, 0, 981), 0, 0, 0, 0))


class ScriptedDevice:
    """A pty peer that answers HELLO as told and streams telemetry (plus whatever is injected)."""

    def __init__(self, tmp_path, version=p.PROTO_VERSION, answer_hello=True, ack_status=p.ACK_OK,
                 answer_acks=True):
        self.master, slave = os.openpty()
        tty.setraw(slave)
        self.slave = slave
        self.link = tmp_path / 'dev'
        os.symlink(os.ttyname(slave), self.link)
        self.version, self.answer_hello, self.ack_status, self.answer_acks = version, answer_hello, ack_status, \
            answer_acks
        self.inject = bytearray()
        self.hellos = 0
        self.received: list[p.Frame] = []
        self.on_surface = (True, True)
        self.req = [(p.MODE_NONE, 0), (p.MODE_NONE, 0)]
        self._stop = threading.Event()
        self._seq = 0
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _send(self, t, payload):
        self._seq = (self._seq + 1) & 0xFF
        os.write(self.master, p.encode_frame(self._seq, t, payload))

    def _run(self):
        dec = p.FrameDecoder()
        os.set_blocking(self.master, False)
        t0 = time.monotonic()
        next_tel = t0
        while not self._stop.is_set():
            try:
                data = os.read(self.master, 4096)
            except (BlockingIOError, OSError):
                data = b''
            for fr in dec.feed(data):
                self.received.append(fr)
                if fr.type == p.MSG_HELLO:
                    self.hellos += 1
                    if self.answer_hello:
                        self._send(p.MSG_HELLO_REPLY, p.encode_hello_reply(p.HelloReply(self.version, 250, 16)))
                elif fr.type != p.MSG_HEARTBEAT and self.answer_acks:
                    if fr.type == p.MSG_SET_MAGNET and self.ack_status == p.ACK_OK:
                        foot, mode, sp = p.decode_set_magnet(fr.payload)
                        self.req[foot] = (mode, 1000 if sp == p.SETPOINT_DEFAULT else sp)
                    self._send(p.MSG_ACK, p.encode_ack(p.Ack(fr.seq, fr.type, self.ack_status, 0)))
            if self.inject:
                os.write(self.master, bytes(self.inject))
                self.inject.clear()
            if time.monotonic() >= next_tel:
                self._send(p.MSG_TELEMETRY, telemetry(int((time.monotonic() - t0) * 1000), self.on_surface,
                                                      tuple(self.req)))
                next_tel += 0.016
            time.sleep(0.002)

    def close(self):
        self._stop.set()
        self._thread.join(2)
        for fd in (self.master, self.slave):
            os.close(fd)


@pytest.fixture
def make_device(tmp_path):
    made = []

    def _make(**kw):
        d = ScriptedDevice(tmp_path, **kw)
        made.append(d)
        return d

    yield _make
    for d in made:
        d.close()


def test_garbage_and_malformed_frames_lose_nothing(make_device):
    dev = make_device()
    got: list[p.Telemetry] = []
    link = ArduinoLink(LinkConfig(str(dev.link)), on_telemetry=got.append).start()
    try:
        assert link.wait_connected(3.0)
        n0 = len(got)
        # garbage, a frame with a valid CRC but a telemetry payload of the wrong length, a bad CRC
        bad_crc = bytearray(p.encode_frame(9, p.MSG_TELEMETRY, telemetry(5)))
        bad_crc[10] ^= 0xFF
        dev.inject += os.urandom(300) + p.encode_frame(8, p.MSG_TELEMETRY, b'\x01\x02') + bytes(bad_crc)
        deadline = time.monotonic() + 3.0
        while link.decoder.stats.crc_errors == 0 and time.monotonic() < deadline:
            time.sleep(0.02)
        time.sleep(0.2)
        assert link.connected
        assert 'malformed frame' in link.stats.last_error
        assert link.decoder.stats.dropped_bytes >= 250
        assert len(got) > n0 + 5 and all(len(t.feet) == 2 for t in got)
    finally:
        link.stop()


def test_wrong_version_is_refused_and_retried_with_backoff(make_device):
    dev = make_device(version=p.PROTO_VERSION + 1)
    states = []
    link = ArduinoLink(LinkConfig(str(dev.link), backoff_min_s=0.05, backoff_max_s=0.2),
                       on_state=lambda up, why: states.append((up, why))).start()
    try:
        time.sleep(1.2)
        assert not link.connected
        assert 'protocol version' in link.stats.last_error
        # doubling backoff 0.05 .. 0.2 s: a handful of attempts, not hundreds
        assert 3 <= dev.hellos <= 12, dev.hellos
    finally:
        link.stop()


def test_silent_device_and_missing_port(make_device, tmp_path):
    dev = make_device(answer_hello=False)
    link = ArduinoLink(LinkConfig(str(dev.link), hello_timeout_s=0.2, backoff_min_s=0.05)).start()
    try:
        time.sleep(0.6)
        assert not link.connected and 'no handshake reply' in link.stats.last_error
    finally:
        link.stop()
    link = ArduinoLink(LinkConfig(str(tmp_path / 'nothing'), backoff_min_s=0.05)).start()
    try:
        time.sleep(0.2)
        assert not link.connected and 'does not exist' in link.stats.last_error
    finally:
        link.stop()


def test_refusal_and_ack_timeout(make_device):
    dev = make_device(ack_status=p.ACK_INTERLOCK)
    link = ArduinoLink(LinkConfig(str(dev.link))).start()
    try:
        assert link.wait_connected(3.0)
        with pytest.raises(CommandRefused) as exc:
            link.command(p.MSG_SET_MAGNET, p.encode_set_magnet(0, p.MODE_UNTOUCHED))
        assert exc.value.ack.status == p.ACK_INTERLOCK and 'interlock' in str(exc.value)
        dev.answer_acks = False
        with pytest.raises(AckTimeout):
            link.command(p.MSG_RESET, timeout=0.2)
        assert link.connected  # a lost ACK is not a lost link
    finally:
        link.stop()


def test_bridge_host_interlock_and_failures(make_device):
    dev = make_device()
    link = ArduinoLink(LinkConfig(str(dev.link)))
    bridge = MagnetBridge(link, Geometry(), stale_s=0.3)
    link.on_telemetry = bridge.on_telemetry
    link.start()
    try:
        assert link.wait_connected(3.0)
        time.sleep(0.1)
        dev.on_surface = (True, False)
        time.sleep(0.1)
        r = bridge.set_magnet(p.FOOT_FRONT, p.MODE_UNTOUCHED)
        assert not r.success and 'interlock (host)' in r.message
        assert not any(f.type == p.MSG_SET_MAGNET for f in dev.received)  # never sent
        dev.on_surface = (True, True)
        time.sleep(0.1)
        # accepted, but this scripted device never reaches the mode: timeout with the reason
        r = bridge.set_magnet(p.FOOT_FRONT, p.MODE_UNTOUCHED, timeout_s=0.3)
        assert not r.success and r.message.startswith('timeout')
        for bad in (dict(foot=2, mode=0), dict(foot=0, mode=3), dict(foot=0, mode=0, setpoint_mm=float('nan')),
                    dict(foot=0, mode=0, setpoint_mm=9.0), dict(foot=0, mode=p.MODE_TOUCHED, setpoint_mm=1.0),
                    dict(foot=0, mode=p.MODE_UNTOUCHED, setpoint_mm=0.0)):
            with pytest.raises(BridgeError):
                bridge.set_magnet(**bad)
    finally:
        link.stop()
    # stale telemetry: the host interlock refuses any release
    time.sleep(0.4)
    assert 'no fresh telemetry' in bridge.host_interlock(0, 1000)
    assert bridge.host_interlock(0, 0) == ''  # touching is always allowed


def test_twist_to_wheels():
    g = Geometry(wheel_radius_m=0.05, track_m=0.3, max_wheel_speed_rad_s=10.0)
    assert twist_to_wheels(0.1, 0.0, g) == pytest.approx((2.0, 2.0, 2.0, 2.0))
    fl, fr, rl, rr = twist_to_wheels(0.0, 1.0, g)
    assert fl == pytest.approx(-3.0) and fr == pytest.approx(3.0) and (rl, rr) == (fl, fr)
    # saturation keeps the curvature: ratio of the sides is unchanged
    fl, fr, _, _ = twist_to_wheels(1.0, 2.0, g)
    assert max(abs(fl), abs(fr)) == pytest.approx(10.0)
    assert fr / fl == pytest.approx((1.0 + 0.3) / (1.0 - 0.3))
    with pytest.raises(BridgeError):
        twist_to_wheels(math.inf, 0.0, g)


def test_foot_view_units_and_faults():
    ft = p.FootTelemetry(dist_um=(1000, p.DIST_INVALID), setpoint_um=1500, mode=p.MODE_FAULT,
                         requested_mode=p.MODE_UNTOUCHED, faults=p.FOOT_FAULT_STALL | p.FOOT_FAULT_SENSOR,
                         motor_out=(0, 0))
    v = foot_view(1, ft)
    assert v.distance_mm[0] == 1.0 and math.isnan(v.distance_mm[1])
    assert v.setpoint_mm == 1.5 and not v.on_surface
    assert 'stall' in v.fault and 'sensor' in v.fault
    assert foot_view(1, ft, link_up=False).fault.endswith('link lost')
