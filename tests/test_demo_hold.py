"""A world this robot cannot cross: ``ara-demo`` on step_down must end in a safe HOLD at the step.

step_down (the paper's 7 cm step) declares ``mission: expect: hold``: a foothold wholly beyond the
riser lies past the arm's flat-foot reach (ara_inchworm/README.md, "Reach of a flat foot"). The
robot must find that out itself (perception: no reachable foothold; or the planner's refusal) and
stop on the upper slab with both feet TOUCHED; a jump, a fall off the step, a released foot or a
HOLD for any other reason (stale input, a fault) fails the run.
"""

from __future__ import annotations

import pytest
from demo_suite import demo, demo_suite

START_X = 0.25  # [m] along step_down's heading: the step is 0.65 m ahead


@pytest.fixture(scope="module")
def suite(tmp_path_factory):
    with demo_suite(tmp_path_factory.mktemp("hold_suite"), "step_down", START_X) as s:
        yield s


def test_step_down_ends_in_hold_on_the_upper_slab_with_both_feet_held(suite, tmp_path):
    # (up to two stops to assess and an approach to the edge to look from nearer, at 0.02-0.03 m/s)
    rc, doc, text = demo(suite, tmp_path / "step", "--no-bag", "--timeout", "120")
    assert rc == 0 and doc["success"], text[-4000:]
    assert doc["expected"] == "hold"
    assert doc["phases"][-1]["name"] == "HOLD"
    last = doc["decisions"][-1]
    assert last["event"] in ("assessment", "jump_failed", "unreachable"), last
    assert doc["jumps_done"] == 0
    assert [s["surface"] for s in doc["surfaces"]] == ["upper"]  # ground truth: never left the slab
    assert doc["feet_at_end"] == {
        "front": {"mode": "TOUCHED", "on_surface": True},
        "rear": {"mode": "TOUCHED", "on_surface": True},
    }, doc["feet_at_end"]
    assert "this world expects HOLD" in text and "result: SUCCESS" in text
