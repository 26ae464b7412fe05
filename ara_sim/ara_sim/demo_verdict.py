"""The demo's verdict and its report, for every way a run can end (no rclpy).

:func:`conclude` closes the :class:`~ara_sim.demo_report.MissionLog` at the end of a run and
decides success from how the run ended (an ``ENDINGS`` name), the world's expectation and the
fault injected; :func:`write_final_report` writes ``report.json`` and, should the report fail its
own validation (a bookkeeping bug), still writes a minimal valid one that names the error, so a
run never ends without a report.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from ara_common.events import MissionEvent
from ara_sim.demo_report import ENDINGS, SUCCESS_ENDINGS, MissionLog, ReportError, write_report


@dataclass
class Conclusion:
    """Success, the reason printed with it, and the ``report.json`` content."""

    success: bool
    why: str
    doc: dict


def held_as_expected(mission: MissionLog, extra: dict) -> tuple[bool, str]:
    """The verdict for a world that expects HOLD (a crossing this robot cannot make).

    Success: the robot decided so itself and stayed safe: HOLD reached from an assessment (the surface
    ahead offers no foothold) or a refused jump (the planner found no way), never a jump done, still on
    the start surface, both feet TOUCHED.
    """
    last = mission.decisions[-1] if mission.decisions else None
    if mission.state != "HOLD" or last is None:
        return False, f"ended in {mission.state or 'no state'}, not HOLD"
    # "unreachable": the switching controller's own verdict from the assessments (no foothold the arm
    # reaches, or only after an approach past the measured edge)
    if last.event not in (MissionEvent.ASSESSMENT, MissionEvent.JUMP_FAILED, MissionEvent.UNREACHABLE):
        return False, f"HOLD for another reason ({last.event}: {last.reason})"
    if mission.jumps_done or mission.on_new_surface():
        return False, "a jump was made"
    if not extra.get("both_feet_held", False):
        return False, f"HOLD without both feet held ({extra.get('feet_at_end')})"
    return True, f"held at the crossing, both feet TOUCHED ({last.event}: {last.reason})"


def conclude(
    mission: MissionLog,
    ending: str,
    reason: str,
    t_end: float,
    *,
    fault: str | None = None,
    expect: str = "cross",
    expect_why: str = "",
    **extra,
) -> Conclusion:
    """Close ``mission`` at ``t_end`` with ``reason`` and judge it.

    Only a run that ended ``success``/``hold``/``done`` can succeed: with ``fault``, when it ended
    in HOLD with both feet held (``extra['both_feet_held']``); on a world that expects HOLD, by
    :func:`held_as_expected`; else when the cycle completed in the world. A time limit, a dead
    node, an interruption, cross-talk, a run that never started or an error is a failure, whatever
    state the robot was in.
    """
    if ending not in ENDINGS:
        raise ValueError(f"unknown ending {ending!r} (one of {ENDINGS})")
    reason = reason or ending.replace("_", " ")
    mission.close(t_end, reason)
    why = None
    if ending not in SUCCESS_ENDINGS:
        success, why = False, f"{ending.replace('_', ' ')}: {reason}"
    elif fault:
        # a fault must end in HOLD with both feet held: that is the demo's success then
        success = mission.state == "HOLD" and bool(extra.get("both_feet_held", False))
        why = "the fault ended in HOLD with both feet held" if success else None
    elif expect == "hold":
        success, why = held_as_expected(mission, extra)
        why = f"{why}; this world expects HOLD: {expect_why}"
    else:
        success = mission.succeeded()
    doc = mission.report(ending, fault=fault, expected="hold" if fault else expect, **extra)
    doc["success"] = bool(success)
    return Conclusion(bool(success), why or reason, doc)


def write_final_report(path: str | Path, conclusion: Conclusion) -> str | None:
    """Write the report; None, or the validation error when only the fallback report was written
    (the error printed, the run's ending, reason and phases kept as far as they are valid)."""
    try:
        write_report(path, conclusion.doc)
        return None
    except ReportError as exc:
        err = f"report failed validation (a bookkeeping bug): {exc}"
        print(f"ara-demo: {err}", file=sys.stderr, flush=True)
        doc = conclusion.doc
        fallback = {
            "success": False,
            "ending": doc.get("ending") if doc.get("ending") in ENDINGS else "error",
            "stop_reason": f"{doc.get('stop_reason') or 'unknown'}; {err}",
            "phases": [],
            "decisions": [],
            "defects": [],
            "report_error": str(exc),
        }
        write_report(path, fallback)
        return err


class RunEnded(Exception):  # noqa: N818 (an ending, not an error)
    """The run ends here, as ``ending`` (an ``ENDINGS`` name) for ``reason``."""

    def __init__(self, ending: str, reason: str) -> None:
        if ending not in ENDINGS:
            raise ValueError(f"unknown ending {ending!r} (one of {ENDINGS})")
        super().__init__(f"{ending}: {reason}")
        self.ending, self.reason = ending, reason
