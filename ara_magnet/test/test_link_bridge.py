"""ArduinoLink and MagnetBridge (plain Python) against a scripted device on a pty: garbage,
malformed frames, a wrong version, silence, refusals; and the bridge's kinematics and checks."""

from __future__ import annotations

import math
import os
import threading
import time
import tty

import pytest

from ara_harness import wait_until
from ara_magnet import protocol as p
from ara_magnet.bridge import BridgeError, Geometry, MagnetBridge, foot_view, twist_to_wheels
from ara_magnet.link import AckTimeout, ArduinoLink, CommandRefused, LinkConfig


def telemetry(t_ms: int, on_surface=(True, True), req=((p.MODE_NONE, 0), (p.MODE_NONE, 0)), enc=0) -> bytes:
    # A foot with a pending command reports MOVING forever: this device never gets anywhere.
    feet = tuple(
        p.FootTelemetry(
            dist_um=(0, 0) if on else (p.DIST_INVALID, p.DIST_INVALID),
            setpoint_um=r[1],
            mode=p.MODE_TOUCHED if r[0] == p.MODE_NONE else p.MODE_MOVING,
            requested_mode=r[0],
            faults=0,
            motor_out=(0, 0),
        )
        for on, r in zip(on_surface, req)
    )
    return p.encode_telemetry(p.Telemetry(t_ms, feet, (enc, enc, enc, enc), 0, (0, 0, 981), 0, 0, 0, 0))


class ScriptedDevice:
    """A pty peer that answers HELLO as told and streams telemetry (plus whatever is injected)."""

    def __init__(
        self,
        tmp_path,
        version=p.PROTO_VERSION,
        answer_hello=True,
        ack_status=p.ACK_OK,
        answer_acks=True,
        link_name="dev",
        enc=0,
        on_surface=(True, True),
    ):
        self.master, slave = os.openpty()
        tty.setraw(slave)
        self.slave = slave
        self.slave_name = os.ttyname(slave)
        self.link = tmp_path / link_name
        # Atomically (re)place the link, as ara-fake-arduino does over a stale or live one.
        tmp = tmp_path / f"{link_name}.tmp"
        os.symlink(self.slave_name, tmp)
        os.replace(tmp, self.link)
        self.enc = enc  # encoder counts in its telemetry: tells devices apart
        self.silent = False  # True: reads but sends nothing (a wedged device, port open)
        self.version, self.answer_hello, self.ack_status, self.answer_acks = (
            version,
            answer_hello,
            ack_status,
            answer_acks,
        )
        self.inject = bytearray()
        self.hellos = 0
        self.received: list[p.Frame] = []
        self.on_surface = on_surface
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
                data = b""
            if self.silent:
                time.sleep(0.002)
                continue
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
                self._send(
                    p.MSG_TELEMETRY,
                    telemetry(int((time.monotonic() - t0) * 1000), self.on_surface, tuple(self.req), self.enc),
                )
                next_tel += 0.016
            time.sleep(0.002)

    def hang_up(self):
        """What kill -9 of the fake does: the pty closes, the link is left behind (stale)."""
        self._stop.set()
        self._thread.join(2)
        for fd in (self.master, self.slave):
            if fd >= 0:
                os.close(fd)
        self.master = self.slave = -1

    close = hang_up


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
        dev.inject += os.urandom(300) + p.encode_frame(8, p.MSG_TELEMETRY, b"\x01\x02") + bytes(bad_crc)
        # the bad CRC is the last of the injected bytes; good telemetry goes on after it
        wait_until(lambda: link.decoder.stats.crc_errors > 0 and len(got) > n0 + 5, 5, message="past the garbage")
        assert link.connected
        assert "malformed frame" in link.stats.last_error
        assert link.decoder.stats.dropped_bytes >= 250
        assert len(got) > n0 + 5 and all(len(t.feet) == 2 for t in got)
    finally:
        link.stop()


