"""Approximate-time pairing of two sensor streams (the camera image and its registered depth).

``message_filters`` is not on PyPI, and a pair needs no more than this: each stream keeps a short
queue of (stamp, item); when an item arrives, the other stream's item nearest in time is taken if
it lies within ``slop_s``; the pair is returned and everything older than it in both queues is
dropped as unmatched (counted, per stream). An item that never finds a partner falls out of its
queue (oldest first) and is counted too, so a camera without depth is visible, not silent.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from typing import Any


class FrameSyncError(ValueError):
    """Bad slop or queue size, or a non-finite stamp."""


@dataclass
class SyncCounts:
    """What the synchroniser has done so far."""

    pairs: int = 0
    unmatched: dict[str, int] = field(default_factory=lambda: {"a": 0, "b": 0})


class ApproximateTimeSync:
    """Pairs items of stream ``"a"`` with items of stream ``"b"`` whose stamps differ by <= ``slop_s``.

    Args:
        slop_s: the largest stamp difference of a pair [s].
        queue_size: items kept per stream while waiting for a partner.
    """

    def __init__(self, slop_s: float = 0.05, queue_size: int = 8) -> None:
        if not (math.isfinite(slop_s) and slop_s >= 0.0):
            raise FrameSyncError(f"slop_s must be a finite number >= 0, got {slop_s!r}")
        if not (isinstance(queue_size, int) and queue_size >= 1):
            raise FrameSyncError(f"queue_size must be an integer >= 1, got {queue_size!r}")
        self.slop_s = float(slop_s)
        self.queue_size = queue_size
        self._q: dict[str, list[tuple[float, Any]]] = {"a": [], "b": []}
        self.counts = SyncCounts()

    def add(self, stream: str, stamp: float, item: Any) -> tuple[float, Any, Any] | None:
        """Add ``item`` stamped ``stamp`` [s] to ``stream`` ("a" or "b").

        Returns ``(stamp_a, item_a, item_b)`` when a pair is complete, else None.

        Raises:
            FrameSyncError: an unknown stream or a non-finite stamp.
        """
        if stream not in self._q:
            raise FrameSyncError(f"stream must be 'a' or 'b', got {stream!r}")
        if not math.isfinite(stamp):
            raise FrameSyncError(f"non-finite stamp {stamp!r} on stream {stream}")
        other = "b" if stream == "a" else "a"
        oq = self._q[other]
        if oq:
            k = min(range(len(oq)), key=lambda i: abs(oq[i][0] - stamp))
            if abs(oq[k][0] - stamp) <= self.slop_s:
                partner_stamp, partner = oq[k]
                # Everything older than the pair in the other queue can no longer be paired
                # better (stamps grow), and neither can the older items of this stream.
                self.counts.unmatched[other] += k
                del oq[: k + 1]
                mine = self._q[stream]
                cut = bisect.bisect_right([t for t, _ in mine], stamp)
                self.counts.unmatched[stream] += cut
                del mine[:cut]
                self.counts.pairs += 1
                if stream == "a":
                    return stamp, item, partner
                return partner_stamp, partner, item
        q = self._q[stream]
        bisect.insort(q, (stamp, item), key=lambda e: e[0])
        if len(q) > self.queue_size:
            q.pop(0)
            self.counts.unmatched[stream] += 1
        return None

    def pending(self, stream: str) -> int:
        """Items of ``stream`` waiting for a partner."""
        return len(self._q[stream])
