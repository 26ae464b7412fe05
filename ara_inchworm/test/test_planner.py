"""The jump planner on real scenes: direct jumps, searched ones, lift-off starts, and clear failures."""

import json
import math
import random
import time
from pathlib import Path

import numpy as np
import pytest

from ara_inchworm.configurations import MOBILE, P_CONV
from ara_inchworm.ik import IKSolver
from ara_inchworm.planner import (
    REASON_APPROACH,
    REASON_BAD_INPUT,
    REASON_COLLISION,
    REASON_NO_IK,
    REASON_UNREACHABLE,
    JumpPlanner,
)
from ara_inchworm.robot_model import default_model, make_transform
from ara_inchworm.scene import Box, Scene, default_standing_surface, foot_on_surface_pose
from ara_inchworm.validation import validate_jump

M = default_model()
DATA = Path(__file__).parent / "data"


def step_down_scene(h=0.07):
    stand = Box(make_transform(np.eye(3), [0.1, 0, -0.15]), np.array([0.44, 0.8, 0.3]), "standing_surface")
    low = Box(make_transform(np.eye(3), [-0.5, 0, -h - 0.15]), np.array([0.6, 0.8, 0.3]), "target_surface")
    return Scene(stand, low)


def cpu_ik() -> IKSolver:
    # IK budgets on the process's CPU clock, as the planner node's default (ik_clock: cpu): a test
    # process descheduled by the machine's load keeps its budget (wall budgets made reruns)
    return IKSolver(M, clock=time.process_time)


@pytest.fixture(scope="module")
def planner():
    return JumpPlanner(M, ik=cpu_ik())


def test_step_down_like_the_papers_7cm(planner):
    sc = step_down_scene()
    target = foot_on_surface_pose([-0.35, 0, -0.07], [0, 0, 1])
    res = planner.plan(sc, P_CONV, target, seed=1)
    assert res.success, res.message
    assert validate_jump(M, sc, res.trajectory, target, P_CONV) == []
    assert res.trajectory.labels[-1] == "approach"
    # The approach ends on the surface, coming straight down its normal.
    tips = [M.fk(q)[:3, 3] for q, lab in zip(res.trajectory.positions, res.trajectory.labels) if lab == "approach"]
    assert np.ptp(np.array(tips)[:, :2], axis=0).max() < 2e-3
    # (planning time is measured by ara-worm-bench, not asserted here)


def test_start_lying_on_the_floor_lifts_off_first(planner):
    sc = Scene(default_standing_surface((2, 2)), Box.surface([-0.4, 0, 0], [0, 0, 1], name="target_surface"))
    target = foot_on_surface_pose([-0.4, 0, 0], [0, 0, 1])
    res = planner.plan(sc, MOBILE, target, seed=2)
    assert res.success, res.message
    assert "departure" in res.trajectory.labels
    assert validate_jump(M, sc, res.trajectory, target, MOBILE) == []
    first_tips = [
        M.fk(q)[:3, 3] for q, lab in zip(res.trajectory.positions, res.trajectory.labels) if lab == "departure"
    ]
    assert first_tips[-1][2] > 0.03  # lifted along the normal before moving on


@pytest.mark.parametrize("name", ["hard_step_down.json", "hard_step_up.json"])
def test_hard_scene_needs_and_gets_a_search(planner, name):
    sc = Scene.from_dict(json.loads((DATA / name).read_text()))
    res = planner.plan(sc, sc.start_joints, sc.target_foot_pose, seed=3)
    assert res.success, res.message
    assert not res.direct  # the straight joint-space line collides in these scenes
    assert validate_jump(M, sc, res.trajectory, sc.target_foot_pose, sc.start_joints) == []


def test_unreachable_target(planner):
    sc = step_down_scene()
    res = planner.plan(sc, P_CONV, foot_on_surface_pose([-1.5, 0, -0.07], [0, 0, 1]))
    assert not res.success and res.reason == REASON_UNREACHABLE and "reach" in res.message