def test_wrong_version_is_refused_and_retried_with_backoff(make_device):
    dev = make_device(version=p.PROTO_VERSION + 1)
    states = []
    link = ArduinoLink(
        LinkConfig(str(dev.link), backoff_min_s=0.05, backoff_max_s=0.2),
        on_state=lambda up, why: states.append((up, why)),
    ).start()
    try:
        t0 = time.monotonic()
        wait_until(lambda: dev.hellos >= 4, 10, message="four handshake attempts")
        elapsed = time.monotonic() - t0
        assert not link.connected
        assert "protocol version" in link.stats.last_error
        # doubling backoff 0.05, 0.1, 0.2 s between the four attempts: a handful, not a busy loop
        # (a lower bound on time: load only makes it longer)
        assert elapsed >= 0.05 + 0.1 + 0.2 - 0.02, elapsed
    finally:
        link.stop()


def test_silent_device_and_missing_port(make_device, tmp_path):
    dev = make_device(answer_hello=False)
    link = ArduinoLink(LinkConfig(str(dev.link), hello_timeout_s=0.2, backoff_min_s=0.05)).start()
    try:
        wait_until(lambda: "no handshake reply" in (link.stats.last_error or ""), 5, message="handshake timeout")
        assert not link.connected
    finally:
        link.stop()
    link = ArduinoLink(LinkConfig(str(tmp_path / "nothing"), backoff_min_s=0.05)).start()
    try:
        wait_until(lambda: "does not exist" in (link.stats.last_error or ""), 5, message="missing port")
        assert not link.connected
    finally:
        link.stop()


def test_refusal_and_ack_timeout(make_device):
    dev = make_device(ack_status=p.ACK_INTERLOCK)
    link = ArduinoLink(LinkConfig(str(dev.link))).start()
    try:
        assert link.wait_connected(3.0)
        with pytest.raises(CommandRefused) as exc:
            link.command(p.MSG_SET_MAGNET, p.encode_set_magnet(0, p.MODE_UNTOUCHED))
        assert exc.value.ack.status == p.ACK_INTERLOCK and "interlock" in str(exc.value)
        dev.answer_acks = False
        with pytest.raises(AckTimeout):
            link.command(p.MSG_RESET, timeout=0.2)
        assert link.connected  # a lost ACK is not a lost link
    finally:
        link.stop()


def _rear_off(bridge) -> bool:
    tel = bridge.telemetry
    return tel is not None and tel.feet[1].dist_um[0] == p.DIST_INVALID


def test_bridge_host_interlock_and_failures(make_device):
    dev = make_device()
    link = ArduinoLink(LinkConfig(str(dev.link)))
    bridge = MagnetBridge(link, Geometry(), stale_s=0.3)
    link.on_telemetry = bridge.on_telemetry
    link.start()
    try:
        assert link.wait_connected(3.0)
        dev.on_surface = (True, False)
        wait_until(lambda: _rear_off(bridge), 5, message="telemetry with the rear foot off the surface")
        r = bridge.set_magnet(p.FOOT_FRONT, p.MODE_UNTOUCHED)
        assert not r.success and "interlock (host)" in r.message
        assert not any(f.type == p.MSG_SET_MAGNET for f in dev.received)  # never sent
        dev.on_surface = (True, True)
        wait_until(lambda: bridge.telemetry is not None and not _rear_off(bridge), 5, message="both feet on")
        # accepted, but this scripted device never reaches the mode: timeout with the reason
        r = bridge.set_magnet(p.FOOT_FRONT, p.MODE_UNTOUCHED, timeout_s=0.3)
        assert not r.success and r.message.startswith("timeout")
        for bad in (
            dict(foot=2, mode=0),
            dict(foot=0, mode=3),
            dict(foot=0, mode=0, setpoint_mm=float("nan")),
            dict(foot=0, mode=0, setpoint_mm=9.0),
            dict(foot=0, mode=p.MODE_TOUCHED, setpoint_mm=1.0),
            dict(foot=0, mode=p.MODE_UNTOUCHED, setpoint_mm=0.0),
        ):
            with pytest.raises(BridgeError):
                bridge.set_magnet(**bad)
    finally:
        link.stop()
    # stale telemetry: the host interlock refuses any release
    wait_until(lambda: "no fresh telemetry" in bridge.host_interlock(0, 1000), 5, message="stale telemetry")
    assert bridge.host_interlock(0, 0) == ""  # touching is always allowed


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
    ft = p.FootTelemetry(
        dist_um=(1000, p.DIST_INVALID),
        setpoint_um=1500,
        mode=p.MODE_FAULT,
        requested_mode=p.MODE_UNTOUCHED,
        faults=p.FOOT_FAULT_STALL | p.FOOT_FAULT_SENSOR,
        motor_out=(0, 0),
    )
    v = foot_view(1, ft)
    assert v.distance_mm[0] == 1.0 and math.isnan(v.distance_mm[1])
    assert v.setpoint_mm == 1.5 and not v.on_surface
    assert "stall" in v.fault and "sensor" in v.fault
    assert foot_view(1, ft, link_up=False).fault.endswith("link lost")


