"""Framing and codecs of ara_magnet.protocol, property-based, and its agreement with the C header."""

import re
import struct
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ara_magnet import plant
from ara_magnet import protocol as p

REPO = Path(__file__).resolve().parents[2]
HEADER = REPO / "firmware" / "include" / "ara_protocol.h"
PLANT_H = REPO / "firmware" / "sim" / "plant.h"

frames = st.tuples(st.integers(0, 255), st.integers(0, 255), st.binary(max_size=p.MAX_PAYLOAD))


def _defines(path: Path) -> dict[str, str]:
    out = {}
    for line in path.read_text().splitlines():
        m = re.match(r"\s*#define\s+([A-Z][A-Z0-9_]+)\s+(\S+)", line)
        if m:
            out[m.group(1)] = m.group(2)
    return out


def test_header_constants_agree_with_python():
    defs = {k: v for k, v in _defines(HEADER).items() if k != "ARA_PROTOCOL_H"}
    assert len(defs) > 60
    for name, value in defs.items():
        py = name[len("ARA_") :]
        assert hasattr(p, py), f"{name} has no Python counterpart {py}"
        assert getattr(p, py) == int(value, 0), f"{name}={value} but protocol.{py}={getattr(p, py)}"


def test_plant_constants_agree_with_c_plant():
    defs = {k: v for k, v in _defines(PLANT_H).items() if k != "ARA_PLANT_H"}
    assert len(defs) >= 10
    for name, value in defs.items():
        py = name[len("PLANT_") :]
        py = re.sub(r"_(MM_S|MM|S|PWM|MV|RAD_S|M_S2|M|US)$", lambda m: "_" + m.group(1), py)
        cands = [py, py.rsplit("_", 1)[0]]
        attr = next((c for c in (py, *cands) if hasattr(plant, c)), None)
        assert attr is not None, f"{name} has no counterpart in ara_magnet.plant"
        assert getattr(plant, attr) == pytest.approx(float(value)), name


def test_crc_known_vector():
    # CRC-16/CCITT-FALSE check value of "123456789".
    assert p.crc16(b"123456789") == 0x29B1


@given(frames)
def test_roundtrip(fr):
    seq, t, payload = fr
    dec = p.FrameDecoder()
    out = dec.feed(p.encode_frame(seq, t, payload))
    assert out == [p.Frame(seq, t, payload)]
    assert dec.pending() == 0


@given(st.lists(frames, min_size=1, max_size=6), st.data())
def test_any_chunking_gives_the_same_frames(frs, data):
    stream = b"".join(p.encode_frame(*f) for f in frs)
    cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=8)))
    dec = p.FrameDecoder()
    got = []
    prev = 0
    for c in cuts + [len(stream)]:
        got += dec.feed(stream[prev:c])
        prev = c
    assert got == [p.Frame(*f) for f in frs]


@given(st.binary(max_size=300), frames, st.binary(max_size=300))
def test_resynchronises_after_garbage(pre, fr, post):
    dec = p.FrameDecoder()
    got = dec.feed(pre + p.encode_frame(*fr) + post)
    # The real frame is always found; anything else the garbage forms must carry a valid CRC.
    assert p.Frame(*fr) in got
    assert dec.stats.frames == len(got)


FLUSH = bytes(p.MAX_PAYLOAD + p.HEADER_LEN + p.CRC_LEN)  # no sync byte in it


@settings(max_examples=200)
@given(frames, st.integers(0, 1000), st.integers(1, 255))
def test_corrupted_frame_is_never_accepted(fr, pos, flip):
    raw = bytearray(p.encode_frame(*fr))
    raw[pos % len(raw)] ^= flip
    dec = p.FrameDecoder()
    got = dec.feed(bytes(raw))
    # A good frame after it is found once enough bytes followed to rule out the corrupted
    # frame's (possibly garbled, long) length.
    got += dec.feed(p.encode_frame(7, p.MSG_HEARTBEAT, b"") + FLUSH)
    assert p.Frame(*fr) not in got
    assert p.Frame(7, p.MSG_HEARTBEAT, b"") in got


@given(frames, st.integers(1, 40))
def test_truncated_frame_then_good_frames(fr, cut):
    raw = p.encode_frame(*fr)
    k = min(cut, len(raw))
    dec = p.FrameDecoder()
    assert dec.feed(raw[:-k]) == []
    following = p.encode_frame(1, 2, b"xy") + p.encode_frame(3, 4, b"") + FLUSH
    got = dec.feed(following)
    if following[:k] != raw[-k:]:
        assert p.Frame(*fr) not in got
    # else the next bytes are exactly the missing ones (e.g. the CRC's last byte equals the sync
    # byte, 1 in 256; hypothesis found fr=(1, 227, b'y\x99\xa8'), cut=1): the decoder has then seen
    # the whole, valid frame, and accepting it is right
    assert p.Frame(3, 4, b"") in got


