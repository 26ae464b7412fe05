"""Exhaustive tests of the switching state machine: every state x every event, then the flows."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ara_switching.switching_control import (
    Abort,
    Assessment,
    CancelJump,
    CancelPath,
    ConfigError,
    EventError,
    Foot,
    JumpFinished,
    MagnetCommandFinished,
    MagnetMode,
    MagnetUpdate,
    OdomUpdate,
    PathBoundChanged,
    PathFinished,
    Pause,
    Resume,
    SendApproach,
    SendJump,
    SendPath,
    SetMagnets,
    Start,
    State,
    SurfaceMode,
    SwitchingConfig,
    SwitchingMachine,
    Tick,
)

T0 = 100.0
POSE = ("pose", 0.3, 0.0)  # opaque to the machine


def feed_fresh(
    m: SwitchingMachine,
    now: float,
    magnet_mode=MagnetMode.UNTOUCHED,
    mode=SurfaceMode.MOBILE,
    stamp: float | None = None,
) -> None:
    for f in Foot:
        m.handle(MagnetUpdate(now, f, magnet_mode, True))
    m.handle(OdomUpdate(now))
    m.handle(Assessment(now, now if stamp is None else stamp, mode, mode == SurfaceMode.INCHWORM, POSE))


def machine_in(state: State, **cfg) -> SwitchingMachine:
    m = SwitchingMachine(SwitchingConfig(**cfg))
    feed_fresh(m, T0)
    if state == State.IDLE:
        return m
    out = m.handle(Start(T0))
    assert m.state == State.MOBILE and isinstance(out.commands[0], SendPath)
    if state == State.MOBILE:
        return m
    if state == State.DONE:
        m.handle(PathFinished(T0, m.active_path_token, True))
        assert m.state == State.DONE
        return m
    if state == State.HOLD:
        m.handle(Pause(T0))
        assert m.state == State.HOLD
        return m
    m.handle(Assessment(T0, T0 + 0.001, SurfaceMode.INCHWORM, True, POSE))
    assert m.state == State.ASSESS
    if state == State.ASSESS:
        return m
    far = state == State.APPROACH
    for i in range(m.config.debounce):
        m.handle(
            Assessment(
                T0,
                T0 + 0.01 * (i + 1),
                SurfaceMode.INCHWORM,
                True,
                POSE,
                approach_distance=0.2 if far else 0.0,
                standing_edge_distance=0.6,
            )
        )
    assert m.state == state
    return m


t1 = T0 + 0.1


def _path_tok(m):
    return m.active_path_token if m.active_path_token is not None else 10_000


def _jump_tok(m):
    return m.active_jump_token if m.active_jump_token is not None else 10_000


EVENTS = {
    "start": lambda m: Start(t1),
    "pause": lambda m: Pause(t1),
    "resume": lambda m: Resume(t1),
    "abort": lambda m: Abort(t1),
    "assess_mobile": lambda m: Assessment(t1, t1, SurfaceMode.MOBILE),
    "assess_inchworm": lambda m: Assessment(t1, t1, SurfaceMode.INCHWORM, True, POSE),
    "assess_hold": lambda m: Assessment(t1, t1, SurfaceMode.HOLD),
    "assess_out_of_order": lambda m: Assessment(t1, T0 - 50.0, SurfaceMode.HOLD),
    "magnet_ok": lambda m: MagnetUpdate(t1, Foot.FRONT, MagnetMode.UNTOUCHED, True),
    "magnet_fault": lambda m: MagnetUpdate(t1, Foot.REAR, MagnetMode.FAULT, True, "sensor out of range"),
    "odom": lambda m: OdomUpdate(t1),
    "tick_fresh": lambda m: Tick(t1),
    "tick_stale": lambda m: Tick(T0 + 2.0),
    "path_ok": lambda m: PathFinished(t1, _path_tok(m), True),
    "path_fail": lambda m: PathFinished(t1, _path_tok(m), False, "diverged"),
    "path_old_token": lambda m: PathFinished(t1, 9_999, False, "cancelled"),
    "jump_ok": lambda m: JumpFinished(t1, _jump_tok(m), True),
    "jump_fail": lambda m: JumpFinished(t1, _jump_tok(m), False, "no IK"),
    "jump_old_token": lambda m: JumpFinished(t1, 9_999, False, "cancelled"),
    "magnet_cmd_ok": lambda m: MagnetCommandFinished(t1, 10_000, True),
    "magnet_cmd_fail": lambda m: MagnetCommandFinished(t1, 10_000, False, "interlock"),
    # a foothold in view that the arm reaches after 0.2 m, the standing surface's edge 0.6 m ahead
    "assess_far": lambda m: Assessment(
        t1, t1, SurfaceMode.INCHWORM, True, POSE, approach_distance=0.2, standing_edge_distance=0.6
    ),
    # no foothold in view, but the standing surface measurably goes on for 0.6 m
    "assess_hold_room": lambda m: Assessment(t1, t1, SurfaceMode.HOLD, standing_edge_distance=0.6),
    "bound_changed": lambda m: PathBoundChanged(t1),
}

I, M, A, W, H, D = State.IDLE, State.MOBILE, State.ASSESS, State.INCHWORM, State.HOLD, State.DONE  # noqa: E741
X = State.APPROACH
# expected state after each event, per state (debounce k = 3, stop_debounce = 1, two-step jump)
EXPECTED = {
    I: dict(
        start=M,
        pause=I,
        resume=I,
        abort=I,
        assess_mobile=I,
        assess_inchworm=I,
        assess_hold=I,
        assess_out_of_order=I,
        magnet_ok=I,
        magnet_fault=I,
        odom=I,
        tick_fresh=I,
        tick_stale=I,
        path_ok=I,
        path_fail=I,
        path_old_token=I,
        jump_ok=I,
        jump_fail=I,
        jump_old_token=I,
        magnet_cmd_ok=I,
        magnet_cmd_fail=I,
        assess_far=I,
        assess_hold_room=I,
        bound_changed=I,
    ),
    M: dict(
        start=M,
        pause=H,
        resume=M,
        abort=I,
        assess_mobile=M,
        assess_inchworm=A,
        assess_hold=A,
        assess_out_of_order=M,
        magnet_ok=M,
        magnet_fault=H,
        odom=M,
        tick_fresh=M,
        tick_stale=H,
        path_ok=D,
        path_fail=H,
        path_old_token=M,
        jump_ok=M,
        jump_fail=M,
        jump_old_token=M,
        magnet_cmd_ok=M,
        magnet_cmd_fail=M,
        assess_far=A,
        assess_hold_room=M,
        bound_changed=M,
    ),
    A: dict(
        start=A,
        pause=H,
        resume=A,
        abort=I,
        assess_mobile=A,
        assess_inchworm=A,
        assess_hold=A,
        assess_out_of_order=A,
        magnet_ok=A,
        magnet_fault=H,
        odom=A,
        tick_fresh=A,
        tick_stale=H,
        path_ok=A,
        path_fail=A,
        path_old_token=A,
        jump_ok=A,
        jump_fail=A,
        jump_old_token=A,
        magnet_cmd_ok=A,
        magnet_cmd_fail=A,
        assess_far=A,
        assess_hold_room=A,
        bound_changed=A,
    ),
    # A late assessment during a jump changes nothing; step 0 done -> still INCHWORM (rear follows).
    W: dict(
        start=W,
        pause=H,
        resume=W,
        abort=I,
        assess_mobile=W,
        assess_inchworm=W,
        assess_hold=W,
        assess_out_of_order=W,
        magnet_ok=W,
        magnet_fault=H,
        odom=W,
        tick_fresh=W,
        tick_stale=H,
        path_ok=W,
        path_fail=W,
        path_old_token=W,
        jump_ok=W,
        jump_fail=H,
        jump_old_token=W,
        magnet_cmd_ok=W,
        magnet_cmd_fail=W,
        assess_far=W,
        assess_hold_room=W,
        bound_changed=W,
    ),
    H: dict(
        start=H,
        pause=H,
        resume=A,
        abort=I,
        assess_mobile=H,
        assess_inchworm=H,
        assess_hold=H,
        assess_out_of_order=H,
        magnet_ok=H,
        magnet_fault=H,
        odom=H,
        tick_fresh=H,
        tick_stale=H,
        path_ok=H,
        path_fail=H,
        path_old_token=H,
        jump_ok=H,
        jump_fail=H,
        jump_old_token=H,
        magnet_cmd_ok=H,
        magnet_cmd_fail=H,
        assess_far=H,
        assess_hold_room=H,
        bound_changed=H,
    ),
    D: dict(
        start=M,
        pause=D,
        resume=D,
        abort=I,
        assess_mobile=D,
        assess_inchworm=D,
        assess_hold=D,
        assess_out_of_order=D,
        magnet_ok=D,
        magnet_fault=D,
        odom=D,
        tick_fresh=D,
        tick_stale=D,
        path_ok=D,
        path_fail=D,
        path_old_token=D,
        jump_ok=D,
        jump_fail=D,
        jump_old_token=D,
        magnet_cmd_ok=D,
        magnet_cmd_fail=D,
        assess_far=D,
        assess_hold_room=D,
        bound_changed=D,
    ),
    # APPROACH: one bad verdict is not yet a HOLD (approach_debounce 2); a foothold in reach or
    # the approach's end -> ASSESS afresh; a failed drive -> HOLD
    X: dict(
        start=X,
        pause=H,
        resume=X,
        abort=I,
        assess_mobile=X,
        assess_inchworm=A,
        assess_hold=X,
        assess_out_of_order=X,
        magnet_ok=X,
        magnet_fault=H,
        odom=X,
        tick_fresh=X,
        tick_stale=H,
        path_ok=A,
        path_fail=H,
        path_old_token=X,
        jump_ok=X,
        jump_fail=X,
        jump_old_token=X,
        magnet_cmd_ok=X,
        magnet_cmd_fail=X,
        assess_far=X,
        assess_hold_room=X,
        bound_changed=X,
    ),
}
REQUESTS = {"start", "pause", "resume", "abort"}


def test_table_is_exhaustive():
    assert set(EXPECTED) == set(State)
    for row in EXPECTED.values():
        assert set(row) == set(EVENTS)


@pytest.mark.parametrize("state", list(State), ids=lambda s: s.name)
@pytest.mark.parametrize("event", sorted(EVENTS))
def test_every_state_x_every_event(state, event):
    m = machine_in(state)
    before = len(m.history)
    out = m.handle(EVENTS[event](m))
    want = EXPECTED[state][event]
    assert m.state == want, f"{state.name} --{event}--> {m.state.name}, expected {want.name}"
    changed = want != state
    # A change is reported exactly once, with the right previous state; no change, no report.
    assert (out.transition is not None) == changed
    assert len(m.history) == before + (1 if changed else 0)
    if changed:
        assert out.transition.previous_state == state and out.transition.state == want
        assert out.transition.reason
    if event in REQUESTS:
        assert out.accepted == changed, out.message
        if not changed:
            assert out.message  # a refused request says why
    # Nothing ever drives or jumps out of HOLD/IDLE/DONE without a start or resume.
    if want in (H, I, D):
        assert not any(isinstance(c, (SendPath, SendJump)) for c in out.commands)
    # Leaving an active state for HOLD/IDLE cancels exactly the goal that was running.
    # (the goal's own end needs no cancel)
    if state in (M, X) and want in (H, I, A) and not event.startswith("path"):
        assert any(isinstance(c, CancelPath) for c in out.commands)
    # a drive is only ever commanded in a driving state
    if any(isinstance(c, SendApproach) for c in out.commands):
        assert want == X
    if any(isinstance(c, SendPath) for c in out.commands):
        assert want == M
    if state == W and want in (H, I) and not event.startswith("jump"):
        assert any(isinstance(c, CancelJump) for c in out.commands)


# ---------------------------------------------------------------------------------------------
# debounce


def test_assess_needs_k_consistent_assessments():
    m = machine_in(State.ASSESS, debounce=3)
    for i, mode in enumerate(
        [SurfaceMode.INCHWORM, SurfaceMode.INCHWORM, SurfaceMode.MOBILE, SurfaceMode.INCHWORM, SurfaceMode.INCHWORM]
    ):
        m.handle(Assessment(t1, T0 + 0.01 * (i + 1), mode, mode == SurfaceMode.INCHWORM, POSE))
        assert m.state == State.ASSESS, f"decided after {i + 1} assessments with a reset"
    out = m.handle(Assessment(t1, T0 + 0.1, SurfaceMode.INCHWORM, True, POSE))
    assert m.state == State.INCHWORM
    jump = [c for c in out.commands if isinstance(c, SendJump)]
    assert len(jump) == 1 and jump[0].moving_foot == Foot.FRONT and jump[0].foot_pose == POSE


def test_assessments_captured_before_the_stop_do_not_count():
    m = machine_in(State.MOBILE, debounce=2)
    m.handle(Assessment(T0 + 1.0, T0 + 0.9, SurfaceMode.HOLD))  # stops at t = 101 (captured at 100.9)
    assert m.state == State.ASSESS
    # Clouds captured after that one but before the stop (the robot was still moving): no vote.
    m.handle(Assessment(T0 + 1.1, T0 + 0.95, SurfaceMode.MOBILE))
    m.handle(Assessment(T0 + 1.2, T0 + 0.97, SurfaceMode.MOBILE))
    assert m.state == State.ASSESS and m.dropped_out_of_order == 0
    # An older one than the newest seen: dropped as out of order.
    m.handle(Assessment(T0 + 1.2, T0 + 0.5, SurfaceMode.MOBILE))
    assert m.dropped_out_of_order == 1
    m.handle(Assessment(T0 + 1.3, T0 + 1.25, SurfaceMode.MOBILE))
    assert m.state == State.ASSESS
    m.handle(Assessment(T0 + 1.4, T0 + 1.35, SurfaceMode.MOBILE))
    assert m.state == State.MOBILE


def test_stop_debounce_counts_consecutive_bad_assessments():
    m = machine_in(State.MOBILE, stop_debounce=2)
    m.handle(Assessment(t1, T0 + 0.01, SurfaceMode.HOLD))
    m.handle(Assessment(t1, T0 + 0.02, SurfaceMode.MOBILE))  # resets
    m.handle(Assessment(t1, T0 + 0.03, SurfaceMode.INCHWORM, True, POSE))
    assert m.state == State.MOBILE
    m.handle(Assessment(t1, T0 + 0.04, SurfaceMode.HOLD))
    assert m.state == State.ASSESS


def test_hold_assessments_lead_to_hold_with_magnets_touched():
    m = machine_in(State.ASSESS, debounce=2)
    m.handle(Assessment(t1, T0 + 0.01, SurfaceMode.HOLD))
    out = m.handle(Assessment(t1, T0 + 0.02, SurfaceMode.HOLD))
    assert m.state == State.HOLD and out.transition.event == "assessment"
    sets = [c for c in out.commands if isinstance(c, SetMagnets)]
    assert len(sets) == 1 and sets[0].mode == MagnetMode.TOUCHED and set(sets[0].feet) == {Foot.FRONT, Foot.REAR}


def test_inchworm_without_foothold_counts_as_hold():
    m = machine_in(State.ASSESS, debounce=2)
    m.handle(Assessment(t1, T0 + 0.01, SurfaceMode.INCHWORM, False))
    m.handle(Assessment(t1, T0 + 0.02, SurfaceMode.INCHWORM, False))
    assert m.state == State.HOLD


def test_assess_timeout_goes_to_hold():
    m = machine_in(State.ASSESS, assess_timeout_s=1.0, perception_timeout_s=0, magnet_timeout_s=0, odom_timeout_s=0)
    m.handle(Tick(T0 + 0.9))
    assert m.state == State.ASSESS
    out = m.handle(Tick(T0 + 1.1))
    assert m.state == State.HOLD and out.transition.event == "assess_timeout"


# ---------------------------------------------------------------------------------------------
# staleness


@pytest.mark.parametrize("missing", ["perception", "odom", "front", "rear"])
def test_any_stale_input_while_driving_holds(missing):
    m = machine_in(State.MOBILE)
    t = T0 + 0.4
    if missing != "perception":
        m.handle(Assessment(t, t, SurfaceMode.MOBILE))
    if missing != "odom":
        m.handle(OdomUpdate(t))
    for f in Foot:
        if missing != f.name.lower():
            m.handle(MagnetUpdate(t, f, MagnetMode.UNTOUCHED, True))
    m.handle(Tick(T0 + 0.55))
    assert m.state == State.HOLD
    assert "stale" in m.history[-1].reason and m.history[-1].event == "stale_input"


def test_stale_perception_during_a_jump_is_ignored_but_stale_magnets_are_not():
    m = machine_in(State.INCHWORM)
    for f in Foot:
        m.handle(MagnetUpdate(T0 + 0.9, f, MagnetMode.TOUCHED, True))
    m.handle(Tick(T0 + 1.0))  # perception is 1 s old
    assert m.state == State.INCHWORM
    m.handle(Tick(T0 + 1.5))  # magnets 0.6 s old: the link is down mid-jump
    assert m.state == State.HOLD


def test_a_frozen_or_delayed_cloud_stream_is_stale():
    m = machine_in(State.MOBILE)
    # the camera driver keeps republishing its last frame: arrivals are fresh, the capture is not
    for i in range(1, 8):
        m.handle(Assessment(T0 + 0.1 * i, T0, SurfaceMode.MOBILE))
        for f in Foot:
            m.handle(MagnetUpdate(T0 + 0.1 * i, f, MagnetMode.UNTOUCHED, True))
        m.handle(OdomUpdate(T0 + 0.1 * i))
        m.handle(Tick(T0 + 0.1 * i))
    assert m.state == State.HOLD and "surface_assessment stale" in m.history[-1].reason
    assert m.dropped_out_of_order == 7
    # a stream that arrives now but was captured 2 s ago does not count as fresh either
    feed_fresh(m, T0 + 2.0)
    m.handle(Resume(T0 + 2.0))
    assert m.state == State.ASSESS
    for i in range(1, 5):
        m.handle(Assessment(T0 + 3.0 + 0.1 * i, T0 + 2.0 + 0.1 * i, SurfaceMode.MOBILE))  # each 1 s old
    assert m.state == State.ASSESS and m.dropped_stale == 4


def test_zero_timeout_disables_a_check():
    m = machine_in(State.MOBILE, odom_timeout_s=0.0)
    for f in Foot:
        m.handle(MagnetUpdate(T0 + 5.0, f, MagnetMode.UNTOUCHED, True))
    m.handle(Assessment(T0 + 5.0, T0 + 5.0, SurfaceMode.MOBILE))
    m.handle(Tick(T0 + 5.1))
    assert m.state == State.MOBILE


def test_start_is_refused_without_fresh_inputs_or_with_a_fault():
    m = SwitchingMachine()
    out = m.handle(Start(T0))
    assert not out.accepted and "no surface_assessment" in out.message and m.state == State.IDLE
    feed_fresh(m, T0)
    out = m.handle(Start(T0 + 0.6))
    assert not out.accepted and "stale" in out.message
    feed_fresh(m, T0 + 1.0)
    m.handle(MagnetUpdate(T0 + 1.0, Foot.FRONT, MagnetMode.FAULT, True, "stalled motor"))
    out = m.handle(Start(T0 + 1.0))
    assert not out.accepted and "stalled motor" in out.message


# ---------------------------------------------------------------------------------------------
# magnets and the release interlock


def test_start_releases_touched_magnets_before_driving():
    m = SwitchingMachine()
    feed_fresh(m, T0, magnet_mode=MagnetMode.TOUCHED)
    out = m.handle(Start(T0))
    assert m.state == State.MOBILE
    assert [type(c) for c in out.commands] == [SetMagnets]
    cmd = out.commands[0]
    assert cmd.mode == MagnetMode.UNTOUCHED and set(cmd.feet) == {Foot.FRONT, Foot.REAR}
    out = m.handle(MagnetCommandFinished(t1, cmd.token, True))
    assert [type(c) for c in out.commands] == [SendPath] and out.commands[0].restart


def test_release_is_refused_by_the_controller_when_the_other_foot_is_off_the_surface():
    m = SwitchingMachine()
    feed_fresh(m, T0, magnet_mode=MagnetMode.TOUCHED)
    m.handle(MagnetUpdate(T0, Foot.REAR, MagnetMode.TOUCHED, False))  # rear foot over nothing
    out = m.handle(Start(T0))
    assert m.state == State.HOLD and m.history[-1].event == "magnet_refused"
    assert not out.accepted and "not confirmed on a surface" in out.message
    # nothing released: no UNTOUCHED command at all
    assert not any(isinstance(c, SetMagnets) and c.mode == MagnetMode.UNTOUCHED for c in out.commands)


def test_release_refused_by_firmware_holds_and_touches():
    m = SwitchingMachine()
    feed_fresh(m, T0, magnet_mode=MagnetMode.TOUCHED)
    out = m.handle(Start(T0))
    tok = out.commands[0].token
    m.handle(MagnetUpdate(T0 + 0.05, Foot.FRONT, MagnetMode.UNTOUCHED, True))  # front released, rear refused
    out = m.handle(MagnetCommandFinished(t1, tok, False, "interlock: front not touched"))
    assert m.state == State.HOLD and "interlock" in m.history[-1].reason
    sets = [c for c in out.commands if isinstance(c, SetMagnets)]
    assert sets and sets[0].mode == MagnetMode.TOUCHED and Foot.FRONT in sets[0].feet
    assert not any(isinstance(c, SendPath) for c in out.commands)


def test_hold_touches_only_feet_on_a_surface():
    m = machine_in(State.INCHWORM)
    m.handle(MagnetUpdate(t1, Foot.FRONT, MagnetMode.MOVING, False))  # the front foot is in the air
    out = m.handle(Pause(t1))
    sets = [c for c in out.commands if isinstance(c, SetMagnets)]
    assert len(sets) == 1 and sets[0].feet == (Foot.REAR,)


def test_magnet_fault_while_driving_holds():
    m = machine_in(State.MOBILE)
    out = m.handle(MagnetUpdate(t1, Foot.FRONT, MagnetMode.UNTOUCHED, True, "sensor 1 out of range"))
    assert m.state == State.HOLD and "sensor 1 out of range" in out.transition.reason


# ---------------------------------------------------------------------------------------------
# the jump and the way back to driving


def test_full_jump_cycle_two_steps_then_drive_on_the_new_surface():
    m = machine_in(State.INCHWORM)
    tok0 = m.active_jump_token
    out = m.handle(JumpFinished(T0 + 0.2, tok0, True))
    assert m.state == State.INCHWORM and out.transition is None
    follow = [c for c in out.commands if isinstance(c, SendJump)]
    assert len(follow) == 1 and follow[0].moving_foot == Foot.REAR and follow[0].step == 1
    # a late assessment and a late (cancelled) result of the first goal arrive: ignored
    m.handle(Assessment(T0 + 0.25, T0 + 0.25, SurfaceMode.HOLD))
    m.handle(JumpFinished(T0 + 0.25, tok0, False, "late duplicate"))
    assert m.state == State.INCHWORM
    for f in Foot:
        m.handle(MagnetUpdate(T0 + 0.3, f, MagnetMode.TOUCHED, True))
    out = m.handle(JumpFinished(T0 + 0.3, follow[0].token, True))
    assert m.state == State.MOBILE and out.transition.event == "jump_done"
    cmd = [c for c in out.commands if isinstance(c, SetMagnets)][0]
    assert cmd.mode == MagnetMode.UNTOUCHED
    out = m.handle(MagnetCommandFinished(T0 + 0.35, cmd.token, True))
    assert out.commands == [SendPath(out.commands[0].token, True)]


def test_a_cloud_captured_during_the_jump_does_not_stop_the_drive_on_the_new_surface():
    m = machine_in(State.INCHWORM, two_step_jump=False)
    for f in Foot:
        m.handle(MagnetUpdate(T0 + 0.3, f, MagnetMode.UNTOUCHED, True))
    m.handle(JumpFinished(T0 + 0.4, m.active_jump_token, True))
    assert m.state == State.MOBILE
    # delivered after jump_done, captured during the jump (from the old pose): no vote
    m.handle(Assessment(T0 + 0.5, T0 + 0.35, SurfaceMode.INCHWORM, True, POSE))
    assert m.state == State.MOBILE
    # captured on the new surface: it counts
    m.handle(Assessment(T0 + 0.6, T0 + 0.55, SurfaceMode.INCHWORM, True, POSE))
    assert m.state == State.ASSESS


def test_one_step_jump_config():
    m = machine_in(State.INCHWORM, two_step_jump=False)
    out = m.handle(JumpFinished(t1, m.active_jump_token, True))
    assert m.state == State.MOBILE and any(isinstance(c, SendPath) for c in out.commands)


def test_resume_goes_through_assess_and_continues_the_path():
    m = machine_in(State.HOLD, debounce=2)
    feed_fresh(m, T0 + 1.0)
    out = m.handle(Resume(T0 + 1.0))
    assert out.accepted and m.state == State.ASSESS
    m.handle(Assessment(T0 + 1.1, T0 + 1.1, SurfaceMode.MOBILE))
    out = m.handle(Assessment(T0 + 1.2, T0 + 1.2, SurfaceMode.MOBILE))
    assert m.state == State.MOBILE
    assert out.commands == [SendPath(out.commands[0].token, False)]  # the rest of the same path


def test_resume_is_refused_while_stale_or_faulted():
    m = machine_in(State.HOLD)
    out = m.handle(Resume(T0 + 2.0))
    assert not out.accepted and "stale" in out.message and m.state == State.HOLD
    feed_fresh(m, T0 + 3.0)
    m.handle(MagnetUpdate(T0 + 3.0, Foot.REAR, MagnetMode.FAULT, True, "link lost"))
    out = m.handle(Resume(T0 + 3.0))
    assert not out.accepted and "link lost" in out.message


def test_path_result_after_cancel_is_ignored():
    m = machine_in(State.MOBILE)
    tok = m.active_path_token
    m.handle(Pause(t1))
    feed_fresh(m, T0 + 0.2)
    m.handle(Resume(T0 + 0.2))
    m.handle(PathFinished(T0 + 0.3, tok, False, "cancelled"))  # the old goal's result comes late
    assert m.state == State.ASSESS


# ---------------------------------------------------------------------------------------------
# bad input


def test_bad_config_and_events_raise_typed_errors():
    with pytest.raises(ConfigError, match="debounce"):
        SwitchingMachine(SwitchingConfig(debounce=0))
    with pytest.raises(ConfigError, match="perception_timeout_s"):
        SwitchingMachine(SwitchingConfig(perception_timeout_s=math.nan))
    m = SwitchingMachine()
    with pytest.raises(EventError, match="now"):
        m.handle(Tick(math.nan))
    with pytest.raises(EventError, match="mode"):
        m.handle(Assessment(T0, T0, 7))
    with pytest.raises(EventError, match="foot"):
        m.handle(MagnetUpdate(T0, 5, MagnetMode.TOUCHED, True))
    with pytest.raises(EventError, match="stamp"):
        m.handle(Assessment(T0, math.inf, SurfaceMode.MOBILE))
    assert m.state == State.IDLE and not m.history  # nothing lost, nothing changed


# ---------------------------------------------------------------------------------------------
# property: random event streams keep the safety invariants


_event = st.one_of(
    st.builds(lambda dt: ("start", dt), st.floats(0, 0.3)),
    st.builds(lambda dt: ("pause", dt), st.floats(0, 0.3)),
    st.builds(lambda dt: ("resume", dt), st.floats(0, 0.3)),
    st.builds(lambda dt: ("abort", dt), st.floats(0, 0.3)),
    st.builds(
        lambda dt, mode, valid, late, d, edge: ("assess", dt, mode, valid, late, d, edge),
        st.floats(0, 0.3),
        st.sampled_from(list(SurfaceMode)),
        st.booleans(),
        st.booleans(),
        st.sampled_from([0.0, 0.0, 0.05, 0.2, 0.5, math.nan]),
        st.sampled_from([math.nan, 0.1, 0.3, 0.6]),
    ),
    st.builds(lambda dt, x: ("odom_at", dt, x), st.floats(0, 0.3), st.floats(0.0, 1.0)),
    st.builds(
        lambda dt, foot, mode, on: ("magnet", dt, foot, mode, on),
        st.floats(0, 0.3),
        st.sampled_from(list(Foot)),
        st.sampled_from(list(MagnetMode)),
        st.booleans(),
    ),
    st.builds(lambda dt: ("odom", dt), st.floats(0, 0.3)),
    st.builds(lambda dt: ("tick", dt), st.floats(0, 0.8)),
    st.builds(lambda dt, ok: ("path", dt, ok), st.floats(0, 0.3), st.booleans()),
    st.builds(lambda dt, ok: ("jump", dt, ok), st.floats(0, 0.3), st.booleans()),
    st.builds(lambda dt, ok: ("magcmd", dt, ok), st.floats(0, 0.3), st.booleans()),
)


@settings(max_examples=300, deadline=None)
@given(st.lists(_event, min_size=1, max_size=60))
def test_random_streams_keep_the_invariants(stream):
    m = SwitchingMachine(SwitchingConfig(debounce=2))
    now = T0
    feet = {f: (MagnetMode.UNTOUCHED, True) for f in Foot}
    last_magnet_cmd = None
    for ev in stream:
        now += ev[1]
        kind = ev[0]
        before = m.state
        if kind == "start":
            e = Start(now)
        elif kind == "pause":
            e = Pause(now)
        elif kind == "resume":
            e = Resume(now)
        elif kind == "abort":
            e = Abort(now)
        elif kind == "assess":
            e = Assessment(
                now,
                now - (1.0 if ev[4] else 0.0),
                ev[2],
                ev[3],
                POSE,
                approach_distance=ev[5],
                standing_edge_distance=ev[6],
            )
        elif kind == "magnet":
            feet[ev[2]] = (ev[3], ev[4])
            e = MagnetUpdate(now, ev[2], ev[3], ev[4])
        elif kind == "odom":
            e = OdomUpdate(now)
        elif kind == "odom_at":
            e = OdomUpdate(now, ev[2], 0.0)
        elif kind == "tick":
            e = Tick(now)
        elif kind == "path":
            e = PathFinished(now, m.active_path_token or 0, ev[2])
        elif kind == "jump":
            e = JumpFinished(now, m.active_jump_token or 0, ev[2])
        else:
            e = MagnetCommandFinished(now, last_magnet_cmd or 0, ev[2])
        out = m.handle(e)
        for c in out.commands:
            if isinstance(c, SetMagnets):
                last_magnet_cmd = c.token
                if c.mode == MagnetMode.UNTOUCHED:
                    # never release a foot unless the other one is on a surface and healthy
                    for f in c.feet:
                        mode, on = feet[Foot(1 - f)]
                        assert on and mode not in (MagnetMode.FAULT, MagnetMode.MOVING)
                    assert m.state in (State.MOBILE, State.APPROACH)
        # HOLD is left only by an explicit resume or abort
        if before == State.HOLD and m.state != State.HOLD:
            assert kind in ("resume", "abort")
        # driving or jumping commands only come in MOBILE / INCHWORM
        if any(isinstance(c, SendPath) for c in out.commands):
            assert m.state == State.MOBILE
        if any(isinstance(c, SendApproach) for c in out.commands):
            assert m.state == State.APPROACH
        if out.transition is not None and out.transition.state == State.APPROACH:
            # decided on this assessment: never past its measured edge less the wheels' offset and margin
            assert kind == "assess" and m._approach_distance <= ev[6] - 0.17 - 0.01 + 1e-9
        if any(isinstance(c, SendJump) for c in out.commands):
            assert m.state == State.INCHWORM


def _touch_commands(out):
    return [c for c in out.commands if isinstance(c, SetMagnets) and c.mode == MagnetMode.TOUCHED]


def test_hold_touches_again_a_foot_whose_touched_command_was_lost():
    """The link drops as HOLD begins: the TOUCHED command fails. Once the firmware reports again,
    the released foot is commanded TOUCHED again (rate-limited), until both feet are held."""
    m = machine_in(State.MOBILE, hold_retry_s=1.0)
    out = m.handle(MagnetUpdate(T0 + 0.1, Foot.FRONT, MagnetMode.FAULT, True, "link lost"))
    assert m.state == State.HOLD
    first = _touch_commands(out)
    assert len(first) == 1 and set(first[0].feet) == {Foot.REAR}  # the faulted foot is not commanded
    m.handle(MagnetCommandFinished(T0 + 0.2, first[0].token, False, "link down: command not sent"))
    # The link is back; the front foot reports UNTOUCHED, the rear too (its command was never sent).
    too_soon = m.handle(MagnetUpdate(T0 + 0.3, Foot.FRONT, MagnetMode.UNTOUCHED, True))
    assert _touch_commands(too_soon) == []  # within hold_retry_s of the last command
    again = _touch_commands(m.handle(MagnetUpdate(T0 + 1.2, Foot.FRONT, MagnetMode.UNTOUCHED, True)))
    assert len(again) == 1 and set(again[0].feet) == {Foot.FRONT, Foot.REAR}
    # While that command runs nothing more is sent; once both report TOUCHED nothing is sent at all.
    assert _touch_commands(m.handle(MagnetUpdate(T0 + 2.5, Foot.REAR, MagnetMode.UNTOUCHED, True))) == []
    m.handle(MagnetCommandFinished(T0 + 2.6, again[0].token, True))
    for f in Foot:
        m.handle(MagnetUpdate(T0 + 2.7, f, MagnetMode.TOUCHED, True))
    assert _touch_commands(m.handle(MagnetUpdate(T0 + 5.0, Foot.REAR, MagnetMode.TOUCHED, True))) == []
    assert m.state == State.HOLD


def test_hold_never_commands_a_foot_that_is_off_the_surface():
    m = machine_in(State.MOBILE)
    m.handle(Pause(T0 + 0.1))
    assert m.state == State.HOLD
    out = m.handle(MagnetUpdate(T0 + 5.0, Foot.FRONT, MagnetMode.UNTOUCHED, False))
    cmds = _touch_commands(out)
    assert all(Foot.FRONT not in c.feet for c in cmds)


def test_hold_retry_is_validated():
    with pytest.raises(ConfigError, match="hold_retry_s"):
        SwitchingConfig(hold_retry_s=0.0).validate()


# ---------------------------------------------------------------------------------------------
# the approach step (APPROACH) and the bounded drive


def far(now, stamp, d=0.2, edge=0.6, mode=SurfaceMode.INCHWORM, valid=True, pose=POSE):
    return Assessment(now, stamp, mode, valid, pose, approach_distance=d, standing_edge_distance=edge)


def approaching(d=0.2, edge=0.6, **cfg) -> tuple[SwitchingMachine, SendApproach, float]:
    """A machine that decided to approach: (machine, the approach command, the time)."""
    m = machine_in(State.ASSESS, **cfg)
    now = T0 + 0.1
    out = None
    for _i in range(m.config.debounce):
        out = m.handle(far(now, now, d, edge))
        now += 0.1
    assert m.state == State.APPROACH, m.history[-1].reason
    cmd = [c for c in out.commands if isinstance(c, SendApproach)]
    assert len(cmd) == 1 and cmd[0].token == m.active_path_token
    return m, cmd[0], now


def fresh(m, now, x=0.0, y=0.0):
    for f in Foot:
        m.handle(MagnetUpdate(now, f, MagnetMode.UNTOUCHED, True))
    return m.handle(OdomUpdate(now, x, y))


def assert_held(m, out, event, text):
    assert m.state == State.HOLD, m.history[-1]
    assert m.history[-1].event == event and text in m.history[-1].reason, m.history[-1].reason
    assert any(isinstance(c, CancelPath) for c in out.commands)
    touched = [c for c in out.commands if isinstance(c, SetMagnets) and c.mode == MagnetMode.TOUCHED]
    assert touched and set(touched[0].feet) == {Foot.FRONT, Foot.REAR}  # both feet held


def test_approach_drives_stops_assesses_afresh_then_jumps_to_the_fresh_foothold():
    m, cmd, now = approaching(d=0.2, edge=0.6)
    assert cmd.distance == pytest.approx(0.2)
    assert "approaching 0.200 m" in m.history[-1].reason
    fresh(m, now, 0.0, 0.0)
    for i in range(1, 20):  # drives 0.19 m, 1 cm per 0.1 s: never a stall
        now += 0.1
        fresh(m, now, 0.01 * i, 0.0)
        assert m.state == State.APPROACH
    # the odometry reaches the distance: stopped there (the goal cancelled), not on the tracker's word
    now += 0.1
    out = fresh(m, now, 0.2, 0.0)
    assert m.state == State.ASSESS and m.history[-1].event == "approach_done"
    assert "0.200 m of 0.200 m, by odometry" in m.history[-1].reason
    assert [type(c) for c in out.commands] == [CancelPath] and out.commands[0].token == cmd.token
    # the goal's own result after the stop changes nothing
    assert m.handle(PathFinished(now, cmd.token, True)).transition is None
    # a cloud captured while still approaching does not vote
    m.handle(far(now + 0.05, now - 0.05, d=0.0))
    assert m.state == State.ASSESS
    new_pose = ("pose", 0.31, 0.0)
    for i in range(m.config.debounce):
        out = m.handle(far(now + 0.1 * (i + 1), now + 0.1 * (i + 1), d=0.0, pose=new_pose))
    assert m.state == State.INCHWORM
    jump = [c for c in out.commands if isinstance(c, SendJump)]
    assert jump[0].foot_pose == new_pose and jump[0].moving_foot == Foot.FRONT


def test_an_approach_whose_goal_finishes_first_is_assessed_too():
    m, cmd, now = approaching(d=0.2)
    fresh(m, now, 0.0, 0.0)
    fresh(m, now + 0.1, 0.195, 0.0)
    m.handle(PathFinished(now + 0.2, cmd.token, True))
    assert m.state == State.ASSESS and "0.195 m of 0.200 m" in m.history[-1].reason


def test_an_approach_past_the_measured_edge_is_refused_with_the_reason():
    m = machine_in(State.ASSESS)
    # edge 0.45 m ahead, wheels 0.17 m ahead of base_link, margin 0.01 m: 0.27 m of room
    for i in range(3):
        out = m.handle(far(T0 + 0.1 * (i + 1), T0 + 0.1 * (i + 1), d=0.28, edge=0.45))
    assert m.state == State.HOLD and m.history[-1].event == "unreachable"
    assert "front wheels may go only 0.270 m" in m.history[-1].reason
    assert not any(isinstance(c, SendApproach) for c in out.commands)
    # the same with exactly the room left: driven
    m = machine_in(State.ASSESS)
    for i in range(3):
        m.handle(far(T0 + 0.1 * (i + 1), T0 + 0.1 * (i + 1), d=0.27, edge=0.45))
    assert m.state == State.APPROACH


@pytest.mark.parametrize(
    "d, edge, text",
    [
        (math.nan, 0.6, "no foothold the arm reaches"),
        (0.2, math.nan, "edge is not measured"),
        (1.5, 3.0, "max_approach_m"),
    ],
)
def test_unreachable_footholds_hold_with_the_reason(d, edge, text):
    m = machine_in(State.ASSESS)
    for i in range(3):
        out = m.handle(far(T0 + 0.1 * (i + 1), T0 + 0.1 * (i + 1), d=d, edge=edge))
    assert m.state == State.HOLD and m.history[-1].event == "unreachable"
    assert text in m.history[-1].reason
    assert _touch_commands(out)


def test_the_foothold_drifting_out_of_view_while_approaching_holds():
    m, cmd, now = approaching()
    fresh(m, now)
    # one assessment without a foothold is not yet a HOLD (approach_debounce 2) ...
    out = m.handle(far(now + 0.1, now + 0.1, valid=False))
    assert m.state == State.APPROACH and not out.commands
    out = m.handle(far(now + 0.2, now + 0.2))  # ... and a good one in between resets the count
    assert m.state == State.APPROACH
    m.handle(far(now + 0.3, now + 0.3, valid=False))
    assert m.state == State.APPROACH
    out = m.handle(far(now + 0.4, now + 0.4, d=math.nan))  # a foothold no longer reachable at all
    assert_held(m, out, "approach_lost", "drifted out of view")


def test_the_assessment_flipping_to_hold_or_mobile_while_approaching_holds():
    m, cmd, now = approaching()
    fresh(m, now)
    m.handle(Assessment(now + 0.1, now + 0.1, SurfaceMode.HOLD, reason="no plane"))
    out = m.handle(Assessment(now + 0.2, now + 0.2, SurfaceMode.HOLD, reason="no plane"))
    assert_held(m, out, "approach_lost", "flipped to HOLD")
    assert "no plane" in m.history[-1].reason
    m, cmd, now = approaching()
    fresh(m, now)
    m.handle(Assessment(now + 0.1, now + 0.1, SurfaceMode.MOBILE))
    out = m.handle(Assessment(now + 0.2, now + 0.2, SurfaceMode.MOBILE))
    assert_held(m, out, "approach_lost", "flipped to MOBILE")


def test_assessments_captured_before_the_approach_began_do_not_count():
    m, cmd, now = approaching()
    fresh(m, now)
    since = m.history[-1].time
    for i in range(5):
        m.handle(far(now + 0.01 * (i + 1), since - 0.05 + 0.001 * i, valid=False))
    assert m.state == State.APPROACH


def test_odometry_that_stops_arriving_while_approaching_holds():
    m, cmd, now = approaching(odom_timeout_s=0.5)
    for f in Foot:
        m.handle(MagnetUpdate(now + 0.6, f, MagnetMode.UNTOUCHED, True))
    m.handle(far(now + 0.6, now + 0.6))
    out = m.handle(Tick(now + 0.7))
    assert_held(m, out, "stale_input", "odom")


def test_an_approach_without_progress_holds_as_blocked():
    m, cmd, now = approaching(approach_stall_s=2.0)
    t = now
    for i in range(30):  # fresh odometry, but the position creeps < 5 mm: the wheels are blocked
        t += 0.1
        fresh(m, t, 0.0001 * i, 0.0)
        m.handle(far(t, t))
        out = m.handle(Tick(t))
        if m.state != State.APPROACH:
            break
    assert_held(m, out, "approach_stalled", "no odometry progress")
    assert t - now == pytest.approx(2.1, abs=0.15)


def test_a_failed_or_overrun_approach_holds():
    m, cmd, now = approaching()
    out = m.handle(PathFinished(now, cmd.token, False, "aborted: diverged from the path"))
    assert m.state == State.HOLD and m.history[-1].event == "approach_blocked"
    assert "diverged" in m.history[-1].reason and _touch_commands(out)
    m, cmd, now = approaching(d=0.2)
    fresh(m, now, 0.0, 0.0)
    fresh(m, now + 0.1, 0.1, 0.0)
    out = fresh(m, now + 0.2, 0.24, 0.0)  # 4 cm beyond the approach (> approach_overrun_m 3 cm)
    assert_held(m, out, "approach_overrun", "drove 0.240 m of a 0.200 m approach")


def test_an_approach_stops_early_when_the_foothold_comes_in_reach_or_the_room_ends():
    m, cmd, now = approaching()
    fresh(m, now)
    out = m.handle(far(now + 0.1, now + 0.1, d=0.005))
    assert m.state == State.ASSESS and m.history[-1].event == "approach_reached"
    assert any(isinstance(c, CancelPath) and c.token == cmd.token for c in out.commands)
    m, cmd, now = approaching()
    fresh(m, now)
    out = m.handle(far(now + 0.1, now + 0.1, d=0.1, edge=0.175))  # wheels at the edge less the margin
    assert m.state == State.ASSESS and m.history[-1].event == "approach_edge"


def test_approaches_are_bounded_in_number():
    m, cmd, now = approaching(max_approaches=2)
    for n in range(2):
        fresh(m, now)
        m.handle(PathFinished(now, m.active_path_token, True))
        assert m.state == State.ASSESS
        for _i in range(3):
            now += 0.1
            m.handle(far(now, now, d=0.1))
        if n == 0:
            assert m.state == State.APPROACH
    assert m.state == State.HOLD and "after 2 approach(es)" in m.history[-1].reason


def test_an_approach_after_resume_releases_the_held_magnets_first():
    m = machine_in(State.HOLD)
    for f in Foot:
        m.handle(MagnetUpdate(t1, f, MagnetMode.TOUCHED, True))
    m.handle(OdomUpdate(t1, 0.0, 0.0))
    m.handle(Assessment(t1, t1 + 0.001, SurfaceMode.MOBILE))
    assert m.handle(Resume(t1)).accepted and m.state == State.ASSESS
    out = None
    for i in range(3):
        out = m.handle(far(t1 + 0.1, t1 + 0.01 * (i + 1)))
    assert m.state == State.APPROACH
    release = [c for c in out.commands if isinstance(c, SetMagnets)]
    assert release and release[0].mode == MagnetMode.UNTOUCHED
    assert not any(isinstance(c, SendApproach) for c in out.commands)
    out = m.handle(MagnetCommandFinished(t1 + 0.2, release[0].token, True))
    assert [type(c) for c in out.commands] == [SendApproach]
    # a refused release holds instead
    m2 = machine_in(State.HOLD)
    for f in Foot:
        m2.handle(MagnetUpdate(t1, f, MagnetMode.TOUCHED, True))
    m2.handle(Assessment(t1, t1 + 0.001, SurfaceMode.MOBILE))
    m2.handle(Resume(t1))
    for i in range(3):
        out = m2.handle(far(t1 + 0.1, t1 + 0.01 * (i + 1)))
    tok = [c for c in out.commands if isinstance(c, SetMagnets)][0].token
    m2.handle(MagnetCommandFinished(t1 + 0.2, tok, False, "interlock"))
    assert m2.state == State.HOLD and m2.history[-1].event == "magnet_refused"


def test_no_foothold_in_view_yet_keeps_driving_while_the_surface_goes_on():
    m = machine_in(State.MOBILE)
    tok = m.active_path_token
    # room 0.6 - 0.17 - 0.01 = 0.42 m > creep_min 0.03 m: no stop
    out = m.handle(Assessment(t1, t1, SurfaceMode.HOLD, standing_edge_distance=0.6))
    assert m.state == State.MOBILE and not out.commands
    # the node bounded the path at the newly measured edge: the goal is replaced
    out = m.handle(PathBoundChanged(t1))
    assert [type(c) for c in out.commands] == [CancelPath, SendPath] and out.commands[0].token == tok
    assert out.commands[1].restart is False
    # the bounded path ends at the edge with the surface ahead not drivable: assess there
    m.handle(PathFinished(t1, m.active_path_token, True))
    assert m.state == State.ASSESS and m.history[-1].event == "path_done"
    # too little room left: a HOLD verdict stops the robot as before
    m = machine_in(State.MOBILE)
    m.handle(Assessment(t1, t1, SurfaceMode.HOLD, standing_edge_distance=0.2))
    assert m.state == State.ASSESS


def test_consistent_hold_with_room_in_assess_drives_on():
    m = machine_in(State.ASSESS)
    for i in range(3):
        out = m.handle(Assessment(t1, T0 + 0.01 * (i + 1), SurfaceMode.HOLD, standing_edge_distance=0.5))
    assert m.state == State.MOBILE and "driving on towards the next surface" in m.history[-1].reason
    assert any(isinstance(c, SendPath) and not c.restart for c in out.commands)


def test_approach_config_and_event_errors():
    for bad in (
        dict(edge_margin_m=-0.01),
        dict(max_approaches=1.5),
        dict(approach_debounce=0),
        dict(approach_stall_s=math.nan),
        dict(front_wheel_offset_m=5.0),
        dict(max_approaches=True),
    ):
        with pytest.raises(ConfigError):
            SwitchingConfig(**bad).validate()
    m = machine_in(State.ASSESS)
    for bad in (dict(approach_distance=-0.1), dict(approach_distance=math.inf), dict(standing_edge_distance=math.inf)):
        with pytest.raises(EventError):
            m.handle(Assessment(t1, t1, SurfaceMode.INCHWORM, True, POSE, **bad))
    with pytest.raises(EventError):
        m.handle(OdomUpdate(t1, math.inf, 0.0))


def test_a_bounded_path_ending_is_judged_not_done():
    m = machine_in(State.MOBILE)
    m.handle(PathFinished(t1, m.active_path_token, True, "finished", bounded=True))
    assert m.state == State.ASSESS and m.history[-1].event == "path_done"
    m = machine_in(State.MOBILE)
    m.handle(PathFinished(t1, m.active_path_token, True, "finished"))
    assert m.state == State.DONE


def test_near_the_edge_an_out_of_reach_foothold_with_the_standing_surface_out_of_view_is_no_alarm():
    """The camera no longer sees the standing surface close to its edge: perception says HOLD (a foot
    fits, out of reach, no approach it can measure); the approach measured before goes on."""
    m, cmd, now = approaching()
    fresh(m, now)
    for i in range(5):
        m.handle(
            far(now + 0.1 * (i + 1), now + 0.1 * (i + 1), d=math.nan, edge=math.nan, mode=SurfaceMode.HOLD, valid=True)
        )
    assert m.state == State.APPROACH
    # but no foothold at all (the next surface lost) is
    m.handle(far(now + 0.7, now + 0.7, d=math.nan, edge=math.nan, mode=SurfaceMode.HOLD, valid=False))
    m.handle(far(now + 0.8, now + 0.8, d=math.nan, edge=math.nan, mode=SurfaceMode.HOLD, valid=False))
    assert m.state == State.HOLD and "flipped to HOLD" in m.history[-1].reason


def test_a_foothold_out_of_reach_stops_the_drive_and_is_looked_at_from_the_edge_then_held():
    """A foot fits on the next surface but the arm does not reach it, even after the approach
    perception can measure: no creeping on; the robot approaches the measured edge (less the
    margin) to assess from nearer, and holds with perception's reason if it is still out of reach."""
    m = machine_in(State.MOBILE)
    m.handle(Assessment(t1, t1, SurfaceMode.HOLD, True, POSE, reason="out of reach", standing_edge_distance=0.6))
    assert m.state == State.ASSESS
    out = None
    for i in range(3):
        out = m.handle(
            Assessment(
                t1, t1 + 0.01 * (i + 1), SurfaceMode.HOLD, True, POSE, reason="out of reach", standing_edge_distance=0.6
            )
        )
    assert m.state == State.APPROACH and "to assess from nearer" in m.history[-1].reason
    cmd = [c for c in out.commands if isinstance(c, SendApproach)][0]
    assert cmd.distance == pytest.approx(0.6 - 0.17 - 0.01)
    now = t1 + 0.1
    fresh(m, now)
    for i in range(4):  # the same verdict on the way is no alarm
        m.handle(
            Assessment(
                now + 0.1 * (i + 1),
                now + 0.1 * (i + 1),
                SurfaceMode.HOLD,
                True,
                POSE,
                reason="out of reach",
                standing_edge_distance=0.5 - 0.1 * i,
            )
        )
    assert m.state == State.APPROACH
    m.handle(PathFinished(now + 1.0, cmd.token, True))
    assert m.state == State.ASSESS
    for i in range(3):  # at the edge the standing surface is out of view: no further approach
        m.handle(
            Assessment(
                now + 1.1,
                now + 1.0 + 0.01 * (i + 1),
                SurfaceMode.HOLD,
                True,
                POSE,
                reason="out of reach: beyond reach 0.44 m",
                standing_edge_distance=math.nan,
            )
        )
    assert m.state == State.HOLD and "beyond reach 0.44 m" in m.history[-1].reason


