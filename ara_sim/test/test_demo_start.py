"""Why the demo's mission has not started: the first blocking reason, printed once per change."""

from __future__ import annotations

from ara_sim.demo_start import StartReporter, not_started_reason


def test_the_first_blocking_reason():
    assert "switching_controller is not in the ROS graph" in not_started_reason(10.0, 9.9, 3.0, False)
    assert not_started_reason(10.0, None, 3.0, True) == "no perception yet: no surface_assessment received"
    assert not_started_reason(10.0, 5.5, 3.0, True) == "no fresh perception: the newest surface_assessment is 4.5 s old"
    assert not_started_reason(10.0, 9.0, 3.0, True) is None
    why = not_started_reason(10.0, 9.0, 3.0, True, "cannot start: magnet_state of the rear foot is stale")
    assert why == "start refused by the switching controller: cannot start: magnet_state of the rear foot is stale"


def test_a_reason_is_printed_when_it_changes_and_repeated_every_interval():
    r = StartReporter(repeat_s=10.0)
    assert r.update(0.0, None) is None
    assert r.update(0.0, "no fresh perception: the newest surface_assessment is 4.5 s old").startswith(
        "not started yet: no fresh perception"
    )
    assert r.update(0.5, "no fresh perception: the newest surface_assessment is 5.0 s old") is None  # numbers only
    assert (
        r.update(1.0, "start refused by the switching controller: x")
        == "not started yet: start refused by the switching controller: x"
    )
    assert r.update(5.0, "start refused by the switching controller: x") is None
    assert r.update(11.5, "start refused by the switching controller: x") is not None  # the repeat
    assert r.last == "start refused by the switching controller: x"
