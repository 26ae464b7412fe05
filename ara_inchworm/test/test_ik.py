"""IK: solve rate on random reachable poses, free-yaw mode, the symmetric foothold, selection."""

import math
import random

import numpy as np
import pytest

from ara_inchworm.ik import IKError, IKSolver, NewtonIK, pose_error, select_solution
from ara_inchworm.robot_model import default_model
from ara_inchworm.scene import foot_on_surface_pose

M = default_model()


def test_restarting_solver_solves_random_reachable_poses_better_than_newton():
    # A generous budget: this asserts the solve rate; time is the benchmark's business (the machine is shared).
    ik = IKSolver(M, timeout=0.5)
    newton = NewtonIK(M)
    rng = np.random.default_rng(11)
    r = random.Random(11)
    qs = M.random_joints(rng, 300)
    ok = newton_ok = 0
    for q in qs:
        target = M.fk(q)
        try:
            res = ik.solve(target, rng=r)
        except IKError:
            continue
        ok += 1
        perr, rerr = pose_error(M, res.q, target)
        assert perr < 1.5e-4 and rerr < 1.5e-3
        assert M.within_limits(res.q)
        try:
            newton.solve(target)
            newton_ok += 1
        except IKError:
            pass
    assert ok >= 299  # >= 99.6 %
    assert newton_ok < ok - 30  # the single-seed baseline fails far more often on this chain


def test_free_yaw_finds_a_foothold_whose_exact_yaw_is_out_of_reach():
    ik = IKSolver(M)
    target = foot_on_surface_pose([-0.3, 0.1, 0.0], [0, 0, 1], yaw=0.0)
    with pytest.raises(IKError, match="no IK solution"):
        ik.solve(target, timeout=0.05, rng=random.Random(1))
    res = ik.solve(target, yaw_tolerance=1.2, timeout=0.3, rng=random.Random(1))
    t = M.fk(res.q)
    np.testing.assert_allclose(t[:3, 3], target[:3, 3], atol=2e-4)
    assert t[:3, 2] @ target[:3, 2] > math.cos(2e-3)  # the sole is still flat on the surface
    assert 0.0 < res.yaw_deviation <= 1.2 + 1e-3


def test_target_turned_half_a_turn_about_its_normal_is_the_same_foothold():
    ik = IKSolver(M)
    q = np.array([-0.8, 0.3, -0.7, -0.2, -0.4, -0.4])
    target = M.fk(q)
    turned = target.copy()
    turned[:3, :3] = target[:3, :3] @ np.diag([-1.0, -1.0, 1.0])
    res = ik.solve(turned, seed=q, rng=random.Random(0))
    assert res.flipped
    np.testing.assert_allclose(res.q, q, atol=1e-3)
    exact = ik.solve(turned, seed=q, accept_flip=False, rng=random.Random(0))
    assert not exact.flipped
    np.testing.assert_allclose(M.fk(exact.q)[:3, :3], turned[:3, :3], atol=2e-3)


def test_solve_many_returns_distinct_solutions_and_selection_prefers_the_nearest():
    ik = IKSolver(M)
    target = M.fk(np.array([-0.6, 0.5, -0.5, 0.1, 0.6, -0.3]))
    sols = ik.solve_many(target, 4, timeout=0.5, rng=random.Random(2))
    assert len(sols) >= 2
    for i in range(len(sols)):
        for j in range(i + 1, len(sols)):
            assert np.linalg.norm(sols[i].q - sols[j].q) >= 0.1
    current = sols[-1].q + 0.01
    assert select_solution(sols, current) is sols[-1]
    # A clearance reward can outweigh the distance.
    far = sols[0]
    best = select_solution(sols, current, clearance=lambda q: 0.1 if q is far.q else 0.0, clearance_weight=100)
    assert best is far
    with pytest.raises(IKError):
        select_solution([], current)


def test_bad_targets_raise_value_error():
    ik = IKSolver(M)
    bad = np.eye(4)
    bad[0, 3] = float("nan")
    with pytest.raises(ValueError):
        ik.solve(bad)
    with pytest.raises(ValueError):
        ik.solve(np.eye(3))
    with pytest.raises(ValueError):
        IKSolver(M, timeout=0)


def test_unreachable_target_fails_within_budget():
    ik = IKSolver(M)
    far = foot_on_surface_pose([-2.0, 0.0, 0.0], [0, 0, 1])
    with pytest.raises(IKError, match="best position error"):
        ik.solve(far, timeout=0.02)