# ---- losing the device and finding it again (issue 4 follow-up) ---------------------------------
class Recorder:
    """on_state / on_telemetry sink: the transitions and which device (by encoder count) spoke."""

    def __init__(self):
        self.states: list[tuple[bool, str]] = []
        self.sources: list[int] = []

    def state(self, up, why):
        self.states.append((up, why))

    def tel(self, t):
        self.sources.append(t.encoders[0])

    def wait_source(self, enc, timeout):
        n = len(self.sources)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.sources[n:].count(enc) >= 5:
                return True
            time.sleep(0.01)
        return False


def fast_link(dev, rec, **kw):
    cfg = LinkConfig(str(dev.link), backoff_min_s=0.05, backoff_max_s=0.2, **kw)
    return ArduinoLink(cfg, on_telemetry=rec.tel, on_state=rec.state).start()


def test_hang_up_then_a_new_device_on_the_same_link(make_device):
    """kill -9 of the fake: its pty closes, its link stays (stale) until a new fake replaces it."""
    a = make_device(enc=1)
    rec = Recorder()
    link = fast_link(a, rec)
    try:
        assert link.wait_connected(5.0) and rec.wait_source(1, 5.0)
        a.hang_up()
        wait_for(lambda: not link.connected, 2.0)
        t_down = time.monotonic()
        assert "hung up" in rec.states[-1][1], rec.states
        # the bridge retries the stale link meanwhile
        wait_for(lambda: "does not exist" in (link.stats.last_error or ""), 3.0)
        assert not link.connected
        t_new = time.monotonic()
        b = make_device(enc=2)
        assert rec.wait_source(2, 5.0), rec.states
        assert [up for up, _ in rec.states] == [True, False, True]
        assert link.stats.last_loss.startswith(f"port {a.link} hung up")
        assert link.stats.last_outage_s >= t_new - t_down and link.stats.device == b.slave_name
        assert b.hellos == 1
    finally:
        link.stop()


def test_link_replaced_while_the_old_device_still_answers(make_device):
    """The bug: a new device replaced the link before the old one hung up (a fast restart, an
    orphaned simulator still holding its pty): the bridge stayed on the old one forever."""
    a = make_device(enc=1)
    rec = Recorder()
    link = fast_link(a, rec)
    try:
        assert link.wait_connected(5.0) and rec.wait_source(1, 5.0)
        b = make_device(enc=2)  # same link path, a's pty still open and streaming
        assert rec.wait_source(2, 5.0), rec.states
        down = [why for up, why in rec.states if not up]
        assert len(down) == 1 and "now names another device" in down[0]
        assert a.slave_name in down[0] and b.slave_name in down[0]
        n = len(rec.sources)
        wait_for(lambda: len(rec.sources) >= n + 10, 3.0)
        assert set(rec.sources[n:]) == {2}  # nothing from the old device any more
        assert link.connected
    finally:
        link.stop()


