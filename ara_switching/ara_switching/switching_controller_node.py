"""switching_controller: the ROS wrapper of :mod:`ara_switching.switching_control`.

Subscribes ``surface_assessment``, ``magnet_state``, ``odom``; drives through the ``track_path``
action, jumps through ``inchworm_jump``, holds / releases magnets through ``set_magnet_mode``;
publishes ``robot_mode`` (latched) on every change; serves ``start_mission``, ``pause_mission``,
``resume_mission``, ``abort_mission`` (std_srvs/Trigger).

Everything runs in one single-threaded executor and nothing blocks: goals and service calls are
sent asynchronously and their results come back as events to the state machine, so a slow
action server can never delay a HOLD.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from action_msgs.msg import GoalStatus
from ara_common.events import MissionEvent
from ara_common.params import Spec
from ara_common.ros_node import declare, on_set, run_node
from ara_common.stamps import stamp_to_seconds
from ara_common.transforms import QuaternionError, yaw_from_quaternion
from ara_msgs.action import InchwormJump, TrackPath
from ara_msgs.msg import MagnetState, RobotMode, SurfaceAssessment
from ara_msgs.srv import SetMagnetMode
from geometry_msgs.msg import Pose, PoseStamped
from nav_msgs.msg import Odometry, Path
from rclpy.action import ActionClient
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger

from ara_mobile.coverage import CoverageError, LaneSpec, SurfaceRegion, bound_path, remaining_path, surface_lanes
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
    Outcome,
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
    SwitchingConfig,
    SwitchingMachine,
    Tick,
)


@dataclass(frozen=True)
class SwitchingParams:
    """Every parameter of the node (ROS names use '.' for the '__' of the coverage fields)."""

    debounce: int = 3
    stop_debounce: int = 1
    perception_timeout_s: float = 0.5
    magnet_timeout_s: float = 0.5
    odom_timeout_s: float = 0.5
    assess_timeout_s: float = 5.0
    hold_touch_magnets: bool = True
    two_step_jump: bool = True
    tick_rate_hz: float = 20.0
    speed: float = 0.05
    coverage__length: float = 3.0
    coverage__width: float = 0.0
    coverage__lane_spacing: float = 0.25
    coverage__step: float = 0.05
    approach__speed: float = 0.02
    approach__tolerance_m: float = 0.01
    approach__front_wheel_offset_m: float = 0.17
    approach__front_toe_offset_m: float = 0.205
    approach__rise_tilt_deg: float = 30.0
    approach__rise_height_m: float = 0.01
    approach__edge_margin_m: float = 0.01
    approach__max_distance_m: float = 1.0
    approach__max_count: int = 2
    approach__debounce: int = 2
    approach__stall_s: float = 4.0
    approach__overrun_m: float = 0.03
    approach__creep_min_m: float = 0.03
    rear_follow_offset_m: float = 0.30
    foot_length_m: float = 0.28
    foot_width_m: float = 0.24
    magnet_timeout_service_s: float = 5.0
    server_wait_s: float = 2.0

    def machine_config(self) -> SwitchingConfig:
        return SwitchingConfig(
            debounce=self.debounce,
            stop_debounce=self.stop_debounce,
            perception_timeout_s=self.perception_timeout_s,
            magnet_timeout_s=self.magnet_timeout_s,
            odom_timeout_s=self.odom_timeout_s,
            assess_timeout_s=self.assess_timeout_s,
            hold_touch_magnets=self.hold_touch_magnets,
            two_step_jump=self.two_step_jump,
            approach_tolerance_m=self.approach__tolerance_m,
            front_wheel_offset_m=self.approach__front_wheel_offset_m,
            front_toe_offset_m=self.approach__front_toe_offset_m,
            edge_margin_m=self.approach__edge_margin_m,
            max_approach_m=self.approach__max_distance_m,
            max_approaches=self.approach__max_count,
            approach_debounce=self.approach__debounce,
            approach_stall_s=self.approach__stall_s,
            approach_overrun_m=self.approach__overrun_m,
            creep_min_m=self.approach__creep_min_m,
        ).validate()

    def coverage(self) -> LaneSpec:
        return LaneSpec(
            length=self.coverage__length,
            width=self.coverage__width,
            lane_spacing=self.coverage__lane_spacing,
            step=self.coverage__step,
        ).validate()

    def edge_stop(self, rises: bool = False) -> float:
        """[m] how far short of a measured edge base_link stops: the front wheels' offset (the front
        foot's toe when the next surface rises there) + the margin."""
        ahead = self.approach__front_wheel_offset_m
        if rises:
            ahead = max(ahead, self.approach__front_toe_offset_m)
        return ahead + self.approach__edge_margin_m

    def validate(self) -> "SwitchingParams":
        self.machine_config()
        self.coverage()
        for name, lo, hi in (
            ("speed", 1e-3, 2.0),
            ("approach__speed", 1e-3, 2.0),
            ("rear_follow_offset_m", 0.0, 2.0),
            ("foot_length_m", 0.01, 2.0),
            ("foot_width_m", 0.01, 2.0),
            ("magnet_timeout_service_s", 0.1, 60.0),
            ("server_wait_s", 0.0, 60.0),
            ("tick_rate_hz", 1.0, 1000.0),
        ):
            v = getattr(self, name)
            if not math.isfinite(v) or not lo <= v <= hi:
                raise ConfigError(f"{name} must be in [{lo}, {hi}], got {v!r}")
        return self


