"""Collision checking: environment, self-collision, allowed contact, and the sphere pre-check's exactness."""

import fcl
import numpy as np
import pytest

from ara_inchworm.collision import CollisionChecker
from ara_inchworm.configurations import MOBILE, P_CONV
from ara_inchworm.robot_model import default_model, make_transform
from ara_inchworm.scene import Box, Scene, default_standing_surface, foot_on_surface_pose

M = default_model()


def floor_scene(obstacles=()):
    return Scene(
        default_standing_surface((2.0, 2.0)),
        Box.surface([-0.4, 0, 0], [0, 0, 1], name="target_surface"),
        list(obstacles),
    )


def test_named_configurations_match_the_model():
    tip = M.fk(np.array(MOBILE))
    np.testing.assert_allclose(tip[:3, 3], [-0.22, 0, 0], atol=1e-3)
    assert tip[:3, 2] @ np.array([0, 0, -1.0]) > 0.9999  # sole flat on the floor
    tip = M.fk(np.array(P_CONV))
    np.testing.assert_allclose(tip[:3, 3], [-0.25, 0, 0.15], atol=1e-3)
    c = CollisionChecker(M, floor_scene(), padding=0.005)
    assert c.is_valid(P_CONV)


def test_a_foot_on_the_floor_touches_and_one_in_the_floor_collides():
    strict = CollisionChecker(M, floor_scene())
    touch = CollisionChecker(M, floor_scene(), allow_contact=("standing_surface",))
    assert strict.clearance(MOBILE) < 1e-3  # lying on the floor
    assert CollisionChecker(M, floor_scene(), padding=0.005).first_collision(MOBILE) == (
        "end_effector",
        "standing_surface",
    )
    assert touch.is_valid(MOBILE)
    # 1 cm into the floor is not a touch.
    from ara_inchworm.ik import IKSolver

    q_in = IKSolver(M).solve(foot_on_surface_pose([-0.25, 0, -0.01], [0, 0, 1]), seed=MOBILE).q
    assert not touch.is_valid(q_in)


def test_obstacle_on_a_link_is_reported_with_its_name():
    frames = M.link_frames(np.array(P_CONV))
    p = frames[4][:3, 3]  # link_03's origin
    obstacle = Box(make_transform(np.eye(3), p), np.array([0.05, 0.05, 0.05]), "pillar")
    c = CollisionChecker(M, floor_scene([obstacle]))
    hit = c.first_collision(P_CONV)
    assert hit is not None and hit[1] == "pillar"
    assert hit[0] in ("link_02", "link_03")


def _brute_force_valid(checker: CollisionChecker, q) -> bool:
    """Every relevant pair through fcl, no pre-check (the reference for the pre-check)."""
    centers = checker._place([float(v) for v in q])
    for i in range(len(checker._shapes)):
        checker._ensure(i, centers)
    req = fcl.CollisionRequest()
    for s in checker._shapes:
        if s.link_index == 0:
            continue
        for _n, obj, _pc, _c, low in checker._env:
            o = low[0] if (low is not None and s.link_index == checker._tip) else obj
            if fcl.collide(s.obj, o, req, fcl.CollisionResult()):
                return False
    for a, b in checker._self_pairs:
        if fcl.collide(checker._shapes[a].obj, checker._shapes[b].obj, req, fcl.CollisionResult()):
            return False
    return True


def test_sphere_precheck_never_changes_the_answer():
    obstacle = Box(make_transform(np.eye(3), [-0.3, 0.0, 0.35]), np.array([0.05, 0.6, 0.05]), "bar")
    c = CollisionChecker(M, floor_scene([obstacle]), allow_contact=("target_surface",))
    rng = np.random.default_rng(8)
    qs = M.random_joints(rng, 400)
    got = [c.first_collision(q) is None for q in qs]
    want = [_brute_force_valid(c, q) for q in qs]
    assert got == want
    assert 0 < sum(got) < len(got)  # both outcomes occur


def test_self_collision_is_detected():
    c = CollisionChecker(
        M,
        Scene(
            default_standing_surface((0.01, 0.01), thickness=0.001),
            Box.surface([5, 5, 5], [0, 0, 1], (0.01, 0.01), name="target_surface"),
        ),
    )
    rng = np.random.default_rng(9)
    hits = [c.first_collision(q) for q in M.random_joints(rng, 600)]
    self_hits = [h for h in hits if h is not None and h[1] in M.link_names]
    assert self_hits, "random configurations never self-collided"
    # Adjacent links are never reported (they share a joint).
    idx = {n: i for i, n in enumerate(M.link_names)}
    assert all(abs(idx[a] - idx[b]) > 1 for a, b in self_hits)


def test_padding_only_removes_valid_configurations():
    sc = floor_scene()
    plain = CollisionChecker(M, sc)
    padded = CollisionChecker(M, sc, padding=0.02)
    rng = np.random.default_rng(10)
    qs = M.random_joints(rng, 300)
    v0 = np.array([plain.is_valid(q) for q in qs])
    v1 = np.array([padded.is_valid(q) for q in qs])
    assert np.all(v0 | ~v1)  # padded valid => plain valid
    assert v0.sum() > v1.sum()


def test_clearance_and_motion_check():
    c = CollisionChecker(M, floor_scene())
    assert c.clearance(P_CONV) == pytest.approx(0.1, abs=0.06)
    assert c.motion_valid(P_CONV, P_CONV)
    below = IKSolverHelper.below_floor()
    assert not c.motion_valid(P_CONV, below)


class IKSolverHelper:
    @staticmethod
    def below_floor():
        from ara_inchworm.ik import IKSolver

        return IKSolver(M).solve(foot_on_surface_pose([-0.3, 0, -0.03], [0, 0, 1]), seed=MOBILE).q
