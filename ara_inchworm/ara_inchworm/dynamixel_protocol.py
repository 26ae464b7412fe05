"""DYNAMIXEL Protocol 2.0 on the wire, and the servo models' control tables.

Packet (ROBOTIS e-manual, Protocol 2.0): ``FF FF FD 00 | ID | LEN_L LEN_H | INST | PARAMS | CRC_L CRC_H``;
LEN counts INST + PARAMS + CRC after byte stuffing; a status packet's INST is 0x55 followed by an
ERROR byte (bit 7: hardware alert, bits 0-6: error number). Byte stuffing: inside INST..PARAMS every
``FF FF FD`` gets an extra ``FD``. CRC-16: polynomial 0x8005 (CRC-16/BUYPASS), over the header to the
last parameter, stuffed bytes included.

The host side talks through ROBOTIS's own ``dynamixel_sdk``; this module is what the fake servo bus
(``fake_dynamixel.py``) speaks, and the model YAMLs (``config/dynamixel_<model>.yaml``) both share.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml

from .paths import share_path

HEADER = bytes([0xFF, 0xFF, 0xFD, 0x00])
BROADCAST_ID = 0xFE

INST_PING = 0x01
INST_READ = 0x02
INST_WRITE = 0x03
INST_REBOOT = 0x08
INST_STATUS = 0x55
INST_SYNC_READ = 0x82
INST_SYNC_WRITE = 0x83

# status ERROR byte: error numbers (bits 0-6) and the hardware alert (bit 7)
ERR_RESULT_FAIL = 0x01
ERR_INSTRUCTION = 0x02
ERR_CRC = 0x03
ERR_DATA_RANGE = 0x04
ERR_DATA_LENGTH = 0x05
ERR_DATA_LIMIT = 0x06
ERR_ACCESS = 0x07
ERR_ALERT = 0x80

# Hardware Error Status bits (the same in the X and PRO+ series)
HW_INPUT_VOLTAGE = 0x01
HW_MOTOR_HALL = 0x02
HW_OVERHEATING = 0x04
HW_MOTOR_ENCODER = 0x08
HW_ELECTRICAL_SHOCK = 0x10
HW_OVERLOAD = 0x20
HW_BITS = {
    "input_voltage": HW_INPUT_VOLTAGE,
    "motor_hall": HW_MOTOR_HALL,
    "overheating": HW_OVERHEATING,
    "motor_encoder": HW_MOTOR_ENCODER,
    "electrical_shock": HW_ELECTRICAL_SHOCK,
    "overload": HW_OVERLOAD,
}


class ProtocolError(ValueError):
    """A malformed packet or an unknown servo model."""


def _crc_table() -> list[int]:
    table = []
    for i in range(256):
        crc = i << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return table


_CRC_TABLE = _crc_table()


def crc16(data: bytes) -> int:
    """CRC-16 of the Protocol 2.0 (polynomial 0x8005, initial value 0, no reflection)."""
    crc = 0
    for b in data:
        crc = ((crc << 8) ^ _CRC_TABLE[((crc >> 8) ^ b) & 0xFF]) & 0xFFFF
    return crc


def stuff(body: bytes) -> bytes:
    """Byte stuffing of INST..PARAMS: an ``FD`` after every ``FF FF FD`` (the header must not recur)."""
    out = bytearray()
    for b in body:
        out.append(b)
        if b == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def unstuff(body: bytes) -> bytes:
    """Inverse of :func:`stuff`: drop the ``FD`` after each ``FF FF FD``."""
    out = bytearray()
    i = 0
    while i < len(body):
        b = body[i]
        out.append(b)
        if (
            b == 0xFD
            and len(out) >= 3
            and out[-3] == 0xFF
            and out[-2] == 0xFF
            and i + 1 < len(body)
            and body[i + 1] == 0xFD
        ):
            i += 1  # the stuffed FD
        i += 1
    return bytes(out)


def build_packet(dxl_id: int, inst: int, params: bytes = b"") -> bytes:
    """A complete packet (header, stuffed INST + PARAMS, CRC)."""
    body = stuff(bytes([inst]) + bytes(params))
    length = len(body) + 2
    head = HEADER + bytes([dxl_id & 0xFF, length & 0xFF, (length >> 8) & 0xFF])
    pkt = head + body
    crc = crc16(pkt)
    return pkt + bytes([crc & 0xFF, crc >> 8])


def status_packet(dxl_id: int, error: int = 0, params: bytes = b"") -> bytes:
    """A status packet (INST 0x55, ERROR, PARAMS)."""
    return build_packet(dxl_id, INST_STATUS, bytes([error & 0xFF]) + bytes(params))


@dataclass
class Packet:
    """One received packet: id, instruction and unstuffed parameters."""

    dxl_id: int
    inst: int
    params: bytes


class PacketReader:
    """Reassembles packets from a byte stream: skips noise up to a header, checks length and CRC.

    ``feed(data)`` returns the complete packets; ``crc_errors`` / ``dropped`` count what was thrown away.
    """

    MAX_LEN = 1024

    def __init__(self) -> None:
        self.buf = bytearray()
        self.crc_errors = 0
        self.dropped = 0

    def feed(self, data: bytes) -> list[Packet]:
        self.buf.extend(data)
        out = []
        while True:
            i = self.buf.find(HEADER)
            if i < 0:
                keep = 3  # a header may be split over two reads
                self.dropped += max(0, len(self.buf) - keep)
                del self.buf[: -keep or None]
                return out
            if i > 0:
                self.dropped += i
                del self.buf[:i]
            if len(self.buf) < 7:
                return out
            length = self.buf[5] | (self.buf[6] << 8)
            if length < 3 or length > self.MAX_LEN:
                self.dropped += 1
                del self.buf[:1]
                continue
            total = 7 + length
            if len(self.buf) < total:
                return out
            pkt = bytes(self.buf[:total])
            crc = pkt[-2] | (pkt[-1] << 8)
            if crc16(pkt[:-2]) != crc:
                self.crc_errors += 1
                del self.buf[:1]  # resynchronise on the next header
                continue
            del self.buf[:total]
            body = unstuff(pkt[7:-2])
            out.append(Packet(pkt[4], body[0], body[1:]))


# ---- servo models ------------------------------------------------------------------------------------------
@dataclass
class ServoModel:
    """A servo series' control table (address, size per field) and its units, from its YAML."""

    name: str
    model_number: int
    position_ticks_per_rad: float  # [tick/rad]
    velocity_unit: float  # [rad/s] per register unit
    acceleration_unit: float  # [rad/s^2] per register unit
    current_unit: float  # [A] per register unit
    position_range: tuple[int, int]  # [tick]
    max_velocity: int  # [register unit]
    addresses: dict[str, tuple[int, int]] = field(default_factory=dict)

    def addr(self, name: str) -> int:
        return self.addresses[name][0]

    def size(self, name: str) -> int:
        return self.addresses[name][1]

    def span(self, names) -> tuple[int, int]:
        """(start address, length) of the block covering the fields ``names`` (one sync read)."""
        start = min(self.addr(n) for n in names)
        end = max(self.addr(n) + self.size(n) for n in names)
        return start, end - start


