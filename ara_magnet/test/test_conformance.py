"""One conformance suite for the protocol and the firmware's behaviour, run against the Python
fake and against the real firmware ELF in simavr (parametrized ``device`` fixture)."""

from __future__ import annotations

import struct
import time

from ara_magnet import protocol as p


def gap_mm(t: p.Telemetry, foot: int) -> float:
    g = t.feet[foot].gap_um
    assert g is not None
    return g / 1000.0


def test_handshake_and_telemetry_rate(device, client):
    # Before the handshake: telemetry flows with NO_HELLO, commands are refused.
    t = client.wait_telemetry(lambda t: True, 2.0, heartbeat=False)
    assert t.faults & p.FAULT_NO_HELLO
    assert client.command(p.MSG_SET_MAGNET, p.encode_set_magnet(0, 1)).status == p.ACK_NO_HELLO
    client.send(p.MSG_HELLO, bytes((p.PROTO_VERSION + 1,)))
    bad = client.wait_frame(lambda f: f.type == p.MSG_ACK)
    assert p.decode_ack(bad.payload).status == p.ACK_BAD_VERSION
    h = client.hello()
    assert h == p.HelloReply(p.PROTO_VERSION, p.WATCHDOG_MS, p.TELEMETRY_PERIOD_MS)
    client.telemetry.clear()
    client.pump(1.0)
    ts = client.telemetry
    fw_span = (ts[-1][1].t_ms - ts[0][1].t_ms) / 1000.0
    rate = (len(ts) - 1) / fw_span
    assert rate >= 50.0, rate
    assert not ts[-1][1].faults & p.FAULT_NO_HELLO
    # both feet start on the steel, touched
    assert all(f.on_surface for f in ts[-1][1].feet)


def test_untouched_step_settles_then_touches(device, client):
    client.hello()
    client.pump(0.05)
    first = len(client.telemetry)
    assert client.command(p.MSG_SET_MAGNET, p.encode_set_magnet(0, p.MODE_UNTOUCHED)).ok
    if len(client.telemetry) <= first:  # a lagging simulator sent no frame before the ACK
        client.wait_telemetry(lambda t: True, 1.0)
    start_ms = client.telemetry[first][1].t_ms
    reached = client.wait_telemetry(lambda t: t.feet[0].mode == p.MODE_UNTOUCHED, 3.0)
    client.wait_telemetry(lambda t: t.t_ms - start_ms > 1500, 3.0)
    gaps = [(t.t_ms - start_ms, gap_mm(t, 0)) for _, t in client.telemetry[first:]]
    # lift-off: the first sample above 0.2 mm; never below it afterwards
    lift = next(i for i, (_, g) in enumerate(gaps) if g > 0.2)
    assert min(g for _, g in gaps[lift:]) >= 0.2
    settled = [g for ms, g in gaps if ms >= 1000]
    assert settled and all(abs(g - 1.0) <= 0.05 for g in settled), (min(settled), max(settled))
    assert 1.0 - 0.05 <= gap_mm(reached, 0) <= 1.0 + 0.05
    assert reached.feet[0].setpoint_um == p.UNTOUCHED_SETPOINT_UM
    # the other foot did not move
    assert reached.feet[1].mode == p.MODE_TOUCHED
    # touched -> 0
    assert client.command(p.MSG_SET_MAGNET, p.encode_set_magnet(0, p.MODE_TOUCHED)).ok
    t = client.wait_telemetry(
        lambda t: t.feet[0].mode == p.MODE_TOUCHED and t.feet[0].requested_mode == p.MODE_TOUCHED, 3.0
    )
    assert gap_mm(t, 0) < p.TOUCH_TOL_UM / 1000.0


def test_custom_setpoint(device, client):
    client.hello()
    assert client.command(p.MSG_SET_MAGNET, p.encode_set_magnet(1, p.MODE_UNTOUCHED, 2000)).ok
    t = client.wait_telemetry(lambda t: t.feet[1].mode == p.MODE_UNTOUCHED, 4.0)
    assert abs(gap_mm(t, 1) - 2.0) <= 0.05
    assert client.command(p.MSG_SET_MAGNET, struct.pack("<BBH", 1, p.MODE_UNTOUCHED, 9000)).status == p.ACK_BAD_ARG


