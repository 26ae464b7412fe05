"""Planning the moving foot's motion: OMPL RRTConnect to a pre-contact pose, then a straight approach.

Why this shape (and not the lab's single RRTConnect call to one KDL goal):
- the goal is a set: several IK solutions of the pre-contact pose (the target lifted along its normal),
  each of which already passed the approach check (the straight line down to contact, tracked by IK,
  collision-free), handed to RRTConnect as ``ob.GoalStates``; one bad IK branch no longer sinks a plan;
- the search is retried a bounded number of times with fresh trees, and a direct joint-space line is
  tried first (most jumps need no search at all);
- planning runs against shapes inflated by ``padding``; the final trajectory is re-checked unpadded at a
  finer resolution, so the straight lines between its points are collision-free;
- the result is densified (``output_step``) and time-parameterised within the velocity/acceleration
  limits. A failure carries its reason: unreachable (no IK), in collision, approach blocked, no path.
"""

from __future__ import annotations

import math
import random
import time
from dataclasses import dataclass, field

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from .collision import CollisionChecker
from .ik import IKError, IKSolver
from .robot_model import ArmModel, JointLimitError, make_transform
from .scene import Scene
from .trajectory import Trajectory, densify, time_parameterize

ou.setLogLevel(ou.LOG_WARN)


class PlanningError(RuntimeError):
    """Planning failed; ``reason`` is one of the REASON_* codes, the message says why."""

    def __init__(self, reason: str, message: str):
        super().__init__(f"{reason}: {message}")
        self.reason = reason


REASON_UNREACHABLE = "unreachable"
REASON_NO_IK = "no_ik"
REASON_COLLISION = "in_collision"
REASON_APPROACH = "approach_blocked"
REASON_NO_PATH = "no_path"
REASON_BAD_INPUT = "bad_input"


@dataclass
class PlannerConfig:
    """Planner knobs (units in the names' comments)."""

    precontact_offset: float = 0.04  # [m] pre-contact pose above the target along its normal
    # [m] when no pre-contact pose along the normal has a free approach, one is also tried this far back along the
    # surface towards the base (an approach from above-behind: the far end of the reach on level and higher
    # targets is the pre-contact pose's, not the contact pose's); 0 = along the normal only
    precontact_back: float = 0.03
    approach_step: float = 0.005  # [m] IK-tracked step of the straight approach
    max_approach_joint_step: float = 0.1  # [rad] larger jumps between approach steps = a branch flip
    approach_refine: int = 3  # times a straight-line step that breaks is halved (5 mm -> 0.625 mm)
    approach_free_yaw: bool = True  # a free-yaw goal's approach may move the yaw within the tolerance
    goal_count: int = 6  # IK goals (pre-contact configurations) handed to RRTConnect
    goal_ik_timeout: float = 0.25  # [s] budget to collect the goals
    yaw_tolerance: float = 0.05  # [rad] free yaw about the target normal when the exact yaw is out of reach
    attempt_time: float = 0.4  # [s] one RRTConnect call (on the IK solver's clock, like every budget here)
    attempts: int = 8  # RRTConnect calls before giving up
    goal_retries: int = 2  # extra, longer goal searches when every IK solution was blocked
    attempt_growth: float = 0.5  # each retry gets (1 + k * growth) x attempt_time: 0.4, 0.6, ... 1.2 s
    range: float = 0.0  # [rad] RRTConnect step (0 = OMPL's default)
    padding: float = 0.005  # [m] inflation of the robot's shapes while planning
    check_resolution: float = 0.02  # [rad] motion checks while planning
    verify_resolution: float = 0.01  # [rad] final unpadded check of every trajectory segment
    output_step: float = 0.05  # [rad] max joint change between output points
    simplify_time: float = 0.1  # [s]
    try_direct: bool = True  # try the straight joint-space line before searching
    max_acceleration: float = 1.0  # [rad/s^2]
    velocity_scale: float = 1.0  # fraction of the URDF velocity limits
    contact_depth: float = 0.002  # [m] slack of a touching foot
    departure: bool = True  # a start whose foot touches a surface first lifts straight off it
    clearance_weight: float = 2.0  # [rad/m] goal choice: joint distance minus this x clearance (capped at 0.1 m)
    fix_start: bool = True  # a start inside the padding (exactly free) first leaves it along a checked segment
    escape_radii: tuple = (0.02, 0.05, 0.1, 0.2, 0.35)  # [rad] joint-space radii sampled, smallest first
    escape_samples: int = 40  # samples per radius
    max_planning_time: float = 5.0  # [s] bound of one plan (goal searches + RRTConnect attempts), IK solver's clock