REQUIRED_FIELDS = (
    "model_number",
    "torque_enable",
    "hardware_error_status",
    "profile_acceleration",
    "profile_velocity",
    "goal_position",
    "present_current",
    "present_velocity",
    "present_position",
)


def model_path(name: str) -> Path:
    return share_path("config", f"dynamixel_{name}.yaml")


def load_model(name: str) -> ServoModel:
    """The model ``name`` from the installed ``config/dynamixel_<name>.yaml``; ProtocolError if unknown."""
    if not name.replace("_", "").isalnum():
        raise ProtocolError(f"servo model name {name!r} is not a plain name")
    p = model_path(name)
    if not p.exists():
        known = sorted(q.stem.removeprefix("dynamixel_") for q in p.parent.glob("dynamixel_*.yaml"))
        raise ProtocolError(f"unknown servo model {name!r} (known: {', '.join(known)})")
    try:
        d = yaml.safe_load(p.read_text())
        m = ServoModel(
            name=str(d["model"]),
            model_number=int(d["model_number"]),
            position_ticks_per_rad=float(d["position_ticks_per_rad"]),
            velocity_unit=float(d["velocity_unit"]),
            acceleration_unit=float(d["acceleration_unit"]),
            current_unit=float(d["current_unit"]),
            position_range=(int(d["position_range"][0]), int(d["position_range"][1])),
            max_velocity=int(d["max_velocity"]),
            addresses={k: (int(v[0]), int(v[1])) for k, v in d["addresses"].items()},
        )
    except (KeyError, TypeError, ValueError, IndexError, yaml.YAMLError) as exc:
        raise ProtocolError(f"{p}: malformed servo model ({exc})") from exc
    missing = [f for f in REQUIRED_FIELDS if f not in m.addresses]
    if missing:
        raise ProtocolError(f"{p}: control table lacks {missing}")
    return m


def to_signed(value: int, size: int) -> int:
    """A register's unsigned value as the signed integer it holds (two's complement of ``size`` bytes)."""
    bits = 8 * size
    return value - (1 << bits) if value & (1 << (bits - 1)) else value


def le_bytes(value: int, size: int) -> bytes:
    """``value`` (signed or not) as ``size`` little-endian bytes."""
    return int(value & ((1 << (8 * size)) - 1)).to_bytes(size, "little")
