"""The switching control of the paper (Sec. III-A) as a mission state machine.

The paper's switching function S = S_pa * S_am * S_hc is computed by perception
(``ara_perception``) and arrives here as one :class:`Assessment` per point cloud, already reduced
to the mode it implies (MOBILE, INCHWORM or HOLD). The paper then "configures the robot" from a
single value of S. That is not safe on a real sensor: one noisy cloud would start an inch-worm
jump. This module adds what the paper leaves out:

- **debounce**: the robot stops (ASSESS) after ``stop_debounce`` non-drivable assessments while
  driving, and decides only after ``debounce`` (k) *consistent* assessments captured after it
  stopped (a cloud captured while still driving never counts);
- **staleness**: any input older than its timeout (perception 0.5 s, magnets, odometry) sends the
  robot to HOLD; for perception "older" is the capture stamp, so a stream that keeps arriving but
  carries old or repeated frames is stale too;
- **HOLD is sticky**: wheels stopped (goals cancelled), magnets held (TOUCHED where a foot is on a
  surface); only an explicit resume leaves it, and resume itself re-checks every input and goes
  through ASSESS again;
- **out-of-order events** are harmless: every goal carries a token and a result with an old
  token is ignored; an assessment older than the newest one seen is dropped; assessments during
  a jump are ignored (the camera looks wherever the arm points);
- **a third magnet interlock**: a foot is released (UNTOUCHED, for driving) only when the other
  foot is reported on a surface and not faulted, before the firmware's own two interlocks.

The machine is pure: :meth:`SwitchingMachine.handle` takes an event and returns an
:class:`Outcome` with the state change (if any) and the commands for the node to execute. Time is
whatever the caller passes as ``now`` (seconds, one clock); nothing here sleeps or reads a clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any, Union


class State(IntEnum):
    """Mission states; the values are those of ``ara_msgs/RobotMode``."""

    IDLE = 0
    MOBILE = 1
    ASSESS = 2
    INCHWORM = 3
    HOLD = 4
    DONE = 5


class SurfaceMode(IntEnum):
    """The mode an assessment implies; the values are those of ``ara_msgs/SurfaceAssessment``."""

    MOBILE = 0
    INCHWORM = 1
    HOLD = 2


class Foot(IntEnum):
    """``ara_msgs/MagnetState`` FRONT / REAR."""

    FRONT = 0
    REAR = 1


class MagnetMode(IntEnum):
    """``ara_msgs/MagnetState`` modes."""

    UNTOUCHED = 0
    TOUCHED = 1
    MOVING = 2
    FAULT = 3


ACTIVE_STATES = (State.MOBILE, State.ASSESS, State.INCHWORM)


class SwitchingError(Exception):
    """Base class of this module's errors."""


class ConfigError(SwitchingError, ValueError):
    """A :class:`SwitchingConfig` value is out of range."""


class EventError(SwitchingError, ValueError):
    """An event carries an impossible value (NaN time, unknown mode or foot)."""