def test_target_without_ik_solution(planner):
    # Within reach, but facing away: the sole would have to point up from under the floor.
    sc = step_down_scene()
    bad = foot_on_surface_pose([-0.1, 0.0, 0.1], [0, 0, -1])
    res = planner.plan(sc, P_CONV, bad)
    assert not res.success and res.reason in (REASON_NO_IK, REASON_COLLISION, REASON_APPROACH), res.message


def test_target_covered_by_an_obstacle(planner):
    sc = step_down_scene()
    sc.obstacles.append(Box(make_transform(np.eye(3), [-0.35, 0, 0.0]), np.array([0.3, 0.4, 0.1]), "crate"))
    res = planner.plan(sc, P_CONV, foot_on_surface_pose([-0.35, 0, -0.07], [0, 0, 1]))
    assert not res.success and res.reason in (REASON_COLLISION, REASON_APPROACH)
    assert res.message


def test_start_in_collision_and_bad_start(planner):
    sc = step_down_scene()
    p = M.link_frames(np.array(P_CONV))[4][:3, 3]
    sc.obstacles.append(Box(make_transform(np.eye(3), p), np.array([0.06, 0.06, 0.06]), "pillar"))
    res = planner.plan(sc, P_CONV, foot_on_surface_pose([-0.35, 0, -0.07], [0, 0, 1]))
    assert not res.success and res.reason == REASON_COLLISION and "pillar" in res.message
    res = planner.plan(sc, [0, 0, math.nan, 0, 0, 0], foot_on_surface_pose([-0.35, 0, -0.07], [0, 0, 1]))
    assert res.reason == REASON_BAD_INPUT
    res = planner.plan(sc, P_CONV, np.full((4, 4), np.nan))
    assert res.reason == REASON_BAD_INPUT


def test_result_json_shape(planner):
    sc = step_down_scene()
    target = foot_on_surface_pose([-0.3, 0, -0.07], [0, 0, 1])
    d = planner.plan(sc, P_CONV, target, seed=4).to_dict()
    assert set(d) >= {"success", "reason", "planning_time_s", "trajectory"}
    pts = d["trajectory"]["points"]
    assert d["trajectory"]["joint_names"] == M.joint_names
    assert pts[0]["positions"] == pytest.approx(list(P_CONV))
    times = [p["time_from_start"] for p in pts]
    assert all(b > a for a, b in zip(times, times[1:]))


def test_a_goal_bounds_the_free_yaw():
    """A foothold 3 cm off the centre line needs ~0.2 rad of yaw on this chain: a plan bounded below
    that is refused (no IK), one bounded above it turns the foot no further than the bound."""
    from ara_inchworm.planner import PlannerConfig

    sc = step_down_scene()
    target = foot_on_surface_pose([-0.35, 0.03, -0.07], [0, 0, 1])
    pl = JumpPlanner(M, PlannerConfig(yaw_tolerance=0.5), ik=cpu_ik())
    assert pl.plan(sc, P_CONV, target, seed=1, yaw_tolerance=0.1).reason == REASON_NO_IK
    res = pl.plan(sc, P_CONV, target, seed=1, yaw_tolerance=0.25)
    assert res.success, res.message
    tip = M.fk(res.trajectory.positions[-1])
    turn = math.atan2(float(np.cross(target[:3, 0], tip[:3, 0])[2]), float(target[:3, 0] @ tip[:3, 0]))
    # the 180 deg twin is the same foothold (the rectangle is symmetric)
    turn = (turn + math.pi / 2) % math.pi - math.pi / 2
    assert 0.05 < abs(turn) <= 0.25 + 1e-3
    bad = pl.plan(sc, P_CONV, target, yaw_tolerance=-0.1)
    assert bad.reason == REASON_BAD_INPUT and "yaw_tolerance" in bad.message


# ---- starts inside the planning padding ---------------------------------------------------------------
def _padding_start(sc, kind, seed):
    import random

    from ara_inchworm.scenarios import near_contact_start

    q = near_contact_start(M, sc, random.Random(seed), kind)
    assert q is not None
    return q


