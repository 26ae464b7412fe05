"""The approach from above-behind (``precontact_back``): at the far end of the reach on a level or
higher target the pre-contact pose along the normal fails first; set back 3 cm it does not."""

import time

import numpy as np
import pytest

from ara_inchworm.configurations import P_CONV
from ara_inchworm.ik import IKSolver
from ara_inchworm.planner import JumpPlanner, PlannerConfig, precontact_pose
from ara_inchworm.robot_model import default_model
from ara_inchworm.scene import foot_on_surface_pose, plates_scene
from ara_inchworm.validation import validate_jump

M = default_model()


def planner(back):
    return JumpPlanner(M, PlannerConfig(precontact_back=back), ik=IKSolver(M, clock=time.process_time))


def test_precontact_pose_is_lifted_and_set_back_towards_the_base():
    tip = foot_on_surface_pose([-0.45, 0.1, 0.0], [0, 0, 1])
    pre = precontact_pose(tip, 0.04, 0.03)
    d = pre[:3, 3] - tip[:3, 3]
    assert d[2] == pytest.approx(0.04)
    back = d[:2] / np.linalg.norm(d[:2])
    np.testing.assert_allclose(back, -tip[:2, 3] / np.linalg.norm(tip[:2, 3]), atol=1e-9)
    np.testing.assert_allclose(pre[:3, :3], tip[:3, :3])
    np.testing.assert_allclose(precontact_pose(tip, 0.04, 0.0), precontact_pose(tip, 0.04))


@pytest.mark.parametrize("x, z", [(0.45, 0.0), (0.44, 0.04)])
def test_far_targets_are_planned_only_from_above_behind(x, z):
    tip = foot_on_surface_pose([-x, 0.0, z], [0, 0, 1])
    scene = plates_scene(tip)
    along_normal = planner(0.0).plan(scene, np.array(P_CONV), tip, seed=1)
    assert not along_normal.success and along_normal.reason in ("no_ik", "approach_blocked")
    res = planner(0.03).plan(scene, np.array(P_CONV), tip, seed=1)
    assert res.success, res.message
    assert validate_jump(M, scene, res.trajectory, tip, np.array(P_CONV)) == []
    # the last motion comes down from above-behind: forwards (-x) while going down
    approach = [q for q, lab in zip(res.trajectory.positions, res.trajectory.labels) if lab == "approach"]
    p0, p1 = M.fk(approach[0])[:3, 3], M.fk(approach[-1])[:3, 3]
    assert p0[2] - p1[2] == pytest.approx(0.04, abs=0.005) and p0[0] - p1[0] == pytest.approx(0.03, abs=0.005)
