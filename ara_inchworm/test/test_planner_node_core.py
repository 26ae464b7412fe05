"""inchworm_planner's core without ROS: its parameters, the goal's frames, the stage scene and
the stage dispatch."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from ara_common.params import ParamError, check_specs, updated, validate

from ara_inchworm.configurations import MOBILE, P_CONV
from ara_inchworm.goal_frames import (
    GoalError,
    foot_frame,
    goal_yaw_tolerance,
    path_in_foot,
    target_in_model,
    to_model,
    to_physical,
    urdf_base_in_foot,
    velocities_to_physical,
)
from ara_inchworm.jump_scene import jump_scene, obstacle_boxes
from ara_inchworm.jump_sequence import FRONT, REAR
from ara_inchworm.planner_params import SPECS, PlannerParams, check
from ara_inchworm.robot_model import SOLE_FLIP, default_model, swap_base
from ara_inchworm.stage_plan import jump_kind, plan_stage

CONFIG = Path(__file__).resolve().parents[1] / "config" / "inchworm_planner.yaml"
BOX = [0.1, 0.0, 0.05, 0.0, 0.0, 0.0, 1.0, 0.02, 0.02, 0.1]  # center, quaternion, size


@pytest.fixture(scope="module")
def model():
    return default_model()


def test_specs_match_the_fields_and_the_shipped_yaml():
    check_specs(PlannerParams, SPECS)
    shipped = yaml.safe_load(CONFIG.read_text())["inchworm_planner"]["ros__parameters"]
    assert set(shipped) <= set(SPECS), set(shipped) - set(SPECS)
    p = check(updated(validate(PlannerParams(), SPECS), SPECS, shipped))
    assert p.standing_surface_size == (0.3, 0.4, 0.02) and p.planner_config().goal_count == p.goal_count


@pytest.mark.parametrize(
    "change,why",
    [
        ({"sequence": "bogus"}, "sequence"),
        ({"ik_clock": "sundial"}, "ik_clock"),
        ({"goal_count": 0}, "outside"),
        ({"attempt_time": float("nan")}, "finite"),
        ({"goal_count": 2.5}, "integer"),
    ],
)
def test_bad_values_are_refused_with_a_reason(change, why):
    with pytest.raises(ParamError, match=why):
        updated(PlannerParams(), SPECS, change)


@pytest.mark.parametrize(
    "change,why",
    [
        ({"obstacles": (1.0,) * 7}, "10 numbers"),
        ({"obstacles": tuple(BOX[:7]) + (0.0, 0.02, 0.1)}, "obstacles"),  # a box without size
        ({"standing_surface_size": (0.3, 0.4)}, "3 positive"),
        ({"target_surface_size": (0.3, -0.4, 0.02)}, "3 positive"),
    ],
)
def test_cross_field_checks(change, why):
    with pytest.raises(ParamError, match=why):
        check(dataclasses.replace(PlannerParams(), **change))


def test_obstacles_become_boxes_in_the_scene():
    boxes = obstacle_boxes(BOX + BOX)
    assert [b.name for b in boxes] == ["obstacle_0", "obstacle_1"]
    np.testing.assert_allclose(boxes[0].size, [0.02, 0.02, 0.1])
    scene = jump_scene((0.3, 0.4, 0.02), (0.4, 0.4, 0.02), boxes, None)
    assert scene.standing_surface.pose[2, 3] == pytest.approx(-0.01)  # the plate's top at the sole
    np.testing.assert_allclose(
        scene.target_surface.pose, scene.standing_surface.pose
    )  # no tip target: the standing plate


def test_target_plate_lies_under_the_tip_against_its_z(model):
    tip = model.fk(np.array(MOBILE))
    scene = jump_scene((0.3, 0.4, 0.02), (0.4, 0.2, 0.01), [], tip)
    # The plate's top face is at the tip, its normal against the tip's z (into the surface).
    top = scene.target_surface.pose[:3, 3] + scene.target_surface.pose[:3, 2] * 0.005
    np.testing.assert_allclose(top, tip[:3, 3], atol=1e-9)
    np.testing.assert_allclose(scene.target_surface.pose[:3, 2], -tip[:3, 2], atol=1e-9)


def test_joint_maps_are_inverse_and_rear_is_the_identity(model):
    rng = np.random.default_rng(3)
    q = rng.uniform(model.lower, model.upper)
    np.testing.assert_array_equal(to_model(model, q, REAR), q)
    np.testing.assert_allclose(to_model(model, q, FRONT), swap_base(model, q))
    np.testing.assert_allclose(to_physical(model, to_model(model, q, FRONT), FRONT), q, atol=1e-12)
    v = np.arange(len(q), dtype=float)
    np.testing.assert_array_equal(velocities_to_physical(v, FRONT), v[::-1])


def test_targets_in_every_frame_agree(model):
    sep = 0.22
    # A foothold 0.30 m ahead of the rear (standing) foot, flat, as perception gives it.
    in_rear = target_in_model([0.30, 0.0, 0.0], [0, 0, 0, 1], "foot_rear", REAR, sep)
    in_base = target_in_model([0.30 - sep / 2, 0.0, 0.0], [0, 0, 0, 1], "base_link", REAR, sep)
    np.testing.assert_allclose(in_base, in_rear, atol=1e-12)
    assert target_in_model([0.30, 0.0, 0.0], [0, 0, 0, 1], "", REAR, sep) == pytest.approx(in_rear)
    # The arm reaches along the URDF's -x from the rear foot; the tip's z points into the surface.
    np.testing.assert_allclose(in_rear[:3, 3], [-0.30, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(in_rear[:3, 2], [0, 0, -1], atol=1e-12)
    tip = target_in_model([0.30, 0.0, 0.0], [0, 0, 0, 1], "foot_rear", REAR, sep, "tip")
    np.testing.assert_allclose(tip @ SOLE_FLIP, in_rear, atol=1e-12)
    np.testing.assert_allclose(foot_frame(FRONT, sep)[:3, 3], [0.11, 0, 0])
    np.testing.assert_allclose(urdf_base_in_foot(FRONT), np.eye(4))


@pytest.mark.parametrize(
    "frame,orientation,why",
    [
        ("foot_front", [0, 0, 0, 1], "moving foot's own frame"),
        ("map", [0, 0, 0, 1], "unknown"),
        ("foot_rear", [0, 0, 0, 0], "target_foot_pose"),
        ("foot_rear", [0, 0, float("nan"), 1], "target_foot_pose"),
    ],
)
def test_bad_targets_are_goal_errors(frame, orientation, why):
    with pytest.raises(GoalError, match=why):
        target_in_model([0.3, 0, 0], orientation, frame, REAR, 0.22)


def test_goal_yaw_bound_and_jump_kind():
    assert goal_yaw_tolerance(0.0, 0.05) == 0.05
    assert goal_yaw_tolerance(0.02, 0.05) == 0.02
    assert goal_yaw_tolerance(0.5, 0.05) == 0.05
    for bad in (-0.1, math.nan, math.inf):
        with pytest.raises(GoalError, match="yaw_tolerance"):
            goal_yaw_tolerance(bad, 0.05)
    assert jump_kind("full", True) == "full"
    assert jump_kind("two_step", True) == "follow" and jump_kind("two_step", False) == "lead"


class _Recorder:
    """Stands in for a JumpPlanner: records which plan a stage asked for."""

    def __init__(self):
        self.calls = []

    def plan(self, scene, q, target, yaw_tolerance=None):
        self.calls.append(("plan", scene, target, yaw_tolerance))
        return "planned"

    def plan_to_joints(self, scene, q, goal):
        self.calls.append(("joints", scene, tuple(goal), None))
        return "planned"


def test_stage_dispatch(model):
    target = model.fk(np.array(MOBILE)) @ np.diag([1.0, 1.0, 1.0, 1.0])
    scenes = []

    def scene_for(tip):
        scenes.append(tip)
        return f"scene {len(scenes)}"

    rec = _Recorder()
    at_pconv = plan_stage(rec, model, "p_conv", np.array(P_CONV) + 1e-4, target, scene_for)
    assert at_pconv.result is None and "already" in at_pconv.message and not rec.calls
    q = np.array(MOBILE, dtype=float)
    assert plan_stage(rec, model, "p_conv", q, target, scene_for).result == "planned"
    assert rec.calls[-1][0] == "joints" and rec.calls[-1][2] == tuple(P_CONV) and scenes[-1] is None
    plan_stage(rec, model, "to_target", q, target, scene_for, 0.03)
    assert rec.calls[-1][0] == "plan" and rec.calls[-1][2] is target and rec.calls[-1][3] == 0.03
    plan_stage(rec, model, "swing", q, target, scene_for)
    np.testing.assert_allclose(rec.calls[-1][2], model.fk(np.array(MOBILE)))  # the mobile configuration
    np.testing.assert_allclose(scenes[-1], rec.calls[-1][2])
    with pytest.raises(ValueError, match="unknown arm stage"):
        plan_stage(rec, model, "wave", q, target, scene_for)


def test_planned_path_in_the_standing_foot_frame(model):
    path = path_in_foot(model, [np.array(MOBILE)] * 2, REAR)
    assert path.shape == (2, 3)
    tip = model.fk(np.array(MOBILE))
    np.testing.assert_allclose(path[0], [-tip[0, 3], -tip[1, 3], tip[2, 3]], atol=1e-12)  # a half turn about z