@dataclass(frozen=True)
class SwitchingConfig:
    """Tuning of the state machine (the node fills it from its parameters).

    A timeout of 0 disables that staleness check (for a bench without that input).
    """

    debounce: int = 3  # k: consistent assessments needed in ASSESS to decide
    stop_debounce: int = 1  # non-MOBILE assessments in a row while driving before stopping
    perception_timeout_s: float = 0.5  # [s] surface_assessment older than this -> HOLD
    magnet_timeout_s: float = 0.5  # [s] magnet_state (each foot) older than this -> HOLD
    odom_timeout_s: float = 0.5  # [s] odom older than this -> HOLD (while driving or assessing)
    assess_timeout_s: float = 5.0  # [s] no consistent decision within this -> HOLD
    hold_touch_magnets: bool = True  # HOLD commands TOUCHED on every foot that is on a surface
    # [s] in HOLD, a foot still not TOUCHED (its command was lost with the link, refused, or it
    # came back on a surface) is commanded again, at most this often
    hold_retry_s: float = 1.0
    two_step_jump: bool = True  # a transition is two jump goals: front foot, then the rear follows

    def validate(self) -> "SwitchingConfig":
        """Raise :class:`ConfigError` naming the first bad value; return self."""
        if not isinstance(self.debounce, int) or not 1 <= self.debounce <= 100:
            raise ConfigError(f"debounce must be an integer in [1, 100], got {self.debounce!r}")
        if not isinstance(self.stop_debounce, int) or not 1 <= self.stop_debounce <= 100:
            raise ConfigError(f"stop_debounce must be an integer in [1, 100], got {self.stop_debounce!r}")
        for name in ("perception_timeout_s", "magnet_timeout_s", "odom_timeout_s"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or not 0.0 <= v <= 60.0:
                raise ConfigError(f"{name} must be in [0, 60] s (0 = off), got {v!r}")
        v = self.assess_timeout_s
        if not isinstance(v, (int, float)) or not math.isfinite(v) or not 0.05 <= v <= 600.0:
            raise ConfigError(f"assess_timeout_s must be in [0.05, 600] s, got {v!r}")
        v = self.hold_retry_s
        if not isinstance(v, (int, float)) or not math.isfinite(v) or not 0.05 <= v <= 60.0:
            raise ConfigError(f"hold_retry_s must be in [0.05, 60] s, got {v!r}")
        return self


# ------------------------------------------------------------------------------------------------
# Events (what the node feeds in)


@dataclass(frozen=True)
class Start:
    """start_mission: IDLE/DONE -> MOBILE."""

    now: float


@dataclass(frozen=True)
class Pause:
    """pause_mission: an active state -> HOLD."""

    now: float


@dataclass(frozen=True)
class Resume:
    """resume_mission: HOLD -> ASSESS (when every input is fresh and no magnet is faulted)."""

    now: float


@dataclass(frozen=True)
class Abort:
    """abort_mission: any state but IDLE -> IDLE, goals cancelled, magnets held."""

    now: float


@dataclass(frozen=True)
class Assessment:
    """One surface assessment: ``stamp`` is the cloud's capture time, ``now`` its arrival."""

    now: float
    stamp: float
    mode: int
    foot_pose_valid: bool = False
    foot_pose: Any = None  # opaque to the machine: handed back in SendJump
    reason: str = ""


@dataclass(frozen=True)
class MagnetUpdate:
    """One foot's magnet_state."""

    now: float
    foot: int
    mode: int
    on_surface: bool
    fault: str = ""


@dataclass(frozen=True)
class OdomUpdate:
    """An odometry message arrived (only its freshness matters here)."""

    now: float


@dataclass(frozen=True)
class Tick:
    """Periodic time step: staleness and ASSESS timeout checks."""

    now: float


@dataclass(frozen=True)
class PathFinished:
    """The track_path goal ``token`` ended (a rejected or unreachable goal is success=False)."""

    now: float
    token: int
    success: bool
    message: str = ""


@dataclass(frozen=True)
class JumpFinished:
    """The inchworm_jump goal ``token`` ended (rejected / failed / cancelled: success=False)."""

    now: float
    token: int
    success: bool
    message: str = ""


@dataclass(frozen=True)
class MagnetCommandFinished:
    """The SetMagnets command ``token`` ended (all feet reached the mode, or the first refusal)."""

    now: float
    token: int
    success: bool
    message: str = ""


Event = Union[
    Start, Pause, Resume, Abort, Assessment, MagnetUpdate, OdomUpdate, Tick, PathFinished, JumpFinished,
    MagnetCommandFinished,
]

# ------------------------------------------------------------------------------------------------
# Commands (what the node must do)


@dataclass(frozen=True)
class SendPath:
    """Send a track_path goal. ``restart``: a new coverage path from here (a new surface);
    otherwise the rest of the current one."""

    token: int
    restart: bool


@dataclass(frozen=True)
class CancelPath:
    token: int


@dataclass(frozen=True)
class SendJump:
    """Send an inchworm_jump goal. ``foot_pose`` None: the follow step (node computes the pose)."""

    token: int
    moving_foot: Foot
    foot_pose: Any
    step: int


@dataclass(frozen=True)
class CancelJump:
    token: int


@dataclass(frozen=True)
class SetMagnets:
    """Command ``mode`` on ``feet`` one after the other; report one MagnetCommandFinished."""

    token: int
    mode: MagnetMode
    feet: tuple


Command = Union[SendPath, CancelPath, SendJump, CancelJump, SetMagnets]


@dataclass(frozen=True)
class Transition:
    """A state change (what robot_mode publishes)."""

    state: State
    previous_state: State
    event: str
    reason: str
    time: float


@dataclass
class Outcome:
    """Result of one event: the state change (or None), commands, and for a request its answer."""

    transition: Transition | None = None
    commands: list = field(default_factory=list)
    accepted: bool = True
    message: str = ""


@dataclass
class _FootInfo:
    time: float
    mode: int
    on_surface: bool
    fault: str


def _finite(name: str, v: float) -> float:
    if not isinstance(v, (int, float)) or not math.isfinite(v):
        raise EventError(f"{name} must be a finite number, got {v!r}")
    return float(v)


class SwitchingMachine:
    """The mission state machine; feed events to :meth:`handle`, execute the returned commands."""

    def __init__(self, config: SwitchingConfig | None = None) -> None:
        self.config = (config or SwitchingConfig()).validate()
        self.state = State.IDLE
        self.history: list[Transition] = []
        self._tokens = 0
        self._path_token: int | None = None
        self._jump_token: int | None = None
        self._magnet_token: int | None = None
        self._hold_retry_at = -math.inf  # HOLD: earliest time to command TOUCHED again
        self._now = 0.0  # the time of the event being handled
        self._magnet_purpose: str = ""
        self._restart_path = True
        self._jump_step = 0
        self._last_perception: float | None = None
        self._last_odom: float | None = None
        self._newest_stamp: float | None = None
        self._feet: dict[int, _FootInfo] = {}
        self._mobile_bad = 0
        self._assess_since = 0.0
        self._mobile_since = 0.0
        self._assess_mode: int | None = None
        self._assess_count = 0
        self.dropped_out_of_order = 0
        self.dropped_stale = 0

    # -- public helpers ------------------------------------------------------------------------
    @property
    def active_path_token(self) -> int | None:
        return self._path_token

    @property
    def active_jump_token(self) -> int | None:
        return self._jump_token

    @property
    def active_magnet_token(self) -> int | None:
        return self._magnet_token

    def set_config(self, config: SwitchingConfig) -> None:
        """Replace the tuning (validated first); the state is kept."""
        self.config = config.validate()

    def stale_reason(self, now: float, state: State | None = None) -> str | None:
        """Why the inputs needed in ``state`` (default: the current one) are not fresh, or None."""
        state = self.state if state is None else state
        cfg = self.config
        if state in (State.MOBILE, State.ASSESS):
            t = cfg.perception_timeout_s
            if t > 0:
                if self._last_perception is None:
                    return "no surface_assessment received"
                if now - self._last_perception > t:
                    return f"surface_assessment stale ({now - self._last_perception:.2f} s > {t:.2f} s)"
            t = cfg.odom_timeout_s
            if t > 0:
                if self._last_odom is None:
                    return "no odom received"
                if now - self._last_odom > t:
                    return f"odom stale ({now - self._last_odom:.2f} s > {t:.2f} s)"
        if state in ACTIVE_STATES:
            t = cfg.magnet_timeout_s
            if t > 0:
                for foot in Foot:
                    info = self._feet.get(foot)
                    if info is None:
                        return f"no magnet_state received for the {foot.name.lower()} foot"
                    if now - info.time > t:
                        age = now - info.time
                        return f"magnet_state of the {foot.name.lower()} foot stale ({age:.2f} s > {t:.2f} s)"
        return None

    def fault_reason(self) -> str | None:
        """A magnet fault currently reported, or None."""
        for foot in Foot:
            info = self._feet.get(foot)
            if info is not None and (info.mode == MagnetMode.FAULT or info.fault):
                return f"magnet fault on the {foot.name.lower()} foot: {info.fault or 'FAULT'}"
        return None

    # -- the machine ---------------------------------------------------------------------------
    def handle(self, event: Event) -> Outcome:
        """Process one event; return what changed and what to do."""
        now = _finite("now", event.now)
        self._now = now
        handler = {
            Start: self._on_start,
            Pause: self._on_pause,
            Resume: self._on_resume,
            Abort: self._on_abort,
            Assessment: self._on_assessment,
            MagnetUpdate: self._on_magnet,
            OdomUpdate: self._on_odom,
            Tick: self._on_tick,
            PathFinished: self._on_path,
            JumpFinished: self._on_jump,
            MagnetCommandFinished: self._on_magnet_command,
        }.get(type(event))
        if handler is None:
            raise EventError(f"unknown event {event!r}")
        return handler(event, now)

    # -- transitions ---------------------------------------------------------------------------
    def _token(self) -> int:
        self._tokens += 1
        return self._tokens

    def _go(self, out: Outcome, state: State, event: str, reason: str, now: float) -> Outcome:
        t = Transition(state=state, previous_state=self.state, event=event, reason=reason, time=now)
        self.state = state
        self.history.append(t)
        out.transition = t
        return out

    def _cancel_goals(self, out: Outcome) -> None:
        if self._path_token is not None:
            out.commands.append(CancelPath(self._path_token))
            self._path_token = None
        if self._jump_token is not None:
            out.commands.append(CancelJump(self._jump_token))
            self._jump_token = None
        # A pending magnet command's result no longer drives anything.
        self._magnet_token = None

    def _hold_magnets(self, out: Outcome) -> None:
        if not self.config.hold_touch_magnets:
            return
        feet = tuple(f for f in Foot if (info := self._feet.get(f)) is not None and info.on_surface
                     and info.mode != MagnetMode.FAULT and info.mode != MagnetMode.TOUCHED)
        if feet:
            tok = self._token()
            self._magnet_token = tok
            self._magnet_purpose = "hold"
            self._hold_retry_at = self._now + self.config.hold_retry_s
            out.commands.append(SetMagnets(tok, MagnetMode.TOUCHED, feet))

    def _to_hold(self, out: Outcome, event: str, reason: str, now: float) -> Outcome:
        self._cancel_goals(out)
        self._hold_magnets(out)
        return self._go(out, State.HOLD, event, reason, now)

    def _enter_assess(self, out: Outcome, event: str, reason: str, now: float) -> Outcome:
        self._cancel_goals(out)
        self._assess_since = now
        self._assess_mode = None
        self._assess_count = 0
        return self._go(out, State.ASSESS, event, reason, now)

    def _enter_mobile(self, out: Outcome, event: str, reason: str, now: float, restart: bool) -> Outcome:
        """MOBILE: first bring both arrays to UNTOUCHED (if needed), then drive."""
        self._mobile_bad = 0
        self._mobile_since = now
        self._restart_path = restart
        need = tuple(f for f in Foot if (info := self._feet.get(f)) is None or info.mode != MagnetMode.UNTOUCHED)
        if need:
            # Third interlock (the firmware has two more): never release a foot unless the other one
            # is reported on a surface and healthy, so the robot never hangs on the foot released.
            for f in need:
                other = self._feet.get(Foot(1 - f))
                if other is None or not other.on_surface or other.mode in (MagnetMode.FAULT, MagnetMode.MOVING):
                    why = (f"release of the {Foot(f).name.lower()} magnet refused by the controller: the "
                           f"{Foot(1 - f).name.lower()} foot is not confirmed on a surface")
                    return self._to_hold(out, "magnet_refused", why, now)
            tok = self._token()
            self._magnet_token = tok
            self._magnet_purpose = "release"
            out.commands.append(SetMagnets(tok, MagnetMode.UNTOUCHED, need))
            return self._go(out, State.MOBILE, event, reason + "; releasing magnets for driving", now)
        tok = self._token()
        self._path_token = tok
        out.commands.append(SendPath(tok, restart))
        return self._go(out, State.MOBILE, event, reason, now)

    # -- handlers ------------------------------------------------------------------------------
    def _refuse(self, message: str) -> Outcome:
        return Outcome(accepted=False, message=message)

    def _on_start(self, ev: Start, now: float) -> Outcome:
        if self.state not in (State.IDLE, State.DONE):
            if self.state == State.HOLD:
                return self._refuse("in HOLD: resume or abort the mission first")
            return self._refuse(f"a mission is already running ({self.state.name})")
        why = self.fault_reason() or self.stale_reason(now, State.MOBILE)
        if why:
            return self._refuse(f"cannot start: {why}")
        out = self._enter_mobile(Outcome(message="mission started"), "start", "mission started", now, restart=True)
        if out.transition is not None and out.transition.state == State.HOLD:
            # Not started: it went straight to HOLD (a refused release); say so to the caller.
            out.accepted = False
            out.message = out.transition.reason
        return out

    def _on_pause(self, ev: Pause, now: float) -> Outcome:
        if self.state not in ACTIVE_STATES:
            return self._refuse(f"nothing to pause in {self.state.name}")
        return self._to_hold(Outcome(message="paused"), "pause", "mission paused by the operator", now)

    def _on_resume(self, ev: Resume, now: float) -> Outcome:
        if self.state != State.HOLD:
            return self._refuse(f"resume only leaves HOLD (state is {self.state.name})")
        why = self.fault_reason() or self.stale_reason(now, State.ASSESS)
        if why:
            return self._refuse(f"cannot resume: {why}")
        # Back through ASSESS: the surface is judged afresh before anything moves.
        out = self._enter_assess(Outcome(message="resumed"), "resume", "resumed by the operator: assessing", now)
        return out

    def _on_abort(self, ev: Abort, now: float) -> Outcome:
        if self.state == State.IDLE:
            return self._refuse("no mission to abort")
        out = Outcome(message="aborted")
        self._cancel_goals(out)
        self._hold_magnets(out)
        return self._go(out, State.IDLE, "abort", "mission aborted by the operator", now)

    def _on_assessment(self, ev: Assessment, now: float) -> Outcome:
        stamp = _finite("stamp", ev.stamp)
        if ev.mode not in (SurfaceMode.MOBILE, SurfaceMode.INCHWORM, SurfaceMode.HOLD):
            raise EventError(f"unknown assessment mode {ev.mode!r}")
        out = Outcome()
        if self._newest_stamp is not None and stamp <= self._newest_stamp:
            # Captured before (or is) one already seen: a late delivery or a frozen camera
            # republishing its last frame. It says nothing new and must not look like fresh input.
            self.dropped_out_of_order += 1
            return out
        t = self.config.perception_timeout_s
        if t > 0 and now - stamp > t:
            # Arrives now but was captured long ago (a delayed or replayed stream): stale data is
            # no evidence, so it neither refreshes perception nor votes.
            self.dropped_stale += 1
            return out
        self._newest_stamp = stamp
        self._last_perception = now
        mode = SurfaceMode(ev.mode)
        if mode == SurfaceMode.INCHWORM and not ev.foot_pose_valid:
            mode = SurfaceMode.HOLD  # an inch-worm verdict without a foothold is no verdict
        if self.state == State.MOBILE:
            if stamp < self._mobile_since:
                # Captured before this drive began: during the jump (the camera looked wherever the
                # arm pointed, from the old pose) or while assessing. It says nothing about the
                # surface the robot now drives on (seen in the demo: a cloud of the wall taken from
                # the floor, delivered after jump_done, stopped the robot on the wall).
                return out
            if mode == SurfaceMode.MOBILE:
                self._mobile_bad = 0
                return out
            self._mobile_bad += 1
            if self._mobile_bad >= self.config.stop_debounce:
                return self._enter_assess(out, "assessment", f"surface not drivable ({mode.name}): stopping to assess"
                                          + (f": {ev.reason}" if ev.reason else ""), now)
            return out
        if self.state == State.ASSESS:
            if stamp < self._assess_since:
                return out  # captured while still moving: it does not count
            if mode == self._assess_mode:
                self._assess_count += 1
            else:
                self._assess_mode = mode
                self._assess_count = 1
            if self._assess_count < self.config.debounce:
                return out
            k = self.config.debounce
            detail = f" ({ev.reason})" if ev.reason else ""
            if mode == SurfaceMode.MOBILE:
                return self._enter_mobile(out, "assessment", f"{k} consistent MOBILE assessments{detail}", now,
                                          restart=False)
            if mode == SurfaceMode.INCHWORM:
                tok = self._token()
                self._jump_token = tok
                self._jump_step = 0
                out.commands.append(SendJump(tok, Foot.FRONT, ev.foot_pose, 0))
                return self._go(out, State.INCHWORM, "assessment", f"{k} consistent INCHWORM assessments{detail}", now)
            return self._to_hold(out, "assessment", f"{k} consistent HOLD assessments{detail}", now)
        # INCHWORM (late or mid-jump assessments), HOLD, IDLE, DONE: freshness only.
        return out

    def _on_magnet(self, ev: MagnetUpdate, now: float) -> Outcome:
        if ev.foot not in (Foot.FRONT, Foot.REAR):
            raise EventError(f"unknown foot {ev.foot!r}")
        if ev.mode not in tuple(MagnetMode):
            raise EventError(f"unknown magnet mode {ev.mode!r}")
        self._feet[ev.foot] = _FootInfo(now, ev.mode, bool(ev.on_surface), ev.fault or "")
        out = Outcome()
        if self.state in ACTIVE_STATES:
            why = self.fault_reason()
            if why:
                return self._to_hold(out, "magnet_fault", why, now)
        elif self.state == State.HOLD and self._magnet_token is None and now >= self._hold_retry_at:
            # "HOLD: magnets held" must stay true after the TOUCHED command was lost (the link was
            # down when HOLD began, the firmware refused it) or a foot came back on a surface:
            # command the feet that are on a surface and not yet TOUCHED again.
            self._hold_magnets(out)
        return out

    def _on_odom(self, ev: OdomUpdate, now: float) -> Outcome:
        self._last_odom = now
        return Outcome()

    def _on_tick(self, ev: Tick, now: float) -> Outcome:
        out = Outcome()
        if self.state not in ACTIVE_STATES:
            return out
        why = self.stale_reason(now)
        if why:
            return self._to_hold(out, "stale_input", why, now)
        if self.state == State.ASSESS and now - self._assess_since > self.config.assess_timeout_s:
            return self._to_hold(out, "assess_timeout",
                                 f"no {self.config.debounce} consistent assessments within "
                                 f"{self.config.assess_timeout_s:.1f} s", now)
        return out

    def _on_path(self, ev: PathFinished, now: float) -> Outcome:
        out = Outcome()
        if ev.token != self._path_token or self.state != State.MOBILE:
            return out  # a goal we already cancelled or replaced
        self._path_token = None
        if ev.success:
            return self._go(out, State.DONE, "path_done", "coverage path finished" +
                            (f": {ev.message}" if ev.message else ""), now)
        return self._to_hold(out, "path_failed", f"track_path failed: {ev.message or 'no reason given'}", now)

    def _on_jump(self, ev: JumpFinished, now: float) -> Outcome:
        out = Outcome()
        if ev.token != self._jump_token or self.state != State.INCHWORM:
            return out
        self._jump_token = None
        if not ev.success:
            return self._to_hold(out, "jump_failed",
                                 f"inchworm_jump step {self._jump_step} failed: {ev.message or 'no reason given'}", now)
        if self.config.two_step_jump and self._jump_step == 0:
            tok = self._token()
            self._jump_token = tok
            self._jump_step = 1
            out.commands.append(SendJump(tok, Foot.REAR, None, 1))
            return out  # still INCHWORM: no state change
        return self._enter_mobile(out, "jump_done", "inch-worm jump finished: driving on the new surface", now,
                                  restart=True)

    def _on_magnet_command(self, ev: MagnetCommandFinished, now: float) -> Outcome:
        out = Outcome()
        if ev.token != self._magnet_token:
            return out
        self._magnet_token = None
        if self._magnet_purpose == "hold":
            # Already in HOLD (or IDLE): a refused TOUCHED changes no state, the node logs it.
            out.accepted = ev.success
            out.message = ev.message
            return out
        if self.state != State.MOBILE:
            return out
        if not ev.success:
            return self._to_hold(out, "magnet_refused", f"magnet release refused: {ev.message or 'no reason given'}",
                                 now)
        tok = self._token()
        self._path_token = tok
        out.commands.append(SendPath(tok, self._restart_path))
        return out