def test_looking_from_nearer_can_find_the_foothold_in_reach():
    m = machine_in(State.ASSESS)
    for i in range(3):
        m.handle(Assessment(t1, T0 + 0.01 * (i + 1), SurfaceMode.HOLD, True, POSE, standing_edge_distance=0.4))
    assert m.state == State.APPROACH
    fresh(m, t1)
    m.handle(far(t1 + 0.1, t1 + 0.1, d=0.0, edge=math.nan))
    assert m.state == State.ASSESS and m.history[-1].event == "approach_reached"
    for i in range(3):
        out = m.handle(far(t1 + 0.2, t1 + 0.1 + 0.01 * (i + 1), d=0.0, edge=math.nan))
    assert m.state == State.INCHWORM and any(isinstance(c, SendJump) for c in out.commands)


def test_no_room_to_look_closer_holds_at_once():
    m = machine_in(State.ASSESS)
    for i in range(3):
        m.handle(
            Assessment(
                t1, T0 + 0.01 * (i + 1), SurfaceMode.HOLD, True, POSE, reason="out of reach", standing_edge_distance=0.2
            )
        )
    assert m.state == State.HOLD and m.history[-1].event == "assessment"


def test_against_a_rising_next_surface_the_toe_bounds_the_room():
    """A wall or a step up: the front foot's toe (0.205 m ahead of base_link) meets it before the wheels."""
    m = machine_in(State.ASSESS)
    for i in range(3):
        m.handle(
            Assessment(
                t1,
                T0 + 0.01 * (i + 1),
                SurfaceMode.INCHWORM,
                True,
                POSE,
                approach_distance=0.25,
                standing_edge_distance=0.45,
                rises_ahead=True,
            )
        )
    # wheels: 0.45 - 0.17 - 0.01 = 0.27 m would do; the toe: 0.45 - 0.205 - 0.01 = 0.235 m does not
    assert m.state == State.HOLD and "may go only 0.235 m" in m.history[-1].reason
    m = machine_in(State.ASSESS)
    for i in range(3):
        m.handle(
            Assessment(
                t1,
                T0 + 0.01 * (i + 1),
                SurfaceMode.INCHWORM,
                True,
                POSE,
                approach_distance=0.25,
                standing_edge_distance=0.45,
            )
        )
    assert m.state == State.APPROACH  # a step down: the toe overhangs the lower slab
