"""Why the demo's mission has not started yet, said once per change (no rclpy).

The demo calls ``start_mission`` once perception streams; until the controller accepts, the user
sees why: no suite in the graph, no (fresh) ``surface_assessment``, the controller's refusal with
its reason, or cross-talk. :class:`StartReporter` prints a reason when it changes (numbers in it,
such as an age, do not count as a change) and repeats it every ``repeat_s``.
"""

from __future__ import annotations

import re

_NUMBER = re.compile(r"[-+]?\d+(\.\d+)?")


def not_started_reason(
    now: float, last_assessment: float | None, fresh_s: float, controller_up: bool, refused: str | None = None
) -> str | None:
    """The first thing that keeps the mission from starting, None when it may be started now.

    ``last_assessment``: when the newest ``surface_assessment`` arrived (None: never); ``refused``:
    the controller's answer to the last ``start_mission`` (None: not asked, or no answer).
    """
    if not controller_up:
        return "waiting for the suite: switching_controller is not in the ROS graph"
    if last_assessment is None:
        return "no perception yet: no surface_assessment received"
    if now - last_assessment > fresh_s:
        return f"no fresh perception: the newest surface_assessment is {now - last_assessment:.1f} s old"
    if refused:
        return f"start refused by the switching controller: {refused}"
    return None


class StartReporter:
    """Turns a stream of reasons into the lines to print (changes, and a repeat every ``repeat_s``)."""

    def __init__(self, repeat_s: float = 10.0) -> None:
        self.repeat_s = repeat_s
        self.last: str | None = None
        self._key: str | None = None
        self._said_at = -float("inf")

    def update(self, now: float, reason: str | None) -> str | None:
        """The line to print now for ``reason`` (None: nothing new to say)."""
        if reason is None:
            return None
        key = _NUMBER.sub("#", reason)
        if key == self._key and now - self._said_at < self.repeat_s:
            return None
        self._key, self._said_at, self.last = key, now, reason
        return f"not started yet: {reason}"
