"""The Dynamixel backend through ROBOTIS's dynamixel_sdk against ara-fake-dynamixel on a real pty.

Protocol details (CRC-16, byte stuffing, reassembly) against the spec's example and the SDK's own
code; then connect / follow / every fault (missing servo, hardware error, garbled bytes, lost port,
position outside the limits) with the fake bus as a separate process.
"""

from __future__ import annotations

import random
import time

import numpy as np
import pytest
from ara_harness import wait_until
from dynamixel_sdk import PacketHandler

from ara_inchworm.arm_backend import TrajectoryFollower, accept_trajectory, Limits
from ara_inchworm.dynamixel_arm import DynamixelArm, QuietPortHandler, ServoFault, ServoJoint
from ara_inchworm.fake_dynamixel import FakeDynamixelProcess
from ara_inchworm.dynamixel_protocol import (
    INST_PING,
    PacketReader,
    ProtocolError,
    build_packet,
    crc16,
    load_model,
    status_packet,
    stuff,
    unstuff,
)
from ara_inchworm.robot_model import default_model

M = default_model()
PRO = load_model("pro_plus")


# ---- the wire -------------------------------------------------------------------------------------------
def test_crc_and_packet_match_the_spec_example_and_the_sdk():
    # e-manual, Protocol 2.0, PING to ID 1: FF FF FD 00 01 03 00 01 19 4E
    assert build_packet(1, INST_PING) == bytes.fromhex("FF FF FD 00 01 03 00 01 19 4E")
    ph = PacketHandler(2.0)
    rng = random.Random(0)
    for _ in range(200):
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 80)))
        assert crc16(data) == ph.updateCRC(0, list(data), len(data))


def test_byte_stuffing_round_trip_and_the_sdk_reads_a_stuffed_status():
    body = bytes([0x55, 0x00, 0xFF, 0xFF, 0xFD, 0x01, 0xFF, 0xFF, 0xFD, 0xFD])
    st = stuff(body)
    assert st.count(b"\xff\xff\xfd\xfd") == 2 and unstuff(st) == body
    pkt = status_packet(3, 0, bytes([0xFF, 0xFF, 0xFD, 0x07]))
    reader = PacketReader()
    out = reader.feed(b"\x00\x13garbage\xff" + pkt[:5]) + reader.feed(pkt[5:])
    assert len(out) == 1 and out[0].dxl_id == 3 and out[0].params == bytes([0, 0xFF, 0xFF, 0xFD, 0x07])
    bad = bytearray(pkt)
    bad[-1] ^= 0xFF
    assert reader.feed(bytes(bad)) == [] and reader.crc_errors == 1
    # the SDK's own unstuffing gives the same parameters
    rx = PacketHandler(2.0).removeStuffing(list(pkt))
    assert bytes(rx[8 : 8 + 5]) == bytes([0, 0xFF, 0xFF, 0xFD, 0x07]) and rx[4] == 3


def test_models_load_and_a_bad_model_is_refused():
    x = load_model("x_series")
    assert PRO.addr("goal_position") == 564 and x.addr("goal_position") == 116
    assert PRO.position_ticks_per_rad == pytest.approx(500000 / np.pi, rel=1e-6)
    with pytest.raises(ProtocolError, match="unknown servo model"):
        load_model("no_such_servo")
    with pytest.raises(ProtocolError):
        load_model("../etc/passwd")


# ---- the fake bus as a process ----------------------------------------------------------------------------
def FakeBusProcess(tmp_path, **kw):  # noqa: N802 - reads like the class it returns
    return FakeDynamixelProcess(
        tmp_path / "ttyDXL",
        control=tmp_path / "dxl_control",
        log_path=tmp_path / "fake_dynamixel.log",
        **{"speed": 4.0, **kw},
    )


def ticks_of(q):
    return [int(round(v * PRO.position_ticks_per_rad)) for v in q]


START = np.array([-0.5946, 0.0, -1.0744, -0.4804, 0.0, -0.2064])  # the mobile configuration


@pytest.fixture
def bus(tmp_path):
    b = FakeBusProcess(tmp_path, initial_ticks=ticks_of(START))
    yield b
    b.stop()


def make_arm(link, joints=None, **kw):
    joints = joints or [ServoJoint(n, i + 1) for i, n in enumerate(M.joint_names)]
    return DynamixelArm(joints, PRO, link, 1000000, M.lower, M.upper, M.velocity * 1.05, **kw)


