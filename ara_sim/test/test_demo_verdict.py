"""Every way a demo run can end writes a valid report: the ending injected into the bookkeeping.

(The real runs of some of these endings are in tests/test_demo.py.)
"""

from __future__ import annotations

import json

import pytest

from ara_sim.demo_report import ENDINGS, SUCCESS_ENDINGS, MissionLog, validate_report
from ara_sim.demo_verdict import Conclusion, RunEnded, conclude, write_final_report

HELD = {
    "both_feet_held": True,
    "feet_at_end": {"front": {"mode": "TOUCHED", "on_surface": True}, "rear": {"mode": "TOUCHED", "on_surface": True}},
}


def _log_until(phase: str | None) -> MissionLog:
    """A mission that got as far as ``phase`` (None: no robot_mode ever seen)."""
    log = MissionLog(t0=0.0)
    if phase is None:
        return log
    log.on_pose(0.0, (0.0, 0.0, 0.0), "floor")
    seq = [
        ("IDLE", "IDLE", "startup"),
        ("MOBILE", "IDLE", "start"),
        ("ASSESS", "MOBILE", "assessment"),
        ("INCHWORM", "ASSESS", "assessment"),
        ("MOBILE", "INCHWORM", "jump_done"),
    ]
    names = [s[0] for s in seq]
    stop = names.index(phase) if phase != "MOBILE2" else 4
    for k, (state, prev, ev) in enumerate(seq[: stop + 1]):
        log.on_mode(1.0 + 2 * k, state, prev, ev, f"{ev} reason")
    return log


def _written(tmp_path, concl: Conclusion) -> dict:
    assert write_final_report(tmp_path / "report.json", concl) is None
    doc = json.loads((tmp_path / "report.json").read_text())
    validate_report(doc)
    return doc


FAILURES = [e for e in ENDINGS if e not in SUCCESS_ENDINGS]


@pytest.mark.parametrize("phase", [None, "IDLE", "MOBILE", "ASSESS", "INCHWORM", "MOBILE2"])
@pytest.mark.parametrize("ending", FAILURES)
def test_every_failed_ending_in_every_phase_writes_a_closed_failed_report(tmp_path, ending, phase):
    log = _log_until(phase)
    concl = conclude(log, ending, f"{ending} injected", 30.0, world="two_slabs", **HELD)
    # a robot_mode change after the close, as the demo's own pause (the old duration_s None bug)
    log.on_mode(31.0, "HOLD", "MOBILE", "pause", "mission paused by the operator")
    doc = _written(tmp_path, concl)
    assert doc["success"] is False and concl.success is False
    assert doc["ending"] == ending and doc["stop_reason"] == f"{ending} injected"
    assert all(isinstance(p["duration_s"], float) and p["duration_s"] >= 0 for p in doc["phases"])
    if phase is not None:
        assert doc["phases"][-1]["result"] == f"demo stopped: {ending} injected"
        assert doc["phases"][-1]["start_s"] + doc["phases"][-1]["duration_s"] == pytest.approx(30.0)
    assert concl.why == f"{ending.replace('_', ' ')}: {ending} injected"
    assert "HOLD" not in [p["name"] for p in doc["phases"]]  # the late change is not a phase


def test_a_fault_run_ending_in_hold_succeeds_only_with_the_hold_ending():
    for ending, ok in (("hold", True), ("cross_talk", False), ("interrupted", False), ("time_limit", False)):
        log = _log_until("INCHWORM")
        log.on_mode(20.0, "HOLD", "INCHWORM", "magnet_fault", "link lost")
        concl = conclude(log, ending, "r", 25.0, fault="link_drop", **HELD)
        assert concl.success is ok, ending
        assert concl.doc["expected"] == "hold" and concl.doc["fault"] == "link_drop"
    log = _log_until("INCHWORM")
    log.on_mode(20.0, "HOLD", "INCHWORM", "magnet_fault", "link lost")
    assert not conclude(log, "hold", "r", 25.0, fault="link_drop", both_feet_held=False).success


def test_the_completed_cycle_and_the_expected_hold():
    log = _log_until("MOBILE2")
    log.on_pose(9.5, (1.29, 0.0, 0.30), "wall")
    log.on_pose(12.0, (1.29, 0.0, 0.45), "wall")
    concl = conclude(log, "success", "cycle completed", 13.0)
    assert concl.success and concl.doc["success"] and concl.doc["ending"] == "success"
    # the same world, but the run was cut short first: a failure, whatever the robot had done
    log = _log_until("MOBILE2")
    log.on_pose(9.5, (1.29, 0.0, 0.30), "wall")
    log.on_pose(12.0, (1.29, 0.0, 0.45), "wall")
    assert not conclude(log, "interrupted", "Ctrl-C", 13.0).success
    # a world that expects HOLD: the robot's own decision, both feet held
    log = _log_until("ASSESS")
    log.on_mode(8.0, "HOLD", "ASSESS", "assessment", "3 consistent HOLD assessments")
    concl = conclude(log, "hold", "HOLD", 9.0, expect="hold", expect_why="beyond reach", **HELD)
    assert concl.success and "this world expects HOLD: beyond reach" in concl.why
    log = _log_until("ASSESS")
    log.on_mode(8.0, "HOLD", "ASSESS", "pause", "mission paused by the operator")
    assert not conclude(log, "hold", "HOLD", 9.0, expect="hold", **HELD).success


def test_a_report_that_fails_validation_still_leaves_a_valid_report(tmp_path, capsys):
    log = _log_until("MOBILE")
    concl = conclude(log, "time_limit", "time limit", 10.0)
    concl.doc["phases"][0]["start_s"] = 99.0  # a bookkeeping bug: phases out of order
    err = write_final_report(tmp_path / "report.json", concl)
    assert err and "time order" in err and "bookkeeping bug" in capsys.readouterr().err
    doc = json.loads((tmp_path / "report.json").read_text())
    validate_report(doc)
    assert doc["success"] is False and doc["ending"] == "time_limit" and "time order" in doc["report_error"]


def test_unknown_endings_are_refused():
    with pytest.raises(ValueError, match="unknown ending"):
        conclude(MissionLog(t0=0.0), "exploded", "x", 1.0)
    with pytest.raises(ValueError, match="unknown ending"):
        RunEnded("exploded", "x")
    assert RunEnded("cross_talk", "two track_path servers").reason == "two track_path servers"