@pytest.mark.parametrize("kind,seed", [("folded", 5), ("folded", 6), ("against", 7)])
def test_start_inside_the_padding_is_planned_out_of_it(planner, kind, seed):
    """Exactly free, inside the 5 mm padding: refused without start fixing; planned with it, the first
    segment leaving the padding exactly checked (validate_jump re-checks it densely, unpadded)."""
    from ara_inchworm.collision import CollisionChecker
    from ara_inchworm.planner import PlannerConfig

    sc = step_down_scene()
    target = foot_on_surface_pose([-0.35, 0, -0.07], [0, 0, 1])
    q0 = _padding_start(sc, kind, seed)
    exact, padded = CollisionChecker(M, sc), CollisionChecker(M, sc, padding=0.005)
    d, pair = exact.nearest(q0)
    assert exact.is_valid(q0) and not padded.is_valid(q0) and 0.0 < d < 0.008
    if kind == "folded":
        assert set(pair) == {"base_link", "end_effector"}
    # without the fix the start is refused, and the message says why
    before = JumpPlanner(M, PlannerConfig(fix_start=False, departure=False), ik=cpu_ik()).plan(sc, q0, target, seed=1)
    assert not before.success and before.reason == REASON_COLLISION and "padding" in before.message
    res = planner.plan(sc, q0, target, seed=1)
    assert res.success, res.message
    assert validate_jump(M, sc, res.trajectory, target, q0) == []
    labels = res.trajectory.labels
    assert labels[0] == "start" and labels[1] in ("escape", "departure")
    # the first point after the start-state fix is outside the padding
    k = max(i for i, lab in enumerate(labels) if lab == labels[1])
    assert padded.is_valid(res.trajectory.positions[k])


def test_foot_resting_against_an_obstacle_is_planned(planner):
    """A crate 2 mm from the moving foot at P_conv (placed by bisection on the exact distance)."""
    from ara_inchworm.collision import CollisionChecker

    sc = step_down_scene()
    tip = M.fk(np.array(P_CONV))
    side = tip[:3, 1]  # beside the foot, along the sole's y
    size = np.array([0.1, 0.1, 0.1])
    lo, hi = 0.0, 0.4
    for _ in range(40):
        m = 0.5 * (lo + hi)
        sc.obstacles = [Box(make_transform(np.eye(3), tip[:3, 3] + side * m), size, "crate")]
        d = CollisionChecker(M, sc).nearest(P_CONV)[0]
        lo, hi = (m, hi) if d < 0.002 else (lo, m)
    sc.obstacles = [Box(make_transform(np.eye(3), tip[:3, 3] + side * hi), size, "crate")]
    d, pair = CollisionChecker(M, sc).nearest(P_CONV)
    assert 0.0015 < d <= 0.0025 and pair[1] == "crate"
    assert not CollisionChecker(M, sc, padding=0.005).is_valid(P_CONV)
    target = foot_on_surface_pose([-0.35, 0, -0.07], [0, 0, 1])
    res = planner.plan(sc, P_CONV, target, seed=2)
    assert res.success, res.message
    assert validate_jump(M, sc, res.trajectory, target, P_CONV) == []
    # a joint goal (the sequence's first move is one, to P_conv) is planned from there too
    free = next(q for q, lab in zip(res.trajectory.positions, res.trajectory.labels) if lab == "transit")
    to_joints = planner.plan_to_joints(sc, P_CONV, free)
    assert to_joints.success, to_joints.message
    assert to_joints.trajectory.labels[1] in ("escape", "departure")


def test_start_in_real_collision_is_still_refused(planner):
    import random

    from ara_inchworm.collision import CollisionChecker

    sc = step_down_scene()
    exact = CollisionChecker(M, sc)
    rng = random.Random(3)
    while True:  # the folded foot digging into the standing foot
        q = np.array([rng.uniform(a, b) for a, b in zip(M.lower, M.upper)])
        if exact.first_collision(q) == ("base_link", "end_effector"):
            break
    res = planner.plan(sc, q, foot_on_surface_pose([-0.35, 0, -0.07], [0, 0, 1]), seed=1)
    assert not res.success and res.reason == REASON_COLLISION and "base_link with end_effector" in res.message
    assert not planner.plan_to_joints(sc, q, P_CONV).success