def test_watchdog_stops_wheels_keeps_magnets(device, client):
    client.hello()
    assert client.command(p.MSG_SET_MAGNET, p.encode_set_magnet(0, p.MODE_UNTOUCHED)).ok
    client.wait_telemetry(lambda t: t.feet[0].mode == p.MODE_UNTOUCHED, 3.0)
    assert client.command(p.MSG_SET_WHEELS, p.encode_set_wheels((3000, 3000, 3000, 3000))).ok
    moving = client.wait_telemetry(lambda t: t.encoders[0] > 20, 2.0)
    assert not moving.faults & p.FAULT_WATCHDOG
    # silence: no frame at all from now on
    silent_from = client.last_tx
    tripped = client.wait_telemetry(lambda t: t.faults & p.FAULT_WATCHDOG, 2.0, heartbeat=False)
    # Silence measured on the device's clock (a simavr catching up after a lag runs faster than
    # the wall clock: 219 ms of wall time were seen for the 250 ms trip), from the last telemetry
    # received before our last frame: the firmware got that frame later, so a correct firmware
    # always passes and one tripping on the first missed heartbeat does not.
    last_seen = max(t.t_ms for w, t in client.telemetry if w <= silent_from)
    assert tripped.t_ms - last_seen >= p.WATCHDOG_MS - 20, (tripped.t_ms, last_seen)
    # Judged on the device's clock (simavr may lag the wall clock on a busy machine): 200 ms
    # after the trip the wheel has coasted down and the encoders no longer count.
    later = client.wait_telemetry(lambda t: t.t_ms >= tripped.t_ms + 400, 2.0, heartbeat=False)
    window = [t for _, t in client.telemetry if tripped.t_ms + 200 <= t.t_ms <= later.t_ms]
    assert len(window) >= 5
    assert window[-1].encoders[0] - window[0].encoders[0] <= 1
    assert later.feet[0].mode == p.MODE_UNTOUCHED and later.feet[1].mode == p.MODE_TOUCHED
    # the next valid frame clears the flag; the wheels stay stopped until commanded again
    cleared = client.wait_telemetry(lambda t: not t.faults & p.FAULT_WATCHDOG, 1.0)
    after = client.wait_telemetry(lambda t: t.t_ms >= cleared.t_ms + 200, 1.0)
    assert after.encoders[0] - cleared.encoders[0] <= 1


def test_interlock_refuses_release_when_partner_off_surface(device, client):
    client.hello()
    device.set_surface(1, False)
    t = client.wait_telemetry(lambda t: not t.feet[1].on_surface, 1.0)
    assert t.feet[1].dist_um == (p.DIST_INVALID, p.DIST_INVALID)
    ack = client.command(p.MSG_SET_MAGNET, p.encode_set_magnet(0, p.MODE_UNTOUCHED))
    assert ack.status == p.ACK_INTERLOCK
    client.pump(0.3)
    t = client.telemetry[-1][1]
    assert t.feet[0].requested_mode != p.MODE_UNTOUCHED and gap_mm(t, 0) < 0.1
    # touching is always allowed
    assert client.command(p.MSG_SET_MAGNET, p.encode_set_magnet(0, p.MODE_TOUCHED)).ok
    device.set_surface(1, True)
    client.wait_telemetry(lambda t: t.feet[1].on_surface, 1.0)
    assert client.command(p.MSG_SET_MAGNET, p.encode_set_magnet(0, p.MODE_UNTOUCHED)).ok


def test_garbage_truncated_and_corrupted_frames(device, client):
    client.hello()
    client.pump(0.1)
    before = client.telemetry[-1][1]
    good = p.encode_frame(200, p.MSG_SET_MAGNET, p.encode_set_magnet(0, p.MODE_UNTOUCHED))
    corrupted = bytearray(good)
    corrupted[6] ^= 0x01  # flips the mode byte: UNTOUCHED would become TOUCHED
    client.write(bytes(range(256)) * 2)  # garbage
    client.write(good[:-3])  # truncated
    client.write(bytes(corrupted))  # bad CRC
    client.write(bytes(p.MAX_PAYLOAD + 10))  # flush the truncated frame's length
    client.pump(0.3)
    assert not any(f.type == p.MSG_ACK and f.payload[0] == 200 for f in client.frames)
    t = client.wait_telemetry(lambda t: t.rx_crc_errors > before.rx_crc_errors, 1.0)
    assert t.rx_dropped_bytes > before.rx_dropped_bytes
    assert t.feet[0].requested_mode != p.MODE_UNTOUCHED  # never acted on
    # it resynchronised: the next valid command is executed
    ack = client.command(p.MSG_SET_MAGNET, p.encode_set_magnet(0, p.MODE_UNTOUCHED))
    assert ack.ok
    ok = client.wait_telemetry(lambda t: t.feet[0].requested_mode == p.MODE_UNTOUCHED, 1.0)
    assert ok.rx_frames > before.rx_frames


