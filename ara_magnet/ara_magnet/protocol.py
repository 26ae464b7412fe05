"""The ARA serial protocol (firmware/PROTOCOL.md): framing, CRC and message codecs.

Pure Python, no rclpy. The constants mirror ``firmware/include/ara_protocol.h``; a test parses
that header and checks that every value here agrees with it.

A frame is ``A5 5A len seq type payload[len] crc16_le`` where the CRC-16/CCITT-FALSE covers
``len seq type payload``. :class:`FrameDecoder` resynchronises on garbage: it drops bytes up to
the next sync pair, and on a bad length or CRC it drops only the first sync byte, so that a real
frame hidden inside a corrupted one is still found.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from ara_common.enums import Foot, MagnetMode

# ---- link ----------------------------------------------------------------------------------
PROTO_VERSION = 1
BAUD = 115200
SYNC0 = 0xA5
SYNC1 = 0x5A
HEADER_LEN = 5
CRC_LEN = 2
CRC_POLY = 0x1021
CRC_INIT = 0xFFFF
MAX_PAYLOAD = 96
WATCHDOG_MS = 250
TELEMETRY_PERIOD_MS = 16

# ---- message types -------------------------------------------------------------------------
MSG_HELLO = 0x01
MSG_HEARTBEAT = 0x02
MSG_SET_MAGNET = 0x03
MSG_SET_WHEELS = 0x04
MSG_PARAM_GET = 0x05
MSG_PARAM_SET = 0x06
MSG_RESET = 0x07
MSG_HELLO_REPLY = 0x81
MSG_ACK = 0x82
MSG_TELEMETRY = 0x83
MSG_PARAM_VALUE = 0x84

TELEMETRY_LEN = 62
HELLO_REPLY_LEN = 4
ACK_LEN = 4

# ---- ack status ----------------------------------------------------------------------------
ACK_OK = 0
ACK_INTERLOCK = 1
ACK_BAD_ARG = 2
ACK_BAD_VERSION = 3
ACK_UNKNOWN_TYPE = 4
ACK_FAULT = 5
ACK_NO_HELLO = 6
ACK_NAMES = {
    ACK_OK: "ok",
    ACK_INTERLOCK: "interlock",
    ACK_BAD_ARG: "bad argument",
    ACK_BAD_VERSION: "bad version",
    ACK_UNKNOWN_TYPE: "unknown type",
    ACK_FAULT: "fault",
    ACK_NO_HELLO: "no handshake",
}

# ---- feet and modes ------------------------------------------------------------------------
# The same codes as ara_msgs/MagnetState (ara_common.enums, pinned to the messages by its tests).
FOOT_FRONT = Foot.FRONT
FOOT_REAR = Foot.REAR
MODE_UNTOUCHED = MagnetMode.UNTOUCHED
MODE_TOUCHED = MagnetMode.TOUCHED
MODE_MOVING = MagnetMode.MOVING
MODE_FAULT = MagnetMode.FAULT
MODE_NONE = 0xFF
MODE_NAMES = {
    MODE_UNTOUCHED: "UNTOUCHED",
    MODE_TOUCHED: "TOUCHED",
    MODE_MOVING: "MOVING",
    MODE_FAULT: "FAULT",
    MODE_NONE: "NONE",
}
SETPOINT_DEFAULT = 0xFFFF
UNTOUCHED_SETPOINT_UM = 1000
TOUCHED_SETPOINT_UM = 0
MAX_SETPOINT_UM = 5000
DIST_INVALID = 0xFFFF
REACHED_TOL_UM = 50
REACHED_HOLD_MS = 60
TOUCH_TOL_UM = 30

FOOT_FAULT_STALL = 0x01
FOOT_FAULT_SENSOR = 0x02
FOOT_FAULT_INJECTED = 0x80
FAULT_WATCHDOG = 0x0001
FAULT_IMU = 0x0002
FAULT_NO_HELLO = 0x0004

PARAM_KP = 0
PARAM_KI = 1
PARAM_KD = 2
PARAM_TILT_KP = 3
PARAM_WHEEL_KP = 4
PARAM_WHEEL_KI = 5
PARAM_DEADBAND_PWM = 6
PARAM_COUNT = 7
PARAM_NAMES = {
    PARAM_KP: "kp",
    PARAM_KI: "ki",
    PARAM_KD: "kd",
    PARAM_TILT_KP: "tilt_kp",
    PARAM_WHEEL_KP: "wheel_kp",
    PARAM_WHEEL_KI: "wheel_ki",
    PARAM_DEADBAND_PWM: "deadband_pwm",
}

ENCODER_CPR = 360
PID_PERIOD_US = 2000
WHEEL_PERIOD_MS = 10
DIST_MV_AT_0 = 500
DIST_UV_PER_UM = 400
DIST_RANGE_UM = 10000
DIST_OOR_MV = 4900
GYRO_MV_AT_0 = 2500
GYRO_URAD_S_PER_MV = 4000
ACC_MV_AT_0 = 2500
ACC_UM_S2_PER_MV = 20000


class ProtocolError(ValueError):
    """A payload that does not decode (wrong length, out-of-range field)."""


def _make_table() -> list[int]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ CRC_POLY) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return table


_CRC_TABLE = _make_table()


def crc16(data: bytes, crc: int = CRC_INIT) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor)."""
    tbl = _CRC_TABLE
    for b in data:
        crc = ((crc << 8) & 0xFFFF) ^ tbl[((crc >> 8) ^ b) & 0xFF]
    return crc


