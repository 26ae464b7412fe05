"""Stage dispatch of a jump (no rclpy): which jump a goal is, and what each arm stage of
:class:`~ara_inchworm.jump_sequence.JumpSequence` plans.

- ``p_conv``: to the folded P_conv joints (nothing to plan when already there);
- ``to_target``: the moving foot to the goal's target pose;
- ``swing``: the old standing foot landed beside the new base, in the mobile configuration.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ara_inchworm.configurations import MOBILE, P_CONV
from ara_inchworm.planner import PlanResult
from ara_inchworm.robot_model import ArmModel
from ara_inchworm.scene import Scene

STAGES = ("p_conv", "to_target", "swing")


def jump_kind(sequence: str, moving_foot_touched: bool) -> str:
    """``full`` (the whole jump in one goal), else ``follow`` when the moving foot already holds
    the steel (the switching controller's second goal), else ``lead``."""
    if sequence == "full":
        return "full"
    return "follow" if moving_foot_touched else "lead"


@dataclass(frozen=True)
class StagePlan:
    """What a stage planned: the planner's result, or None with ``message`` when there is nothing to move."""

    result: PlanResult | None
    message: str = ""


def plan_stage(
    planner,
    model: ArmModel,
    stage: str,
    q_model: np.ndarray,
    target: np.ndarray,
    scene_for: Callable[[np.ndarray | None], Scene],
    yaw_tolerance: float | None = None,
) -> StagePlan:
    """Plan one arm stage from the model joints ``q_model`` (standing foot as the base).

    ``planner`` is the :class:`~ara_inchworm.planner.JumpPlanner` of that base, ``target`` the
    goal's tip pose (4x4, standing sole frame), ``scene_for(tip)`` the scene for a tip target
    (None: no tip target).

    Raises:
        ValueError: an unknown stage.
    """
    if stage == "p_conv":
        if np.max(np.abs(np.asarray(q_model) - np.array(P_CONV))) < 1e-3:
            return StagePlan(None, "already at P_conv")
        return StagePlan(planner.plan_to_joints(scene_for(None), q_model, P_CONV))
    if stage == "to_target":
        return StagePlan(planner.plan(scene_for(target), q_model, target, yaw_tolerance=yaw_tolerance))
    if stage == "swing":
        mobile_tip = model.fk(np.array(MOBILE))
        return StagePlan(planner.plan(scene_for(mobile_tip), q_model, mobile_tip))
    raise ValueError(f"unknown arm stage {stage!r} (one of {STAGES})")
