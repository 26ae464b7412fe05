"""The inch-worm jump as a state machine (paper Sec. "Inch-worm transformation", Fig. inch-worm jump).

    standing foot TOUCHED (confirmed) -> P_conv -> moving foot to the target -> moving foot TOUCHED
    (confirmed) -> standing foot UNTOUCHED -> lift the old standing foot and bring it over (the moving
    foot is now the arm's base) -> both feet on the target plane -> mobile configuration -> both
    feet UNTOUCHED (mobile transformation).

Three shapes of the sequence (``kind``):
- ``full``: the whole jump above in one go (the swing lands the old standing foot in the mobile
  configuration next to the moved one);
- ``lead`` and ``follow``: the same jump split in the two goals the switching controller sends
  (two_step_jump): ``lead`` moves the free foot onto the target and touches it; ``follow`` confirms the
  new standing foot, releases the old one, brings it to its own target, confirms it on steel and
  releases the standing foot for the mobile transformation.

The machine is pure: it hands out actions (a magnet command or an arm motion) and is told their
outcomes; the node executes them. Safety lives here, not in the executor:
- a foot is only commanded UNTOUCHED when the *other* foot's TOUCHED state was confirmed by the
  firmware's reported state (mode TOUCHED and on a surface), or, for the very last step into the
  mobile transformation, when the other foot was confirmed lying on steel in UNTOUCHED mode;
- any failure stops the machine in FAILED without commanding anything: the magnets keep their state,
  so the attached foot (or feet) stay attached; ``holding_feet`` says which foot holds the robot.
The paper releases the standing foot as soon as the first foot "reaches" the target; we wait for the
firmware's confirmation, because a foot that stopped 2 mm short would otherwise leave the robot
hanging on nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from ara_common.enums import Foot, MagnetMode

# The ara_msgs codes (ara_common.enums), under the short names this module's tables use.
FRONT, REAR = Foot.FRONT, Foot.REAR
UNTOUCHED, TOUCHED, MOVING, FAULT = MagnetMode.UNTOUCHED, MagnetMode.TOUCHED, MagnetMode.MOVING, MagnetMode.FAULT


class SequenceError(RuntimeError):
    """The sequence was driven wrongly (an outcome reported with no action pending, a finished machine)."""


class Phase(Enum):
    TOUCH_STANDING = "touch_standing"
    RELEASE_MOVING = "release_moving"
    TO_CONV = "p_conv"
    TO_TARGET = "to_target"
    TOUCH_MOVING = "touch_moving"
    RELEASE_STANDING = "release_standing"
    SWING = "swing"
    CONFIRM_SWUNG = "confirm_swung"
    CONFIRM_MOVING = "confirm_moving"
    RELEASE_FOR_MOBILE = "release_for_mobile"
    DONE = "done"
    FAILED = "failed"


SEQUENCES = {
    "full": [
        Phase.TOUCH_STANDING,
        Phase.TO_CONV,
        Phase.TO_TARGET,
        Phase.TOUCH_MOVING,
        Phase.RELEASE_STANDING,
        Phase.SWING,
        Phase.CONFIRM_SWUNG,
        Phase.RELEASE_FOR_MOBILE,
        Phase.DONE,
    ],
    "lead": [Phase.TOUCH_STANDING, Phase.TO_CONV, Phase.TO_TARGET, Phase.TOUCH_MOVING, Phase.DONE],
    "follow": [
        Phase.TOUCH_STANDING,
        Phase.RELEASE_MOVING,
        Phase.TO_TARGET,
        Phase.CONFIRM_MOVING,
        Phase.RELEASE_FOR_MOBILE,
        Phase.DONE,
    ],
}
ORDER = SEQUENCES["full"]


@dataclass(frozen=True)
class MagnetCommand:
    """Command ``foot`` (FRONT/REAR) to ``mode`` (UNTOUCHED/TOUCHED); wait for the firmware's answer."""

    foot: int
    mode: int


@dataclass(frozen=True)
class ArmMotion:
    """Plan and execute an arm motion: ``stage`` 'p_conv', 'to_target' or 'swing'; ``base_foot`` holds the arm."""

    stage: str
    base_foot: int


@dataclass
class MagnetReport:
    """What the firmware reported for one foot (from SetMagnetMode's response state)."""

    foot: int
    mode: int
    on_surface: bool


@dataclass
class Outcome:
    """Result of an action: ``ok``, a message, and the magnet state reached (for magnet commands)."""

    ok: bool
    message: str = ""
    magnet: MagnetReport | None = None


