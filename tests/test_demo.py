"""The mission demo end to end: ``ara-bringup --sim`` (every node its own process), ``ara-demo``.

One suite is brought up for the module (bring-up is the slow part); each test then runs
``ara-demo --attach`` against it, which resets the mission (abort -> IDLE, base back to the start)
and runs one mission: the shortened cycle (the robot starts 0.6 m along two_slabs, so it reaches
the wall within seconds), and the three faults injected mid-mission, each of which must end in
HOLD with both feet held. The arm driver runs its simulated time 3x faster here (sim_speed),
so that a jump costs a third of its wall time; nothing else differs from ``make demo``.

Ways a run ends other than its verdict, each with its report (the bookkeeping of every ending is
tested in ara_sim/test/test_demo_verdict.py): a foreign node on the suite's names, before the start
(the mission never starts) and while running (HOLD, both feet held), Ctrl-C mid-mission, and no
suite at all.
"""

from __future__ import annotations

import signal
from pathlib import Path

import pytest
from demo_suite import DemoRun, demo, demo_suite

from ara_harness import NodeProcess, repo_root, wait_until
from ara_sim.ros_domain import claim_free_domain

START_X = 0.60  # [m] along two_slabs' start heading: the wall is 0.7 m ahead


@pytest.fixture(scope="module")
def suite(tmp_path_factory):
    """ara-bringup --sim on the shortened world; yields (world path, fake Arduino pid, log path)."""
    with demo_suite(tmp_path_factory.mktemp("demo_suite"), "two_slabs", START_X) as s:
        yield s


def assert_held(doc: dict, text: str, event: str | None = None) -> None:
    assert doc["phases"][-1]["name"] == "HOLD", text[-3000:]
    if event is not None:
        assert doc["decisions"][-1]["event"] == event, doc["decisions"]
    assert doc["both_feet_held"], doc["feet_at_end"]
    assert doc["feet_at_end"] == {
        "front": {"mode": "TOUCHED", "on_surface": True},
        "rear": {"mode": "TOUCHED", "on_surface": True},
    }, doc["feet_at_end"]
    # the printed summary agrees with the exit code and the report
    assert "result: SUCCESS (the fault ended in HOLD with both feet held)" in text, text[-3000:]


def is_png(path: str | Path) -> bool:
    data = Path(path).read_bytes()
    return data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_shortened_mission_succeeds_with_report_figures_and_bag(suite, tmp_path):
    rc, doc, text = demo(suite, tmp_path / "ok", "--timeout", "80")
    assert rc == 0 and doc["success"], text[-4000:]
    names = [p["name"] for p in doc["phases"] if p["name"] != "IDLE"]  # (attached: IDLE came before the reset)
    assert names[:3] == ["MOBILE", "ASSESS", "INCHWORM"] and names[3] == "MOBILE", names
    jump = [d for d in doc["decisions"] if d["event"] == "jump_done"]
    assert jump and jump[0]["from_state"] == "INCHWORM"
    # judged in the world: the ground truth put the base on the wall, and it drove on there
    assert doc["surfaces"][0]["surface"] == "floor" and doc["surfaces"][-1]["surface"] == "wall"
    assert doc["driven_after_jump_m"] >= 0.10
    assert all(p["duration_s"] >= 0 for p in doc["phases"])
    # the summary names every phase and decision
    assert "=== mission summary ===" in text and "ASSESS -> INCHWORM" in text and "SUCCESS" in text
    # figures and bag
    for name in ("trajectory.png", "assessment.png", "inspection_overlays.png"):
        assert is_png(tmp_path / "ok" / name), name
    meta = (tmp_path / "ok" / "bag" / "metadata.yaml").read_text()
    assert "robot_mode" in meta and "ground_truth_pose" in meta and "mcap" in meta


def test_stale_clouds_hold_with_both_feet_held(suite, tmp_path):
    rc, doc, text = demo(
        suite, tmp_path / "stale", "--fault", "stale_clouds", "--fault-after", "1", "--no-bag", "--timeout", "40"
    )
    assert rc == 0, text[-4000:]
    assert_held(doc, text, "stale_input")
    assert "surface_assessment" in doc["decisions"][-1]["reason"]
    assert doc["faults"] and "camera.rate_hz -> 0.2 Hz (ok)" in doc["faults"][0]


def test_refused_release_during_the_jump_holds_with_both_feet_held(suite, tmp_path):
    rc, doc, text = demo(
        suite, tmp_path / "refuse", "--fault", "refuse_release", "--fault-after", "0", "--no-bag", "--timeout", "60"
    )
    assert rc == 0, text[-4000:]
    # Where in the jump the refusal bites depends on timing (the lead step or the follow step):
    # what must hold is HOLD with both feet TOUCHED, never a released foot.
    assert_held(doc, text)
    assert doc["decisions"][-1]["event"] in ("jump_failed", "magnet_refused"), doc["decisions"]
    assert doc["faults"] and "refuses the rear foot" in doc["faults"][0]