@dataclass
class PlanResult:
    """Outcome of one plan: success, the reason on failure, the timed trajectory, statistics."""

    success: bool
    reason: str
    message: str
    planning_time_s: float
    trajectory: Trajectory | None = None
    goals: list[np.ndarray] = field(default_factory=list)
    attempts: int = 0
    direct: bool = False
    transit_path: list[np.ndarray] = field(default_factory=list)

    def to_dict(self) -> dict:
        """The ``ara-plan-jump`` JSON form."""
        traj = self.trajectory.to_dict() if self.trajectory is not None else {"joint_names": [], "points": []}
        return {
            "success": self.success,
            "reason": self.reason if not self.success else "ok",
            "message": self.message,
            "planning_time_s": self.planning_time_s,
            "trajectory": traj,
        }


def offset_along_normal(target: np.ndarray, distance: float) -> np.ndarray:
    """The tip pose moved ``distance`` [m] out of the surface (the tip's z points into it)."""
    out = target.copy()
    out[:3, 3] = target[:3, 3] - target[:3, 2] * distance
    return out


def precontact_pose(target: np.ndarray, distance: float, back: float = 0.0) -> np.ndarray:
    """The pre-contact pose: ``distance`` [m] out of the surface and ``back`` [m] along it towards the base
    frame's origin (the standing foot), same orientation; the approach comes down from above-behind."""
    out = offset_along_normal(target, distance)
    if back > 0.0:
        n = target[:3, 2]
        d = -target[:3, 3]
        d = d - n * float(d @ n)
        norm = float(np.linalg.norm(d))
        if norm > 1e-9:
            out[:3, 3] += d * (back / norm)
    return out