_DESCRIPTIONS = {
    "debounce": ("k: consistent assessments needed (while stopped) before switching", (1, 100)),
    "stop_debounce": ("non-drivable assessments in a row, while driving, before stopping to assess", (1, 100)),
    "perception_timeout_s": ("[s] surface_assessment older than this -> HOLD (0 = off)", (0.0, 60.0)),
    "magnet_timeout_s": ("[s] magnet_state of a foot older than this -> HOLD (0 = off)", (0.0, 60.0)),
    "odom_timeout_s": ("[s] odom older than this -> HOLD while driving or assessing (0 = off)", (0.0, 60.0)),
    "assess_timeout_s": ("[s] no consistent decision within this -> HOLD", (0.05, 600.0)),
    "hold_touch_magnets": ("HOLD commands TOUCHED on every foot that is on a surface", None),
    "two_step_jump": ("a transition is two inchworm_jump goals: the front foot, then the rear follows", None),
    "tick_rate_hz": ("[Hz] staleness check rate (read-only)", (1.0, 1000.0)),
    "speed": ("[m/s] cruise speed sent with track_path", (0.001, 2.0)),
    "coverage__length": (
        "[m] longest lane along the start heading (the prior extent of the steel; "
        "lanes end short of every edge perception measures)",
        (0.001, 1000.0),
    ),
    "coverage__width": ("[m] lanes to the left of the start line (0 = one lane)", (0.0, 1000.0)),
    "coverage__lane_spacing": ("[m] distance between coverage lanes", (0.001, 1000.0)),
    "coverage__step": ("[m] distance between path points", (0.001, 1000.0)),
    "approach__speed": ("[m/s] speed of the approach drive towards a foothold", (0.001, 2.0)),
    "approach__tolerance_m": ("[m] approach_distance up to this counts as reachable now", (0.0, 0.2)),
    "approach__front_wheel_offset_m": ("[m] front wheel contacts ahead of base_link", (0.0, 2.0)),
    "approach__front_toe_offset_m": (
        "[m] the front foot's toe ahead of base_link: the room to a rising next surface (a wall, a step up) ends there",
        (0.0, 2.0),
    ),
    "approach__rise_tilt_deg": ("[deg] a target plane tilted more than this rises ahead (a wall)", (0.0, 90.0)),
    "approach__rise_height_m": ("[m] a target plane higher than this above the standing one rises ahead", (0.0, 1.0)),
    "approach__edge_margin_m": ("[m] the front wheels stop at least this short of a measured edge", (0.0, 1.0)),
    "approach__max_distance_m": ("[m] a longer approach is refused (HOLD)", (0.0, 10.0)),
    "approach__max_count": ("approaches in a row (each followed by a fresh ASSESS) before HOLD", (0, 20)),
    "approach__debounce": ("bad assessments in a row while approaching before HOLD", (1, 100)),
    "approach__stall_s": ("[s] no odometry progress for this long while approaching -> HOLD", (0.1, 600.0)),
    "approach__overrun_m": ("[m] driven beyond the approach distance -> HOLD", (0.001, 1.0)),
    "approach__creep_min_m": (
        "[m] a HOLD verdict with more room than this to the measured edge keeps driving",
        (0.0, 10.0),
    ),
    "rear_follow_offset_m": (
        "[m] rear foot target behind the front foot (in foot_front) for the follow step",
        (0.0, 2.0),
    ),
    "foot_length_m": ("[m] perception's foot rectangle (its foot.length): bounds the jump's free yaw", (0.01, 2.0)),
    "foot_width_m": ("[m] perception's foot rectangle (its foot.width): bounds the jump's free yaw", (0.01, 2.0)),
    "magnet_timeout_service_s": ("[s] timeout_s sent with each set_magnet_mode request", (0.1, 60.0)),
    "server_wait_s": ("[s] how long a goal waits for its action server before it fails", (0.0, 60.0)),
}