def test_stale_link_to_a_reused_pty_is_left_when_the_link_is_replaced(make_device, tmp_path):
    """After kill -9 the stale link can name a pty number the kernel gave to somebody else's
    device (on a shared machine: another test's fake). The bridge cannot tell and connects; it
    must move on as soon as the real device replaces the link."""
    a = make_device(enc=1)
    foreign = make_device(enc=9, link_name="other")
    rec = Recorder()
    link = fast_link(a, rec)
    try:
        assert link.wait_connected(5.0) and rec.wait_source(1, 5.0)
        a.hang_up()
        wait_for(lambda: not link.connected, 2.0)
        os.unlink(a.link)
        os.symlink(foreign.slave_name, a.link)  # what pty-number reuse does to a stale link
        assert rec.wait_source(9, 5.0)
        make_device(enc=2)
        assert rec.wait_source(2, 5.0), rec.states
        assert "now names another device" in link.stats.last_loss
    finally:
        link.stop()


def test_silent_device_is_dropped_and_reopened(make_device):
    """A device that keeps its port open but sends nothing: lost after N telemetry periods."""
    a = make_device()
    rec = Recorder()
    link = fast_link(a, rec, liveness_periods=10)  # 10 x 16 ms
    try:
        assert link.wait_connected(5.0)
        assert link.silence_limit_s() == pytest.approx(0.16)
        a.silent = True
        t0 = time.monotonic()
        wait_for(lambda: not link.connected, 2.0)
        assert time.monotonic() - t0 < 1.0
        assert "no valid frame" in rec.states[-1][1]
        hellos = a.hellos
        a.silent = False
        assert link.wait_connected(5.0)
        assert a.hellos == hellos + 1  # reopened and handshaken again
    finally:
        link.stop()


def test_a_second_opener_is_refused_and_the_owner_keeps_its_bytes(make_device):
    dev = make_device()
    rec = Recorder()
    owner = fast_link(dev, rec)
    other = None
    try:
        assert owner.wait_connected(5.0)
        other = ArduinoLink(LinkConfig(str(dev.link), backoff_min_s=0.05)).start()
        wait_for(lambda: other.stats.last_error, 3.0)
        assert not other.connected and "held by another process" in other.stats.last_error
        n = owner.stats.telemetry
        wait_for(lambda: owner.stats.telemetry - n >= 8, 3.0)
        assert owner.decoder.stats.crc_errors == 0
    finally:
        if other is not None:
            other.stop()
        owner.stop()


def test_bridge_while_the_link_is_down_sends_nothing_and_forgets_old_telemetry(make_device):
    a = make_device(enc=1)
    link = ArduinoLink(LinkConfig(str(a.link), backoff_min_s=0.05, backoff_max_s=0.1))
    bridge = MagnetBridge(link, Geometry(), stale_s=5.0)  # telemetry "fresh" for 5 s by age alone
    link.on_telemetry = bridge.on_telemetry
    link.start()
    try:
        assert link.wait_connected(5.0)
        wait_for(bridge.fresh, 2.0)
        a.hang_up()
        wait_for(lambda: not link.connected, 2.0)
        assert not bridge.fresh()  # 5 s young, but from a link that is gone
        for mode in (p.MODE_UNTOUCHED, p.MODE_TOUCHED):
            r = bridge.set_magnet(p.FOOT_FRONT, mode)
            assert not r.success and r.message.startswith("link down (") and "not sent" in r.message
            assert r.state is not None and r.state.mode == p.MODE_FAULT and "link lost" in r.state.fault
        # A new device (its rear foot off the steel): the cache from the old one must not vouch
        # for the partner foot; the host interlock judges the new device's telemetry only.
        b = make_device(enc=2, on_surface=(True, False))
        assert link.wait_connected(5.0)
        wait_for(bridge.fresh, 2.0)
        r = bridge.set_magnet(p.FOOT_FRONT, p.MODE_UNTOUCHED)
        assert not r.success and "interlock (host)" in r.message
        assert not any(f.type == p.MSG_SET_MAGNET for f in a.received + b.received)
    finally:
        link.stop()


def wait_for(pred, timeout):
    end = time.monotonic() + timeout
    while not pred():
        assert time.monotonic() < end, "condition not met in time"
        time.sleep(0.01)
