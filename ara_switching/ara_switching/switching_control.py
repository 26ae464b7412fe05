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
  foot is reported on a surface and not faulted, before the firmware's own two interlocks;
- **an approach step** (APPROACH): when the consistent decision is INCHWORM but the arm reaches
  the foothold only after a straight drive (``approach_distance`` > 0), the robot drives that far
  slowly, never past the measured edge of the standing surface less the front wheels' offset and
  a margin, stops and assesses afresh before it jumps; the foothold leaving the view, a HOLD
  verdict, stalled odometry or a blocked drive each end in HOLD with the reason;
- **a bounded drive**: while driving, a HOLD verdict that still measures the standing surface's
  edge far enough ahead (no foothold in view *yet*) does not stop the robot: it drives on towards
  the next surface (the node ends the path short of that edge).

The machine is pure: :meth:`SwitchingMachine.handle` takes an event and returns an
:class:`Outcome` with the state change (if any) and the commands for the node to execute. Time is
whatever the caller passes as ``now`` (seconds, one clock); nothing here sleeps or reads a clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Union

from ara_common.enums import Foot, MagnetMode, MissionState, SurfaceMode


# The mission states (RobotMode), assessment modes, feet and magnet modes are the shared codes of
# ara_common (values pinned to ara_msgs there); ``State`` is this machine's name for the states.
State = MissionState


ACTIVE_STATES = (State.MOBILE, State.ASSESS, State.INCHWORM, State.APPROACH)
DRIVING_STATES = (State.MOBILE, State.APPROACH)  # the wheels turn: perception and odometry must be fresh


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
    # --- the approach step (APPROACH) and the bounded drive
    approach_tolerance_m: float = 0.01  # [m] approach_distance up to this counts as "reachable now"
    front_wheel_offset_m: float = 0.17  # [m] front wheel contacts ahead of base_link
    # [m] the front foot's toe ahead of base_link: against a rising next surface (a wall, a step up)
    # the body, not the wheels, meets it first
    front_toe_offset_m: float = 0.205
    edge_margin_m: float = 0.01  # [m] the front wheels stop at least this short of the measured edge
    max_approach_m: float = 1.0  # [m] a longer approach is refused (HOLD)
    max_approaches: int = 2  # approaches in a row (each followed by a fresh ASSESS) before HOLD
    approach_debounce: int = 2  # bad assessments in a row while approaching before HOLD
    approach_stall_s: float = 4.0  # [s] no odometry progress for this long while approaching -> HOLD
    approach_min_progress_m: float = 0.005  # [m] what counts as progress for the stall check
    approach_overrun_m: float = 0.03  # [m] driven beyond the approach distance -> HOLD
    creep_min_m: float = 0.03  # [m] a HOLD verdict with more room than this to the edge keeps driving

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
        for name, lo, hi in (
            ("approach_tolerance_m", 0.0, 0.2),
            ("front_wheel_offset_m", 0.0, 2.0),
            ("front_toe_offset_m", 0.0, 2.0),
            ("edge_margin_m", 0.0, 1.0),
            ("max_approach_m", 0.0, 10.0),
            ("approach_stall_s", 0.1, 600.0),
            ("approach_min_progress_m", 1e-4, 0.5),
            ("approach_overrun_m", 1e-3, 1.0),
            ("creep_min_m", 0.0, 10.0),
        ):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
                raise ConfigError(f"{name} must be in [{lo}, {hi}], got {v!r}")
        for name, lo, hi in (("max_approaches", 0, 20), ("approach_debounce", 1, 100)):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
                raise ConfigError(f"{name} must be an integer in [{lo}, {hi}], got {v!r}")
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
    # [m] straight drive along base +x after which the arm reaches foot_pose (0: now; NaN: never)
    approach_distance: float = 0.0
    # [m] along base +x from base_link to the measured edge of the standing surface (NaN: unknown)
    standing_edge_distance: float = math.nan
    # the next surface rises at that edge (a wall, a step up): the front foot's toe must stay short of it
    rises_ahead: bool = False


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
    """An odometry message arrived: its freshness, and its position (odom frame, [m]; NaN when the
    caller has none) for the approach's progress check."""

    now: float
    x: float = math.nan
    y: float = math.nan


@dataclass(frozen=True)
class Tick:
    """Periodic time step: staleness and ASSESS timeout checks."""

    now: float