def test_a_truncated_frame_completed_by_its_own_missing_byte_is_the_frame():
    fr = (1, 227, b"y\x99\xa8")
    raw = p.encode_frame(*fr)
    following = p.encode_frame(1, 2, b"xy") + p.encode_frame(3, 4, b"") + FLUSH
    assert raw[-1:] == following[:1]  # the case hypothesis found
    dec = p.FrameDecoder()
    assert dec.feed(raw[:-1]) == []
    got = dec.feed(following)
    assert got[0] == p.Frame(*fr) and p.Frame(3, 4, b"") in got


def test_length_over_max_is_rejected():
    bad = bytes((p.SYNC0, p.SYNC1, p.MAX_PAYLOAD + 1, 0, 0)) + bytes(p.MAX_PAYLOAD + 3)
    dec = p.FrameDecoder()
    assert dec.feed(bad + p.encode_frame(9, 9, b"ok")) == [p.Frame(9, 9, b"ok")]
    assert dec.stats.length_errors == 1
    with pytest.raises(p.ProtocolError):
        p.encode_frame(0, 0, bytes(p.MAX_PAYLOAD + 1))
    with pytest.raises(p.ProtocolError):
        p.encode_frame(256, 0, b"")


foot_st = st.builds(
    p.FootTelemetry,
    dist_um=st.tuples(st.integers(0, 65535), st.integers(0, 65535)),
    setpoint_um=st.integers(0, 65535),
    mode=st.integers(0, 255),
    requested_mode=st.integers(0, 255),
    faults=st.integers(0, 255),
    motor_out=st.tuples(st.integers(-255, 255), st.integers(-255, 255)),
)
tel_st = st.builds(
    p.Telemetry,
    t_ms=st.integers(0, 2**32 - 1),
    feet=st.tuples(foot_st, foot_st),
    encoders=st.tuples(*[st.integers(-(2**31), 2**31 - 1)] * 4),
    gyro_z_mrad_s=st.integers(-32768, 32767),
    accel_cm_s2=st.tuples(*[st.integers(-32768, 32767)] * 3),
    faults=st.integers(0, 65535),
    rx_crc_errors=st.integers(0, 65535),
    rx_dropped_bytes=st.integers(0, 65535),
    rx_frames=st.integers(0, 65535),
)


@given(tel_st)
def test_telemetry_roundtrip(t):
    raw = p.encode_telemetry(t)
    assert len(raw) == p.TELEMETRY_LEN
    assert p.decode_telemetry(raw) == t


def test_payload_codecs_and_errors():
    assert p.decode_set_magnet(p.encode_set_magnet(1, 0, 1500)) == (1, 0, 1500)
    assert p.decode_set_wheels(p.encode_set_wheels((1.4, -2, 40000, -40000))) == (1, -2, 32767, -32768)
    pid, val = p.decode_param(p.encode_param_set(p.PARAM_KP, 40.0))
    assert (pid, val) == (p.PARAM_KP, 40.0)
    assert p.decode_ack(p.encode_ack(p.Ack(5, 3, p.ACK_INTERLOCK, 1))).reason == "interlock"
    h = p.HelloReply(1, 250, 16)
    assert p.decode_hello_reply(p.encode_hello_reply(h)) == h
    for bad in (
        lambda: p.encode_set_magnet(2, 0),
        lambda: p.encode_set_magnet(0, 2),
        lambda: p.encode_set_magnet(0, 0, 6000),
        lambda: p.decode_telemetry(b"\0" * 10),
        lambda: p.decode_ack(b"\0"),
        lambda: p.decode_param(b""),
    ):
        with pytest.raises(p.ProtocolError):
            bad()


def test_seq_counter_skips_zero():
    c = p.SeqCounter()
    seen = [c.next() for _ in range(600)]
    assert 0 not in seen and max(seen) == 255 and seen[255] == 1


def test_adc_distance_conversion_matches_firmware_integer_math():
    assert plant.counts_to_um(plant.adc_counts(500.0)) == 0
    assert abs(plant.counts_to_um(plant.adc_counts(900.0)) - 1000) <= 13
    assert plant.counts_to_um(1023) == p.DIST_INVALID
    # the integer formula never overflows 32 bits on the AVR
    assert 1023 * 78125 < 2**31
    assert struct.calcsize("<I") == 4
