"""The mission demo's bookkeeping: phases, decisions, the success rule judged on the world, report shape."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ara_sim.demo_report import MissionLog, ReportError, validate_report, write_report
from ara_sim.demo_setup import surface_of
from ara_sim.world import load_world, resolve_world


def _cycle(log: MissionLog, t: float = 100.0) -> None:
    log.on_pose(t, (0.0, 0.0, 0.0), "floor")
    log.on_mode(t + 0.1, "IDLE", "IDLE", "startup", "node started")
    log.on_mode(t + 1.0, "MOBILE", "IDLE", "start", "mission started")
    log.on_pose(t + 5.0, (0.5, 0.0, 0.0), "floor")
    log.on_mode(t + 6.0, "ASSESS", "MOBILE", "assessment", "surface not drivable (INCHWORM)")
    log.on_mode(t + 8.0, "INCHWORM", "ASSESS", "assessment", "3 consistent INCHWORM assessments")


def test_phases_decisions_and_durations():
    log = MissionLog(t0=100.0)
    _cycle(log)
    assert [p.name for p in log.phases] == ["IDLE", "MOBILE", "ASSESS", "INCHWORM"]
    assert log.phases[1].start_s == pytest.approx(1.0) and log.phases[1].duration_s == pytest.approx(5.0)
    assert log.phases[1].result.startswith("assessment: surface not drivable")
    assert [(d.from_state, d.to_state) for d in log.decisions] == [
        ("IDLE", "MOBILE"),
        ("MOBILE", "ASSESS"),
        ("ASSESS", "INCHWORM"),
    ]
    # a repeated latched robot_mode is not a new phase
    assert log.on_mode(108.5, "INCHWORM", "ASSESS", "assessment", "again") is None
    assert log.phases[-1].duration_s is None
    log.close(110.0, "time limit")
    assert log.phases[-1].duration_s == pytest.approx(2.0) and "time limit" in log.phases[-1].result


def test_success_needs_the_jump_the_new_surface_and_driving_on():
    log = MissionLog(t0=100.0, drive_on_m=0.10)
    _cycle(log)
    assert not log.succeeded()
    log.on_mode(120.0, "MOBILE", "INCHWORM", "jump_done", "inch-worm jump finished")
    assert log.jumps_done == 1 and not log.succeeded()  # the controller's word is not enough
    log.on_pose(120.5, (1.29, 0.0, 0.30), "wall")
    assert log.on_new_surface() and not log.succeeded()  # on the wall, not driven yet
    log.on_pose(123.0, (1.29, 0.0, 0.36), "wall")
    assert not log.succeeded()
    log.on_pose(125.0, (1.29, 0.0, 0.42), "wall")
    assert log.driven_since_jump() == pytest.approx(0.12) and log.succeeded()


def test_the_simulators_move_onto_the_new_surface_is_not_driving():
    """The sim puts the base on the wall just after jump_done (it reacts to robot_mode): that move
    (here 0.5 m) must not count as driving on (seen in a demo run: 'driven 0.44 m' after 0.3 s)."""
    log = MissionLog(t0=100.0, drive_on_m=0.10)
    _cycle(log)
    log.on_mode(120.0, "MOBILE", "INCHWORM", "jump_done", "inch-worm jump finished")
    log.on_pose(120.1, (0.9, 0.0, 0.0), "floor")  # still where the jump started
    log.on_pose(120.3, (1.29, 0.0, 0.30), "wall")  # moved by the simulator
    assert log.driven_since_jump() == 0.0 and not log.succeeded()
    log.on_pose(121.0, (1.29, 0.0, 0.41), "wall")
    assert log.driven_since_jump() == pytest.approx(0.11) and log.succeeded()


def test_a_jump_the_world_never_saw_is_no_success():
    log = MissionLog(t0=0.0)
    _cycle(log, 0.0)
    log.on_mode(20.0, "MOBILE", "INCHWORM", "jump_done", "done")
    for k in range(10):  # the base kept driving on the floor: the sim refused the jump's outcome
        log.on_pose(21.0 + k, (0.5 + 0.05 * k, 0.0, 0.0), "floor")
    assert log.driven_since_jump() > 0.4 and not log.succeeded()


def test_hold_is_a_failed_mission_with_its_reason_in_the_report(tmp_path):
    log = MissionLog(t0=0.0)
    _cycle(log, 0.0)
    log.on_mode(9.0, "HOLD", "INCHWORM", "jump_failed", "inchworm_jump step 0 failed: unreachable")
    log.on_defects(3.0, 0.04, [120, 900], [0.2, 0.0])
    log.on_defects(3.2, 0.0, [], [0.2, 0.0])  # images without corrosion are not defects
    log.on_pose(4.0, (float("nan"), 0.0, 0.0), "floor")  # ignored, never in the figure
    log.close(10.0, "HOLD")
    doc = log.report("hold", world="two_slabs")
    assert doc["success"] is False and doc["world"] == "two_slabs"
    assert doc["decisions"][-1]["event"] == "jump_failed" and "unreachable" in doc["decisions"][-1]["reason"]
    assert doc["defects"] == [
        {"t_s": 3.0, "defect_fraction": 0.04, "regions": 2, "largest_region_px": 900, "robot_xy": [0.2, 0.0]}
    ]
    path = write_report(tmp_path / "report.json", doc)
    back = json.loads(path.read_text())
    validate_report(back)
    assert [p["name"] for p in back["phases"]] == ["IDLE", "MOBILE", "ASSESS", "INCHWORM", "HOLD"]
    text = log.summary()
    assert "INCHWORM -> HOLD (jump_failed)" in text and "FAILED" in text and "corrosion in 1 images" in text
    # a fault run's verdict is not the cycle's: the caller's verdict is printed
    assert "result: SUCCESS (held)" in log.summary(True, "held")
    assert "result: FAILED (" in log.summary(False)


@pytest.mark.parametrize(
    "doc, why",
    [
        ([], "must be an object"),
        ({"success": "yes", "phases": [], "decisions": [], "defects": []}, "success"),
        ({"success": True, "phases": [{"name": "IDLE"}], "decisions": [], "defects": []}, "lacks"),
        (
            {
                "success": True,
                "phases": [{"name": "IDLE", "start_s": 0, "duration_s": -1, "result": ""}],
                "decisions": [],
                "defects": [],
            },
            "duration_s",
        ),
        (
            {
                "success": True,
                "phases": [
                    {"name": "A", "start_s": 5, "duration_s": 1, "result": ""},
                    {"name": "B", "start_s": 1, "duration_s": 1, "result": ""},
                ],
                "decisions": [],
                "defects": [],
            },
            "time order",
        ),
        ({"success": True, "phases": [], "decisions": {}, "defects": []}, "decisions"),
    ],
)
def test_malformed_reports_are_refused(doc, why):
    with pytest.raises(ReportError, match=why):
        validate_report(doc)


def test_surface_of_the_ground_truth_pose():
    world = load_world(resolve_world("two_slabs"))
    T = np.eye(4)
    assert surface_of(world, T) == "floor"
    wall = np.array([[0, 0, -1, 1.30], [0, 1, 0, 0.0], [1, 0, 0, 0.40], [0, 0, 0, 1.0]], dtype=float)
    assert surface_of(world, wall) == "wall"
    T[2, 3] = 0.2  # in the air
    assert surface_of(world, T) is None


def test_a_mode_change_after_the_log_is_closed_is_no_phase_without_a_duration(tmp_path):
    """The demo's own pause (or another suite's robot_mode) can arrive after close(): it was once
    appended as a phase with duration None ("phases[7]: duration_s must be a number >= 0, got None")."""
    log = MissionLog(t0=0.0)
    _cycle(log, 0.0)
    log.close(10.0, "time limit 10 s reached in INCHWORM")
    assert log.on_mode(10.5, "HOLD", "INCHWORM", "pause", "mission paused by the operator") is None
    assert log.on_mode(10.6, "HOLD", "INCHWORM", "pause", "again") is None  # latched repeat: once
    log.on_pose(10.7, (9.0, 9.0, 9.0), "wall")
    log.close(11.0, "a second close changes nothing")
    doc = log.report("time_limit")
    write_report(tmp_path / "report.json", doc)
    assert [p["name"] for p in doc["phases"]] == ["IDLE", "MOBILE", "ASSESS", "INCHWORM"]
    assert doc["phases"][-1]["duration_s"] == pytest.approx(2.0)
    assert doc["stop_reason"] == "time limit 10 s reached in INCHWORM"
    assert [(d["to_state"], d["event"]) for d in doc["after_stop"]] == [("HOLD", "pause")]
    assert doc["surfaces"] == [{"t_s": 0.0, "surface": "floor"}]


def test_a_report_of_an_open_log_is_refused():
    log = MissionLog(t0=0.0)
    _cycle(log, 0.0)
    with pytest.raises(ReportError, match="not closed"):
        log.report("time_limit")


@pytest.mark.parametrize(
    "patch, why",
    [
        ({"ending": "crashed"}, "ending"),
        ({"stop_reason": ""}, "stop_reason"),
        ({"success": True, "ending": "cross_talk"}, "cannot be a success"),
    ],
)
def test_reports_without_a_valid_ending_are_refused(patch, why):
    doc = {"success": False, "phases": [], "decisions": [], "defects": [], "ending": "hold", "stop_reason": "x"}
    doc.update(patch)
    with pytest.raises(ReportError, match=why):
        validate_report(doc)
