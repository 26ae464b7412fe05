"""The mission demo end to end: ``ara-bringup --sim`` (every node its own process), ``ara-demo``.

One suite is brought up for the module (bring-up is the slow part); each test then runs
``ara-demo --attach`` against it, which resets the mission (abort -> IDLE, base back to the start)
and runs one mission: the shortened cycle (the robot starts 0.6 m along two_slabs, so it reaches
the wall within seconds), and the three faults injected mid-mission, each of which must end in
HOLD with both feet held. The arm driver runs its simulated time 3x faster here (sim_speed),
so that a jump costs a third of its wall time; nothing else differs from ``make demo``.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from demo_suite import demo, demo_suite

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
    assert doc["feet_at_end"] == {"front": {"mode": "TOUCHED", "on_surface": True},
                                  "rear": {"mode": "TOUCHED", "on_surface": True}}, doc["feet_at_end"]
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
    rc, doc, text = demo(suite, tmp_path / "stale", "--fault", "stale_clouds", "--fault-after", "1", "--no-bag",
                         "--timeout", "40")
    assert rc == 0, text[-4000:]
    assert_held(doc, text, "stale_input")
    assert "surface_assessment" in doc["decisions"][-1]["reason"]
    assert doc["faults"] and "camera.rate_hz -> 0.2 Hz (ok)" in doc["faults"][0]


def test_refused_release_during_the_jump_holds_with_both_feet_held(suite, tmp_path):
    rc, doc, text = demo(suite, tmp_path / "refuse", "--fault", "refuse_release", "--fault-after", "0", "--no-bag",
                         "--timeout", "60")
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
    rc, doc, text = demo(suite, tmp_path / "drop", "--fault", "link_drop", "--fault-after", "1", "--no-bag",
                         "--timeout", "60")
    last = doc["decisions"][-1]
    assert last["event"] in ("magnet_fault", "stale_input", "jump_failed", "magnet_refused"), last
    assert doc["faults"] and "serial link dropped" in doc["faults"][0]
    assert rc == 0, text[-4000:]
    assert_held(doc, text)