@dataclass(frozen=True)
class Frame:
    """One decoded frame: sequence number, message type and raw payload."""

    seq: int
    type: int
    payload: bytes


def encode_frame(seq: int, msg_type: int, payload: bytes = b"") -> bytes:
    """Frame ``payload`` as message ``msg_type`` with sequence number ``seq`` (0..255)."""
    if not 0 <= seq <= 255 or not 0 <= msg_type <= 255:
        raise ProtocolError(f"seq {seq} / type {msg_type} out of byte range")
    if len(payload) > MAX_PAYLOAD:
        raise ProtocolError(f"payload of {len(payload)} bytes exceeds {MAX_PAYLOAD}")
    body = bytes((len(payload), seq, msg_type)) + bytes(payload)
    return bytes((SYNC0, SYNC1)) + body + struct.pack("<H", crc16(body))


@dataclass
class DecoderStats:
    """What the decoder threw away, for diagnostics."""

    frames: int = 0
    crc_errors: int = 0
    length_errors: int = 0
    dropped_bytes: int = 0


class FrameDecoder:
    """Incremental frame decoder: feed it bytes in any chunking, get whole frames back."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self.stats = DecoderStats()

    def feed(self, data: bytes) -> list[Frame]:
        """Append ``data`` and return every complete, valid frame found so far."""
        buf = self._buf
        buf.extend(data)
        out: list[Frame] = []
        st = self.stats
        while True:
            i = buf.find(b"\xa5\x5a")
            if i < 0:
                # Keep a trailing SYNC0: it may be the first half of the next sync pair.
                keep = 1 if buf and buf[-1] == SYNC0 else 0
                st.dropped_bytes += len(buf) - keep
                del buf[: len(buf) - keep]
                break
            if i:
                st.dropped_bytes += i
                del buf[:i]
            if len(buf) < HEADER_LEN:
                break
            n = buf[2]
            if n > MAX_PAYLOAD:
                st.length_errors += 1
                st.dropped_bytes += 1
                del buf[:1]
                continue
            total = HEADER_LEN + n + CRC_LEN
            if len(buf) < total:
                break
            body = bytes(buf[2 : HEADER_LEN + n])
            (crc,) = struct.unpack_from("<H", buf, HEADER_LEN + n)
            if crc != crc16(body):
                st.crc_errors += 1
                st.dropped_bytes += 1
                del buf[:1]
                continue
            out.append(Frame(seq=buf[3], type=buf[4], payload=bytes(buf[HEADER_LEN : HEADER_LEN + n])))
            st.frames += 1
            del buf[:total]
        return out

    def pending(self) -> int:
        """Bytes buffered waiting for the rest of a frame."""
        return len(self._buf)


# ---- payloads ------------------------------------------------------------------------------
@dataclass
class FootTelemetry:
    """One foot's part of a telemetry frame, in protocol units (micrometres, PWM counts)."""

    dist_um: tuple[int, int]
    setpoint_um: int
    mode: int
    requested_mode: int
    faults: int
    motor_out: tuple[int, int]

    @property
    def on_surface(self) -> bool:
        """Both side sensors in range: the foot is over steel."""
        return DIST_INVALID not in self.dist_um

    @property
    def gap_um(self) -> float | None:
        """Mean gap of the two sides, None when either sensor is out of range."""
        if not self.on_surface:
            return None
        return 0.5 * (self.dist_um[0] + self.dist_um[1])