class Foothold(NamedTuple):
    """The deciding assessment's foot pose and the clearance perception measured around it."""

    pose: PoseStamped
    clearance: float  # [m]


SPECS = {
    name: Spec(text, *(rng or (None, None)), read_only=(name == "tick_rate_hz"))
    for name, (text, rng) in _DESCRIPTIONS.items()
}


class SwitchingControllerNode(Node):
    """The switching controller node (see the module docstring)."""

    def __init__(self, **kwargs) -> None:
        super().__init__("switching_controller", **kwargs)
        self.params: SwitchingParams = declare(self, SwitchingParams, SPECS, check=SwitchingParams.validate)
        self.machine = SwitchingMachine(self.params.machine_config())
        self.add_on_set_parameters_callback(on_set(self, SwitchingParams, SPECS, self._apply_params))

        sensor_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        latched = QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.mode_pub = self.create_publisher(RobotMode, "robot_mode", latched)
        self.create_subscription(SurfaceAssessment, "surface_assessment", self._on_assessment, sensor_qos)
        self.create_subscription(MagnetState, "magnet_state", self._on_magnet, sensor_qos)
        self.create_subscription(Odometry, "odom", self._on_odom, sensor_qos)
        self.path_client = ActionClient(self, TrackPath, "track_path")
        self.jump_client = ActionClient(self, InchwormJump, "inchworm_jump")
        self.magnet_client = self.create_client(SetMagnetMode, "set_magnet_mode")
        self.create_service(Trigger, "start_mission", self._srv(Start))
        self.create_service(Trigger, "pause_mission", self._srv(Pause))
        self.create_service(Trigger, "resume_mission", self._srv(Resume))
        self.create_service(Trigger, "abort_mission", self._srv(Abort))

        self._odom: Odometry | None = None
        self._path = None
        self._path_index = 0
        self._lanes_start: tuple[float, float, float] | None = None  # odom pose the lanes start from
        # (x, y, yaw, distance) in odom: base_link goes no further than distance ahead of (x, y) along
        # yaw (the newest measured edge of the standing surface, less the wheels' offset and margin)
        self._bound: tuple[float, float, float, float] | None = None
        # (x, y) in odom of the newest measured edge of the standing surface ahead (non-MOBILE verdicts)
        self._edge_mark: tuple[float, float] | None = None
        self._sent_end = None  # (x, y) of the end of the coverage goal last sent
        self._bounded_tokens: set[int] = set()  # path goals shortened by the bound
        # (stamp, x, y, yaw) of recent odometry: an edge is measured from where the cloud was taken
        self._odom_history: deque = deque(maxlen=400)
        self._handles: dict[int, object] = {}  # token -> accepted goal handle
        self._cancelled: set[int] = set()  # tokens cancelled before their goal was accepted
        self._pending: list[tuple[float, object]] = []  # (deadline, command) waiting for a server
        self._magnet_calls: dict[int, float] = {}  # token -> deadline of the call in flight
        self.create_timer(1.0 / self.params.tick_rate_hz, self._on_tick)
        self._publish_mode(State.IDLE, State.IDLE, MissionEvent.STARTUP, "node started")
        self.get_logger().info(
            f"switching_controller up: k={self.params.debounce}, "
            f"perception timeout {self.params.perception_timeout_s} s"
        )

    # -- helpers -------------------------------------------------------------------------------
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _publish_mode(self, state: State, previous: State, event: str, reason: str) -> None:
        msg = RobotMode()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.state = int(state)
        msg.previous_state = int(previous)
        msg.state_name = state.name
        msg.event = event
        msg.reason = reason
        self.mode_pub.publish(msg)

    def _feed(self, event) -> Outcome | None:
        try:
            out = self.machine.handle(event)
        except EventError as exc:
            self.get_logger().warn(f"dropped an input the state machine refused: {exc} ({event!r})")
            return None
        t = out.transition
        if t is not None:
            line = f"{t.previous_state.name} -> {t.state.name} [{t.event}]: {t.reason}"
            # (rclpy refuses one call site logging at two severities: two call sites)
            if t.state == State.HOLD:
                self.get_logger().warn(line)
            else:
                self.get_logger().info(line)
            self._publish_mode(t.state, t.previous_state, t.event, t.reason)
        for cmd in out.commands:
            self._execute(cmd)
        return out

    def _srv(self, event_type):
        def handler(request, response):
            if event_type is Start and not self.path_client.server_is_ready():
                response.success = False
                response.message = "cannot start: the track_path action server is not available"
                return response
            out = self._feed(event_type(self._now()))
            response.success = bool(out and out.accepted)
            response.message = out.message if out else "refused"
            return response

        return handler

    # -- parameters ----------------------------------------------------------------------------
    def _apply_params(self, new: SwitchingParams) -> None:
        """Take an accepted update (ValueError refuses it: ConfigError, CoverageError)."""
        new.validate()
        self.machine.set_config(new.machine_config())

    # -- inputs --------------------------------------------------------------------------------
    def _on_assessment(self, msg: SurfaceAssessment) -> None:
        now = self._now()
        stamp = stamp_to_seconds(msg.header.stamp)
        if stamp == 0.0:
            stamp = now  # an unstamped assessment is taken as captured on arrival
        pose = PoseStamped()
        pose.header = msg.header
        pose.pose = msg.foot_pose
        stale, late = self.machine.dropped_stale, self.machine.dropped_out_of_order
        foothold = Foothold(pose, float(msg.foot_clearance))  # opaque to the machine, back in SendJump
        edge = float(msg.standing_edge_distance)
        if edge <= 0.0:
            # base_link stands on the surface, so its edge is ahead: 0 is a publisher that does
            # not fill the field (the message default), not a measurement
            edge = math.nan
        measured = edge
        if math.isnan(edge):
            edge = self._remembered_edge(stamp)
        # a target plane above the standing one or steeply tilted (a wall, a step up) rises at the edge
        rises = bool(msg.plane_available) and (
            (math.isfinite(msg.tilt_deg) and msg.tilt_deg > self.params.approach__rise_tilt_deg)
            or (math.isfinite(msg.height_difference) and msg.height_difference > self.params.approach__rise_height_m)
        )
        self._feed(
            Assessment(
                now,
                stamp,
                msg.mode,
                bool(msg.foot_pose_valid),
                foothold,
                msg.reason,
                approach_distance=float(msg.approach_distance),
                standing_edge_distance=edge,
                rises_ahead=rises,
            )
        )
        if self.machine.state in (State.MOBILE, State.ASSESS):
            # (in ASSESS too: a drive on from there is bounded by what it measured)
            self._update_bound(int(msg.mode), measured, stamp, rises)
        if self.machine.dropped_stale > stale:
            self.get_logger().warn(
                f"surface_assessment captured {now - stamp:.2f} s ago: stale, ignored", throttle_duration_sec=2.0
            )
        elif self.machine.dropped_out_of_order > late:
            self.get_logger().warn("surface_assessment not newer than the last one: ignored", throttle_duration_sec=2.0)

    def _on_magnet(self, msg: MagnetState) -> None:
        self._feed(MagnetUpdate(self._now(), msg.foot, msg.mode, bool(msg.on_surface), msg.fault))

    def _on_odom(self, msg: Odometry) -> None:
        p = msg.pose.pose.position
        if not all(math.isfinite(v) for v in (p.x, p.y, p.z)):
            self.get_logger().warn(f"dropped odom with a non-finite position ({p.x}, {p.y}, {p.z})")
            return
        try:
            yaw = yaw_from_quaternion(msg.pose.pose.orientation)
        except QuaternionError as exc:
            self.get_logger().warn(f"dropped odom: {exc}")
            return
        self._odom = msg
        t = stamp_to_seconds(msg.header.stamp) or self._now()
        if not self._odom_history or t > self._odom_history[-1][0]:
            self._odom_history.append((t, float(p.x), float(p.y), yaw))
        self._feed(OdomUpdate(self._now(), float(p.x), float(p.y)))

    def _on_tick(self) -> None:
        now = self._now()
        # Commands still waiting for their server: send, or fail at the deadline.
        pending, self._pending = self._pending, []
        for deadline, cmd in pending:
            self._execute(cmd, deadline)
        for token, deadline in list(self._magnet_calls.items()):
            if now > deadline:
                del self._magnet_calls[token]
                self._feed(MagnetCommandFinished(now, token, False, "set_magnet_mode did not answer"))
        self._feed(Tick(now))

    # -- commands ------------------------------------------------------------------------------
    def _execute(self, cmd, deadline: float | None = None) -> None:
        now = self._now()
        if deadline is None:
            deadline = now + self.params.server_wait_s
        if isinstance(cmd, (SendPath, SendApproach)):
            self._send_path(cmd, now, deadline)
        elif isinstance(cmd, SendJump):
            self._send_jump(cmd, now, deadline)
        elif isinstance(cmd, (CancelPath, CancelJump)):
            self._cancel(cmd.token)
        elif isinstance(cmd, SetMagnets):
            self._set_magnets(cmd, 0, now)

    def _cancel(self, token: int) -> None:
        self._pending = [(d, c) for d, c in self._pending if c.token != token]
        handle = self._handles.pop(token, None)
        if handle is not None:
            handle.cancel_goal_async()
        else:
            self._cancelled.add(token)

    def _pose(self) -> tuple[float, float, float, str]:
        odom = self._odom
        if odom is None:
            return 0.0, 0.0, 0.0, "odom"
        p = odom.pose.pose.position
        return p.x, p.y, yaw_from_quaternion(odom.pose.pose.orientation), odom.header.frame_id or "odom"

    def _pose_at(self, stamp: float) -> tuple[float, float, float] | None:
        """The odometry pose at ``stamp`` (the newest one not after it), None when none is that old."""
        h = self._odom_history
        i = bisect.bisect_right([e[0] for e in h], stamp) - 1
        if i < 0:
            return None
        _, x, y, yaw = h[i]
        return x, y, yaw

    def _update_bound(self, mode: int, edge: float, stamp: float, rises: bool = False) -> None:
        """While driving: a verdict that is not MOBILE with a measured edge of the standing surface
        bounds the lane there (base_link stops the front wheels' offset and the margin short of it);
        a running goal that goes further is replaced. A MOBILE verdict (the surface goes on with room
        for a foot) lifts the bound: perception's edge is then the end of its view, not of the steel."""
        if mode == SurfaceAssessment.MOBILE:
            self._bound = None
            return
        if not math.isfinite(edge):
            return
        pose = self._pose_at(stamp)
        if pose is None:
            return  # older than the odometry kept: cannot be placed
        self._bound = (*pose, edge - self.params.edge_stop(rises))
        x, y, yaw = pose
        self._edge_mark = (x + edge * math.cos(yaw), y + edge * math.sin(yaw))
        if self._sent_end is None or self._lanes_start is None or self.machine.state != State.MOBILE:
            return
        region = self._region()
        if not region.contains(*self._sent_end, tol=0.01):
            self.get_logger().info(f"standing surface's edge measured {edge:.3f} m ahead: the path is shortened")
            self._feed(PathBoundChanged(self._now()))

    def _remembered_edge(self, stamp: float) -> float:
        """[m] ahead of the pose at ``stamp`` to the standing surface's edge measured earlier on this
        surface (NaN if none). Close to the edge the camera no longer sees the standing surface, so
        perception stops measuring it; the edge it measured before stays where it was (odometry
        carries it over the few decimetres driven since)."""
        if self._edge_mark is None:
            return math.nan
        pose = self._pose_at(stamp)
        if pose is None:
            return math.nan
        x, y, yaw = pose
        d = (self._edge_mark[0] - x) * math.cos(yaw) + (self._edge_mark[1] - y) * math.sin(yaw)
        return d if d > 0.0 else math.nan

    def _region(self) -> SurfaceRegion:
        """Where base_link may go: the lanes' box from their start, cut at the newest bound."""
        region = SurfaceRegion(self.params.coverage(), *self._lanes_start)
        if self._bound is not None:
            try:
                region.cut_ahead(*self._bound)
            except CoverageError as exc:
                self.get_logger().warn(f"measured edge {self._bound} not used: {exc}")
        return region

    def _build_path(self, cmd) -> Path:
        x, y, yaw, frame = self._pose()
        if isinstance(cmd, SendApproach):
            # straight along the heading: the approach the foothold's reach was computed for
            n = max(2, int(math.ceil(cmd.distance / self.params.coverage__step)) + 1)
            t = [cmd.distance * i / (n - 1) for i in range(n)]
            pts = [(x + ti * math.cos(yaw), y + ti * math.sin(yaw), yaw) for ti in t]
        else:
            spec = self.params.coverage()
            if cmd.restart or self._path is None or self._lanes_start is None:
                self._lanes_start = (x, y, yaw)
                self._bound = None  # a new surface: nothing measured on it yet
                self._edge_mark = None
                self._path = surface_lanes(SurfaceRegion(spec, x, y, yaw), spec, x, y, yaw)
                self._path_index = 0
                pts = self._path
            else:
                self._path_index, pts = remaining_path(self._path, x, y, self._path_index)
            full = len(pts)
            pts = bound_path(pts, self._region())
            if len(pts) < full or (full and not np.allclose(pts[-1][:2], self._path[-1][:2])):
                self._bounded_tokens.add(cmd.token)
            self._sent_end = (float(pts[-1][0]), float(pts[-1][1])) if len(pts) else None
        msg = Path()
        msg.header.frame_id = frame
        msg.header.stamp = self.get_clock().now().to_msg()
        for px, py, pyaw in pts:
            ps = PoseStamped()
            ps.header = msg.header
            ps.pose.position.x = float(px)
            ps.pose.position.y = float(py)
            ps.pose.orientation.z = math.sin(pyaw / 2.0)
            ps.pose.orientation.w = math.cos(pyaw / 2.0)
            msg.poses.append(ps)
        return msg

    def _send_path(self, cmd: SendPath | SendApproach, now: float, deadline: float) -> None:
        if not self.path_client.server_is_ready():
            if now < deadline:
                self._pending.append((deadline, cmd))
            else:
                self._feed(PathFinished(now, cmd.token, False, "track_path action server not available"))
            return
        goal = TrackPath.Goal()
        try:
            goal.path = self._build_path(cmd)
        except CoverageError as exc:
            self.get_logger().error(f"cannot build the path: {exc}")
            self._feed(PathFinished(now, cmd.token, False, f"no path: {exc}"))
            return
        if len(goal.path.poses) < 2:
            # already at the end of the (bounded) path: nothing to drive
            self._bounded_tokens.discard(cmd.token)
            self._feed(
                PathFinished(now, cmd.token, True, "at the end of the path bounded by the measured edge", bounded=True)
            )
            return
        approach = isinstance(cmd, SendApproach)
        goal.speed = float(self.params.approach__speed if approach else self.params.speed)
        what = f"approach {cmd.distance:.3f} m" if approach else ("new coverage" if cmd.restart else "rest of the path")
        self.get_logger().info(f"track_path goal {cmd.token}: {len(goal.path.poses)} points ({what})")
        fut = self.path_client.send_goal_async(goal)
        fut.add_done_callback(lambda f: self._on_accepted(f, cmd.token, PathFinished, "track_path"))

    def _send_jump(self, cmd: SendJump, now: float, deadline: float) -> None:
        if not self.jump_client.server_is_ready():
            if now < deadline:
                self._pending.append((deadline, cmd))
            else:
                self._feed(JumpFinished(now, cmd.token, False, "inchworm_jump action server not available"))
            return
        goal = InchwormJump.Goal()
        goal.moving_foot = int(cmd.moving_foot)
        goal.plan_only = False
        if cmd.foot_pose is not None:
            goal.target_foot_pose = cmd.foot_pose.pose
            goal.yaw_tolerance = self._yaw_bound(cmd.foot_pose.clearance)
        else:
            # The follow step: the rear foot lands behind the front one, in the front foot's frame.
            target = PoseStamped()
            target.header.frame_id = "foot_front" if cmd.moving_foot == Foot.REAR else "foot_rear"
            target.header.stamp = self.get_clock().now().to_msg()
            target.pose = Pose()
            target.pose.position.x = -self.params.rear_follow_offset_m
            target.pose.orientation.w = 1.0
            goal.target_foot_pose = target
        self.get_logger().info(
            f"inchworm_jump goal {cmd.token}: step {cmd.step}, moving foot "
            f"{Foot(cmd.moving_foot).name} to {goal.target_foot_pose.header.frame_id} "
            f"({goal.target_foot_pose.pose.position.x:.3f}, "
            f"{goal.target_foot_pose.pose.position.y:.3f}, "
            f"{goal.target_foot_pose.pose.position.z:.3f})"
            + (f", free yaw <= {goal.yaw_tolerance:.3f} rad" if goal.yaw_tolerance > 0 else "")
        )
        fut = self.jump_client.send_goal_async(goal, feedback_callback=self._on_jump_feedback)
        fut.add_done_callback(lambda f: self._on_accepted(f, cmd.token, JumpFinished, "inchworm_jump"))

    def _yaw_bound(self, clearance: float) -> float:
        """The free yaw about the normal that keeps the turned foot rectangle on the checked surface.

        Turning the rectangle by theta about its centre moves each corner by 2 r sin(theta / 2) <= r theta
        (r: half its diagonal), so theta = clearance / r keeps every corner within the clearance perception
        measured. 0 (the planner's own parameter) when the clearance is unknown (not finite).
        """
        if not math.isfinite(clearance):
            return 0.0
        r = 0.5 * math.hypot(self.params.foot_length_m, self.params.foot_width_m)
        # at least 1e-6 rad: 0 would mean "the planner's parameter", and a foot that just fits may not turn
        return max(clearance / r, 1e-6)

    def _on_jump_feedback(self, fb) -> None:
        self.get_logger().debug(f"jump phase {fb.feedback.phase} {fb.feedback.progress:.2f}")

    def _on_accepted(self, future, token: int, event_type, what: str) -> None:
        now = self._now()
        handle = future.result() if future.exception() is None else None
        if handle is None or not handle.accepted:
            self._cancelled.discard(token)
            why = f"{what} goal rejected" if handle is not None else f"{what}: {future.exception()}"
            self._feed(event_type(now, token, False, why))
            return
        if token in self._cancelled:
            self._cancelled.discard(token)
            handle.cancel_goal_async()
            return
        self._handles[token] = handle
        handle.get_result_async().add_done_callback(lambda f: self._on_result(f, token, event_type, what))

    def _on_result(self, future, token: int, event_type, what: str) -> None:
        self._handles.pop(token, None)
        now = self._now()
        if future.exception() is not None:
            self._feed(event_type(now, token, False, f"{what}: {future.exception()}"))
            return
        res = future.result()
        status = res.status
        ok = status == GoalStatus.STATUS_SUCCEEDED and bool(res.result.success)
        names = {
            GoalStatus.STATUS_SUCCEEDED: "succeeded",
            GoalStatus.STATUS_ABORTED: "aborted",
            GoalStatus.STATUS_CANCELED: "cancelled",
        }
        message = f"{names.get(status, f'status {status}')}: {res.result.message}"
        if event_type is PathFinished:
            bounded = token in self._bounded_tokens
            self._bounded_tokens.discard(token)
            self._feed(PathFinished(now, token, ok, message, bounded=bounded))
            return
        self._feed(event_type(now, token, ok, message))

    def _set_magnets(self, cmd: SetMagnets, i: int, now: float) -> None:
        """Command the feet one after the other; stop at the first refusal."""
        if i >= len(cmd.feet):
            self._magnet_calls.pop(cmd.token, None)
            self._feed(MagnetCommandFinished(now, cmd.token, True, "all feet reached the mode"))
            return
        if cmd.mode == MagnetMode.UNTOUCHED and self.machine.active_magnet_token != cmd.token:
            # The release was superseded (a HOLD came in between): release nothing more.
            self._magnet_calls.pop(cmd.token, None)
            self.get_logger().warn(f"release of {[Foot(f).name for f in cmd.feet[i:]]} dropped: superseded")
            return
        if not self.magnet_client.service_is_ready():
            self._magnet_calls.pop(cmd.token, None)
            self._feed(MagnetCommandFinished(now, cmd.token, False, "set_magnet_mode service not available"))
            return
        req = SetMagnetMode.Request()
        req.foot = int(cmd.feet[i])
        req.mode = int(cmd.mode)
        req.setpoint_mm = -1.0
        req.timeout_s = float(self.params.magnet_timeout_service_s)
        self._magnet_calls[cmd.token] = now + self.params.magnet_timeout_service_s + 2.0
        fut = self.magnet_client.call_async(req)
        fut.add_done_callback(lambda f: self._on_magnet_answer(f, cmd, i))

    def _on_magnet_answer(self, future, cmd: SetMagnets, i: int) -> None:
        now = self._now()
        if cmd.token not in self._magnet_calls:
            return  # timed out already
        foot = Foot(cmd.feet[i]).name
        if future.exception() is not None:
            self._magnet_calls.pop(cmd.token, None)
            self._feed(MagnetCommandFinished(now, cmd.token, False, f"{foot}: {future.exception()}"))
            return
        res = future.result()
        if not res.success:
            self._magnet_calls.pop(cmd.token, None)
            self.get_logger().warn(f"set_magnet_mode {MagnetMode(cmd.mode).name} on {foot} refused: {res.message}")
            self._feed(MagnetCommandFinished(now, cmd.token, False, f"{foot}: {res.message}"))
            return
        self._set_magnets(cmd, i + 1, now)


def main(args=None) -> int:
    return run_node(SwitchingControllerNode, args=args, name="switching_controller")


if __name__ == "__main__":
    raise SystemExit(main())
