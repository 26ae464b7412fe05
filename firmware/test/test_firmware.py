"""The firmware build (warnings as errors, size), and its portable C++ modules (framing, magnet
control) driven through ctypes against the Python side (protocol.py, the fake's FirmwareModel)."""

from __future__ import annotations

import ctypes
import random
import re
import subprocess
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ara_magnet import plant as pl
from ara_magnet import protocol as p
from ara_magnet.firmware_model import FirmwareModel

FW = Path(__file__).resolve().parents[1]
BUILD = FW / "build"


def _make(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(["make", "-s", "-C", str(FW), *args], capture_output=True, text=True, check=check)


@pytest.fixture(scope="module")
def built():
    # Incremental: nothing to do when `make setup` already built it.
    r = _make("all", check=False)
    assert r.returncode == 0, r.stdout + r.stderr
    return BUILD


@pytest.fixture(scope="module")
def lib(built):
    so = ctypes.CDLL(str(built / "libara_host.so"))
    so.dec_new.restype = ctypes.c_void_p
    so.dec_feed.argtypes = [ctypes.c_void_p, ctypes.c_uint8, ctypes.c_char_p]
    so.dec_more.argtypes = [ctypes.c_void_p, ctypes.c_char_p]
    so.dec_stats.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint16)]
    so.dec_free.argtypes = [ctypes.c_void_p]
    so.host_adc_to_um.restype = ctypes.c_uint16
    so.host_crc16.restype = ctypes.c_uint16
    so.host_crc16.argtypes = [ctypes.c_char_p, ctypes.c_uint8]
    so.foot_new.restype = ctypes.c_void_p
    so.foot_free.argtypes = [ctypes.c_void_p]
    so.foot_set_dist.argtypes = [ctypes.c_void_p, ctypes.c_uint16, ctypes.c_uint16]
    so.host_foot_tick.argtypes = [ctypes.c_void_p, ctypes.c_uint8]
    so.host_foot_command.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint8, ctypes.c_uint16]
    so.host_foot_command.restype = ctypes.c_uint8
    so.foot_get.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_int32)]
    return so