@dataclass
class Telemetry:
    """A decoded telemetry frame (firmware -> host, ``MSG_TELEMETRY``)."""

    t_ms: int
    feet: tuple[FootTelemetry, FootTelemetry]
    encoders: tuple[int, int, int, int]
    gyro_z_mrad_s: int
    accel_cm_s2: tuple[int, int, int]
    faults: int
    rx_crc_errors: int
    rx_dropped_bytes: int
    rx_frames: int


_FOOT_FMT = "HHHBBBhh"
_TELEM = struct.Struct("<I" + _FOOT_FMT * 2 + "4i4hH3H")
assert _TELEM.size == TELEMETRY_LEN


def encode_telemetry(t: Telemetry) -> bytes:
    """Pack a :class:`Telemetry` into its payload bytes."""
    vals: list[int] = [t.t_ms & 0xFFFFFFFF]
    for f in t.feet:
        vals += [
            f.dist_um[0],
            f.dist_um[1],
            f.setpoint_um,
            f.mode,
            f.requested_mode,
            f.faults,
            f.motor_out[0],
            f.motor_out[1],
        ]
    vals += list(t.encoders) + [t.gyro_z_mrad_s] + list(t.accel_cm_s2)
    vals += [t.faults, t.rx_crc_errors & 0xFFFF, t.rx_dropped_bytes & 0xFFFF, t.rx_frames & 0xFFFF]
    try:
        return _TELEM.pack(*vals)
    except struct.error as exc:
        raise ProtocolError(f"telemetry field out of range: {exc}") from exc


def decode_telemetry(payload: bytes) -> Telemetry:
    """Unpack a telemetry payload; raises :class:`ProtocolError` on a wrong length."""
    if len(payload) != TELEMETRY_LEN:
        raise ProtocolError(f"telemetry payload of {len(payload)} bytes, expected {TELEMETRY_LEN}")
    v = _TELEM.unpack(payload)
    feet = []
    for k in range(2):
        o = 1 + 8 * k
        feet.append(
            FootTelemetry(
                dist_um=(v[o], v[o + 1]),
                setpoint_um=v[o + 2],
                mode=v[o + 3],
                requested_mode=v[o + 4],
                faults=v[o + 5],
                motor_out=(v[o + 6], v[o + 7]),
            )
        )
    return Telemetry(
        t_ms=v[0],
        feet=(feet[0], feet[1]),
        encoders=tuple(v[17:21]),
        gyro_z_mrad_s=v[21],
        accel_cm_s2=tuple(v[22:25]),
        faults=v[25],
        rx_crc_errors=v[26],
        rx_dropped_bytes=v[27],
        rx_frames=v[28],
    )


@dataclass(frozen=True)
class Ack:
    """The firmware's answer to a command frame."""

    seq: int
    msg_type: int
    status: int
    detail: int = 0

    @property
    def ok(self) -> bool:
        """The command was accepted."""
        return self.status == ACK_OK

    @property
    def reason(self) -> str:
        """The status in words (``'interlock'``, ``'fault'``, ...)."""
        return ACK_NAMES.get(self.status, f"status {self.status}")


def encode_ack(a: Ack) -> bytes:
    """Payload of ``MSG_ACK``."""
    return bytes((a.seq & 0xFF, a.msg_type & 0xFF, a.status & 0xFF, a.detail & 0xFF))


def decode_ack(payload: bytes) -> Ack:
    """Unpack an ``MSG_ACK`` payload; raises :class:`ProtocolError` on a wrong length."""
    if len(payload) != ACK_LEN:
        raise ProtocolError(f"ack payload of {len(payload)} bytes, expected {ACK_LEN}")
    return Ack(payload[0], payload[1], payload[2], payload[3])