class JumpSequence:
    """One jump of ``moving_foot`` (the other foot stands), driven by ``next_action`` / ``report``."""

    def __init__(self, moving_foot: int, kind: str = "full"):
        if moving_foot not in (FRONT, REAR):
            raise ValueError(f"moving_foot must be FRONT (0) or REAR (1), got {moving_foot!r}")
        if kind not in SEQUENCES:
            raise ValueError(f"kind must be one of {sorted(SEQUENCES)}, got {kind!r}")
        self.kind = kind
        self.order = SEQUENCES[kind]
        self.moving = moving_foot
        self.standing = REAR if moving_foot == FRONT else FRONT
        self.phase = Phase.TOUCH_STANDING
        self.failed_phase: Phase | None = None
        self.failure = ""
        self._pending = None
        # What the firmware confirmed last, per foot: (mode, on_surface); None = unknown.
        self.known: dict[int, MagnetReport | None] = {FRONT: None, REAR: None}
        self.history: list[tuple[str, object, bool, str]] = []

    # ---- queries -----------------------------------------------------------------------------------
    @property
    def finished(self) -> bool:
        return self.phase in (Phase.DONE, Phase.FAILED)

    @property
    def progress(self) -> float:
        """0..1 over the whole jump."""
        if self.phase == Phase.FAILED:
            return self.order.index(self.failed_phase) / (len(self.order) - 1) if self.failed_phase else 0.0
        return self.order.index(self.phase) / (len(self.order) - 1)

    def confirmed_touched(self, foot: int) -> bool:
        k = self.known[foot]
        return k is not None and k.mode == TOUCHED and k.on_surface

    def confirmed_on_steel(self, foot: int) -> bool:
        k = self.known[foot]
        return k is not None and k.mode in (TOUCHED, UNTOUCHED) and k.on_surface

    def holding_feet(self) -> list[int]:
        """Feet confirmed TOUCHED: full holding force."""
        return [f for f in (FRONT, REAR) if self.confirmed_touched(f)]

    def attached_feet(self) -> list[int]:
        """Feet confirmed on steel (TOUCHED, or UNTOUCHED at 1 mm, which still adheres: the paper's mobile mode)."""
        return [f for f in (FRONT, REAR) if self.confirmed_on_steel(f)]

    # ---- driving -------------------------------------------------------------------------------------
    def next_action(self):
        """The action for the current phase (None once finished). Call ``report`` with its outcome."""
        if self.finished:
            return None
        if self._pending is not None:
            return self._pending
        p = self.phase
        if p == Phase.TOUCH_STANDING:
            act = MagnetCommand(self.standing, TOUCHED)
        elif p == Phase.RELEASE_MOVING:
            if not self.confirmed_touched(self.standing):
                return self._fail("refusing to release the moving foot: the standing foot is not confirmed TOUCHED")
            act = MagnetCommand(self.moving, UNTOUCHED)
        elif p == Phase.CONFIRM_MOVING:
            act = MagnetCommand(self.moving, UNTOUCHED)
        elif p == Phase.TO_CONV:
            act = ArmMotion("p_conv", self.standing)
        elif p == Phase.TO_TARGET:
            act = ArmMotion("to_target", self.standing)
        elif p == Phase.TOUCH_MOVING:
            act = MagnetCommand(self.moving, TOUCHED)
        elif p == Phase.RELEASE_STANDING:
            if not self.confirmed_touched(self.moving):  # the interlock: never release the only attached foot
                return self._fail("refusing to release the standing foot: the moving foot is not confirmed TOUCHED")
            act = MagnetCommand(self.standing, UNTOUCHED)
        elif p == Phase.SWING:
            if not self.confirmed_touched(self.moving):
                return self._fail("refusing to swing: the new base foot is not confirmed TOUCHED")
            act = ArmMotion("swing", self.moving)
        elif p == Phase.CONFIRM_SWUNG:
            # Already untouched: asking again makes the firmware confirm that the foot lies on steel.
            act = MagnetCommand(self.standing, UNTOUCHED)
        elif p == Phase.RELEASE_FOR_MOBILE:
            # full: the moved foot is the base now and the swung (old standing) foot lies beside it;
            # follow: the standing foot is the base and the moved foot lies beside it.
            base, other = (self.moving, self.standing) if self.kind == "full" else (self.standing, self.moving)
            if not self.confirmed_on_steel(other):
                return self._fail("refusing to release the base foot: the other foot is not confirmed on steel")
            act = MagnetCommand(base, UNTOUCHED)
        else:  # pragma: no cover - DONE/FAILED handled above
            return None
        self._pending = act
        return act

    def report(self, outcome: Outcome) -> Phase:
        """Record the outcome of the pending action and advance (or fail). Returns the new phase."""
        if self._pending is None:
            raise SequenceError(f"no action pending in phase {self.phase.value}")
        act, self._pending = self._pending, None
        self.history.append((self.phase.value, act, outcome.ok, outcome.message))
        if outcome.magnet is not None:
            self.known[outcome.magnet.foot] = outcome.magnet
        if not outcome.ok:
            self._fail(f"{self.phase.value} failed: {outcome.message}")
            return self.phase
        if isinstance(act, MagnetCommand):
            m = outcome.magnet
            if m is None or m.foot != act.foot or m.mode != act.mode:
                self._fail(f"{self.phase.value}: the firmware did not confirm foot {act.foot} mode {act.mode}")
                return self.phase
            if act.mode == TOUCHED and not m.on_surface:
                self._fail(f"{self.phase.value}: foot {act.foot} TOUCHED but not on a surface")
                return self.phase
            if self.phase in (Phase.CONFIRM_SWUNG, Phase.CONFIRM_MOVING) and not m.on_surface:
                self._fail(f"{self.phase.value}: the foot is not on steel")
                return self.phase
        self.phase = self.order[self.order.index(self.phase) + 1]
        return self.phase

    def abort(self, reason: str) -> None:
        """Stop where we are (e.g. the action was cancelled); nothing is released."""
        if not self.finished:
            self._pending = None
            self._fail(f"aborted: {reason}")

    def _fail(self, reason: str):
        self.failed_phase = self.phase
        self.failure = reason
        self.phase = Phase.FAILED
        self._pending = None
        return None


def run_sequence(seq: JumpSequence, execute) -> JumpSequence:
    """Drive ``seq`` to the end with ``execute(action) -> Outcome`` (exceptions are the caller's)."""
    while not seq.finished:
        act = seq.next_action()
        if act is None:
            break
        seq.report(execute(act))
    return seq
