"""The names of the events that cause a mission state change (``ara_msgs/RobotMode.event``).

The switching controller writes them; the simulator, the demo report and the tests read them.
Compare against these constants, never against a string typed again.
"""

from __future__ import annotations


class MissionEvent:
    """Event names (plain ``str`` constants: they go straight into ``RobotMode.event``)."""

    STARTUP = "startup"  # the node came up (the first RobotMode, IDLE)
    START = "start"  # the operator started the mission
    PAUSE = "pause"  # the operator paused it (HOLD)
    RESUME = "resume"  # the operator resumed it (ASSESS)
    ABORT = "abort"  # the operator aborted it (IDLE)
    ASSESSMENT = "assessment"  # consistent surface assessments decided the next state
    MAGNET_REFUSED = "magnet_refused"  # a magnet command was refused (HOLD)
    MAGNET_FAULT = "magnet_fault"  # a foot reported FAULT (HOLD)
    STALE_INPUT = "stale_input"  # perception, magnets or odometry went stale (HOLD)
    ASSESS_TIMEOUT = "assess_timeout"  # no consistent decision in time (HOLD)
    PATH_DONE = "path_done"  # the coverage path finished (DONE)
    PATH_FAILED = "path_failed"  # path tracking failed (HOLD)
    JUMP_DONE = "jump_done"  # the inch-worm jump finished: driving on the new surface (MOBILE)
    JUMP_FAILED = "jump_failed"  # the inch-worm jump failed (HOLD)
    UNREACHABLE = "unreachable"  # no foothold the arm reaches, and no approach can bring one in reach (HOLD)
    APPROACH_REACHED = "approach_reached"  # while approaching, the foothold came in reach (ASSESS)
    APPROACH_EDGE = "approach_edge"  # while approaching, no room left before the standing edge (ASSESS)
    APPROACH_DONE = "approach_done"  # the approach drive finished its distance (ASSESS)
    APPROACH_LOST = "approach_lost"  # the foothold left the view while approaching (HOLD)
    APPROACH_OVERRUN = "approach_overrun"  # the approach drove past its distance (HOLD)
    APPROACH_STALLED = "approach_stalled"  # no progress while approaching (HOLD)
    APPROACH_BLOCKED = "approach_blocked"  # the approach drive failed (HOLD)


#: Every event name.
ALL_EVENTS: frozenset[str] = frozenset(
    v for k, v in vars(MissionEvent).items() if not k.startswith("_") and isinstance(v, str)
)

#: Events that end in HOLD because something failed (not the operator's pause).
FAILURE_EVENTS: frozenset[str] = frozenset(
    {
        MissionEvent.MAGNET_REFUSED,
        MissionEvent.MAGNET_FAULT,
        MissionEvent.STALE_INPUT,
        MissionEvent.ASSESS_TIMEOUT,
        MissionEvent.PATH_FAILED,
        MissionEvent.JUMP_FAILED,
        MissionEvent.UNREACHABLE,
        MissionEvent.APPROACH_LOST,
        MissionEvent.APPROACH_OVERRUN,
        MissionEvent.APPROACH_STALLED,
        MissionEvent.APPROACH_BLOCKED,
    }
)

__all__ = ["ALL_EVENTS", "FAILURE_EVENTS", "MissionEvent"]