def cycle(arm, until, timeout=15.0, follower=None):
    """Run bus cycles at ~50 Hz until ``until()`` holds (the driver's timer does this on the robot)."""

    def once():
        if follower is not None:
            follower.update(0.02 * 4)
        else:
            arm.step(0.02)
        time.sleep(0.01)
        return until()

    return wait_until(once, timeout, interval=0.0)


def raw_read(arm, dxl_id, name):
    """A register read over the arm's own port (the SDK's read, not the backend's)."""
    size = PRO.size(name)
    fn = {1: arm.ph.read1ByteTxRx, 2: arm.ph.read2ByteTxRx, 4: arm.ph.read4ByteTxRx}[size]
    for _ in range(5):
        v, res, _e = fn(arm.port, dxl_id, PRO.addr(name))
        if res == 0:
            return v
    raise AssertionError(f"no answer from {dxl_id}")


def test_connect_reads_positions_first_then_torque_on_and_nothing_jumps(bus):
    arm = make_arm(bus.link)
    arm.connect()
    assert arm.connected and arm.fault is None
    np.testing.assert_allclose(arm.read(), START, atol=1e-5)
    for j in arm.joints:
        assert raw_read(arm, j.dxl_id, "torque_enable") == 1
        goal = raw_read(arm, j.dxl_id, "goal_position")
        assert goal == raw_read(arm, j.dxl_id, "present_position")
        assert raw_read(arm, j.dxl_id, "profile_velocity") > 0
    n0 = arm.reads
    cycle(arm, lambda: arm.reads >= n0 + 20)
    np.testing.assert_allclose(arm.read(), START, atol=1e-5)


def test_direction_and_zero_offset_map_joint_angles_to_ticks(tmp_path):
    joints = [ServoJoint(n, i + 1, -1 if i % 2 else 1, 0.1 * i) for i, n in enumerate(M.joint_names)]
    ticks = [int(round((q - 0.1 * i) * (-1 if i % 2 else 1) * PRO.position_ticks_per_rad)) for i, q in enumerate(START)]
    b = FakeBusProcess(tmp_path, initial_ticks=ticks)
    try:
        arm = make_arm(b.link, joints)
        arm.connect()
        np.testing.assert_allclose(arm.read(), START, atol=1e-5)
        target = START + np.array([0.05, -0.05, 0.05, 0.05, -0.05, 0.05])
        arm.command(target)
        cycle(arm, lambda: np.max(np.abs(arm.read() - target)) < 1e-4)
        # joint 2 turns backwards (-1): its angle went down, its ticks up
        assert raw_read(arm, 2, "present_position") == arm.to_ticks(target)[1] > ticks[1]
    finally:
        b.stop()


def test_follows_a_trajectory_and_reports_velocity_and_current(bus):
    arm = make_arm(bus.link)
    arm.connect()
    limits = Limits(M.joint_names, M.lower, M.upper, M.velocity)
    end = START + np.array([0.2, 0.1, 0.15, -0.1, 0.1, 0.1])
    traj = accept_trajectory(
        M.joint_names, [START, (START + end) / 2, end], [0.0, 0.5, 1.0], limits, current=arm.read()
    )
    f = TrajectoryFollower(arm, tolerance=0.005)
    f.start(traj)
    seen = {"v": 0.0}

    def done():
        seen["v"] = max(seen["v"], float(np.max(np.abs(arm.velocity))))
        return not f.active

    cycle(arm, done, follower=f)
    np.testing.assert_allclose(arm.read(), end, atol=0.005)
    assert seen["v"] > 0.05 and np.all(arm.current > 0)


def test_missing_servo_at_start_is_named(tmp_path):
    b = FakeBusProcess(tmp_path, ids=(1, 2, 3, 4, 6))
    try:
        arm = make_arm(b.link)
        with pytest.raises(ServoFault, match=r"id 5 \(link_04__link_05\) not answering"):
            arm.connect()
        assert not arm.connected
    finally:
        b.stop()


def test_port_that_does_not_exist_is_a_clear_fault(tmp_path):
    arm = make_arm(str(tmp_path / "no_such_tty"))
    with pytest.raises(ServoFault, match="cannot open"):
        arm.connect()


def _moving(arm):
    """Connect and start a 2.4 s trajectory (0.6 s of wall time on the 4x fake); returns its end."""
    arm.connect()
    end = START + 0.3
    limits = Limits(M.joint_names, M.lower, M.upper, M.velocity)
    f = TrajectoryFollower(arm)
    f.start(accept_trajectory(M.joint_names, [START, end], [0.0, 2.4], limits, current=arm.read()))
    n0 = arm.reads
    cycle(arm, lambda: arm.reads > n0 + 3, follower=f)
    return end, f