@dataclass(frozen=True)
class PathFinished:
    """The track_path goal ``token`` ended (a rejected or unreachable goal is success=False).
    ``bounded``: the path was shortened at a measured edge of the standing surface."""

    now: float
    token: int
    success: bool
    message: str = ""
    bounded: bool = False


@dataclass(frozen=True)
class PathBoundChanged:
    """The node has shortened the coverage path (a newly measured edge of the standing surface):
    in MOBILE the running track_path goal is replaced by the rest of the bounded path."""

    now: float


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
    Start,
    Pause,
    Resume,
    Abort,
    Assessment,
    MagnetUpdate,
    OdomUpdate,
    Tick,
    PathFinished,
    JumpFinished,
    MagnetCommandFinished,
    PathBoundChanged,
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
class SendApproach:
    """Send a track_path goal: straight ahead along the current heading for ``distance`` [m], slowly.
    Its result comes back as a PathFinished with this token."""

    token: int
    distance: float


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


Command = Union[SendPath, SendApproach, CancelPath, SendJump, CancelJump, SetMagnets]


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
        self._mobile_last_drivable = True  # the newest verdict while driving was MOBILE
        self._assess_since = 0.0
        self._mobile_since = 0.0
        self._assess_mode: int | None = None
        self._assess_count = 0
        self.dropped_out_of_order = 0
        self.dropped_stale = 0
        self._odom_xy: tuple[float, float] | None = None
        self._approaches = 0  # approaches since the last drive on the coverage path
        self._approach_distance = 0.0
        self._approach_since = 0.0
        self._approach_start: tuple[float, float] | None = None
        self._approach_best = 0.0  # [m] furthest progress seen
        self._approach_progress_at = 0.0
        self._approach_bad = 0
        self._approach_closer = False  # approaching the edge to see the next surface from nearer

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
        if state in (State.MOBILE, State.ASSESS, State.APPROACH):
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
            PathBoundChanged: self._on_path_bound,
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
        feet = tuple(
            f
            for f in Foot
            if (info := self._feet.get(f)) is not None
            and info.on_surface
            and info.mode != MagnetMode.FAULT
            and info.mode != MagnetMode.TOUCHED
        )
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
        self._mobile_last_drivable = True
        self._mobile_since = now
        self._restart_path = restart
        self._approaches = 0
        return self._enter_drive(out, State.MOBILE, event, reason, now)

    def _enter_approach(
        self, out: Outcome, distance: float, event: str, reason: str, now: float, closer: bool = False
    ) -> Outcome:
        """APPROACH: release the arrays if needed (after a resume they are TOUCHED), then drive.
        ``closer``: no foothold is in reach even after an approach, so the robot drives to the measured
        edge (less the margin) to see the next surface from nearer (less of it hidden by the edge)."""
        self._approaches += 1
        self._approach_closer = closer
        self._approach_distance = distance
        self._approach_since = now
        self._approach_start = self._odom_xy
        self._approach_best = 0.0
        self._approach_progress_at = now
        self._approach_bad = 0
        return self._enter_drive(out, State.APPROACH, event, reason, now)

    def _drive_command(self, state: State) -> Command:
        tok = self._token()
        self._path_token = tok
        if state == State.APPROACH:
            # the stall clock starts when the wheels are told to turn (a release may come first)
            self._approach_progress_at = self._now
            self._approach_start = self._odom_xy
            return SendApproach(tok, self._approach_distance)
        return SendPath(tok, self._restart_path)

    def _enter_drive(self, out: Outcome, state: State, event: str, reason: str, now: float) -> Outcome:
        need = tuple(f for f in Foot if (info := self._feet.get(f)) is None or info.mode != MagnetMode.UNTOUCHED)
        if need:
            # Third interlock (the firmware has two more): never release a foot unless the other one
            # is reported on a surface and healthy, so the robot never hangs on the foot released.
            for f in need:
                other = self._feet.get(Foot(1 - f))
                if other is None or not other.on_surface or other.mode in (MagnetMode.FAULT, MagnetMode.MOVING):
                    why = (
                        f"release of the {Foot(f).name.lower()} magnet refused by the controller: the "
                        f"{Foot(1 - f).name.lower()} foot is not confirmed on a surface"
                    )
                    return self._to_hold(out, "magnet_refused", why, now)
            tok = self._token()
            self._magnet_token = tok
            self._magnet_purpose = "release"
            out.commands.append(SetMagnets(tok, MagnetMode.UNTOUCHED, need))
            return self._go(out, state, event, reason + "; releasing magnets for driving", now)
        out.commands.append(self._drive_command(state))
        return self._go(out, state, event, reason, now)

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
        approach = ev.approach_distance
        if not isinstance(approach, (int, float)) or math.isinf(approach) or approach < 0.0:
            raise EventError(f"approach_distance must be >= 0 m or NaN, got {approach!r}")
        edge = ev.standing_edge_distance
        if not isinstance(edge, (int, float)) or math.isinf(edge):
            raise EventError(f"standing_edge_distance must be finite or NaN, got {edge!r}")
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
            self._mobile_last_drivable = mode == SurfaceMode.MOBILE
            if mode == SurfaceMode.MOBILE or self._creep(ev, mode):
                # drivable, or no foothold in view yet while the standing surface measurably goes
                # on: keep going towards the next surface (the path ends short of the edge)
                self._mobile_bad = 0
                return out
            self._mobile_bad += 1
            if self._mobile_bad >= self.config.stop_debounce:
                return self._enter_assess(
                    out,
                    "assessment",
                    f"surface not drivable ({mode.name}): stopping to assess" + (f": {ev.reason}" if ev.reason else ""),
                    now,
                )
            return out
        if self.state == State.APPROACH:
            return self._approach_assessment(out, ev, mode, stamp, now)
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
                return self._enter_mobile(
                    out, "assessment", f"{k} consistent MOBILE assessments{detail}", now, restart=False
                )
            if mode == SurfaceMode.INCHWORM:
                return self._decide_inchworm(out, ev, f"{k} consistent INCHWORM assessments{detail}", now)
            room = self._room(ev)
            if self._creep(ev, mode):
                return self._enter_mobile(
                    out,
                    "assessment",
                    f"{k} consistent HOLD assessments{detail}, but the "
                    f"standing surface goes on ({room:.2f} m of room to its edge): "
                    "driving on towards the next surface",
                    now,
                    restart=False,
                )
            if (
                mode == SurfaceMode.HOLD
                and ev.foot_pose_valid
                and room > self.config.creep_min_m
                and room <= self.config.max_approach_m
                and self._approaches < self.config.max_approaches
            ):
                # a foothold fits but the arm does not reach it, even after the approach perception
                # can measure: seen from nearer, less of the next surface hides behind the edge
                self._cancel_goals(out)
                return self._enter_approach(
                    out,
                    room,
                    "assessment",
                    f"{k} consistent HOLD assessments{detail}; "
                    f"a foothold out of reach: approaching {room:.3f} m to the measured "
                    "edge (less the margin) to assess from nearer",
                    now,
                    closer=True,
                )
            return self._to_hold(out, "assessment", f"{k} consistent HOLD assessments{detail}", now)
        # INCHWORM (late or mid-jump assessments), HOLD, IDLE, DONE: freshness only.
        return out

    def _room(self, ev: Assessment) -> float:
        """[m] how far base_link may still go along +x before the front wheels reach the measured
        edge of the standing surface less the margin (NaN when the edge is not measured)."""
        cfg = self.config
        ahead = max(cfg.front_wheel_offset_m, cfg.front_toe_offset_m) if ev.rises_ahead else cfg.front_wheel_offset_m
        return float(ev.standing_edge_distance) - ahead - cfg.edge_margin_m

    def _creep(self, ev: Assessment, mode: SurfaceMode) -> bool:
        """No foothold in view *yet* (a HOLD verdict without one) while the standing surface measurably
        goes on for more than ``creep_min_m``: drive on towards the next surface. A HOLD with a
        foothold (one the arm cannot reach) is the next surface assessed: no creeping."""
        return mode == SurfaceMode.HOLD and not ev.foot_pose_valid and self._room(ev) > self.config.creep_min_m

    def _decide_inchworm(self, out: Outcome, ev: Assessment, why: str, now: float) -> Outcome:
        """k consistent INCHWORM assessments: jump now, approach first, or hold (with the reason)."""
        cfg = self.config
        d = float(ev.approach_distance)
        if math.isnan(d):
            return self._to_hold(
                out,
                "unreachable",
                f"{why}; no foothold the arm reaches, even after an approach within the standing surface",
                now,
            )
        if d <= cfg.approach_tolerance_m:
            tok = self._token()
            self._jump_token = tok
            self._jump_step = 0
            out.commands.append(SendJump(tok, Foot.FRONT, ev.foot_pose, 0))
            return self._go(out, State.INCHWORM, "assessment", why, now)
        if self._approaches >= cfg.max_approaches:
            return self._to_hold(
                out,
                "unreachable",
                f"{why}; the foothold is still {d:.3f} m out of reach after {self._approaches} approach(es)",
                now,
            )
        if d > cfg.max_approach_m:
            return self._to_hold(
                out,
                "unreachable",
                f"{why}; the foothold needs an approach of {d:.3f} m (> max_approach_m {cfg.max_approach_m:.2f} m)",
                now,
            )
        room = self._room(ev)
        if math.isnan(room):
            return self._to_hold(
                out,
                "unreachable",
                f"{why}; an approach of {d:.3f} m is needed but the standing "
                "surface's edge is not measured: a wheel could leave the steel",
                now,
            )
        if d > room:
            return self._to_hold(
                out,
                "unreachable",
                f"{why}; an approach of {d:.3f} m is needed but the front "
                f"wheels may go only {max(room, 0.0):.3f} m (edge {ev.standing_edge_distance:.3f} m "
                f"ahead, wheels {cfg.front_wheel_offset_m:.2f} m ahead of base_link, margin "
                f"{cfg.edge_margin_m:.3f} m)",
                now,
            )
        self._cancel_goals(out)
        return self._enter_approach(out, d, "assessment", f"{why}; approaching {d:.3f} m (room {room:.3f} m)", now)

    def _approach_travelled(self) -> float:
        if self._approach_start is None or self._odom_xy is None:
            return 0.0
        return math.hypot(self._odom_xy[0] - self._approach_start[0], self._odom_xy[1] - self._approach_start[1])

    def _approach_assessment(
        self, out: Outcome, ev: Assessment, mode: SurfaceMode, stamp: float, now: float
    ) -> Outcome:
        """While approaching, the foothold must stay in view and the verdict INCHWORM."""
        if stamp < self._approach_since:
            return out  # captured before the approach began: nothing about where it goes now
        cfg = self.config
        d = float(ev.approach_distance)
        if mode == SurfaceMode.INCHWORM and not math.isnan(d):
            self._approach_bad = 0
            room = self._room(ev)
            if d <= cfg.approach_tolerance_m:
                return self._enter_assess(
                    out,
                    "approach_reached",
                    f"the foothold is in reach after {self._approach_travelled():.3f} m: stopping to assess afresh",
                    now,
                )
            if not math.isnan(room) and room <= 0.0:
                return self._enter_assess(
                    out,
                    "approach_edge",
                    f"the standing surface's edge is {ev.standing_edge_distance:.3f} m ahead "
                    "(no room left): stopping to assess afresh",
                    now,
                )
            return out
        if (
            mode == SurfaceMode.HOLD
            and ev.foot_pose_valid
            and (self._approach_closer or math.isnan(float(ev.standing_edge_distance)))
        ):
            # a foothold still fits on the next surface, out of reach from here, and the standing
            # surface is out of view (the camera's blind zone near the edge): perception cannot
            # allow an approach it cannot measure, but this one was measured before it began
            return out
        self._approach_bad += 1
        if self._approach_bad < cfg.approach_debounce:
            return out
        n = self._approach_bad
        detail = f": {ev.reason}" if ev.reason else ""
        if mode == SurfaceMode.INCHWORM or (
            mode == SurfaceMode.HOLD and not ev.foot_pose_valid and SurfaceMode(ev.mode) == SurfaceMode.INCHWORM
        ):
            why = f"the foothold drifted out of view while approaching ({n} assessments{detail})"
        elif mode == SurfaceMode.HOLD:
            why = f"the assessment flipped to HOLD while approaching ({n} assessments{detail})"
        else:
            why = f"the assessment flipped to MOBILE while approaching: the next surface left the view ({n}{detail})"
        return self._to_hold(out, "approach_lost", why, now)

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
        for name in ("x", "y"):
            v = getattr(ev, name)
            if not isinstance(v, (int, float)) or math.isinf(v):
                raise EventError(f"odom {name} must be finite or NaN, got {v!r}")
        self._last_odom = now
        out = Outcome()
        if math.isnan(ev.x) or math.isnan(ev.y):
            return out
        self._odom_xy = (float(ev.x), float(ev.y))
        if self.state == State.APPROACH and self._path_token is not None:
            if self._approach_start is None:
                self._approach_start = self._odom_xy
            s = self._approach_travelled()
            if s > self._approach_best + self.config.approach_min_progress_m:
                self._approach_best = s
                self._approach_progress_at = now
            if s > self._approach_distance + self.config.approach_overrun_m:
                return self._to_hold(
                    out, "approach_overrun", f"drove {s:.3f} m of a {self._approach_distance:.3f} m approach", now
                )
            if s >= self._approach_distance:
                # stop on the odometry, not on the tracker's arrival (measured: ~3 cm past the end
                # of a 0.165 m approach at 0.02 m/s before the goal finished)
                return self._enter_assess(
                    out,
                    "approach_done",
                    f"approach done ({s:.3f} m of {self._approach_distance:.3f} m, by odometry): assessing afresh",
                    now,
                )
        return out

    def _on_tick(self, ev: Tick, now: float) -> Outcome:
        out = Outcome()
        if self.state not in ACTIVE_STATES:
            return out
        why = self.stale_reason(now)
        if why:
            return self._to_hold(out, "stale_input", why, now)
        if (
            self.state == State.APPROACH
            and self._path_token is not None
            and now - self._approach_progress_at > self.config.approach_stall_s
        ):
            return self._to_hold(
                out,
                "approach_stalled",
                f"approach blocked: no odometry progress for {now - self._approach_progress_at:.1f} s "
                f"({self._approach_travelled():.3f} of {self._approach_distance:.3f} m driven)",
                now,
            )
        if self.state == State.ASSESS and now - self._assess_since > self.config.assess_timeout_s:
            return self._to_hold(
                out,
                "assess_timeout",
                f"no {self.config.debounce} consistent assessments within {self.config.assess_timeout_s:.1f} s",
                now,
            )
        return out

    def _on_path(self, ev: PathFinished, now: float) -> Outcome:
        out = Outcome()
        if ev.token != self._path_token or self.state not in DRIVING_STATES:
            return out  # a goal we already cancelled or replaced
        self._path_token = None
        if self.state == State.APPROACH:
            if not ev.success:
                return self._to_hold(
                    out,
                    "approach_blocked",
                    f"approach blocked: track_path failed: {ev.message or 'no reason given'}",
                    now,
                )
            return self._enter_assess(
                out,
                "approach_done",
                f"approach done ({self._approach_travelled():.3f} m of "
                f"{self._approach_distance:.3f} m): assessing afresh",
                now,
            )
        if ev.success and (ev.bounded or not self._mobile_last_drivable):
            # the path ended short of the standing surface's measured edge, or with the surface
            # ahead not drivable: the end of the lane is where the next surface is judged
            return self._enter_assess(out, "path_done", "the path ended at the standing surface's edge: assessing", now)
        if ev.success:
            return self._go(
                out, State.DONE, "path_done", "coverage path finished" + (f": {ev.message}" if ev.message else ""), now
            )
        return self._to_hold(out, "path_failed", f"track_path failed: {ev.message or 'no reason given'}", now)

    def _on_path_bound(self, ev: PathBoundChanged, now: float) -> Outcome:
        out = Outcome()
        if self.state != State.MOBILE or self._path_token is None:
            return out  # not driving the coverage path (a release in progress sends the bounded path)
        out.commands.append(CancelPath(self._path_token))
        tok = self._token()
        self._path_token = tok
        out.commands.append(SendPath(tok, restart=False))
        return out

    def _on_jump(self, ev: JumpFinished, now: float) -> Outcome:
        out = Outcome()
        if ev.token != self._jump_token or self.state != State.INCHWORM:
            return out
        self._jump_token = None
        if not ev.success:
            return self._to_hold(
                out,
                "jump_failed",
                f"inchworm_jump step {self._jump_step} failed: {ev.message or 'no reason given'}",
                now,
            )
        if self.config.two_step_jump and self._jump_step == 0:
            tok = self._token()
            self._jump_token = tok
            self._jump_step = 1
            out.commands.append(SendJump(tok, Foot.REAR, None, 1))
            return out  # still INCHWORM: no state change
        return self._enter_mobile(
            out, "jump_done", "inch-worm jump finished: driving on the new surface", now, restart=True
        )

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
        if self.state not in DRIVING_STATES:
            return out
        if not ev.success:
            return self._to_hold(
                out, "magnet_refused", f"magnet release refused: {ev.message or 'no reason given'}", now
            )
        out.commands.append(self._drive_command(self.state))
        return out
