"""rosbag2 (mcap storage) reading and writing through ``rosbags``: the core of ara-record / ara-replay.

No rclpy here: messages travel as CDR bytes (what DDS carries), so recording and replaying never
deserialise a point cloud. The only edit replay makes to a message is the optional re-stamp,
which patches the ``header.stamp`` bytes in place (every message type that starts with a
``std_msgs/Header`` has it at the same offset right after the 4-byte CDR encapsulation).

The bags are rosbag2 version 8 (what Jazzy's ``ros2 bag`` writes and reads), mcap storage, with
each topic's message definition and RIHS01 type hash, so ``ros2 bag info`` on a robot reads them.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

from ara_common.share import PackageShareError, package_share
from typing import Iterable, Iterator

from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

_CDR_HEADER = 4
_STAMP = struct.Struct("<iI")


class BagError(Exception):
    """A bag cannot be read or written (missing, corrupt, unknown message type, bad topic)."""


def _ara_msgs_dirs() -> list[Path]:
    try:
        d = package_share("ara_msgs", "msg")
    except PackageShareError:
        return []
    return [d] if d.is_dir() else []


_TYPESTORE = None


def typestore():
    """The Jazzy type store plus ``ara_msgs`` (read from its .msg files)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        ts = get_typestore(Stores.ROS2_JAZZY)
        for d in _ara_msgs_dirs()[:1]:
            types = {}
            for f in sorted(d.glob("*.msg")):
                types.update(get_types_from_msg(f.read_text(), f"ara_msgs/msg/{f.stem}"))
            ts.register(types)
        _TYPESTORE = ts
    return _TYPESTORE


def has_header(msgtype: str) -> bool:
    """Whether ``msgtype``'s first field is a ``std_msgs/msg/Header``."""
    ts = typestore()
    if msgtype not in ts.fielddefs:
        return False
    fields = ts.fielddefs[msgtype][1]
    return bool(fields) and fields[0][1][1:] == ("std_msgs/msg/Header",)


def restamp(data: bytes | memoryview, stamp_ns: int) -> bytes:
    """``data`` (CDR, little-endian, a type starting with a Header) with header.stamp set to ``stamp_ns``."""
    buf = bytearray(data)
    if len(buf) < _CDR_HEADER + _STAMP.size:
        raise BagError(f"message of {len(buf)} bytes is too short to hold a header")
    if buf[1] != 0x01:
        raise BagError("only little-endian CDR can be re-stamped")
    _STAMP.pack_into(buf, _CDR_HEADER, stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)
    return bytes(buf)


def header_stamp_ns(data: bytes | memoryview) -> int:
    """header.stamp (ns) of a CDR message whose type starts with a Header."""
    sec, nsec = _STAMP.unpack_from(bytes(data[: _CDR_HEADER + _STAMP.size]), _CDR_HEADER)
    return sec * 1_000_000_000 + nsec


class BagWriter:
    """Write CDR messages into a new rosbag2 directory (mcap)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"{self.path} already exists: a bag is never overwritten")
        self._writer = Writer(self.path, version=8, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections: dict[str, object] = {}
        self.counts: dict[str, int] = {}

    def add_topic(self, topic: str, msgtype: str) -> None:
        if topic in self._connections:
            return
        ts = typestore()
        if msgtype not in ts.types:
            raise BagError(f"unknown message type {msgtype} for {topic}")
        self._connections[topic] = self._writer.add_connection(topic, msgtype, typestore=ts)
        self.counts[topic] = 0

    def write(self, topic: str, stamp_ns: int, data: bytes | memoryview) -> None:
        conn = self._connections.get(topic)
        if conn is None:
            raise BagError(f"topic {topic} was not added")
        self._writer.write(conn, int(stamp_ns), bytes(data))
        self.counts[topic] += 1

    def write_message(self, topic: str, msgtype: str, stamp_ns: int, msg) -> None:
        """Serialise a rosbags message object and write it (used to make sample bags)."""
        self.add_topic(topic, msgtype)
        self.write(topic, stamp_ns, typestore().serialize_cdr(msg, msgtype))

    def close(self) -> None:
        self._writer.close()

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass(frozen=True)
class BagMessage:
    topic: str
    msgtype: str
    time_ns: int  # receive (log) time
    data: bytes


@dataclass(frozen=True)
class BagInfo:
    path: Path
    duration_s: float
    start_ns: int
    end_ns: int
    topics: dict  # topic -> (msgtype, count)
    storage: str

    def describe(self) -> str:
        lines = [
            f"bag {self.path} ({self.storage}): {self.duration_s:.2f} s, "
            f"{sum(c for _, c in self.topics.values())} messages"
        ]
        for t, (ty, c) in sorted(self.topics.items()):
            lines.append(f"  {t:40s} {ty:40s} {c}")
        return "\n".join(lines)


def _open(path: str | Path) -> Reader:
    path = Path(path)
    if not (path / "metadata.yaml").is_file():
        raise BagError(f"{path} is not a rosbag2 directory (no metadata.yaml)")
    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:  # noqa: BLE001 - rosbags raises many kinds; all mean 'unreadable'
        raise BagError(f"cannot open bag {path}: {exc}") from exc
    return reader


def bag_info(path: str | Path) -> BagInfo:
    """Topics, types, counts and duration of a bag."""
    reader = _open(path)
    try:
        topics = {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}
        storage = str(reader.metadata.get("storage_identifier", "")) if hasattr(reader, "metadata") else ""
        return BagInfo(Path(path), reader.duration * 1e-9, reader.start_time, reader.end_time, topics, storage)
    finally:
        reader.close()


def read_messages(
    path: str | Path, topics: Iterable[str] | None = None, start_offset_s: float = 0.0
) -> Iterator[BagMessage]:
    """The bag's messages in time order, optionally only ``topics``, skipping the first ``start_offset_s``."""
    reader = _open(path)
    try:
        wanted = set(topics) if topics else None
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        if wanted:
            missing = wanted - {c.topic for c in reader.connections}
            if missing:
                have = sorted({c.topic for c in reader.connections})
                raise BagError(f"topics {sorted(missing)} are not in {path} (it has {have})")
        t_from = reader.start_time + int(start_offset_s * 1e9)
        for conn, t, raw in reader.messages(connections=conns, start=t_from):
            yield BagMessage(conn.topic, conn.msgtype, t, bytes(raw))
    finally:
        reader.close()