def test_planning_time_is_bounded_and_the_failure_says_what_was_tried():
    """10 us RRTConnect attempts cannot solve a hard scene (the straight line collides):
    max_planning_time stops the retries long before the 1000 attempts asked for, and the message
    lists what ran."""
    from ara_inchworm.planner import REASON_NO_PATH, PlannerConfig

    sc = Scene.from_dict(json.loads((DATA / "hard_step_up.json").read_text()))
    pl = JumpPlanner(M, PlannerConfig(attempt_growth=0.0), ik=cpu_ik())
    res = pl.plan(
        sc, sc.start_joints, sc.target_foot_pose, seed=3, attempts=1000, attempt_time=1e-5, max_planning_time=0.5
    )
    assert not res.success and res.reason == REASON_NO_PATH
    assert 1 <= res.attempts < 1000
    assert "max_planning_time 0.5 s" in res.message and "RRTConnect attempt" in res.message
    assert pl.plan(sc, sc.start_joints, sc.target_foot_pose, max_planning_time=0.0).reason == REASON_BAD_INPUT


# Two wall scenes of ara-worm-bench (seed 0) that the planner missed with the approach tracked at one fixed
# orientation in 5 mm steps (approach_blocked after ~3 s of goal searches, every IK solution "blocked"): the
# exact yaw has no pre-contact solution there, and at a freed yaw the straight approach broke on IK steps
# that did not converge from their seed, near the rank-5 configurations, or needed the yaw to move.
WALL_SCENES = ["wall_free_yaw_a.json", "wall_free_yaw_b.json"]


@pytest.mark.parametrize("name", WALL_SCENES)
def test_free_yaw_approach_to_a_wall_keeps_the_sole_parallel_and_the_yaw_within_tolerance(name):
    from ara_inchworm.planner import PlannerConfig, precontact_pose
    from ara_inchworm.scenarios import CountingClock

    sc = Scene.from_dict(json.loads((DATA / name).read_text()))
    target = sc.target_foot_pose
    ik = IKSolver(M, clock=CountingClock())  # deterministic: the same IK solutions on any machine
    new = JumpPlanner(M, ik=ik)
    old = JumpPlanner(M, PlannerConfig(approach_refine=0, approach_free_yaw=False), ik=ik)
    _, contact_c, _ = new.checkers(sc)
    tol = new.config.yaw_tolerance
    pre = ik.solve_many(
        precontact_pose(target, 0.04),
        10,
        seed=sc.start_joints,
        yaw_tolerance=tol,
        timeout=0.5,
        rng=random.Random(0),
        patience=40,
    )
    assert pre
    fixed = [old.approach_from(r.q, target, contact_c) for r in pre]
    free = [new.approach_from(r.q, target, contact_c, yaw_tolerance=tol) for r in pre]
    assert sum(a is not None for a in free) > sum(a is not None for a in fixed)
    for app in (a for a in free if a is not None):
        tips = [M.fk(q) for q in app]
        for t in tips:
            assert float(t[:3, 2] @ target[:3, 2]) > math.cos(2e-3)  # the sole stays parallel to the wall
            yaw = math.atan2(float(t[:3, 0] @ target[:3, 1]), float(t[:3, 0] @ target[:3, 0]))
            assert min(abs(yaw), math.pi - abs(yaw)) <= tol + 2e-3
        # a straight line along the wall's normal, ending at the target
        off = np.array([t[:3, 3] - target[:3, 3] for t in tips])
        lateral = off - np.outer(off @ target[:3, 2], target[:3, 2])
        assert np.max(np.linalg.norm(lateral, axis=1)) < 2e-3
        assert np.linalg.norm(off[-1]) < 2e-3
        assert all(contact_c.is_valid(q) for q in app)
        assert max(float(np.max(np.abs(b - a))) for a, b in zip(app, app[1:])) <= new.config.max_approach_joint_step


@pytest.mark.parametrize("name", WALL_SCENES)
def test_wall_scene_with_only_free_yaw_goals_is_planned(planner, name):
    sc = Scene.from_dict(json.loads((DATA / name).read_text()))
    res = planner.plan(sc, sc.start_joints, sc.target_foot_pose, seed=4)
    assert res.success, res.message
    assert validate_jump(M, sc, res.trajectory, sc.target_foot_pose, sc.start_joints) == []
