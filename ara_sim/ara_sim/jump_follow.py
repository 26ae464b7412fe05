"""Jump following (no rclpy): where the sim puts the base when an inch-worm jump is done.

The arm is not simulated physically: the outcome of a jump is where the base lands. The switching
controller sends the deciding assessment's foot_pose (base_link) as the front foot's target, then
the rear foot follows behind it. The sim cannot see action goals (they travel on hidden services),
so it watches the two public streams the controller acts on:

- ``surface_assessment``: the newest INCHWORM foothold is the candidate target (the k deciding
  assessments agree to the foothold raster's cells);
- ``robot_mode``: entering INCHWORM freezes the candidate as the target; INCHWORM -> MOBILE with
  event ``jump_done`` (both goals succeeded) moves the base there. Any other way out of INCHWORM
  (a failed or cancelled jump) leaves the base where the feet hold it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ara_common.enums import MissionState, SurfaceMode
from ara_common.events import MissionEvent

from ara_sim.robot import OffSurfaceError, SimRobot
from ara_sim.world import Surface


class JumpFollowError(ValueError):
    """A completed jump the sim cannot carry out (no foothold seen, or its outcome is off every surface)."""


@dataclass(frozen=True)
class Landing:
    """Where a completed jump put the base."""

    surface: Surface
    T_world_base: np.ndarray  # 4x4


class JumpFollower:
    """Tracks the jump target from the assessments and the controller's mode transitions."""

    def __init__(self) -> None:
        self.candidate: np.ndarray | None = None  # T_base_foot of the newest INCHWORM foothold
        self.target: np.ndarray | None = None  # frozen when the controller enters INCHWORM

    def on_assessment(self, mode: int, foot_pose_valid: bool, T_base_foot: np.ndarray) -> None:
        """A surface assessment: an INCHWORM one with a valid foot pose is the candidate target."""
        if mode == SurfaceMode.INCHWORM and foot_pose_valid:
            self.candidate = np.asarray(T_base_foot, dtype=float)

    def on_mode(self, state: int, previous_state: int, event: str) -> np.ndarray | None:
        """A robot_mode transition; returns the front foot's target (T_base_foot) when a jump is
        done and the base must move, else None.

        Raises:
            JumpFollowError: the jump is done but no INCHWORM foothold was seen before it began.
        """
        if state == MissionState.INCHWORM and previous_state != MissionState.INCHWORM:
            self.target = self.candidate
            return None
        if previous_state != MissionState.INCHWORM:
            return None
        target, self.target = self.target, None
        if state != MissionState.MOBILE or event != MissionEvent.JUMP_DONE:
            return None  # a failed or cancelled jump: the feet stay where they are held
        if target is None:
            raise JumpFollowError("jump done but no INCHWORM foothold was seen: base not moved")
        return target


def land(
    robot: SimRobot, T_base_foot: np.ndarray, base_behind_front: float, tolerance: float, max_tilt_deg: float
) -> Landing:
    """Move ``robot``'s base where the front foot at ``T_base_foot`` (base_link) and the rear foot
    following ``base_behind_front`` [m] behind put it, snapped onto the surface there.

    Raises:
        JumpFollowError: the outcome is not on a surface (the base stays where it was).
    """
    try:
        T = robot.pose_after_jump(T_base_foot, base_behind_front, "front")
        surface = robot.teleport(T, tolerance, max_tilt_deg)
    except OffSurfaceError as exc:
        where = np.round(np.asarray(T_base_foot, dtype=float)[:3, 3], 3).tolist()
        raise JumpFollowError(f"jump outcome refused (foothold {where} in base_link): {exc}") from exc
    return Landing(surface, robot.T_world_base.copy())
