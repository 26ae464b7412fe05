"""inchworm_planner: the ``inchworm_jump`` action server (ara_msgs/InchwormJump).

Plans with :class:`ara_inchworm.planner.JumpPlanner`, runs :class:`ara_inchworm.jump_sequence.JumpSequence`
(magnet commands through ``set_magnet_mode``, arm motions through ``arm_trajectory`` +
``joint_states``), publishes every planned path as markers on ``planned_path_markers``.

The node converts messages, holds the parameters (:mod:`ara_inchworm.planner_params`) and calls the
core: :mod:`ara_inchworm.goal_frames` (joints and target frames, see there for the conventions of
``target_foot_pose`` and ``target_convention``), :mod:`ara_inchworm.jump_scene` (the planning scene)
and :mod:`ara_inchworm.stage_plan` (which jump, what each arm stage plans). ``sequence``:
``two_step`` (default; the switching controller's two goals: a goal whose moving foot is reported
TOUCHED on ``magnet_state`` is the *follow* step, otherwise the *lead* step) or ``full`` (the whole
jump of the paper in one goal).
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np
from ara_common.ros_node import declare, on_set, run_node
from ara_msgs.action import InchwormJump
from ara_msgs.msg import MagnetState
from ara_msgs.srv import SetMagnetMode
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Point
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

from ara_inchworm.goal_frames import (
    FOOT_FRAMES,
    GoalError,
    goal_yaw_tolerance,
    path_in_foot,
    target_in_model,
    to_model,
    to_physical,
    velocities_to_physical,
)
from ara_inchworm.jump_scene import jump_scene
from ara_inchworm.jump_sequence import (
    FRONT,
    REAR,
    TOUCHED,
    ArmMotion,
    JumpSequence,
    MagnetCommand,
    MagnetReport,
    Outcome,
    Phase,
)
from ara_inchworm.planner import JumpPlanner, PlanResult
from ara_inchworm.planner_params import SPECS, PlannerParams, check
from ara_inchworm.robot_model import base_swapped_model, default_model
from ara_inchworm.scene import Scene
from ara_inchworm.stage_plan import jump_kind, plan_stage
from ara_inchworm.trajectory import Trajectory


def _duration(t: float) -> Duration:
    sec = int(math.floor(t))
    return Duration(sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1000000000)


class InchwormPlannerNode(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__("inchworm_planner", **kwargs)
        self.params: PlannerParams = declare(self, PlannerParams, SPECS, check=check)
        self.model = default_model()
        # One planner per standing foot: with the front foot as the base the chain is the same but the
        # joint limits are the mapped physical ones (robot_model.base_swapped_model).
        self.models = {REAR: self.model, FRONT: base_swapped_model(self.model)}
        self.planners = {
            b: JumpPlanner(m, self.params.planner_config(), ik=self.params.ik_solver(m)) for b, m in self.models.items()
        }
        self.add_on_set_parameters_callback(on_set(self, PlannerParams, SPECS, self._apply))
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
        self.server = ActionServer(
            self,
            InchwormJump,
            "inchworm_jump",
            execute_callback=self._execute,
            goal_callback=self._on_goal,
            cancel_callback=lambda _h: CancelResponse.ACCEPT,
            callback_group=self._cb,
        )
        self.get_logger().info(f"inchworm_planner ready (sequence {self.params.sequence})")

    # ---- parameters ------------------------------------------------------------------------------
    def _apply(self, new: PlannerParams) -> None:
        """Take an accepted update: new planners (the IK solver kept unless its clock changed)."""
        check(new)
        self.planners = {
            b: JumpPlanner(
                m,
                new.planner_config(),
                ik=self.planners[b].ik if new.ik_clock == self.params.ik_clock else new.ik_solver(m),
            )
            for b, m in self.models.items()
        }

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
            self._arm_status = (
                stamp,
                int.from_bytes(msg.level, "little") if isinstance(msg.level, bytes) else int(msg.level),
                msg.message,
            )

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

    # ---- frames and scenes (ara_inchworm.goal_frames, ara_inchworm.jump_scene) ------------------------
    def target_in_model(self, pose_stamped, standing: int) -> np.ndarray:
        """The goal's target pose as the chain tip's pose in the standing sole (URDF) frame."""
        p, o = pose_stamped.pose.position, pose_stamped.pose.orientation
        return target_in_model(
            [p.x, p.y, p.z],
            [o.x, o.y, o.z, o.w],
            pose_stamped.header.frame_id,
            standing,
            self.params.foot_separation,
            self.params.target_convention,
        )

    def scene_for(self, target_tip: np.ndarray | None) -> Scene:
        """Standing plate under the base foot, target plate under the target, the configured obstacles."""
        p = self.params
        return jump_scene(p.standing_surface_size, p.target_surface_size, p.obstacle_boxes(), target_tip)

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
            yaw_tol = goal_yaw_tolerance(goal.yaw_tolerance, self.params.yaw_tolerance)
            q_phys = self._current_physical()
        except GoalError as exc:
            self.get_logger().error(f"goal refused: {exc}")
            handle.abort()
            result.success, result.message = False, str(exc)
            return result
        if goal.plan_only:
            res = self.planners[standing].plan(
                self.scene_for(target), to_model(self.model, q_phys, standing), target, yaw_tolerance=yaw_tol
            )
            self._publish_markers(res, standing)
            result.success, result.message, result.planning_time_s = res.success, res.message, res.planning_time_s
            if res.success:
                result.executed_trajectory = self._to_msg(res.trajectory, standing)
                handle.succeed()
            else:
                result.message = f"{res.reason}: {res.message}"
                handle.abort()
            return result

        kind = jump_kind(self.params.sequence, self._reported_touched(moving))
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
        req = SetMagnetMode.Request(
            foot=act.foot, mode=act.mode, setpoint_mm=-1.0, timeout_s=float(self.params.magnet_timeout_s)
        )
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
    def _arm(self, act: ArmMotion, target, standing: int, moving: int, kind: str, yaw_tol: float | None = None):
        try:
            q_phys = self._current_physical()
        except GoalError as exc:
            return Outcome(False, str(exc)), None, 0.0
        base = act.base_foot
        stage = plan_stage(
            self.planners[base],
            self.model,
            act.stage,
            to_model(self.model, q_phys, base),
            target,
            self.scene_for,
            yaw_tol,
        )
        res = stage.result
        if res is None:
            return Outcome(True, stage.message), None, 0.0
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
            pt.positions = [float(x) for x in to_physical(self.model, p, base)]
            pt.velocities = [float(x) for x in velocities_to_physical(v, base)]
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
            if (
                status is not None
                and status[0] == stamp
                and status[2] == "done"
                and q is not None
                and np.max(np.abs(q - end)) <= self.params.arm_goal_tolerance
            ):
                return True, "done"
            time.sleep(0.02)
        return False, f"the arm did not reach the trajectory's end within {duration:.1f} s + margin"

    # ---- markers --------------------------------------------------------------------------------------------
    def _publish_markers(self, res: PlanResult, base: int) -> None:
        arr = MarkerArray()
        line = Marker()
        line.header.frame_id = FOOT_FRAMES[base]
        line.header.stamp = self.get_clock().now().to_msg()
        line.ns, line.id, line.type = "planned_path", 0, Marker.LINE_STRIP
        line.action = Marker.ADD if res.success else Marker.DELETE
        line.scale.x = 0.005
        line.color.r, line.color.g, line.color.a = 0.1, 0.9, 1.0
        line.pose.orientation.w = 1.0
        if res.success:
            for p in path_in_foot(self.model, res.trajectory.positions, base):
                line.points.append(Point(x=float(p[0]), y=float(p[1]), z=float(p[2])))
        arr.markers.append(line)
        self.pub_markers.publish(arr)


def main(args=None) -> int:
    return run_node(
        InchwormPlannerNode,
        args=args,
        name="inchworm_planner",
        num_threads=4,
    )


if __name__ == "__main__":
    raise SystemExit(main())