@dataclass(frozen=True)
class HelloReply:
    """The firmware's answer to HELLO: its protocol version, watchdog and telemetry period."""

    version: int
    watchdog_ms: int
    telemetry_period_ms: int


def encode_hello_reply(h: HelloReply) -> bytes:
    """Payload of ``MSG_HELLO_REPLY``."""
    return struct.pack("<BHB", h.version, h.watchdog_ms, h.telemetry_period_ms)


def decode_hello_reply(payload: bytes) -> HelloReply:
    """Unpack a ``MSG_HELLO_REPLY`` payload; raises :class:`ProtocolError` on a wrong length."""
    if len(payload) != HELLO_REPLY_LEN:
        raise ProtocolError(f"hello reply of {len(payload)} bytes, expected {HELLO_REPLY_LEN}")
    return HelloReply(*struct.unpack("<BHB", payload))


def encode_hello(version: int = PROTO_VERSION) -> bytes:
    """Payload of ``MSG_HELLO``: the host's protocol version."""
    return bytes((version & 0xFF,))


def encode_set_magnet(foot: int, mode: int, setpoint_um: int = SETPOINT_DEFAULT) -> bytes:
    """Payload of ``MSG_SET_MAGNET``; ``setpoint_um`` = SETPOINT_DEFAULT for the mode's standard."""
    if foot not in (FOOT_FRONT, FOOT_REAR):
        raise ProtocolError(f"foot {foot} is neither FRONT (0) nor REAR (1)")
    if mode not in (MODE_UNTOUCHED, MODE_TOUCHED):
        raise ProtocolError(f"mode {mode} is neither UNTOUCHED (0) nor TOUCHED (1)")
    if setpoint_um != SETPOINT_DEFAULT and not 0 <= setpoint_um <= MAX_SETPOINT_UM:
        raise ProtocolError(f"setpoint {setpoint_um} um outside 0..{MAX_SETPOINT_UM}")
    return struct.pack("<BBH", foot, mode, setpoint_um)


def decode_set_magnet(payload: bytes) -> tuple[int, int, int]:
    """(foot, mode, setpoint_um) of a ``MSG_SET_MAGNET`` payload."""
    if len(payload) != 4:
        raise ProtocolError(f"set_magnet payload of {len(payload)} bytes, expected 4")
    return struct.unpack("<BBH", payload)


def encode_set_wheels(mrad_s: tuple[int, int, int, int]) -> bytes:
    """Payload of ``MSG_SET_WHEELS``: FL FR RL RR wheel speeds in mrad/s (clamped to int16)."""
    vals = [max(-32768, min(32767, int(round(v)))) for v in mrad_s]
    if len(vals) != 4:
        raise ProtocolError("set_wheels needs four wheel speeds")
    return struct.pack("<4h", *vals)


def decode_set_wheels(payload: bytes) -> tuple[int, int, int, int]:
    """FL FR RL RR wheel speeds [mrad/s] of a ``MSG_SET_WHEELS`` payload."""
    if len(payload) != 8:
        raise ProtocolError(f"set_wheels payload of {len(payload)} bytes, expected 8")
    return struct.unpack("<4h", payload)


def encode_param_set(pid: int, value: float) -> bytes:
    """Payload of ``MSG_PARAM_SET`` / ``MSG_PARAM_VALUE``: id and float32 value."""
    return struct.pack("<Bf", pid, value)


def decode_param(payload: bytes) -> tuple[int, float]:
    """Payload of PARAM_SET or PARAM_VALUE: (id, value)."""
    if len(payload) != 5:
        raise ProtocolError(f"param payload of {len(payload)} bytes, expected 5")
    return struct.unpack("<Bf", payload)


def encode_param_get(pid: int) -> bytes:
    """Payload of ``MSG_PARAM_GET``."""
    return bytes((pid & 0xFF,))


@dataclass
class SeqCounter:
    """Host-side sequence numbers: 1..255 then wraps to 1 (0 is never sent, so a zeroed
    buffer can never look like an acknowledgement of a real command)."""

    value: int = 0

    def next(self) -> int:
        """The next sequence number."""
        self.value = self.value % 255 + 1
        return self.value
