"""The simulated robot body on the world: its base pose, its wheels, the camera it carries.

The base (``base_link``: on the standing surface between the feet, x forward, z along the
surface normal) moves two ways:

- on wheels, :meth:`SimRobot.drive`: ara_mobile's :class:`~ara_mobile.diff_drive_sim.DiffDriveSim`
  plant integrates wheel speeds in the standing surface's plane. A step that would put a wheel off the
  steel (over the edge or a hole) is refused and the wheels stall: the sim never lets the robot
  drive off a cliff silently, it reports ``blocked``. Wheels can be locked (arm unfolded, magnets
  touched) with a reason.
- by a jump, :meth:`SimRobot.teleport`: the inch-worm planner (or the mission) places the base
  on a surface; the pose is snapped onto the nearest surface and refused when none is close.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ara_mobile.diff_drive_sim import BodyMotion, DiffDriveSim, SimParams

from ara_sim.world import Surface, World

#: Wheel contact points (x, y) [m] in base_link: two wheels under each foot.
DEFAULT_WHEEL_CONTACTS = ((0.17, 0.10), (0.17, -0.10), (-0.17, 0.10), (-0.17, -0.10))


class OffSurfaceError(ValueError):
    """A requested base pose that is not on any surface of the world (within the tolerances)."""


@dataclass(frozen=True)
class DriveResult:
    """What one wheel step did."""

    moved: bool
    blocked: str  # empty when the step was carried out, else why not
    motion: BodyMotion | None = None


def sim_drive_params(
    track_width: float = 0.30,
    wheel_radius: float = 0.05,
    max_wheel_speed: float = 0.60,
    motor_time_constant: float = 0.05,
) -> SimParams:
    """The sim's wheel plant: motor lag and saturation, no slip and no sensor noise (the world's
    steel is ideal; ara_mobile's tests add slip and noise themselves)."""
    return SimParams.ideal(
        track_width=track_width,
        wheel_radius=wheel_radius,
        max_wheel_speed=max_wheel_speed,
        motor_time_constant=motor_time_constant,
    )


