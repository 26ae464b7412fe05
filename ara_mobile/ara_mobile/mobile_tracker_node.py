"""mobile_tracker: the mixed PID path tracker as a ROS 2 action server.

- action server ``track_path`` (ara_msgs/action/TrackPath): drive the goal's nav_msgs/Path
  (odom frame) at its speed (0: ``default_speed``); feedback: cross-track error, progress;
  result: success, message, RMS / max cross-track error, final distance to the path end.
- subscribes ``odom`` (nav_msgs/Odometry); publishes ``cmd_vel`` (geometry_msgs/Twist) only
  while a goal runs (so another controller may drive otherwise) and one zero twist when it ends.
- service ``enable`` (std_srvs/SetBool): the switching controller's on/off. Disabling stops the
  wheels and aborts the running goal; goals are rejected while disabled.
- safety: odometry older than ``odom_timeout`` (200 ms) stops the wheels (the goal waits, and is
  aborted after ``odom_abort_timeout``); a cancelled or preempted goal stops the wheels.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from dataclasses import dataclass

import numpy as np
import rclpy
from ara_common.params import ParamError, Spec
from ara_common.ros_node import declare, on_set, run_node
from ara_common.transforms import QuaternionError, yaw_from_quaternion
from ara_msgs.action import TrackPath
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_srvs.srv import SetBool

from ara_mobile.paths import Path, PathError
from ara_mobile.tracker import MixedPidTracker, PidGains, TrackerError, TrackerParams


@dataclass
class MobileTrackerParams:
    control_rate: float = 50.0
    odom_timeout: float = 0.2
    odom_abort_timeout: float = 2.0
    goal_time_factor: float = 3.0
    goal_time_margin: float = 30.0
    default_speed: float = 0.1
    frame_id: str = "odom"
    start_enabled: bool = True
    feedback_rate: float = 10.0
    track_width: float = 0.30
    max_wheel_speed: float = 0.30
    max_speed: float = 0.25
    max_yaw_rate: float = 1.5
    lookahead_time: float = 0.3
    min_lookahead: float = 0.03
    distance_kp: float = 4.0
    distance_ki: float = 0.5
    distance_kd: float = 0.0
    distance_i_limit: float = 0.05
    heading_kp: float = 6.5
    heading_ki: float = 0.0
    heading_kd: float = 0.1
    heading_i_limit: float = 0.3
    arrival_tolerance: float = 0.005
    corner_tolerance: float = 0.008
    corner_angle: float = math.radians(35.0)
    turn_in_place_angle: float = math.radians(50.0)
    turn_exit_angle: float = math.radians(4.0)
    reverse_when_behind: bool = False


SPECS = {
    "control_rate": Spec("[Hz] control loop rate", 5.0, 500.0, read_only=True),
    "odom_timeout": Spec("[s] odometry older than this stops the wheels", 0.02, 5.0),
    "odom_abort_timeout": Spec("[s] odometry stale this long aborts the goal", 0.1, 60.0),
    "goal_time_factor": Spec("[-] a goal is aborted after factor * length / speed + margin", 1.0, 100.0),
    "goal_time_margin": Spec("[s] see goal_time_factor", 0.0, 3600.0),
    "default_speed": Spec("[m/s] cruise speed of goals that give speed 0", 0.005, 1.0),
    "frame_id": Spec("frame of odometry and paths (a path with another frame is refused)"),
    "start_enabled": Spec("accept goals from start-up (else wait for enable)", read_only=True),
    "feedback_rate": Spec("[Hz] action feedback rate", 0.5, 100.0),
    "track_width": Spec("[m] wheel separation (mixer)", 0.02, 2.0),
    "max_wheel_speed": Spec("[m/s] per-wheel speed limit (curvature-preserving scaling)", 0.01, 5.0),
    "max_speed": Spec("[m/s] body speed limit; goals above it are refused", 0.01, 5.0),
    "max_yaw_rate": Spec("[rad/s] yaw-rate limit", 0.05, 10.0),
    "lookahead_time": Spec("[s] tracking point leads the projection by speed * this", 0.01, 5.0),
    "min_lookahead": Spec("[m] minimum lead of the tracking point", 0.002, 1.0),
    "distance_kp": Spec("[1/s] loop 1 (distance -> speed) proportional gain", 0.01, 100.0),
    "distance_ki": Spec("[1/s^2] loop 1 integral gain", 0.0, 100.0),
    "distance_kd": Spec("[-] loop 1 derivative gain", 0.0, 100.0),
    "distance_i_limit": Spec("[m/s] loop 1 integral clamp (anti-windup)", 0.0, 5.0),
    "heading_kp": Spec("[1/s] loop 2 (heading error -> yaw rate) proportional gain", 0.01, 100.0),
    "heading_ki": Spec("[1/s^2] loop 2 integral gain", 0.0, 100.0),
    "heading_kd": Spec("[-] loop 2 derivative gain", 0.0, 100.0),
    "heading_i_limit": Spec("[rad/s] loop 2 integral clamp (anti-windup)", 0.0, 10.0),
    "arrival_tolerance": Spec("[m] distance to the path end that counts as arrived", 0.001, 0.5),
    "corner_tolerance": Spec("[m] distance to a sharp corner that counts as reached", 0.001, 0.5),
    "corner_angle": Spec("[rad] turns sharper than this are stop-and-turn corners", 0.05, 3.1),
    "turn_in_place_angle": Spec("[rad] heading error above which the robot turns on the spot", 0.1, 3.1416),
    "turn_exit_angle": Spec("[rad] ... until the heading error is below this", 0.005, 1.5),
    "reverse_when_behind": Spec("drive backwards to a tracking point behind (else turn on the spot)"),
}


def tracker_params(p: MobileTrackerParams) -> TrackerParams:
    """The core's parameters from the node's (validated by TrackerParams.validate)."""
    tp = TrackerParams(
        track_width=p.track_width,
        max_wheel_speed=p.max_wheel_speed,
        max_speed=p.max_speed,
        max_yaw_rate=p.max_yaw_rate,
        lookahead_time=p.lookahead_time,
        min_lookahead=p.min_lookahead,
        distance_gains=PidGains(p.distance_kp, p.distance_ki, p.distance_kd, p.distance_i_limit),
        heading_gains=PidGains(p.heading_kp, p.heading_ki, p.heading_kd, p.heading_i_limit),
        arrival_tolerance=p.arrival_tolerance,
        corner_tolerance=p.corner_tolerance,
        corner_angle=p.corner_angle,
        turn_in_place_angle=p.turn_in_place_angle,
        turn_exit_angle=p.turn_exit_angle,
        behind="reverse" if p.reverse_when_behind else "turn",
    )
    tp.validate()
    return tp


@dataclass
class _ActiveGoal:
    handle: object
    tracker: MixedPidTracker
    deadline: float
    done: threading.Event = dataclasses.field(default_factory=threading.Event)
    outcome: str = ""  # succeed | abort | cancel
    message: str = ""
    errors: list = dataclasses.field(default_factory=list)
    final_error: float = math.nan
    last_step: float | None = None
    last_feedback: float = 0.0
    stale_since: float | None = None


class MobileTrackerNode(Node):
    def __init__(self) -> None:
        super().__init__("mobile_tracker")
        self.params: MobileTrackerParams = declare(self, MobileTrackerParams, SPECS)
        try:
            self._tp = tracker_params(self.params)
        except TrackerError as exc:
            raise ParamError(f"invalid parameters: {exc}") from exc
        self.add_on_set_parameters_callback(on_set(self, MobileTrackerParams, SPECS, self._apply))
        self._lock = threading.Lock()
        self._goal: _ActiveGoal | None = None
        self._enabled = bool(self.params.start_enabled)
        self._odom: tuple[float, float, float] | None = None
        self._odom_rx = -math.inf
        self._cb = ReentrantCallbackGroup()
        self.pub_cmd = self.create_publisher(Twist, "cmd_vel", 10)
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.create_subscription(Odometry, "odom", self._on_odom, qos, callback_group=self._cb)
        self.create_service(SetBool, "enable", self._on_enable, callback_group=self._cb)
        self._server = ActionServer(
            self,
            TrackPath,
            "track_path",
            execute_callback=self._execute,
            goal_callback=self._on_goal,
            cancel_callback=lambda _: CancelResponse.ACCEPT,
            callback_group=self._cb,
        )
        self.create_timer(1.0 / self.params.control_rate, self._control, callback_group=self._cb)
        self.get_logger().info(f"mobile_tracker ready (enabled={self._enabled}, {self.params.control_rate:.0f} Hz)")

    # ---- parameters -------------------------------------------------------------------------
    def _apply(self, candidate: MobileTrackerParams) -> None:
        try:
            tp = tracker_params(candidate)
        except TrackerError as exc:
            raise ValueError(str(exc)) from exc
        if candidate.odom_abort_timeout < candidate.odom_timeout:
            raise ValueError("odom_abort_timeout must be >= odom_timeout")
        self._tp = tp  # used by the next goal; the running one keeps its parameters

    # ---- inputs -----------------------------------------------------------------------------
    def _on_odom(self, msg: Odometry) -> None:
        p = msg.pose.pose
        try:
            x, y, yaw = p.position.x, p.position.y, yaw_from_quaternion(p.orientation)
        except QuaternionError as exc:
            self.get_logger().warning(f"ignored odometry: {exc}", throttle_duration_sec=2.0)
            return
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            self.get_logger().warning(f"ignored non-finite odometry ({x}, {y}, {yaw})", throttle_duration_sec=2.0)
            return
        if msg.header.frame_id and msg.header.frame_id != self.params.frame_id:
            self.get_logger().warning(
                f"ignored odometry in frame {msg.header.frame_id!r}, expected {self.params.frame_id!r}",
                throttle_duration_sec=2.0,
            )
            return
        with self._lock:
            self._odom = (x, y, yaw)
            self._odom_rx = time.monotonic()

    def _on_enable(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        with self._lock:
            self._enabled = bool(request.data)
            if not self._enabled and self._goal is not None:
                self._finish(self._goal, "abort", "tracker disabled")
        if not request.data:
            self._stop()
        response.success = True
        response.message = "enabled" if request.data else "disabled"
        self.get_logger().info(f"tracker {response.message}")
        return response

    def _on_goal(self, goal: TrackPath.Goal) -> GoalResponse:
        if not self._enabled:
            self.get_logger().warning("track_path goal rejected: tracker disabled")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    # ---- goal execution ---------------------------------------------------------------------
    def _validate_goal(self, goal: TrackPath.Goal) -> tuple[Path, float]:
        frame = goal.path.header.frame_id
        if frame and frame != self.params.frame_id:
            raise TrackerError(f"path frame {frame!r} is not the odometry frame {self.params.frame_id!r}")
        pts = np.array([[ps.pose.position.x, ps.pose.position.y] for ps in goal.path.poses], dtype=float)
        if pts.shape[0] < 2:
            raise TrackerError(f"path has {pts.shape[0]} poses, need at least 2")
        try:
            path = Path(pts)
        except PathError as exc:
            raise TrackerError(str(exc)) from exc
        speed = goal.speed if goal.speed != 0.0 else self.params.default_speed
        if not (math.isfinite(speed) and 0.0 < speed <= self.params.max_speed):
            raise TrackerError(f"speed {goal.speed} m/s outside (0, {self.params.max_speed}]")
        return path, speed

    def _execute(self, handle) -> TrackPath.Result:
        result = TrackPath.Result()
        try:
            path, speed = self._validate_goal(handle.request)
            tracker = MixedPidTracker(self._tp)
            tracker.set_path(path, speed)
        except TrackerError as exc:
            self.get_logger().warning(f"track_path goal aborted: {exc}")
            handle.abort()
            result.success = False
            result.message = f"invalid goal: {exc}"
            result.rms_cross_track_error = result.max_cross_track_error = result.final_error = math.nan
            return result
        limit = self.params.goal_time_factor * path.length / speed + self.params.goal_time_margin
        g = _ActiveGoal(handle=handle, tracker=tracker, deadline=time.monotonic() + limit)
        with self._lock:
            if self._goal is not None:
                self._finish(self._goal, "abort", "preempted by a new goal")
            self._goal = g
        self.get_logger().info(f"tracking a {path.length:.2f} m path ({len(path)} points) at {speed:.3f} m/s")
        while not g.done.wait(0.05):
            if not rclpy.ok():
                g.outcome, g.message = "abort", "shutting down"
                break
        err = np.array(g.errors) if g.errors else np.array([math.nan])
        result.rms_cross_track_error = float(np.sqrt(np.mean(err**2)))
        result.max_cross_track_error = float(np.max(np.abs(err)))
        result.final_error = float(g.final_error)
        result.message = g.message
        result.success = g.outcome == "succeed"
        if g.outcome == "succeed":
            handle.succeed()
        elif g.outcome == "cancel":
            handle.canceled()
        else:
            handle.abort()
        self.get_logger().info(
            f"track_path {g.outcome}: {g.message} (rms {result.rms_cross_track_error * 1000:.1f} mm)"
        )
        return result

    def _finish(self, g: _ActiveGoal, outcome: str, message: str) -> None:
        """End a goal (caller holds the lock); wheels are stopped by the caller / next tick."""
        if g.done.is_set():
            return
        if self._odom is not None:
            end = g.tracker.path.end
            g.final_error = math.hypot(end[0] - self._odom[0], end[1] - self._odom[1])
        g.outcome, g.message = outcome, message
        if self._goal is g:
            self._goal = None
        g.done.set()
        self._stop()

    def _stop(self) -> None:
        self.pub_cmd.publish(Twist())

    def _control(self) -> None:
        with self._lock:
            g = self._goal
            if g is None:
                return
            now = time.monotonic()
            if g.handle.is_cancel_requested:
                self._finish(g, "cancel", "cancelled")
                return
            if now > g.deadline:
                self._finish(g, "abort", "goal time limit exceeded")
                return
            age = now - self._odom_rx
            if self._odom is None or age > self.params.odom_timeout:
                if g.stale_since is None:
                    g.stale_since = now
                    self.get_logger().warning(
                        f"odometry stale ({age:.2f} s > {self.params.odom_timeout} s): wheels stopped"
                    )
                self._stop()
                g.last_step = None
                if now - g.stale_since > self.params.odom_abort_timeout:
                    self._finish(g, "abort", f"odometry stale for more than {self.params.odom_abort_timeout} s")
                return
            g.stale_since = None
            dt = 1.0 / self.params.control_rate if g.last_step is None else now - g.last_step
            g.last_step = now
            x, y, yaw = self._odom
            try:
                out = g.tracker.step(x, y, yaw, dt)
            except TrackerError as exc:
                self.get_logger().error(f"tracker step refused pose ({x}, {y}, {yaw}): {exc}")
                self._finish(g, "abort", f"tracker error: {exc}")
                return
            if out.done:
                self._finish(g, "succeed", "arrived")
                return
            g.errors.append(out.cross_track)
            cmd = Twist()
            cmd.linear.x = float(out.v)
            cmd.angular.z = float(out.omega)
            self.pub_cmd.publish(cmd)
            if now - g.last_feedback >= 1.0 / self.params.feedback_rate:
                g.last_feedback = now
                fb = TrackPath.Feedback()
                fb.cross_track_error = float(out.cross_track)
                fb.progress = float(out.progress)
                g.handle.publish_feedback(fb)


def _stop_wheels(node: MobileTrackerNode) -> None:
    if rclpy.ok():
        node._stop()  # leave the wheels stopped


def main(args=None) -> int:
    return run_node(MobileTrackerNode, args=args, name="mobile_tracker", num_threads=4, on_stop=_stop_wheels)


if __name__ == "__main__":
    raise SystemExit(main())
