"""``builtin_interfaces/Time`` <-> seconds, duck-typed (anything with ``sec`` and ``nanosec``).

No rclpy: a node converts ``self.get_clock().now().to_msg()`` itself and passes the message.
"""

from __future__ import annotations

import math
from typing import Any

_NS = 1_000_000_000


class StampError(ValueError):
    """A time that cannot be a ROS stamp (non-finite, negative, or a message without sec/nanosec)."""


def stamp_to_seconds(stamp: Any) -> float:
    """Seconds of a ``builtin_interfaces/Time`` (or any object with ``sec`` and ``nanosec``).

    Raises:
        StampError: the object has no ``sec`` / ``nanosec``.
    """
    try:
        return float(stamp.sec) + float(stamp.nanosec) * 1e-9
    except (AttributeError, TypeError, ValueError) as exc:
        raise StampError(f"not a stamp (needs sec and nanosec): {stamp!r}") from exc


def stamp_to_nanoseconds(stamp: Any) -> int:
    """Exact integer nanoseconds of a stamp (no float rounding)."""
    try:
        return int(stamp.sec) * _NS + int(stamp.nanosec)
    except (AttributeError, TypeError, ValueError) as exc:
        raise StampError(f"not a stamp (needs sec and nanosec): {stamp!r}") from exc


def split_seconds(t: float) -> tuple[int, int]:
    """``(sec, nanosec)`` of ``t`` >= 0 seconds, nanosec in [0, 1e9), rounded to the nearest ns.

    Raises:
        StampError: ``t`` is negative or not finite.
    """
    try:
        t = float(t)
    except (TypeError, ValueError) as exc:
        raise StampError(f"time must be a number of seconds, got {t!r}") from exc
    if not math.isfinite(t) or t < 0.0:
        raise StampError(f"time must be finite and >= 0 s, got {t!r}")
    ns = round(t * _NS)
    return ns // _NS, ns % _NS


def seconds_to_stamp(t: float, into: Any = None) -> Any:
    """A stamp of ``t`` seconds: fills ``into`` (any object with ``sec``/``nanosec``) and returns it,
    or, with no ``into``, returns a new ``builtin_interfaces/Time``.

    Raises:
        StampError: ``t`` is negative or not finite.
    """
    sec, nanosec = split_seconds(t)
    if into is None:
        from builtin_interfaces.msg import Time  # a message package, not rclpy

        into = Time()
    into.sec = sec
    into.nanosec = nanosec
    return into


def is_zero(stamp: Any) -> bool:
    """True for the unset stamp (0 s, 0 ns): a publisher that did not stamp its message."""
    return stamp_to_nanoseconds(stamp) == 0


__all__ = ["StampError", "is_zero", "seconds_to_stamp", "split_seconds", "stamp_to_nanoseconds", "stamp_to_seconds"]