def _holds(arm):
    """After a fault: the arm stays where it is for many cycles and a command moves nothing."""
    arm.command(START + 0.35)
    q0 = arm.read()
    n0 = arm.reads
    cycle(arm, lambda: arm.reads > n0 + 25 or (not arm.connected and arm.reads > n0))
    assert np.max(np.abs(arm.read() - q0)) < 0.01


def test_servo_dropping_off_the_bus_stops_the_arm(bus):
    arm = make_arm(bus.link, comm_timeout=0.2)
    end, f = _moving(arm)
    bus.send("drop 4")
    cycle(arm, lambda: arm.fault is not None, follower=f)
    assert "id 4 (link_03__link_04) not answering" in arm.fault
    assert np.max(np.abs(arm.read() - end)) > 0.05  # stopped on the way
    with pytest.raises(ServoFault, match="not answering"):
        arm.rearm()
    bus.send("restore 4")
    good = arm.reads - arm.failed_reads
    cycle(arm, lambda: arm.reads - arm.failed_reads > good + 3)
    _holds(arm)  # back on the bus: still holding until a new goal
    arm.rearm()
    assert arm.fault is None
    arm.command(START)
    cycle(arm, lambda: np.max(np.abs(arm.read() - START)) < 1e-3)


def test_hardware_error_stops_the_arm_until_rebooted_and_a_new_goal(bus):
    arm = make_arm(bus.link)
    end, f = _moving(arm)
    bus.send("error 2 overload")
    cycle(arm, lambda: arm.fault is not None, follower=f)
    assert "servo id 2 (link_01__link_02) hardware error overload" in arm.fault
    assert np.max(np.abs(arm.read() - end)) > 0.05
    assert raw_read(arm, 2, "torque_enable") == 0  # the servo's own shutdown
    for j in arm.joints:  # the others hold where they are
        assert raw_read(arm, j.dxl_id, "goal_position") == pytest.approx(
            raw_read(arm, j.dxl_id, "present_position"), abs=2500
        )
    _holds(arm)
    with pytest.raises(ServoFault, match="overload"):
        arm.rearm()
    bus.send("clear 2")
    cycle(arm, lambda: raw_read(arm, 2, "hardware_error_status") == 0)
    arm.step(0.0)
    arm.rearm()
    assert arm.fault is None and raw_read(arm, 2, "torque_enable") == 1


def test_garbled_bytes_are_survived_but_a_garbled_link_is_lost_communication(bus):
    arm = make_arm(bus.link, comm_timeout=0.3)
    arm.connect()
    bus.send("garble 40")
    cycle(arm, lambda: arm.failed_reads >= 1)
    n0 = arm.reads
    cycle(arm, lambda: arm.reads > n0 + 10)
    assert arm.fault is None  # one bad status packet is not a fault
    bus.send("garble 100000000")
    cycle(arm, lambda: arm.fault is not None)
    assert "communication lost" in arm.fault or "not answering" in arm.fault


def test_lost_port_faults_then_reconnects_and_waits_for_a_new_goal(bus):
    arm = make_arm(bus.link, reconnect_interval=0.1)
    end, f = _moving(arm)
    bus.send("close 1.0")
    cycle(arm, lambda: arm.fault is not None, follower=f)
    assert "lost" in arm.fault
    q_lost = arm.read()
    cycle(arm, lambda: arm.connected and arm.reconnects >= 1, timeout=20)
    assert arm.fault is not None  # back, holding, still latched
    _holds(arm)
    np.testing.assert_allclose(arm.read(), q_lost, atol=0.05)
    arm.rearm()
    assert arm.fault is None


def test_position_outside_the_urdf_limits_is_a_fault(bus):
    arm = make_arm(bus.link)
    arm.connect()
    beyond = M.upper[2] + 0.1
    bus.send(f"move 3 {int(round(beyond * PRO.position_ticks_per_rad))}")
    cycle(arm, lambda: arm.fault is not None)
    assert "link_02__link_03" in arm.fault and "outside its limits" in arm.fault
    with pytest.raises(ServoFault, match="outside its limits"):
        arm.rearm()


def test_quiet_port_handler_is_the_sdks(bus):
    p = QuietPortHandler(bus.link)
    assert p.openPort() and p.ser.timeout == 0.002
    model, res, _ = PacketHandler(2.0).ping(p, 1)
    assert res == 0 and model == PRO.model_number
    p.closePort()