class JumpPlanner:
    """Plans a collision-free, timed motion of the moving foot onto a target pose in a scene."""

    def __init__(self, model: ArmModel, config: PlannerConfig | None = None, ik: IKSolver | None = None):
        self.model = model
        self.config = config or PlannerConfig()
        self.ik = ik or IKSolver(model)

    # ---- pieces -----------------------------------------------------------------------------------
    def checkers(self, scene: Scene):
        """(planning checker: padded, no contact; contact checker: unpadded, foot may touch either surface)."""
        c = self.config
        plan = CollisionChecker(self.model, scene, padding=c.padding)
        contact = CollisionChecker(
            self.model,
            scene,
            padding=0.0,
            allow_contact=("target_surface", "standing_surface"),
            contact_depth=c.contact_depth,
        )
        exact = CollisionChecker(self.model, scene, padding=0.0)
        return plan, contact, exact

    def straight_line(
        self, q_start, pose_start: np.ndarray, pose_end: np.ndarray, validity, yaw_tolerance: float = 0.0
    ) -> list[np.ndarray] | None:
        """IK-tracked straight Cartesian line from ``q_start``; None when it breaks.

        The orientation is ``pose_end``'s, exactly, or with ``yaw_tolerance`` [rad] free about its z axis
        (the surface normal: the sole stays parallel to the surface while its yaw may drift within the
        tolerance; on this chain a flat foot's yaw is coupled to its position, so a pre-contact pose at
        a freed yaw may have no straight approach at that fixed yaw). Each ``approach_step`` is solved
        from the previous solution (one seed) and must
        be valid per ``validity`` and move no joint more than ``max_approach_joint_step``. A step that does
        not converge from its seed or moves a joint further is halved, up to ``approach_refine`` times:
        near the rank-5 configurations (J2, J5 near 0, e.g. a foot on a wall) the joints move fast per
        millimetre along the line and one 5 mm step breaks although the motion is continuous. A branch
        flip stays a jump however small the step, so it is still refused.
        """
        c = self.config
        d = float(np.linalg.norm(pose_end[:3, 3] - pose_start[:3, 3]))
        n = max(1, int(math.ceil(d / c.approach_step)))
        qs = [np.asarray(q_start, float)]
        p0 = pose_start[:3, 3]
        dp = pose_end[:3, 3] - p0

        def solve(q, s):  # one step to the fraction s of the line from q; None = broken here
            t = pose_end.copy()
            t[:3, 3] = p0 + dp * s
            try:
                res = self.ik.solve(t, seed=q, accept_flip=False, timeout=1e-4, yaw_tolerance=yaw_tolerance)
            except IKError:
                return None
            if res.restarts > 0 or np.max(np.abs(res.q - q)) > c.max_approach_joint_step:
                return None  # did not converge from the seed, or jumped: not a straight, continuous motion
            return res.q

        def track(q, s0, s1, depth):  # the points from s0 (at q, excluded) to s1; None when it breaks
            q1 = solve(q, s1)
            if q1 is not None:
                return [q1] if validity(q1) else None
            if depth <= 0:
                return None
            sm = 0.5 * (s0 + s1)
            first = track(q, s0, sm, depth - 1)
            if first is None:
                return None
            second = track(first[-1], sm, s1, depth - 1)
            return None if second is None else first + second

        for k in range(1, n + 1):
            seg = track(qs[-1], (k - 1) / n, k / n, c.approach_refine)
            if seg is None:
                return None
            qs.extend(seg)
        return qs

    def approach_from(
        self,
        q_pre,
        target: np.ndarray,
        contact_checker: CollisionChecker,
        offset: float | None = None,
        back: float = 0.0,
        yaw_tolerance: float = 0.0,
    ):
        """The approach from a pre-contact configuration (``offset`` [m] above the target, ``back`` [m]
        towards the base, see :func:`precontact_pose`) to contact, or None. ``yaw_tolerance`` [rad]: the
        foot's yaw about the normal may move within it of the target's on the way (0: the pre-contact
        pose's orientation is kept exactly)."""
        offset = self.config.precontact_offset if offset is None else offset
        pre = self.model.fk(np.asarray(q_pre, float))
        end = pre.copy()
        if yaw_tolerance > 0.0:
            # the target's orientation, or its 180 deg twin (the same foothold) when the IK took that one
            r = target[:3, :3]
            twin = r @ np.diag([-1.0, -1.0, 1.0])
            end[:3, :3] = r if np.trace(pre[:3, :3].T @ r) >= np.trace(pre[:3, :3].T @ twin) else twin
        # Go to the target point (what the IK left of the pre-contact position error carries over).
        end[:3, 3] = target[:3, 3] + (pre[:3, 3] - precontact_pose(target, offset, back)[:3, 3])
        return self.straight_line(q_pre, pre, end, contact_checker.is_valid, yaw_tolerance=yaw_tolerance)

    def find_goals(
        self,
        scene: Scene,
        target: np.ndarray,
        q_start,
        plan_checker: CollisionChecker,
        contact_checker: CollisionChecker,
        rng: random.Random,
        count: int | None = None,
        timeout: float | None = None,
        check_approach: bool = True,
        patience: int = 8,
        yaw_tolerance: float | None = None,
        offset: float | None = None,
        back: float = 0.0,
    ):
        """Pre-contact configurations (with their approaches) that pass the checks; ``back`` [m]: the
        pre-contact pose set back towards the base (:func:`precontact_pose`, needs ``check_approach``).

        Returns (list of (q_pre, approach list)), diagnostic dict.
        """
        c = self.config
        count = c.goal_count if count is None else count
        timeout = c.goal_ik_timeout if timeout is None else timeout
        offset = c.precontact_offset if offset is None else offset
        pre = precontact_pose(target, offset, back if check_approach else 0.0)
        diag = {"ik_solutions": 0, "in_collision": 0, "approach_blocked": 0, "collision_pair": None, "free_yaw": False}
        goals = []
        yaw_now = [0.0]  # the free yaw of the current search: the approach may use the same (approach_free_yaw)

        def accept(q):
            diag["ik_solutions"] += 1
            hit = plan_checker.first_collision(q)
            if hit is not None:
                diag["in_collision"] += 1
                diag["collision_pair"] = hit
                return False
            if check_approach:
                app = self.approach_from(q, target, contact_checker, offset, back, yaw_tolerance=yaw_now[0])
                if app is None:
                    diag["approach_blocked"] += 1
                    return False
                goals.append((np.asarray(q, float), app))
            else:
                goals.append((np.asarray(q, float), None))  # approach computed after the transit
            return True

        # the goal budget runs on the IK solver's clock (wall, CPU or a deterministic counter)
        clock = self.ik.clock
        t0 = clock()
        self.ik.solve_many(
            pre,
            count,
            seed=q_start,
            yaw_tolerance=0.0,
            timeout=timeout * 0.5,
            rng=rng,
            accept=accept,
            patience=patience,
        )
        yaw_tol = c.yaw_tolerance if yaw_tolerance is None else yaw_tolerance
        if not goals and yaw_tol > 0:
            diag["free_yaw"] = True
            yaw_now[0] = yaw_tol if c.approach_free_yaw else 0.0
            left = max(timeout - (clock() - t0), 0.02)
            self.ik.solve_many(
                pre, count, seed=q_start, yaw_tolerance=yaw_tol, timeout=left, rng=rng, accept=accept, patience=patience
            )
        return goals, diag

    def escape_padding(
        self, q0, plan_checker: CollisionChecker, path_checker: CollisionChecker, rng: random.Random
    ) -> list[np.ndarray] | None:
        """A short straight joint-space segment from ``q0`` (free, but inside the padding) out of the padding.

        MoveIt's start-state fixing, checked: configurations are sampled around ``q0`` at growing
        radii (``escape_radii``); the first radius with one that is valid with padding and whose
        straight line from ``q0`` passes ``path_checker`` (unpadded, at ``verify_resolution``) wins,
        the smallest such move of the samples drawn at that radius. Returns [q0, q_free] or None.
        """
        c = self.config
        q0 = np.asarray(q0, float)
        for radius in c.escape_radii:
            found = []
            for _ in range(c.escape_samples):
                d = np.array([rng.uniform(-radius, radius) for _ in range(self.model.dof)])
                q = np.clip(q0 + d, self.model.lower, self.model.upper)
                if plan_checker.is_valid(q):
                    found.append(q)
            for q in sorted(found, key=lambda v: float(np.max(np.abs(v - q0)))):
                if path_checker.motion_valid(q0, q, c.verify_resolution):
                    return [q0, q]
        return None

    def leave_start(
        self,
        q0,
        plan_checker: CollisionChecker,
        contact_checker: CollisionChecker,
        exact_checker: CollisionChecker,
        rng: random.Random,
    ):
        """The path's prefix from the start out of the padded collision region: (points, labels), or the
        reason (a string) the start is refused.

        Valid with padding: the start alone. A foot lying on a surface: a straight lift-off along the
        sole's normal (touching allowed, ``departure``). Free exactly (or only touching a surface) but
        inside the padding: :meth:`escape_padding` (``escape``, or ``departure`` when it starts touching).
        A start in real collision is refused.
        """
        c = self.config
        if plan_checker.is_valid(q0):
            return [q0], ["start"]
        hit = exact_checker.first_collision(q0)
        touching = hit is not None
        if touching and not contact_checker.is_valid(q0):
            return f"start configuration in collision: {hit[0]} with {hit[1]}"
        if c.departure:
            tip = self.model.fk(q0)
            lifted = self.straight_line(
                q0, tip, offset_along_normal(tip, c.precontact_offset), contact_checker.is_valid
            )
            if lifted is not None and plan_checker.is_valid(lifted[-1]):
                return lifted, ["start"] + ["departure"] * (len(lifted) - 1)
        if c.fix_start:
            seg = self.escape_padding(q0, plan_checker, contact_checker if touching else exact_checker, rng)
            if seg is not None:
                return seg, ["start", "departure" if touching else "escape"]
        pair = hit or plan_checker.first_collision(q0) or ("joint limits", "")
        what = "touching" if touching else f"within the {c.padding * 1e3:.1f} mm planning padding"
        return (
            f"start configuration in collision: {pair[0]} with {pair[1]} ({what}; no straight "
            f"lift-off{' or short free segment' if c.fix_start else ''} leaves the padding)"
        )

    # ---- the whole plan ---------------------------------------------------------------------------------
    def plan(
        self,
        scene: Scene,
        start,
        target: np.ndarray,
        seed: int | None = None,
        *,
        goal_count: int | None = None,
        attempts: int | None = None,
        attempt_time: float | None = None,
        try_direct: bool | None = None,
        check_approach: bool = True,
        goal_timeout: float | None = None,
        yaw_tolerance: float | None = None,
        max_planning_time: float | None = None,
    ) -> PlanResult:
        """Plan from joints ``start`` to the tip pose ``target`` (4x4) in ``scene``; never raises for a
        failed plan (the result carries the reason), raises PlanningError only for malformed input.

        ``yaw_tolerance`` [rad] overrides the configured free yaw about the target normal for this
        plan (e.g. bounded by the clearance perception measured around the foothold).
        ``max_planning_time`` [s] overrides the configured bound: no further goal search or RRTConnect
        attempt starts after it, and the last attempt is cut to what is left. Every budget runs on the
        IK solver's clock (wall time, or CPU time as in the planner node: a loaded machine then slows a
        plan down instead of failing it)."""
        c = self.config
        budget = c.max_planning_time if max_planning_time is None else float(max_planning_time)
        yaw_tol = c.yaw_tolerance if yaw_tolerance is None else float(yaw_tolerance)
        t0 = time.perf_counter()
        rng = random.Random(seed)
        attempts = c.attempts if attempts is None else attempts
        attempt_time = c.attempt_time if attempt_time is None else attempt_time
        try_direct = c.try_direct if try_direct is None else try_direct

        def fail(reason, msg, **kw):
            return PlanResult(False, reason, msg, time.perf_counter() - t0, **kw)

        if not (math.isfinite(yaw_tol) and 0.0 <= yaw_tol <= math.pi):
            return fail(REASON_BAD_INPUT, f"yaw_tolerance must be in [0, pi] rad, got {yaw_tolerance!r}")
        if not (math.isfinite(budget) and budget > 0.0):
            return fail(REASON_BAD_INPUT, f"max_planning_time must be > 0 s, got {max_planning_time!r}")
        clock = self.ik.clock  # the budgets' clock: wall, or CPU time for the node (ik_clock: cpu)
        deadline = clock() + budget

        def left() -> float:  # [s] of the planning budget
            return deadline - clock()

        try:
            q0 = self.model.check_joints(start)
        except JointLimitError as exc:
            return fail(REASON_BAD_INPUT, f"start joints: {exc}")
        target = np.asarray(target, float)
        if target.shape != (4, 4) or not np.all(np.isfinite(target)):
            return fail(REASON_BAD_INPUT, "target pose is not a finite 4x4 transform")
        plan_checker, contact_checker, exact_checker = self.checkers(scene)

        # The start: valid as is, lying on a surface (lift straight off it first) or inside the padding.
        fixed = self.leave_start(q0, plan_checker, contact_checker, exact_checker, rng)
        if isinstance(fixed, str):
            return fail(REASON_COLLISION, fixed)
        prefix, labels = fixed
        q_from = prefix[-1]

        # Quick reachability test: the target must lie within the arm's reach at all.
        reach = _max_reach(self.model)
        base = self.model.link_frames(np.zeros(self.model.dof))[1][:3, 3]
        if np.linalg.norm(target[:3, 3] - base) > reach + 1e-3:
            return fail(
                REASON_UNREACHABLE,
                f"target {np.round(target[:3, 3], 3).tolist()} is "
                f"{np.linalg.norm(target[:3, 3] - base):.3f} m from J1, beyond the reach {reach:.3f} m",
            )
        goals, diag = self.find_goals(
            scene,
            target,
            q_from,
            plan_checker,
            contact_checker,
            rng,
            count=goal_count,
            timeout=goal_timeout,
            check_approach=check_approach,
            yaw_tolerance=yaw_tol,
        )
        if not goals and c.precontact_back > 0.0 and check_approach and left() > 0.0:
            # Every approach along the normal blocked or out of reach: come down from above-behind
            # (near the far end of the reach the pre-contact pose along the normal fails first).
            more, d3 = self.find_goals(
                scene,
                target,
                q_from,
                plan_checker,
                contact_checker,
                rng,
                count=goal_count,
                timeout=(goal_timeout or c.goal_ik_timeout) * 3,
                check_approach=True,
                patience=40,
                yaw_tolerance=yaw_tol,
                back=c.precontact_back,
            )
            goals = more
            for key in ("ik_solutions", "in_collision", "approach_blocked"):
                diag[key] += d3[key]
            diag["collision_pair"] = d3["collision_pair"] or diag["collision_pair"]
        for k in range(c.goal_retries):
            if goals or goal_count == 1 or left() <= 0.0:
                break
            # No goal yet (IK budget spent on a loaded machine, or every branch blocked): look harder for
            # other branches before giving up.
            more, d2 = self.find_goals(
                scene,
                target,
                q_from,
                plan_checker,
                contact_checker,
                rng,
                count=goal_count,
                timeout=(goal_timeout or c.goal_ik_timeout) * 3 * (k + 1),
                check_approach=check_approach,
                patience=40,
                yaw_tolerance=yaw_tol,
            )
            goals = more
            for key in ("ik_solutions", "in_collision", "approach_blocked"):
                diag[key] += d2[key]
            diag["collision_pair"] = d2["collision_pair"] or diag["collision_pair"]
        if not goals:
            if diag["ik_solutions"] == 0:
                return fail(
                    REASON_NO_IK,
                    "no IK solution for the pre-contact pose within the joint limits "
                    f"(exact yaw and +-{math.degrees(yaw_tol):.1f} deg free yaw)",
                )
            if diag["in_collision"] == diag["ik_solutions"]:
                pair = diag["collision_pair"]
                return fail(
                    REASON_COLLISION,
                    f"all {diag['ik_solutions']} IK solutions of the pre-contact pose "
                    f"are in collision (e.g. {pair[0]} with {pair[1]})",
                )
            return fail(
                REASON_APPROACH,
                f"{diag['ik_solutions']} IK solutions, none with a collision-free "
                f"straight approach ({diag['approach_blocked']} blocked)",
            )

        # Transit: direct line or RRTConnect to the set of goals.
        transit = None
        used_goal = None
        n_attempts = 0
        direct = False
        if try_direct:
            # Solution selection: closest to the current joints, rewarded for clearance (select_solution's cost).
            def cost(g):
                return float(np.linalg.norm(g[0] - q_from)) - c.clearance_weight * min(
                    exact_checker.clearance(g[0]), 0.1
                )

            for q_goal, app in sorted(goals, key=cost):
                if plan_checker.motion_valid(q_from, q_goal, c.check_resolution):
                    transit, used_goal, direct = [q_from, q_goal], (q_goal, app), True
                    break
        searched = 0.0
        out_of_time = False
        if transit is None:
            for k_att in range(max(1, attempts)):
                if k_att > 0 and left() <= 0.05:
                    out_of_time = True  # max_planning_time: no attempt shorter than 50 ms
                    break
                n_attempts += 1
                if k_att > 0 and check_approach:
                    # A retry: more goals (new IK branches) and more time; a narrow passage to one goal family
                    # (e.g. a wall) is often wide open to another.
                    # Every other retry lifts the pre-contact pose twice as far: more room next to a wall.
                    off = c.precontact_offset * (2.0 if k_att % 2 == 0 else 1.0)
                    more, _ = self.find_goals(
                        scene,
                        target,
                        q_from,
                        plan_checker,
                        contact_checker,
                        rng,
                        count=c.goal_count,
                        timeout=0.5 * c.goal_ik_timeout,
                        offset=off,
                        yaw_tolerance=yaw_tol,
                    )
                    for g in more:
                        if all(np.linalg.norm(g[0] - h[0]) > 0.1 for h in goals):
                            goals.append(g)
                t_att = attempt_time * (1 + k_att * c.attempt_growth)
                if k_att > 0:
                    t_att = min(t_att, max(left(), 0.05))
                searched += t_att
                path = self._rrt_connect(q_from, [g[0] for g in goals], plan_checker, t_att)
                if path is None:
                    continue
                end = path[-1]
                k = int(np.argmin([np.linalg.norm(end - g[0]) for g in goals]))
                transit, used_goal = path, goals[k]
                break
        if transit is None:
            tried = ("the direct line to each goal, then " if try_direct else "") + (
                f"{n_attempts} RRTConnect attempt(s) of {attempt_time:.2f} s growing by "
                f"{100 * c.attempt_growth:.0f} % ({searched:.2f} s of search)"
            )
            why = f"; stopped at max_planning_time {budget:.1f} s" if out_of_time else ""
            return fail(
                REASON_NO_PATH,
                f"no collision-free path to {len(goals)} pre-contact goal(s): tried {tried}{why}",
                goals=[g[0] for g in goals],
                attempts=n_attempts,
            )

        # Assemble: departure + transit + approach, densify, verify unpadded, time.
        approach = used_goal[1]
        if approach is None:
            approach = self.approach_from(used_goal[0], target, contact_checker)
            if approach is None:
                return fail(
                    REASON_APPROACH,
                    "the straight approach from the reached pre-contact pose is blocked",
                    goals=[g[0] for g in goals],
                    attempts=n_attempts,
                )
        waypoints = list(prefix) + list(transit[1:]) + list(approach[1:])
        wl = labels + ["transit"] * (len(transit) - 1) + ["approach"] * (len(approach) - 1)
        dense, idx = densify(waypoints, c.output_step)
        dense_labels = []
        for i in range(len(waypoints)):
            lo = idx[i - 1] + 1 if i > 0 else 0
            dense_labels += [wl[i]] * (idx[i] - lo + 1)
        bad = self.verify(dense, dense_labels, plan_checker=exact_checker, contact_checker=contact_checker)
        if bad is not None:
            return fail(
                REASON_NO_PATH,
                f"trajectory failed the final unpadded check at point {bad}",
                goals=[g[0] for g in goals],
                attempts=n_attempts,
            )
        vmax = self.model.velocity * c.velocity_scale
        traj = time_parameterize(
            dense, vmax, c.max_acceleration, joint_names=self.model.joint_names, labels=dense_labels
        )
        return PlanResult(
            True,
            "ok",
            f"planned: {'direct line' if direct else f'RRTConnect ({n_attempts} attempt(s))'}"
            f", {len(goals)} goal(s), {len(traj.times)} points, {traj.duration:.1f} s",
            time.perf_counter() - t0,
            traj,
            [g[0] for g in goals],
            n_attempts,
            direct,
            transit,
        )

    def plan_to_joints(self, scene: Scene, start, goal, seed: int | None = None) -> PlanResult:
        """Plan from ``start`` to the joint configuration ``goal`` (e.g. P_conv): lift off a surface the
        foot lies on, then a direct line or RRTConnect; no approach. Never raises for a failed plan."""
        c = self.config
        t0 = time.perf_counter()

        def fail(reason, msg):
            return PlanResult(False, reason, msg, time.perf_counter() - t0)

        try:
            q0 = self.model.check_joints(start)
            qg = self.model.check_joints(goal)
        except JointLimitError as exc:
            return fail(REASON_BAD_INPUT, str(exc))
        plan_checker, contact_checker, exact_checker = self.checkers(scene)
        if not plan_checker.is_valid(qg):
            hit = plan_checker.first_collision(qg) or ("joint limits", "")
            return fail(REASON_COLLISION, f"goal configuration in collision: {hit[0]} with {hit[1]}")
        left = self.leave_start(q0, plan_checker, contact_checker, exact_checker, random.Random(seed))
        if isinstance(left, str):
            return fail(REASON_COLLISION, left)
        prefix, labels = left
        q_from = prefix[-1]
        transit, n = None, 0
        if plan_checker.motion_valid(q_from, qg, c.check_resolution):
            transit = [q_from, qg]
        else:
            while n < c.attempts and transit is None:
                n += 1
                transit = self._rrt_connect(q_from, [qg], plan_checker, c.attempt_time)
        if transit is None:
            return fail(REASON_NO_PATH, f"no collision-free path to the goal configuration in {n} attempt(s)")
        waypoints = list(prefix) + list(transit[1:])
        wl = labels + ["transit"] * (len(transit) - 1)
        dense, idx = densify(waypoints, c.output_step)
        dense_labels = []
        for i in range(len(waypoints)):
            lo = idx[i - 1] + 1 if i > 0 else 0
            dense_labels += [wl[i]] * (idx[i] - lo + 1)
        bad = self.verify(dense, dense_labels, plan_checker=exact_checker, contact_checker=contact_checker)
        if bad is not None:
            return fail(REASON_NO_PATH, f"trajectory failed the final unpadded check at point {bad}")
        traj = time_parameterize(
            dense,
            self.model.velocity * c.velocity_scale,
            c.max_acceleration,
            joint_names=self.model.joint_names,
            labels=dense_labels,
        )
        return PlanResult(
            True,
            "ok",
            f"joint goal: {len(traj.times)} points, {traj.duration:.1f} s",
            time.perf_counter() - t0,
            traj,
            [qg],
            n,
            n == 0,
            transit,
        )

    def verify(self, points, labels, plan_checker: CollisionChecker, contact_checker: CollisionChecker):
        """Index of the first segment that is not collision-free (unpadded, fine resolution), or None.

        Contact of the moving foot with a surface is allowed only on departure/approach segments.
        """
        res = self.config.verify_resolution
        for i in range(len(points) - 1):
            # Touching is allowed only while lifting off (departure) or going down to contact (approach).
            touching = labels[i + 1] in ("departure", "approach")
            checker = contact_checker if touching else plan_checker
            if not checker.motion_valid(points[i], points[i + 1], res):
                return i
        return None

    def _rrt_connect(self, q_from, goal_qs, checker: CollisionChecker, time_limit: float):
        """One RRTConnect call from ``q_from`` to any of ``goal_qs``; the simplified path or None."""
        c = self.config
        dof = self.model.dof
        space = ob.RealVectorStateSpace(dof)
        bounds = ob.RealVectorBounds(dof)
        for i in range(dof):
            bounds.setLow(i, float(self.model.lower[i]))
            bounds.setHigh(i, float(self.model.upper[i]))
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)

        def valid(state):
            return checker.is_valid([state[i] for i in range(dof)])

        ss.setStateValidityChecker(valid)
        si = ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(c.check_resolution / space.getMaximumExtent())
        start = space.allocState()
        for i in range(dof):
            start[i] = float(q_from[i])
        ss.setStartState(start)
        goal = ob.GoalStates(si)
        for q in goal_qs:
            g = space.allocState()
            for i in range(dof):
                g[i] = float(q[i])
            goal.addState(g)
        ss.setGoal(goal)
        planner = og.RRTConnect(si)
        if c.range > 0:
            planner.setRange(c.range)
        ss.setPlanner(planner)
        clock = self.ik.clock
        if clock is time.perf_counter:
            status = ss.solve(time_limit)
        else:  # a work budget (CPU time): a loaded machine slows the search down instead of cutting it short
            c0 = clock()
            ptc = ob.PlannerTerminationCondition(lambda: clock() - c0 > time_limit)
            status = ss.solve(ptc)
            del ptc
        if not ss.haveExactSolutionPath() or not bool(status):
            return None
        if c.simplify_time > 0:
            ss.simplifySolution(c.simplify_time)
        path = ss.getSolutionPath()
        out = [np.array([path.getState(k)[i] for i in range(dof)]) for k in range(path.getStateCount())]
        out[0] = np.asarray(q_from, float)
        return out


def _max_reach(model: ArmModel) -> float:
    """Upper bound of the distance J1 -> tip: the sum of the link offsets after J1."""
    return float(sum(np.linalg.norm(j.origin[:3, 3]) for j in model.joints[1:]))


__all__ = [
    "JumpPlanner",
    "PlannerConfig",
    "PlanResult",
    "PlanningError",
    "make_transform",
    "offset_along_normal",
    "precontact_pose",
]