def test_build_is_incremental_and_fits(built):
    assert (built / "ara_firmware.elf").exists() and (built / "ara_sim").exists()
    # up to date after a build: `make -q` says there is nothing to do
    assert _make("-q", "all", check=False).returncode == 0
    out = subprocess.run(
        ["avr-size", "--mcu=atmega2560", "-C", str(built / "ara_firmware.elf")],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    flash = int(re.search(r"Program:\s+(\d+)", out).group(1))
    data = int(re.search(r"Data:\s+(\d+)", out).group(1))
    assert 4000 < flash < 64 * 1024, out
    assert data < 4096, out  # half the Mega's 8 KB SRAM: the rest is stack


def test_warnings_are_errors(built, tmp_path):
    flags = _make("print-CXXFLAGS_AVR").stdout.split()
    assert "-Werror" in flags and "-Wall" in flags
    bad = tmp_path / "bad.cpp"
    bad.write_text("int f(int a) { int unused; return a; }\n")
    r = subprocess.run(
        ["avr-g++", *flags, "-c", str(bad), "-o", str(tmp_path / "bad.o")], capture_output=True, text=True, cwd=FW
    )
    assert r.returncode != 0 and "unused" in r.stderr


def _c_decode(lib, data: bytes):
    d = lib.dec_new()
    buf = ctypes.create_string_buffer(3 + p.MAX_PAYLOAD)
    frames = []
    try:
        for b in data:
            if lib.dec_feed(d, b, buf):
                while True:
                    raw = buf.raw
                    frames.append(p.Frame(raw[0], raw[1], raw[3 : 3 + raw[2]]))
                    if not lib.dec_more(d, buf):
                        break
        st = (ctypes.c_uint16 * 3)()
        lib.dec_stats(d, st)
        return frames, tuple(st)
    finally:
        lib.dec_free(d)


chunks = st.one_of(
    st.tuples(st.integers(0, 255), st.integers(0, 255), st.binary(max_size=p.MAX_PAYLOAD)).map(
        lambda f: p.encode_frame(*f)
    ),
    st.binary(max_size=40),
    st.tuples(
        st.tuples(st.integers(0, 255), st.integers(0, 255), st.binary(max_size=30)),
        st.integers(0, 200),
        st.integers(1, 255),
    ).map(
        lambda a: bytes(
            b ^ (a[2] if i == a[1] % (len(a[0][2]) + 7) else 0) for i, b in enumerate(p.encode_frame(*a[0]))
        )
    ),
    st.tuples(st.integers(0, 255), st.binary(max_size=30)).map(lambda a: p.encode_frame(a[0], 3, a[1])[:-2]),
)


@settings(max_examples=150, deadline=None)
@given(st.lists(chunks, max_size=12))
def test_c_decoder_agrees_with_python(lib, parts):
    data = b"".join(parts)
    frames, (crc, dropped, good) = _c_decode(lib, data)
    dec = p.FrameDecoder()
    py = dec.feed(data)
    assert frames == py
    assert good == dec.stats.frames
    assert crc == dec.stats.crc_errors + dec.stats.length_errors
    # Python also counts the bytes it discards at the very end of the stream (no sync there);
    # the C decoder only counts a byte once it is known not to start a frame.
    assert dropped <= dec.stats.dropped_bytes


def test_crc_and_adc_conversion_agree(lib):
    assert lib.host_crc16(b"123456789", 9) == 0x29B1 == p.crc16(b"123456789")
    for c in range(1024):
        assert lib.host_adc_to_um(c) == pl.counts_to_um(c), c


def _foot(lib, f):
    out = (ctypes.c_int32 * 6)()
    lib.foot_get(f, out)
    return tuple(out)


def test_magnet_controller_lockstep_with_python_model(lib):
    """The fake's Python controller and the firmware's C++ give the same outputs on one plant."""
    model = FirmwareModel()
    plant = pl.RobotPlant(seed=11)
    cf = [lib.foot_new(), lib.foot_new()]
    rng = random.Random(4)
    script = {
        0: (0, p.MODE_UNTOUCHED, p.SETPOINT_DEFAULT),
        600: (0, p.MODE_TOUCHED, p.SETPOINT_DEFAULT),
        900: (1, p.MODE_UNTOUCHED, 2500),
        1400: (0, p.MODE_UNTOUCHED, 1800),
    }
    mismatch = 0
    try:
        for tick in range(2000):
            dists = []
            for a in plant.arrays:
                dists.append([pl.counts_to_um(pl.adc_counts(a.sensor_mv(s, rng))) for s in range(2)])
            for k in range(2):
                model.feet[k].dist = list(dists[k])
                lib.foot_set_dist(cf[k], *dists[k])
            if tick in script:
                foot, mode, sp = script[tick]
                st_c = lib.host_foot_command(cf[foot], cf[1 - foot], mode, sp)
                ack = model.receive(p.encode_frame(1, p.MSG_HELLO, p.encode_hello()), 0)
                ack = model.receive(p.encode_frame(2, p.MSG_SET_MAGNET, p.encode_set_magnet(foot, mode, sp)), 0)
                assert st_c == p.ACK_OK and p.decode_ack(p.FrameDecoder().feed(ack)[0].payload).ok
            model.tick_pid(2)
            for k in range(2):
                lib.host_foot_tick(cf[k], 2)
            outs = []
            for k in range(2):
                c = _foot(lib, cf[k])
                m = model.feet[k]
                assert c[0] == m.mode and c[1] == m.requested and c[2] == m.setpoint_um, (tick, k, c)
                assert c[3] == m.faults
                if abs(c[4] - m.out[0]) > 1 or abs(c[5] - m.out[1]) > 1:
                    mismatch += 1
                outs.append((c[4], c[5]))
            for _ in range(20):
                plant.step(outs, [0, 0, 0, 0], 1e-4)
        assert mismatch <= 5  # float32 (C) vs float64 (Python) rounding at a truncation edge
        assert abs(sum(plant.arrays[0].gap_mm) / 2 - 1.8) < 0.06
        assert abs(sum(plant.arrays[1].gap_mm) / 2 - 2.5) < 0.06
    finally:
        for f in cf:
            lib.foot_free(f)


def test_interlock_in_the_c_controller(lib):
    a, b = lib.foot_new(), lib.foot_new()
    try:
        lib.foot_set_dist(a, 0, 0)
        lib.foot_set_dist(b, p.DIST_INVALID, p.DIST_INVALID)
        assert lib.host_foot_command(a, b, p.MODE_UNTOUCHED, p.SETPOINT_DEFAULT) == p.ACK_INTERLOCK
        assert lib.host_foot_command(a, b, p.MODE_UNTOUCHED, 300) == p.ACK_INTERLOCK
        assert lib.host_foot_command(a, b, p.MODE_TOUCHED, p.SETPOINT_DEFAULT) == p.ACK_OK
        assert lib.host_foot_command(a, b, 7, p.SETPOINT_DEFAULT) == p.ACK_BAD_ARG
        assert lib.host_foot_command(a, b, p.MODE_UNTOUCHED, 9000) == p.ACK_BAD_ARG
        lib.foot_set_dist(b, 0, p.DIST_INVALID)  # one sensor off the steel is not on a surface
        assert lib.host_foot_command(a, b, p.MODE_UNTOUCHED, p.SETPOINT_DEFAULT) == p.ACK_INTERLOCK
        lib.foot_set_dist(b, 10, 5000)
        assert lib.host_foot_command(a, b, p.MODE_UNTOUCHED, p.SETPOINT_DEFAULT) == p.ACK_OK
        # an uncommanded array is never driven
        c = lib.foot_new()
        lib.foot_set_dist(c, 2000, 2000)
        lib.host_foot_tick(c, 2)
        assert _foot(lib, c)[4:] == (0, 0)
        lib.foot_free(c)
    finally:
        lib.foot_free(a)
        lib.foot_free(b)
