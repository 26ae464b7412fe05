"""Replay timing and topic mapping (the core of ``ara-replay``; no rclpy).

Messages are published at ``t_wall = t_start + (t_bag - t_first) / rate``, like ``ros2 bag
play``. The loop sleeps until each message's time instead of a fixed period, so a slow publish
(a large cloud) delays only that message and the schedule catches up; it never drifts.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Iterable, Iterator

from ara_bringup.bag import BagMessage, has_header, restamp

DEFAULT_TOPICS = ("points", "image", "camera_info", "odom", "magnet_state", "surface_assessment", "robot_mode")


class ReplayError(ValueError):
    """Bad replay options (rate, remap syntax, offset)."""


def parse_remaps(remaps: Iterable[str]) -> dict[str, str]:
    """``["FROM:=TO", ...]`` -> ``{FROM: TO}``; names are used as written (absolute or relative)."""
    out = {}
    for r in remaps:
        if ":=" not in r:
            raise ReplayError(f"remap {r!r} must be FROM:=TO")
        src, dst = r.split(":=", 1)
        src, dst = src.strip(), dst.strip()
        if not src or not dst:
            raise ReplayError(f"remap {r!r} must be FROM:=TO with both names")
        out[src] = dst
    return out


def map_topic(topic: str, remaps: dict[str, str]) -> str:
    """A recorded topic name after the remaps (matched with or without the leading '/')."""
    if topic in remaps:
        return remaps[topic]
    alt = topic[1:] if topic.startswith("/") else "/" + topic
    return remaps.get(alt, topic)


@dataclass
class ReplayStats:
    published: int = 0
    loops: int = 0
    per_topic: dict = field(default_factory=dict)
    max_lateness_s: float = 0.0


def play(
    messages: Callable[[], Iterator[BagMessage]],
    publish: Callable[[str, BagMessage, bytes], None],
    *,
    rate: float = 1.0,
    loop: bool = False,
    restamp_headers: bool = True,
    now_ns: Callable[[], int] = time.time_ns,
    monotonic: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
    should_stop: Callable[[], bool] = lambda: False,
    progress: Callable[[ReplayStats, float], None] | None = None,
    progress_period_s: float = 1.0,
) -> ReplayStats:
    """Publish every message of ``messages()`` on its schedule; return the counts.

    ``publish(topic, message, data)`` gets the recorded topic and the bytes to send (re-stamped
    to the publish time when ``restamp_headers`` and the type has a header). ``messages`` is a
    factory, called again for each ``loop``.
    """
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and 0.01 <= rate <= 100.0):
        raise ReplayError(f"rate must be in [0.01, 100], got {rate!r}")
    stats = ReplayStats()
    headers: dict[str, bool] = {}
    last_progress = monotonic()
    while True:
        t_first = None
        t_start = monotonic()
        for msg in messages():
            if should_stop():
                return stats
            if t_first is None:
                t_first = msg.time_ns
            due = t_start + (msg.time_ns - t_first) * 1e-9 / rate
            wait = due - monotonic()
            while wait > 0:
                if should_stop():
                    return stats
                sleep(min(wait, 0.05))
                wait = due - monotonic()
            stats.max_lateness_s = max(stats.max_lateness_s, -wait)
            data = msg.data
            if restamp_headers:
                if msg.msgtype not in headers:
                    headers[msg.msgtype] = has_header(msg.msgtype)
                if headers[msg.msgtype]:
                    data = restamp(data, now_ns())
            publish(msg.topic, msg, data)
            stats.published += 1
            stats.per_topic[msg.topic] = stats.per_topic.get(msg.topic, 0) + 1
            if progress is not None and monotonic() - last_progress >= progress_period_s:
                last_progress = monotonic()
                progress(stats, (msg.time_ns - t_first) * 1e-9)
        stats.loops += 1
        if not loop or t_first is None:
            return stats