class SimRobot:
    """The base pose on a :class:`World`, driven by a :class:`DiffDriveSim`."""

    def __init__(self, world: World, drive: SimParams | None = None, wheel_contacts=DEFAULT_WHEEL_CONTACTS) -> None:
        self.world = world
        self.base = DiffDriveSim(drive or sim_drive_params())
        contacts = np.asarray(wheel_contacts, dtype=float).reshape(-1, 2)
        if len(contacts) < 1 or not np.all(np.isfinite(contacts)):
            raise ValueError(f"wheel contacts must be finite (x, y) pairs, got {wheel_contacts!r}")
        self.wheel_contacts = contacts
        self.T_world_base = world.T_world_start.copy()
        self.surface: Surface = world.surface(world.start_surface)
        self.locks: dict[str, str] = {}
        self.odometer = 0.0  # [m] distance driven
        bad = ~self._contacts_on(self.surface, self.T_world_base)
        if bad.any():
            raise OffSurfaceError(
                f"world '{world.name}': at the start pose the wheel contacts {contacts[bad].tolist()} are not on "
                f"the steel of '{self.surface.name}'"
            )

    # ------------------------------------------------------------------------------------------
    def _contacts_world(self, T: np.ndarray) -> np.ndarray:
        c = self.wheel_contacts
        pts = np.column_stack([c, np.zeros(len(c)), np.ones(len(c))])
        return (T @ pts.T).T[:, :3]

    def _contacts_on(self, surface: Surface, T: np.ndarray) -> np.ndarray:
        return surface.on_steel(self._contacts_world(T), tolerance=0.005)

    def lock(self, name: str, reason: str) -> None:
        """Block the wheels (e.g. 'arm': the arm is not folded); they stay blocked until unlocked."""
        self.locks[name] = reason
        self.base.stop()

    def unlock(self, name: str) -> None:
        self.locks.pop(name, None)

    def drive(self, v_left: float, v_right: float, dt: float) -> DriveResult:
        """Integrate commanded rim speeds [m/s] for ``dt`` [s] (see :meth:`DiffDriveSim.advance`;
        raises its ``SimError`` for a non-finite command or time step, nothing changed then)."""
        if self.locks:
            self.base.stop()
            return DriveResult(False, "wheels locked: " + "; ".join(f"{k}: {v}" for k, v in self.locks.items()))
        before = (self.base.wheel_angle.copy(), self.base.pose)
        motion = self.base.advance(v_left, v_right, dt)
        T_new = self.T_world_base @ motion.as_transform()
        # A wheel may not leave the steel; one already off it (a jump can leave a foot's wheels
        # past the new surface's edge, at the corner) does not block driving the rest onto it.
        was_on = self._contacts_on(self.surface, self.T_world_base)
        off = ~self._contacts_on(self.surface, T_new) & was_on
        if off.any():
            # Stall at the edge: the plant's speeds drop to zero, the pose stays.
            self.base.wheel_angle[:] = before[0]
            self.base.x, self.base.y, self.base.yaw = before[1]
            self.base.stop()
            where = self._contacts_world(T_new)[off][0]
            return DriveResult(
                False,
                f"edge: wheel at {np.round(where, 3).tolist()} would leave the steel of '{self.surface.name}'",
                motion,
            )
        self.T_world_base = T_new
        self.odometer += math.hypot(motion.dx, motion.dy)
        return DriveResult(True, "", motion)

    def teleport(self, T_requested: np.ndarray, tolerance: float = 0.03, max_tilt_deg: float = 15.0) -> Surface:
        """Place the base at ``T_requested`` (4x4 in the world frame), snapped onto a surface.

        The surface is the nearest one whose plane lies within ``tolerance`` [m] of the position,
        whose steel is under it and whose normal is within ``max_tilt_deg`` of the pose's z axis.
        The snapped pose has its origin on the plane and z along the normal (x kept as close as
        possible). Raises :class:`OffSurfaceError` when no surface qualifies; nothing changes then.
        """
        T_requested = np.asarray(T_requested, dtype=float)
        if T_requested.shape != (4, 4) or not np.all(np.isfinite(T_requested)):
            raise OffSurfaceError("the requested base pose must be a finite 4x4 transform")
        p, R = T_requested[:3, 3], T_requested[:3, :3]
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-3):
            raise OffSurfaceError("the requested base orientation is not a rotation (non-unit quaternion?)")
        best = None
        reasons = []
        for s in self.world.surfaces:
            local = s.to_local(p)[0]
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(R[:, 2] @ s.normal)))))
            if abs(local[2]) > tolerance:
                continue
            if not s.contains_uv(local[None, :2])[0]:
                reasons.append(f"'{s.name}': not over its steel")
                continue
            if tilt > max_tilt_deg:
                reasons.append(f"'{s.name}': base z is {tilt:.1f} deg off its normal")
                continue
            if best is None or abs(local[2]) < best[1]:
                best = (s, abs(local[2]), local)
        if best is None:
            detail = "; ".join(reasons) if reasons else f"no surface plane within {tolerance} m"
            raise OffSurfaceError(f"base pose at {np.round(p, 3).tolist()} is not on a surface ({detail})")
        s, _, local = best
        z = s.normal
        x = R[:, 0] - (R[:, 0] @ z) * z
        if np.linalg.norm(x) < 1e-6:
            x = s.R[:, 0]
        x /= np.linalg.norm(x)
        T = np.eye(4)
        T[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
        T[:3, 3] = s.to_world(local[None, :2])[0]
        self.T_world_base = T
        self.surface = s
        self.base.stop()
        return s

    def pose_after_jump(
        self, T_base_foot: np.ndarray, foot_offset: float = 0.17, moving_foot: str = "front"
    ) -> np.ndarray:
        """Where base_link ends up when the moving foot's sole is put at ``T_base_foot`` (in the
        current base frame, as InchwormJump's target) and the other foot follows it onto the same
        surface, in line: the new base lies ``foot_offset`` behind a front foot (ahead of a rear one)
        along the foot's x. Returns T_world_base (4x4) to publish on ``set_base_pose``; nothing moves.
        """
        if moving_foot not in ("front", "rear"):
            raise ValueError(f"moving_foot must be 'front' or 'rear', got {moving_foot!r}")
        T_base_foot = np.asarray(T_base_foot, dtype=float)
        if T_base_foot.shape != (4, 4) or not np.all(np.isfinite(T_base_foot)):
            raise OffSurfaceError("the target foot pose must be a finite 4x4 transform")
        back = np.eye(4)
        back[0, 3] = -foot_offset if moving_foot == "front" else foot_offset
        return self.T_world_base @ T_base_foot @ back

    def camera_pose(self, T_base_cam: np.ndarray) -> np.ndarray:
        """T_world_cam of a camera fixed on the base (``T_base_cam`` from the extrinsic)."""
        return self.T_world_base @ T_base_cam

    def wheels_on_steel(self) -> np.ndarray:
        """Which wheel contacts are on the standing surface's steel now."""
        return self._contacts_on(self.surface, self.T_world_base)