def test_serial_link_dropped_during_the_jump_holds_with_both_feet_held(suite, tmp_path):
    """The link drops 1 s into the jump: HOLD. The TOUCHED that HOLD commands while the link is
    down fails; the switching controller commands it again once the firmware reports (its
    hold_retry_s), so both feet end up held."""
    rc, doc, text = demo(
        suite, tmp_path / "drop", "--fault", "link_drop", "--fault-after", "1", "--no-bag", "--timeout", "60"
    )
    last = doc["decisions"][-1]
    assert last["event"] in ("magnet_fault", "stale_input", "jump_failed", "magnet_refused"), last
    assert doc["faults"] and "serial link dropped" in doc["faults"][0]
    assert rc == 0, text[-4000:]
    assert_held(doc, text)


FOREIGN = str(repo_root() / "tests" / "nodes" / "foreign_node.py")


def stop_foreign(ros, proc: NodeProcess, name: str, left: int) -> None:
    """Stop the foreign node and wait until the graph has forgotten it (the next run starts clean)."""
    proc.stop()
    wait_until(
        lambda: ros.node.get_node_names_and_namespaces().count((name, "/")) == left,
        20,
        message=f"{name} still in the graph after its stop",
    )


def assert_stopped_in_hold(doc: dict, text: str, ending: str) -> None:
    """A run the demo stopped mid-mission: a failure, the robot paused into HOLD, both feet held."""
    assert doc["success"] is False and doc["ending"] == ending, (doc["ending"], doc["stop_reason"], text[-3000:])
    assert doc["phases"][-1]["name"] == "HOLD", (doc["phases"], text[-3000:])
    assert doc["decisions"][-1]["event"] == "pause", doc["decisions"]
    assert doc["both_feet_held"], doc["feet_at_end"]
    assert all(p["duration_s"] >= 0 for p in doc["phases"])
    assert "result: FAILED" in text


def test_a_foreign_publisher_mid_mission_stops_it_in_hold_with_the_reason(suite, tmp_path, ros):
    """Another graph's node publishing the suite's surface_assessment appears while the robot
    drives: the demo stops the mission (HOLD, both feet held) and says why."""
    run = DemoRun(suite, tmp_path / "xtalk", "--no-bag", "--timeout", "90", "--drive-on", "5")
    foreign = None
    try:
        run.wait_for("mission started")
        foreign = NodeProcess(FOREIGN, name="foreign_camera")
        rc, doc, text = run.finish(timeout=180)
    finally:
        if foreign is not None:
            stop_foreign(ros, foreign, "foreign_camera", 0)
    assert rc == 1
    assert_stopped_in_hold(doc, text, "cross_talk")
    assert "/surface_assessment published by /foreign_camera" in doc["stop_reason"], doc["stop_reason"]
    assert "cross talk: another ROS graph shares this domain" in text


def test_a_second_node_of_a_suite_name_before_the_start_keeps_the_mission_from_starting(suite, tmp_path, ros):
    foreign = NodeProcess(FOREIGN, name="surface_assessor")
    try:
        wait_until(
            lambda: ros.node.get_node_names_and_namespaces().count(("surface_assessor", "/")) == 2,
            20,
            message=f"the second surface_assessor is not in the graph\n{foreign.describe()}",
        )
        rc, doc, text = demo(suite, tmp_path / "xtalk0", "--no-bag", "--timeout", "60", timeout=180)
    finally:
        stop_foreign(ros, foreign, "surface_assessor", 1)
    assert rc == 1 and doc["success"] is False and doc["ending"] == "cross_talk", text[-3000:]
    assert "2 nodes named /surface_assessor" in doc["stop_reason"], doc["stop_reason"]
    assert "mission started" not in text and doc["phases"] == [], text[-3000:]


def test_ctrl_c_mid_mission_pauses_into_hold_and_writes_the_report(suite, tmp_path):
    run = DemoRun(suite, tmp_path / "sigint", "--no-bag", "--timeout", "90", "--drive-on", "5")
    run.wait_for("mission started")
    run.proc.send_signal(signal.SIGINT)
    rc, doc, text = run.finish(timeout=180)
    assert rc == 1
    assert_stopped_in_hold(doc, text, "interrupted")
    assert doc["stop_reason"].startswith("interrupted (Ctrl-C) in "), doc["stop_reason"]


def test_without_a_suite_the_run_never_starts_and_says_why(tmp_path):
    """--attach on a domain where nothing runs: a failed report within the start timeout."""
    free = claim_free_domain()  # held by this test: nobody else's suite can appear there
    try:
        rc, doc, text = demo(
            ("two_slabs", 0, Path("/dev/null")),
            tmp_path / "none",
            "--no-bag",
            "--domain",
            str(free.domain),
            "--start-timeout",
            "2",
            timeout=180,
        )
    finally:
        free.release()
    assert rc == 1 and doc["success"] is False and doc["ending"] == "not_started", text[-3000:]
    assert f"no suite on ROS domain {free.domain}" in doc["stop_reason"]
    assert doc["phases"] == [] and doc["ros_domain"] == free.domain