def test_params_get_set_and_reset(device, client):
    client.hello()
    client.send(p.MSG_PARAM_GET, p.encode_param_get(p.PARAM_KP))
    fr = client.wait_frame(lambda f: f.type == p.MSG_PARAM_VALUE)
    assert p.decode_param(fr.payload) == (p.PARAM_KP, 40.0)
    client.send(p.MSG_PARAM_GET, p.encode_param_get(p.PARAM_KI))
    assert p.decode_param(client.wait_frame(lambda f: f.type == p.MSG_PARAM_VALUE).payload)[1] == 10.0
    assert client.command(p.MSG_PARAM_SET, p.encode_param_set(p.PARAM_KP, 55.5)).ok
    client.send(p.MSG_PARAM_GET, p.encode_param_get(p.PARAM_KP))
    vals = [p.decode_param(client.wait_frame(lambda f: f.type == p.MSG_PARAM_VALUE).payload) for _ in range(2)]
    assert vals[-1] == (p.PARAM_KP, 55.5)
    assert client.command(p.MSG_PARAM_SET, p.encode_param_set(p.PARAM_KP, float("nan"))).status == p.ACK_BAD_ARG
    assert client.command(p.MSG_PARAM_SET, p.encode_param_set(99, 1.0)).status == p.ACK_BAD_ARG
    assert client.command(0x55, b"").status == p.ACK_UNKNOWN_TYPE
    assert client.command(p.MSG_RESET).ok
    t = client.wait_telemetry(lambda t: True, 1.0)
    assert t.feet[0].mode == p.MODE_TOUCHED  # reset never moves a magnet


def test_stall_is_detected_and_reported(device, client):
    client.hello()
    device.set_stall(0, True)
    assert client.command(p.MSG_SET_MAGNET, p.encode_set_magnet(0, p.MODE_UNTOUCHED)).ok
    t = client.wait_telemetry(lambda t: t.feet[0].mode == p.MODE_FAULT, 3.0)
    assert t.feet[0].faults & p.FOOT_FAULT_STALL
    assert t.feet[0].motor_out == (0, 0)
    device.set_stall(0, False)
    assert client.command(p.MSG_SET_MAGNET, p.encode_set_magnet(0, p.MODE_UNTOUCHED)).ok
    client.wait_telemetry(lambda t: t.feet[0].mode == p.MODE_UNTOUCHED, 3.0)


def test_link_drop_and_return(device, client, make_client):
    client.hello()
    device.drop_link(0.5)
    time.sleep(0.1)
    client.close()
    t0 = time.monotonic()
    import os

    while not os.path.exists(device.link_path):
        assert time.monotonic() - t0 < 3.0
        time.sleep(0.02)
    c2 = make_client(str(device.link_path))
    try:
        c2.hello()
        t = c2.wait_telemetry(lambda t: True, 1.0)
        assert t.feet[0].mode == p.MODE_TOUCHED
    finally:
        c2.close()


def test_wheel_loops_encoders_and_imu(device, client):
    client.hello()
    rest = client.wait_telemetry(lambda t: True, 1.0)
    assert abs(rest.accel_cm_s2[2] - 981) <= 20 and abs(rest.gyro_z_mrad_s) <= 30
    assert not rest.faults & p.FAULT_IMU
    # turn on the spot: left wheels backwards, right forwards, 3 rad/s
    assert client.command(p.MSG_SET_WHEELS, p.encode_set_wheels((-3000, 3000, -3000, 3000))).ok
    t0 = client.wait_telemetry(lambda t: t.t_ms >= rest.t_ms + 500, 2.0)
    t1 = client.wait_telemetry(lambda t: t.t_ms >= t0.t_ms + 500, 2.0)
    dt = (t1.t_ms - t0.t_ms) / 1000.0
    rate = [(b - a) / dt for a, b in zip(t0.encoders, t1.encoders)]
    expected = 3.0 * p.ENCODER_CPR / (2 * 3.141592653589793)  # counts/s at 3 rad/s
    for k, sign in enumerate((-1, 1, -1, 1)):
        assert abs(rate[k] - sign * expected) <= 0.1 * expected, rate  # the velocity loop holds 3 rad/s
    # yaw rate = r (wR - wL) / track = 0.05 * 6 / 0.3 = 1 rad/s
    assert abs(t1.gyro_z_mrad_s - 1000) <= 100, t1.gyro_z_mrad_s
    assert client.command(p.MSG_SET_WHEELS, p.encode_set_wheels((0, 0, 0, 0))).ok
