"""sim_world's core without ROS: its parameters (specs, ranges, cross-field checks), the wheel
inputs and locks, and jump following."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from ara_common.enums import MagnetMode, MissionState, SurfaceMode
from ara_common.events import MissionEvent
from ara_common.params import ParamError, check_specs, updated, validate

from ara_sim.base_inputs import WheelCommand, WheelInputError, arm_deviation, array_touched, magnet_lock_reason
from ara_sim.geometry import make_transform
from ara_sim.jump_follow import JumpFollower, JumpFollowError, land
from ara_sim.robot import SimRobot, sim_drive_params
from ara_sim.sim_world_params import SPECS, SimWorldParams, check
from ara_sim.world import load_world, resolve_world

CONFIG = Path(__file__).resolve().parents[1] / "config" / "sim_world.yaml"


def _flatten(d, prefix=""):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _flatten(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}", v


def test_specs_match_the_fields_and_the_shipped_yaml():
    check_specs(SimWorldParams, SPECS)
    p = validate(SimWorldParams(), SPECS)
    check(p)
    shipped = dict(_flatten(yaml.safe_load(CONFIG.read_text())["sim_world"]["ros__parameters"]))
    names = {f.name.replace("__", ".") for f in dataclasses.fields(SimWorldParams)}
    assert set(shipped) <= names, set(shipped) - names  # every YAML key is a declared parameter
    p = updated(p, SPECS, {k: v for k, v in shipped.items() if not SPECS[k.replace(".", "__")].read_only})
    check(p)


@pytest.mark.parametrize(
    "name,value,why",
    [
        ("drive.cmd_timeout", -1.0, "outside"),
        ("camera.rate_hz", float("nan"), "finite"),
        ("world_file", "ibeam", "read-only"),
        ("jump.base_behind_front", "far", "number"),
    ],
)
def test_updates_out_of_range_or_read_only_are_refused_with_a_reason(name, value, why):
    with pytest.raises(ParamError, match=why):
        updated(SimWorldParams(), SPECS, {name: value})


@pytest.mark.parametrize(
    "change,why",
    [
        ({"camera_to_base__rotation": (0.0, 0.0, 0.0, 2.0)}, "norm"),
        ({"camera_to_base__translation": (0.0, float("nan"), 0.0)}, "finite"),
        ({"arm__home_positions": (0.0, math.inf)}, "finite"),
        ({"camera__noise__min_range": 4.0}, "range"),  # above max_range
    ],
)
def test_cross_field_checks_refuse_with_the_offending_value(change, why):
    with pytest.raises(ValueError, match=why):
        check(dataclasses.replace(SimWorldParams(), **change))


def test_measured_wheel_speeds_are_not_filtered_a_second_time():
    cmd, meas = SimWorldParams(), SimWorldParams(drive__source="wheel_joint_states")
    assert cmd.drive().motor_time_constant == 0.05 and cmd.drive().max_wheel_speed == 0.60
    assert meas.drive().motor_time_constant == 0.0 and meas.drive().max_wheel_speed > 100
    with pytest.raises(ParamError, match="not one of"):
        validate(SimWorldParams(drive__source="fake_arduino"), SPECS)


def test_wheel_command_by_source_with_staleness_and_refusals():
    w = WheelCommand("cmd_vel", track_width=0.30, wheel_radius=0.05)
    assert w.rims(0.0, 0.5) == (0.0, 0.0)  # nothing received yet
    w.twist(0.1, 1.0, now=10.0)
    assert w.rims(10.4, 0.5) == pytest.approx((0.1 - 0.15, 0.1 + 0.15))
    assert w.rims(10.6, 0.5) == (0.0, 0.0)  # stale: the wheels stop
    with pytest.raises(WheelInputError, match="non-finite"):
        w.twist(float("nan"), 0.0, now=11.0)
    assert w.rims(11.0, 0.5) == (0.0, 0.0)  # a bad twist stops the wheels, it does not keep the old one
    names = ["front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel"]
    m = WheelCommand("wheel_joint_states", 0.30, 0.05)
    m.joint_velocities(names, [2.0, 4.0, 1.0, 3.0], now=1.0)
    assert m.rims(1.1, 0.5) == pytest.approx((0.075, 0.175))  # side means x radius
    with pytest.raises(WheelInputError, match="rear_right_wheel"):
        m.joint_velocities(names[:3], [1.0, 1.0, 1.0], now=1.2)
    assert m.rims(1.2, 0.5) == pytest.approx((0.075, 0.175))  # a sample without a wheel is ignored
    with pytest.raises(WheelInputError, match="non-finite"):
        m.joint_velocities(names, [1.0, float("inf"), 1.0, 1.0], now=1.3)
    assert m.rims(1.3, 0.5) == (0.0, 0.0)
    assert WheelCommand("none", 0.3, 0.05).rims(0.0, 1.0) == (0.0, 0.0)


def test_touched_arrays_and_arm_deviation_lock_the_wheels():
    assert array_touched(MagnetMode.TOUCHED, [5.0, 5.0], 0.5)
    assert array_touched(MagnetMode.MOVING, [0.2, 0.4], 0.5)  # on the steel by the gap
    assert not array_touched(MagnetMode.UNTOUCHED, [1.0, 1.0], 0.5)
    assert not array_touched(MagnetMode.FAULT, [0.0, 0.0], 0.5)  # a faulted sensor says nothing
    assert not array_touched(MagnetMode.MOVING, [float("nan"), 0.0], 0.5)
    assert magnet_lock_reason({"front": True, "rear": False}) == "magnetic array touched (front)"
    assert magnet_lock_reason({"front": False, "rear": False}) == ""
    assert arm_deviation([0.1, -0.3], [0.0, 0.0]) == pytest.approx(0.3)
    assert arm_deviation([0.0, float("nan")], [0.0, 0.0]) == math.inf
    with pytest.raises(ValueError, match="2 positions"):
        arm_deviation([0.0, 0.0], [0.0])


def _done(follower):
    return follower.on_mode(MissionState.MOBILE, MissionState.INCHWORM, MissionEvent.JUMP_DONE)


def test_jump_follow_takes_the_foothold_frozen_when_the_jump_began():
    f = JumpFollower()
    first = make_transform(np.eye(3), [0.55, 0.0, -0.07])
    later = make_transform(np.eye(3), [0.60, 0.0, -0.07])
    f.on_assessment(SurfaceMode.HOLD, True, later)  # not a foothold
    f.on_assessment(SurfaceMode.INCHWORM, False, later)  # no valid foot pose
    assert f.candidate is None
    f.on_assessment(SurfaceMode.INCHWORM, True, first)
    assert f.on_mode(MissionState.INCHWORM, MissionState.ASSESS, MissionEvent.ASSESSMENT) is None
    f.on_assessment(SurfaceMode.INCHWORM, True, later)  # seen mid-jump: not the target
    np.testing.assert_array_equal(_done(f), first)
    # A failed jump moves nothing; a jump with no foothold seen before it is an error.
    f.on_mode(MissionState.INCHWORM, MissionState.ASSESS, MissionEvent.ASSESSMENT)
    assert f.on_mode(MissionState.HOLD, MissionState.INCHWORM, MissionEvent.JUMP_FAILED) is None
    fresh = JumpFollower()
    fresh.on_mode(MissionState.INCHWORM, MissionState.ASSESS, MissionEvent.ASSESSMENT)
    with pytest.raises(JumpFollowError, match="no INCHWORM foothold"):
        _done(fresh)


def test_landing_on_the_lower_slab_and_refused_in_the_air():
    robot = SimRobot(load_world(resolve_world("step_down")), sim_drive_params(motor_time_constant=0.0))
    for _ in range(100):
        robot.drive(0.3, 0.3, 0.05)  # to the step's edge
    x0 = robot.T_world_base[0, 3]
    landing = land(robot, make_transform(np.eye(3), [0.55, 0.0, -0.07]), 0.15, 0.03, 15.0)
    assert landing.surface.name == "lower"
    np.testing.assert_allclose(landing.T_world_base[:3, 3], [x0 + 0.40, 0.0, -0.07], atol=1e-9)
    before = robot.T_world_base.copy()
    with pytest.raises(JumpFollowError, match="jump outcome refused"):
        land(robot, make_transform(np.eye(3), [0.3, 0.0, 0.5]), 0.15, 0.03, 15.0)
    np.testing.assert_array_equal(robot.T_world_base, before)
