"""The jump state machine: the order of the phases and the magnet interlock under every failure."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ara_inchworm.jump_sequence import (
    FRONT,
    REAR,
    TOUCHED,
    UNTOUCHED,
    ArmMotion,
    JumpSequence,
    MagnetCommand,
    MagnetReport,
    Outcome,
    Phase,
    SequenceError,
    run_sequence,
)


class FakeRobot:
    """Executes actions; magnets reach what they are told unless a failure is scripted."""

    def __init__(self, fail_at=None, off_surface=None, wrong_mode_at=None):
        self.mode = {FRONT: UNTOUCHED, REAR: UNTOUCHED}
        self.fail_at = fail_at
        self.off_surface = off_surface
        self.wrong_mode_at = wrong_mode_at
        self.log = []

    def __call__(self, act):
        i = len(self.log)
        self.log.append(act)
        if i == self.fail_at:
            return Outcome(False, "scripted failure")
        if isinstance(act, MagnetCommand):
            mode = act.mode if i != self.wrong_mode_at else 1 - act.mode
            self.mode[act.foot] = mode
            return Outcome(True, "", MagnetReport(act.foot, mode, i != self.off_surface))
        return Outcome(True)


def test_happy_path_order():
    seq = run_sequence(JumpSequence(FRONT), robot := FakeRobot())
    assert seq.phase == Phase.DONE and seq.progress == 1.0
    assert robot.log == [
        MagnetCommand(REAR, TOUCHED),
        ArmMotion("p_conv", REAR),
        ArmMotion("to_target", REAR),
        MagnetCommand(FRONT, TOUCHED),
        MagnetCommand(REAR, UNTOUCHED),
        ArmMotion("swing", FRONT),
        MagnetCommand(REAR, UNTOUCHED),
        MagnetCommand(FRONT, UNTOUCHED),
    ]


def test_lead_and_follow_split_the_jump_for_the_two_step_switching_controller():
    lead = run_sequence(JumpSequence(FRONT, "lead"), robot := FakeRobot())
    assert lead.phase == Phase.DONE
    assert robot.log == [
        MagnetCommand(REAR, TOUCHED),
        ArmMotion("p_conv", REAR),
        ArmMotion("to_target", REAR),
        MagnetCommand(FRONT, TOUCHED),
    ]
    follow = run_sequence(JumpSequence(REAR, "follow"), robot2 := FakeRobot())
    assert follow.phase == Phase.DONE
    assert robot2.log == [
        MagnetCommand(FRONT, TOUCHED),
        MagnetCommand(REAR, UNTOUCHED),
        ArmMotion("to_target", FRONT),
        MagnetCommand(REAR, UNTOUCHED),
        MagnetCommand(FRONT, UNTOUCHED),
    ]
    # The follow step never releases the old standing foot unless the new one is confirmed.
    f = run_sequence(JumpSequence(REAR, "follow"), robot3 := FakeRobot(off_surface=0))
    assert f.phase == Phase.FAILED and MagnetCommand(REAR, UNTOUCHED) not in robot3.log
    with pytest.raises(ValueError):
        JumpSequence(FRONT, "sideways")


def test_moving_foot_not_confirmed_keeps_the_standing_foot():
    seq = run_sequence(JumpSequence(FRONT), robot := FakeRobot(off_surface=3))
    assert seq.phase == Phase.FAILED and seq.failed_phase == Phase.TOUCH_MOVING
    assert MagnetCommand(REAR, UNTOUCHED) not in robot.log
    assert seq.holding_feet() == [REAR]


def test_arm_failure_stops_in_a_safe_state():
    seq = run_sequence(JumpSequence(REAR), robot := FakeRobot(fail_at=2))
    assert seq.phase == Phase.FAILED and "to_target failed" in seq.failure
    assert len(robot.log) == 3 and seq.holding_feet() == [FRONT]


def test_interlock_refuses_even_if_driven_out_of_order():
    seq = JumpSequence(FRONT)
    seq.phase = Phase.RELEASE_STANDING  # as if a bug skipped the moving foot's touch
    assert seq.next_action() is None
    assert seq.phase == Phase.FAILED and "refusing to release" in seq.failure


def test_report_without_pending_action_is_an_error():
    seq = JumpSequence(FRONT)
    with pytest.raises(SequenceError):
        seq.report(Outcome(True))
    with pytest.raises(ValueError):
        JumpSequence(5)


def test_abort_releases_nothing():
    seq = JumpSequence(FRONT)
    robot = FakeRobot()
    for _ in range(4):
        seq.report(robot(seq.next_action()))
    seq.abort("cancelled")
    assert seq.phase == Phase.FAILED and seq.next_action() is None
    assert seq.holding_feet() == [FRONT, REAR]


@settings(max_examples=200, deadline=None)
@given(
    fail_at=st.one_of(st.none(), st.integers(0, 8)),
    off_surface=st.one_of(st.none(), st.integers(0, 8)),
    wrong=st.one_of(st.none(), st.integers(0, 8)),
    moving=st.sampled_from([FRONT, REAR]),
    kind=st.sampled_from(["full", "lead", "follow"]),
)
def test_never_releases_the_only_attached_foot(fail_at, off_surface, wrong, moving, kind):
    robot = FakeRobot(fail_at, off_surface, wrong)
    seq = JumpSequence(moving, kind)
    # Confirmed by the fake firmware; a follow step starts with the moving foot holding (it stood last).
    touched = {FRONT: False, REAR: False}
    on_steel = {FRONT: False, REAR: False}
    if kind == "follow":
        touched[moving] = on_steel[moving] = True
    while not seq.finished:
        act = seq.next_action()
        if act is None:
            break
        if isinstance(act, MagnetCommand) and act.mode == UNTOUCHED:
            other = REAR if act.foot == FRONT else FRONT
            # Releasing a TOUCHED foot needs the other foot TOUCHED; the last step needs it on steel.
            if touched[act.foot]:
                assert touched[other] or on_steel[other]
        out = robot(act)
        if out.magnet is not None:
            touched[out.magnet.foot] = out.magnet.mode == TOUCHED and out.magnet.on_surface
            on_steel[out.magnet.foot] = out.magnet.on_surface
        seq.report(out)
    if seq.phase == Phase.FAILED:
        # Something holds the robot whenever a foot was ever lifted.
        lifted = any(isinstance(a, ArmMotion) for a in robot.log)
        if lifted:
            assert seq.attached_feet(), f"nothing holds after failing in {seq.failed_phase}"
            before_swing = ArmMotion("swing", moving) not in robot.log and kind != "follow"
            if before_swing:
                assert seq.holding_feet(), f"no TOUCHED foot after failing in {seq.failed_phase}"
