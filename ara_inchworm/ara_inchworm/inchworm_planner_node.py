"""inchworm_planner: the ``inchworm_jump`` action server (ara_msgs/InchwormJump).

Plans with :class:`ara_inchworm.planner.JumpPlanner`, runs :class:`ara_inchworm.jump_sequence.JumpSequence`
(magnet commands through ``set_magnet_mode``, arm motions through ``arm_trajectory`` +
``joint_states``), publishes every planned path as markers on ``planned_path_markers``.

Frames and conventions:
- the URDF base is the standing foot's sole. The physical joint order (``joint_states``) is the URDF's
  with the REAR foot as the base; when the FRONT foot stands, the joints are mapped through the chain's
  symmetry (:func:`ara_inchworm.robot_model.swap_base`) both ways.
- ``target_foot_pose`` may be given in ``foot_front`` / ``foot_rear`` (robot-aligned: x forward, z up,
  at the foot's sole; it must be the standing foot's frame) or ``base_link`` (the robot base in the
  mobile configuration, midway between the feet, ``foot_separation`` apart). With
  ``target_convention: surface_normal`` (default; what perception and the switching controller send)
  the pose's z is the surface normal, as for a standing foot; ``tip`` takes the chain tip's convention
  (z out of the sole, into the surface), as ``ara-plan-jump`` does.
- ``sequence``: ``two_step`` (default; the switching controller's two goals: a goal whose moving foot
  is reported TOUCHED on ``magnet_state`` is the *follow* step, otherwise the *lead* step) or ``full``
  (the whole jump of the paper in one goal).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, fields

import numpy as np
from ara_common.ros_node import run_node
from ara_msgs.action import InchwormJump
from ara_msgs.msg import MagnetState
from ara_msgs.srv import SetMagnetMode
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Point
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

from ara_inchworm.configurations import MOBILE, P_CONV
from ara_inchworm.jump_sequence import (
    FRONT, REAR, TOUCHED, ArmMotion, JumpSequence, MagnetCommand, MagnetReport, Outcome, Phase)
from ara_inchworm.ik import IKSolver
from ara_inchworm.planner import JumpPlanner, PlannerConfig, PlanResult
from ara_inchworm.robot_model import (SOLE_FLIP, base_swapped_model, default_model, make_transform, pose_to_matrix,
                                      rpy_to_matrix, swap_base)
from ara_inchworm.scene import Box, Scene
from ara_inchworm.trajectory import Trajectory


class ParamError(ValueError):
    """A parameter value is out of range or malformed."""


class GoalError(ValueError):
    """A goal cannot be executed as given (unknown frame, bad pose, no joint states)."""


@dataclass
class PlannerParams:
    # sequence
    sequence: str = "two_step"
    target_convention: str = "surface_normal"
    foot_separation: float = 0.22
    # planning
    ik_clock: str = "cpu"
    precontact_offset: float = 0.04
    yaw_tolerance: float = 0.05
    goal_count: int = 6
    attempts: int = 8
    attempt_time: float = 0.4
    max_planning_time: float = 5.0
    padding: float = 0.005
    max_acceleration: float = 1.0
    velocity_scale: float = 1.0
    # scene
    standing_surface_size: tuple = (0.3, 0.4, 0.02)
    target_surface_size: tuple = (0.4, 0.4, 0.02)
    obstacles: tuple = ()
    # execution
    magnet_timeout_s: float = 10.0
    arm_timeout_margin_s: float = 5.0
    arm_goal_tolerance: float = 0.02
    joint_states_timeout_s: float = 3.0

    def validate(self) -> PlannerParams:
        if self.sequence not in ("two_step", "full"):
            raise ParamError(f"sequence must be 'two_step' or 'full', got {self.sequence!r}")
        if self.ik_clock not in ("cpu", "wall"):
            raise ParamError(f"ik_clock must be 'cpu' or 'wall', got {self.ik_clock!r}")
        if self.target_convention not in ("surface_normal", "tip"):
            raise ParamError(f"target_convention must be 'surface_normal' or 'tip', got {self.target_convention!r}")
        for name, (_, rng) in _DESCRIPTIONS.items():
            v = getattr(self, name)
            if rng is None or isinstance(v, (str, tuple)):
                continue
            if not (math.isfinite(v) and rng[0] <= v <= rng[1]):
                raise ParamError(f"{name} must be in [{rng[0]}, {rng[1]}], got {v!r}")
        for name in ("standing_surface_size", "target_surface_size"):
            v = getattr(self, name)
            if len(v) != 3 or not all(math.isfinite(x) and x > 0 for x in v):
                raise ParamError(f"{name} must be 3 positive sizes [m], got {list(v)}")
        if len(self.obstacles) % 10:
            raise ParamError("obstacles: 10 numbers per box (center xyz, quaternion xyzw, size xyz), got "
                             f"{len(self.obstacles)}")
        try:
            self.obstacle_boxes()
        except ValueError as exc:
            raise ParamError(f"obstacles: {exc}") from exc
        return self

    def obstacle_boxes(self) -> list[Box]:
        out = []
        for i in range(0, len(self.obstacles), 10):
            v = self.obstacles[i:i + 10]
            out.append(Box.from_dict({"center": v[0:3], "orientation": v[3:7], "size": v[7:10]}, f"obstacle_{i // 10}"))
        return out

    def ik_solver(self, model) -> IKSolver:
        # IK and goal-search budgets are work budgets: on the CPU clock a busy machine slows a
        # solve down instead of turning a reachable goal into "no IK" (measured: 99.94 % of poses
        # within 50 ms of CPU time against 96.7 % of wall time on the loaded 2-core machine)
        return IKSolver(model, clock=time.process_time if self.ik_clock == "cpu" else time.perf_counter)

    def planner_config(self) -> PlannerConfig:
        return PlannerConfig(precontact_offset=self.precontact_offset, yaw_tolerance=self.yaw_tolerance,
                             goal_count=int(self.goal_count), attempts=int(self.attempts),
                             attempt_time=self.attempt_time, max_planning_time=self.max_planning_time,
                             padding=self.padding,
                             max_acceleration=self.max_acceleration, velocity_scale=self.velocity_scale)


_DESCRIPTIONS = {
    "sequence": ("'two_step' (lead / follow goals, as the switching controller sends) or 'full' (the whole jump)",
                 None),
    "target_convention": ("'surface_normal': the target's z is the surface normal; 'tip': z into the surface", None),
    "foot_separation": ("[m] distance between the feet in the mobile configuration (base_link targets)", (0.1, 1.0)),
    "ik_clock": ("'cpu' (process CPU time) or 'wall': the clock of the IK and IK-goal budgets", None),
    "precontact_offset": ("[m] pre-contact pose above the target along its normal", (0.005, 0.2)),
    "yaw_tolerance": ("[rad] free yaw about the target normal when the exact yaw is out of reach", (0.0, 3.2)),
    "goal_count": ("IK goals handed to RRTConnect", (1, 100)),
    "attempts": ("RRTConnect attempts", (1, 100)),
    "attempt_time": ("[s] time of one RRTConnect attempt", (0.01, 30.0)),
    "max_planning_time": ("[s] bound of one plan (goal searches + RRTConnect attempts), on ik_clock", (0.1, 120.0)),
    "padding": ("[m] inflation of the robot's shapes while planning", (0.0, 0.05)),
    "max_acceleration": ("[rad/s^2] joint acceleration limit of the time parameterisation", (0.05, 20.0)),
    "velocity_scale": ("fraction of the URDF joint velocity limits", (0.05, 1.0)),
    "standing_surface_size": ("[m] plate under the standing foot: lx, ly, thickness", None),
    "target_surface_size": ("[m] plate under the target foot pose: lx, ly, thickness", None),
    "obstacles": ("obstacle boxes in the standing sole frame, 10 numbers each: center xyz, quat xyzw, size xyz",
                  None),
    "magnet_timeout_s": ("[s] timeout of one set_magnet_mode call", (0.1, 120.0)),
    "arm_timeout_margin_s": ("[s] waiting for joint_states beyond a trajectory's duration", (0.1, 120.0)),
    "arm_goal_tolerance": ("[rad] joint_states this close to the last point = motion done", (1e-4, 0.5)),
    "joint_states_timeout_s": ("[s] joint_states older than this = no current joints", (0.05, 60.0)),
}
_INTS = {"goal_count", "attempts"}
_ARRAYS = {"standing_surface_size", "target_surface_size", "obstacles"}


def _duration(t: float) -> Duration:
    sec = int(math.floor(t))
    return Duration(sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1000000000)


class InchwormPlannerNode(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__("inchworm_planner", **kwargs)
        defaults = PlannerParams()
        for f in fields(PlannerParams):
            desc, rng = _DESCRIPTIONS[f.name]
            d = ParameterDescriptor(description=desc)
            if rng is not None and f.name in _INTS:
                d.integer_range = [IntegerRange(from_value=int(rng[0]), to_value=int(rng[1]), step=1)]
            elif rng is not None:
                d.floating_point_range = [FloatingPointRange(from_value=float(rng[0]), to_value=float(rng[1]))]
            value = getattr(defaults, f.name)
            if f.name in _ARRAYS:
                # An empty list has no type in ROS: declare the type, the value may stay unset.
                self.declare_parameter(f.name, [float(v) for v in value] if value else Parameter.Type.DOUBLE_ARRAY, d)
            else:
                self.declare_parameter(f.name, value, d)
        self.params = self._read_params()
        self.model = default_model()
        # One planner per standing foot: with the front foot as the base the chain is the same but the
        # joint limits are the mapped physical ones (robot_model.base_swapped_model).
        self.models = {REAR: self.model, FRONT: base_swapped_model(self.model)}
        self.planners = {b: JumpPlanner(m, self.params.planner_config(), ik=self.params.ik_solver(m))
                         for b, m in self.models.items()}
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._cb = ReentrantCallbackGroup()
        self._lock = threading.Lock()
        self._joints: np.ndarray | None = None
        self._joints_time = 0.0
        self._magnets: dict[int, MagnetState] = {}
        self._arm_status: tuple[str, int, str] | None = None  # (stamp, level, message)
        self._busy = False
        self._handle = None
        self.create_subscription(JointState, "joint_states", self._on_joint_states, 10, callback_group=self._cb)
        self.create_subscription(MagnetState, "magnet_state", self._on_magnet_state, 10, callback_group=self._cb)
        self.create_subscription(DiagnosticStatus, "arm_status", self._on_arm_status, 10, callback_group=self._cb)
        self.pub_traj = self.create_publisher(JointTrajectory, "arm_trajectory", 10)
        self.pub_markers = self.create_publisher(MarkerArray, "planned_path_markers", 10)
        self.magnet_client = self.create_client(SetMagnetMode, "set_magnet_mode", callback_group=self._cb)
        self.server = ActionServer(self, InchwormJump, "inchworm_jump", execute_callback=self._execute,
                                   goal_callback=self._on_goal, cancel_callback=lambda _h: CancelResponse.ACCEPT,
                                   callback_group=self._cb)
        self.get_logger().info(f"inchworm_planner ready (sequence {self.params.sequence})")

    # ---- parameters ------------------------------------------------------------------------------
    def _read_params(self, overrides=None) -> PlannerParams:
        vals = {}
        for f in fields(PlannerParams):
            v = self.get_parameter_or(f.name, Parameter(f.name, value=None)).value
            if overrides and f.name in overrides:
                v = overrides[f.name]
            if f.name in _ARRAYS:
                v = tuple(float(x) for x in (v or ()))
            vals[f.name] = v
        return PlannerParams(**vals).validate()

    def _on_set_parameters(self, params) -> SetParametersResult:
        try:
            new = self._read_params({p.name: p.value for p in params})
        except (ParamError, TypeError, ValueError) as exc:
            self.get_logger().warning(f"refused parameter update: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        self.params = new
        self.planners = {b: JumpPlanner(m, new.planner_config(),
                                        ik=self.planners[b].ik if new.ik_clock == self.params.ik_clock
                                        else new.ik_solver(m))
                         for b, m in self.models.items()}
        return SetParametersResult(successful=True)

    # ---- inputs ---------------------------------------------------------------------------------------
    def _on_joint_states(self, msg: JointState) -> None:
        try:
            idx = [list(msg.name).index(n) for n in self.model.joint_names]
        except ValueError:
            return  # another joint group (e.g. the wheels)
        q = np.array([msg.position[i] for i in idx])
        if not np.all(np.isfinite(q)):
            self.get_logger().warning(f"joint_states with non-finite positions ignored: {q.tolist()}")
            return
        with self._lock:
            self._joints = q
            self._joints_time = time.monotonic()

    def _on_magnet_state(self, msg: MagnetState) -> None:
        with self._lock:
            self._magnets[int(msg.foot)] = msg

    def _on_arm_status(self, msg: DiagnosticStatus) -> None:
        stamp = next((kv.value for kv in msg.values if kv.key == "stamp"), "")
        with self._lock:
            self._arm_status = (stamp, int.from_bytes(msg.level, "little") if isinstance(msg.level, bytes)
                                else int(msg.level), msg.message)

    def _current_physical(self) -> np.ndarray:
        """The latest joints; waits up to joint_states_timeout_s for a fresh message (a goal may arrive
        before the driver is discovered)."""
        deadline = time.monotonic() + self.params.joint_states_timeout_s
        while True:
            with self._lock:
                q, t = self._joints, self._joints_time
            if q is not None and time.monotonic() - t <= self.params.joint_states_timeout_s:
                return q.copy()
            if time.monotonic() > deadline:
                raise GoalError("no recent joint_states from the arm driver")
            time.sleep(0.02)

    # ---- frames ---------------------------------------------------------------------------------------
    def _to_model(self, q_phys, standing: int) -> np.ndarray:
        """Physical joints (REAR = URDF base) -> model joints with ``standing`` as the base."""
        return np.asarray(q_phys, float) if standing == REAR else swap_base(self.model, q_phys)

    def _to_physical(self, q_model, standing: int) -> np.ndarray:
        return np.asarray(q_model, float) if standing == REAR else swap_base(self.model, q_model)

    def _foot_frame(self, foot: int) -> np.ndarray:
        """Robot-aligned foot frame (x forward, z up) in base_link for the mobile configuration."""
        x = 0.5 * self.params.foot_separation * (1 if foot == FRONT else -1)
        return make_transform(np.eye(3), [x, 0, 0])

    def _urdf_base_in_foot(self, standing: int) -> np.ndarray:
        # The arm reaches towards the URDF's -x: the rear foot's URDF x points backwards, the front one's forwards.
        return make_transform(rpy_to_matrix(0, 0, math.pi if standing == REAR else 0.0), [0, 0, 0])

    def target_in_model(self, pose_stamped, standing: int) -> np.ndarray:
        """The goal's target pose as the chain tip's pose in the standing sole (URDF) frame."""
        p, o = pose_stamped.pose.position, pose_stamped.pose.orientation
        try:
            t = pose_to_matrix([p.x, p.y, p.z], [o.x, o.y, o.z, o.w])
        except ValueError as exc:
            raise GoalError(f"target_foot_pose: {exc}") from exc
        frame = pose_stamped.header.frame_id.lstrip("/")
        names = {FRONT: "foot_front", REAR: "foot_rear"}
        if frame in ("", names[standing]):
            in_foot = t
        elif frame == "base_link":
            in_foot = np.linalg.inv(self._foot_frame(standing)) @ t
        elif frame == names[1 - standing]:
            raise GoalError(f"target_foot_pose is in {frame}, the moving foot's own frame; give it in "
                            f"{names[standing]} or base_link")
        else:
            raise GoalError(f"target_foot_pose frame {frame!r} unknown (foot_front, foot_rear, base_link)")
        tip = np.linalg.inv(self._urdf_base_in_foot(standing)) @ in_foot
        if self.params.target_convention == "surface_normal":
            tip = tip @ SOLE_FLIP  # z of the surface normal -> the tip's z into the surface
        return tip

    def scene_for(self, target_tip: np.ndarray | None) -> Scene:
        """Standing plate under the base foot, target plate under the target, the configured obstacles."""
        sx, sy, st = self.params.standing_surface_size
        standing = Box(make_transform(np.eye(3), [0, 0, -st / 2]), np.array([sx, sy, st]), "standing_surface")
        if target_tip is None:
            target_surface = Box(standing.pose.copy(), standing.size.copy(), "target_surface")
        else:
            tx, ty, tt = self.params.target_surface_size
            normal = -target_tip[:3, 2]
            target_surface = Box.surface(target_tip[:3, 3], normal, (tx, ty), tt, yaw_axis=target_tip[:3, 0],
                                         name="target_surface")
        return Scene(standing, target_surface, self.params.obstacle_boxes())

    # ---- action -----------------------------------------------------------------------------------------
    def _on_goal(self, goal) -> GoalResponse:
        if goal.moving_foot not in (FRONT, REAR):
            self.get_logger().error(f"rejected goal: moving_foot {goal.moving_foot} is neither FRONT nor REAR")
            return GoalResponse.REJECT
        with self._lock:
            if self._busy:
                self.get_logger().error("rejected goal: a jump is already running")
                return GoalResponse.REJECT
            self._busy = True
        return GoalResponse.ACCEPT

    def _execute(self, handle):
        self._handle = handle
        try:
            return self._run(handle)
        finally:
            self._handle = None
            with self._lock:
                self._busy = False

    def _run(self, handle):
        goal = handle.request
        result = InchwormJump.Result()
        moving = int(goal.moving_foot)
        standing = REAR if moving == FRONT else FRONT
        total_planning = 0.0
        try:
            target = self.target_in_model(goal.target_foot_pose, standing)
            yaw_tol = self._goal_yaw_tolerance(goal)
            q_phys = self._current_physical()
        except GoalError as exc:
            self.get_logger().error(f"goal refused: {exc}")
            handle.abort()
            result.success, result.message = False, str(exc)
            return result
        if goal.plan_only:
            res = self.planners[standing].plan(self.scene_for(target), self._to_model(q_phys, standing), target,
                                               yaw_tolerance=yaw_tol)
            self._publish_markers(res, standing)
            result.success, result.message, result.planning_time_s = res.success, res.message, res.planning_time_s
            if res.success:
                result.executed_trajectory = self._to_msg(res.trajectory, standing)
                handle.succeed()
            else:
                result.message = f"{res.reason}: {res.message}"
                handle.abort()
            return result

        kind = "full" if self.params.sequence == "full" else ("follow" if self._reported_touched(moving) else "lead")
        seq = JumpSequence(moving, kind)
        with self._lock:
            for foot, st in self._magnets.items():
                seq.known[foot] = MagnetReport(foot, int(st.mode), bool(st.on_surface))
        last_traj = None
        while not seq.finished:
            if handle.is_cancel_requested:
                seq.abort("cancelled by the client")
                self.pub_traj.publish(JointTrajectory())  # stop the arm where it is
                handle.canceled()
                result.success, result.message = False, f"cancelled in {seq.failed_phase.value}; nothing released"
                return result
            act = seq.next_action()
            if act is None:
                break
            fb = InchwormJump.Feedback(phase=seq.phase.value, progress=float(seq.progress))
            handle.publish_feedback(fb)
            if isinstance(act, MagnetCommand):
                outcome = self._magnet(act)
            else:
                outcome, traj, t_plan = self._arm(act, target, standing, moving, kind, yaw_tol)
                total_planning += t_plan
                if traj is not None and act.stage in ("to_target", "swing"):
                    last_traj = traj
            seq.report(outcome)
        result.planning_time_s = total_planning
        if last_traj is not None:
            result.executed_trajectory = last_traj
        if seq.phase == Phase.DONE:
            result.success, result.message = True, f"{kind} jump of foot {moving} done"
            handle.succeed()
        elif handle.is_cancel_requested:
            result.success = False
            result.message = f"cancelled: {seq.failure}; nothing released"
            handle.canceled()
        else:
            held = ", ".join(("FRONT", "REAR")[f] for f in seq.holding_feet()) or "none confirmed"
            result.success = False
            result.message = f"{seq.failure} (stopped safely; TOUCHED: {held})"
            self.get_logger().error(f"jump failed: {result.message}")
            handle.abort()
        return result

    def _reported_touched(self, foot: int) -> bool:
        with self._lock:
            st = self._magnets.get(foot)
        return st is not None and int(st.mode) == TOUCHED and bool(st.on_surface)

    # ---- magnets ------------------------------------------------------------------------------------------
    def _magnet(self, act: MagnetCommand) -> Outcome:
        if not self.magnet_client.wait_for_service(timeout_sec=min(2.0, self.params.magnet_timeout_s)):
            return Outcome(False, "set_magnet_mode service not available")
        req = SetMagnetMode.Request(foot=act.foot, mode=act.mode, setpoint_mm=-1.0,
                                    timeout_s=float(self.params.magnet_timeout_s))
        fut = self.magnet_client.call_async(req)
        done = threading.Event()
        fut.add_done_callback(lambda _f: done.set())
        if not done.wait(self.params.magnet_timeout_s + 1.0):
            fut.cancel()
            return Outcome(False, f"set_magnet_mode foot {act.foot} mode {act.mode}: no answer")
        resp = fut.result()
        if resp is None:
            return Outcome(False, "set_magnet_mode call failed")
        st = resp.state
        report = MagnetReport(int(st.foot), int(st.mode), bool(st.on_surface))
        self.get_logger().info(f"set_magnet_mode foot {act.foot} -> {act.mode}: {resp.success} {resp.message}")
        return Outcome(bool(resp.success), resp.message, report)

    # ---- arm ------------------------------------------------------------------------------------------------
    def _goal_yaw_tolerance(self, goal) -> float:
        """The free yaw this goal may use: the parameter, or less when the goal bounds it (the
        switching controller bounds it by the clearance perception measured around the foothold)."""
        g = float(goal.yaw_tolerance)
        if not math.isfinite(g) or g < 0.0:
            raise GoalError(f"yaw_tolerance must be >= 0 rad (0: the planner's parameter), got {g}")
        return self.params.yaw_tolerance if g == 0.0 else min(self.params.yaw_tolerance, g)

    def _arm(self, act: ArmMotion, target, standing: int, moving: int, kind: str, yaw_tol: float | None = None):
        try:
            q_phys = self._current_physical()
        except GoalError as exc:
            return Outcome(False, str(exc)), None, 0.0
        base = act.base_foot
        q = self._to_model(q_phys, base)
        planner = self.planners[base]
        if act.stage == "p_conv":
            if np.max(np.abs(q - np.array(P_CONV))) < 1e-3:
                return Outcome(True, "already at P_conv"), None, 0.0
            res = planner.plan_to_joints(self.scene_for(None), q, P_CONV)
        elif act.stage == "to_target":
            res = planner.plan(self.scene_for(target), q, target, yaw_tolerance=yaw_tol)
        else:  # swing: land the old standing foot beside the new base, in the mobile configuration
            mobile_tip = self.model.fk(np.array(MOBILE))
            res = planner.plan(self.scene_for(mobile_tip), q, mobile_tip)
        self._publish_markers(res, base)
        if not res.success:
            return Outcome(False, f"{act.stage}: {res.reason}: {res.message}"), None, res.planning_time_s
        msg = self._to_msg(res.trajectory, base)
        ok, why = self._execute_trajectory(msg, res.trajectory.duration)
        return Outcome(ok, why), msg, res.planning_time_s

    def _to_msg(self, traj: Trajectory, base: int) -> JointTrajectory:
        msg = JointTrajectory()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.joint_names = list(self.model.joint_names)
        vel = traj.velocities if traj.velocities is not None else np.zeros_like(traj.positions)
        for p, v, t in zip(traj.positions, vel, traj.times):
            pt = JointTrajectoryPoint()
            qp = self._to_physical(p, base)
            pt.positions = [float(x) for x in qp]
            # Velocities map like positions without the offsets (swap_base is affine, its linear part a reversal).
            vp = v if base == REAR else v[::-1]
            pt.velocities = [float(x) for x in vp]
            pt.time_from_start = _duration(float(t))
            msg.points.append(pt)
        return msg

    def _execute_trajectory(self, msg: JointTrajectory, duration: float) -> tuple[bool, str]:
        stamp = f"{msg.header.stamp.sec}.{msg.header.stamp.nanosec:09d}"
        end = np.array(msg.points[-1].positions)
        if np.any(end < self.model.lower - 1e-6) or np.any(end > self.model.upper + 1e-6):
            return False, "the mapped trajectory leaves the physical joint limits"
        self.pub_traj.publish(msg)
        deadline = time.monotonic() + duration + self.params.arm_timeout_margin_s
        while time.monotonic() < deadline:
            if self._handle is not None and self._handle.is_cancel_requested:
                self.pub_traj.publish(JointTrajectory())  # stop where it is; the magnets keep their state
                return False, "cancelled during the motion"
            with self._lock:
                status = self._arm_status
                q = self._joints
            if status is not None and status[0] == stamp and status[1] != 0:
                return False, f"arm_driver: {status[2]}"
            if status is not None and status[0] == stamp and status[2] == "done" and q is not None \
                    and np.max(np.abs(q - end)) <= self.params.arm_goal_tolerance:
                return True, "done"
            time.sleep(0.02)
        return False, f"the arm did not reach the trajectory's end within {duration:.1f} s + margin"

    # ---- markers --------------------------------------------------------------------------------------------
    def _publish_markers(self, res: PlanResult, base: int) -> None:
        arr = MarkerArray()
        frame = "foot_rear" if base == REAR else "foot_front"
        to_foot = self._urdf_base_in_foot(base)
        line = Marker()
        line.header.frame_id = frame
        line.header.stamp = self.get_clock().now().to_msg()
        line.ns, line.id, line.type = "planned_path", 0, Marker.LINE_STRIP
        line.action = Marker.ADD if res.success else Marker.DELETE
        line.scale.x = 0.005
        line.color.r, line.color.g, line.color.a = 0.1, 0.9, 1.0
        line.pose.orientation.w = 1.0
        if res.success:
            for q in res.trajectory.positions:
                p = (to_foot @ self.model.fk(q))[:3, 3]
                line.points.append(Point(x=float(p[0]), y=float(p[1]), z=float(p[2])))
        arr.markers.append(line)
        self.pub_markers.publish(arr)


def main(args=None) -> int:
    return run_node(InchwormPlannerNode, args=args, name="inchworm_planner", num_threads=4, config_errors=(ParamError,))


if __name__ == "__main__":
    raise SystemExit(main())
