"""The parameters of the ``inchworm_planner`` node (no rclpy): one typed dataclass, a
:class:`~ara_common.params.Spec` per field (description with units, range, choices) and the
cross-field check. The node declares them with :func:`ara_common.ros_node.declare` and refuses bad
updates with :func:`ara_common.ros_node.on_set`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from ara_common.params import ParamError, Spec

from ara_inchworm.ik import IKSolver
from ara_inchworm.jump_scene import obstacle_boxes
from ara_inchworm.planner import PlannerConfig
from ara_inchworm.scene import Box


@dataclass(frozen=True)
class PlannerParams:
    """Every parameter of the node (the ROS names are the field names)."""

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
    standing_surface_size: tuple[float, ...] = (0.3, 0.4, 0.02)
    target_surface_size: tuple[float, ...] = (0.4, 0.4, 0.02)
    obstacles: tuple[float, ...] = ()
    # execution
    magnet_timeout_s: float = 10.0
    arm_timeout_margin_s: float = 5.0
    arm_goal_tolerance: float = 0.02
    joint_states_timeout_s: float = 3.0

    def obstacle_boxes(self) -> list[Box]:
        """The configured obstacle boxes (raises ValueError for a malformed list)."""
        return obstacle_boxes(self.obstacles)

    def ik_solver(self, model) -> IKSolver:
        # IK and goal-search budgets are work budgets: on the CPU clock a busy machine slows a
        # solve down instead of turning a reachable goal into "no IK" (measured: 99.94 % of poses
        # within 50 ms of CPU time against 96.7 % of wall time on the loaded 2-core machine)
        return IKSolver(model, clock=time.process_time if self.ik_clock == "cpu" else time.perf_counter)

    def planner_config(self) -> PlannerConfig:
        return PlannerConfig(
            precontact_offset=self.precontact_offset,
            yaw_tolerance=self.yaw_tolerance,
            goal_count=int(self.goal_count),
            attempts=int(self.attempts),
            attempt_time=self.attempt_time,
            max_planning_time=self.max_planning_time,
            padding=self.padding,
            max_acceleration=self.max_acceleration,
            velocity_scale=self.velocity_scale,
        )


SPECS: dict[str, Spec] = {
    "sequence": Spec(
        "'two_step' (lead / follow goals, as the switching controller sends) or 'full' (the whole jump)",
        choices=("two_step", "full"),
    ),
    "target_convention": Spec(
        "'surface_normal': the target's z is the surface normal; 'tip': z into the surface",
        choices=("surface_normal", "tip"),
    ),
    "foot_separation": Spec("[m] distance between the feet in the mobile configuration (base_link targets)", 0.1, 1.0),
    "ik_clock": Spec(
        "'cpu' (process CPU time) or 'wall': the clock of the IK and IK-goal budgets", choices=("cpu", "wall")
    ),
    "precontact_offset": Spec("[m] pre-contact pose above the target along its normal", 0.005, 0.2),
    "yaw_tolerance": Spec("[rad] free yaw about the target normal when the exact yaw is out of reach", 0.0, 3.2),
    "goal_count": Spec("IK goals handed to RRTConnect", 1, 100),
    "attempts": Spec("RRTConnect attempts", 1, 100),
    "attempt_time": Spec("[s] time of one RRTConnect attempt", 0.01, 30.0),
    "max_planning_time": Spec("[s] bound of one plan (goal searches + RRTConnect attempts), on ik_clock", 0.1, 120.0),
    "padding": Spec("[m] inflation of the robot's shapes while planning", 0.0, 0.05),
    "max_acceleration": Spec("[rad/s^2] joint acceleration limit of the time parameterisation", 0.05, 20.0),
    "velocity_scale": Spec("fraction of the URDF joint velocity limits", 0.05, 1.0),
    "standing_surface_size": Spec("[m] plate under the standing foot: lx, ly, thickness"),
    "target_surface_size": Spec("[m] plate under the target foot pose: lx, ly, thickness"),
    "obstacles": Spec("obstacle boxes in the standing sole frame, 10 numbers each: center xyz, quat xyzw, size xyz"),
    "magnet_timeout_s": Spec("[s] timeout of one set_magnet_mode call", 0.1, 120.0),
    "arm_timeout_margin_s": Spec("[s] waiting for joint_states beyond a trajectory's duration", 0.1, 120.0),
    "arm_goal_tolerance": Spec("[rad] joint_states this close to the last point = motion done", 1e-4, 0.5),
    "joint_states_timeout_s": Spec("[s] joint_states older than this = no current joints", 0.05, 60.0),
}


def check(params: PlannerParams) -> PlannerParams:
    """The checks the Specs cannot express: plate sizes and the obstacle list; returns ``params``.

    Raises:
        ParamError: naming the parameter and the offending value.
    """
    for name in ("standing_surface_size", "target_surface_size"):
        v = getattr(params, name)
        if len(v) != 3 or not all(math.isfinite(x) and x > 0 for x in v):
            raise ParamError(f"{name} must be 3 positive sizes [m], got {list(v)}")
    if len(params.obstacles) % 10:
        raise ParamError(
            f"obstacles: 10 numbers per box (center xyz, quaternion xyzw, size xyz), got {len(params.obstacles)}"
        )
    try:
        params.obstacle_boxes()
    except ValueError as exc:
        raise ParamError(f"obstacles: {exc}") from exc
    return params
