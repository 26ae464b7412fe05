"""The base on the world (SimRobot, on ara_mobile's wheel plant) and the camera extrinsic."""

import math

import numpy as np
import pytest

from ara_mobile.diff_drive_sim import SimError
from ara_sim.geometry import GeometryError, extrinsic_transform, make_transform, quat_to_matrix
from ara_sim.robot import OffSurfaceError, SimRobot, sim_drive_params
from ara_sim.world import load_world, resolve_world

IDEAL = sim_drive_params(motor_time_constant=0.0, max_wheel_speed=1.0)


def test_robot_drives_and_stalls_at_the_edge():
    world = load_world(resolve_world("step_down"))
    robot = SimRobot(world, IDEAL)
    results = [robot.drive(0.2, 0.2, 0.02) for _ in range(300)]  # 1.2 m asked, the edge is 0.73 m away
    x = robot.T_world_base[0, 3]
    assert 0.70 < x <= 0.73  # front wheels (0.17 m ahead) stop on the steel
    assert results[-1].blocked.startswith("edge") and not results[-1].moved
    assert list(robot.base.wheel_speed) == [0.0, 0.0] and robot.wheels_on_steel().all()
    assert robot.T_world_base[2, 3] == pytest.approx(0.0)
    assert robot.odometer == pytest.approx(x, abs=1e-9)
    # Backing away still works.
    assert robot.drive(-0.1, -0.1, 0.1).moved
    # A bad command is refused by the plant; the pose stays.
    before = robot.T_world_base.copy()
    with pytest.raises(SimError):
        robot.drive(float("nan"), 0.0, 0.02)
    with pytest.raises(SimError):
        robot.drive(0.1, 0.1, 0.0)
    np.testing.assert_array_equal(robot.T_world_base, before)


def test_wheels_left_past_the_edge_by_a_jump_do_not_block_driving_onto_the_steel():
    world = load_world(resolve_world("two_slabs"))
    robot = SimRobot(world, IDEAL)
    # After a jump onto the wall with the front foot low: base 4 cm up, the rear wheels (0.17 m
    # behind, x up the wall) below the wall's bottom edge.
    R = np.stack([[0, 0, 1], [0, -1, 0], [-1, 0, 0]], axis=1).astype(float)
    robot.teleport(make_transform(R, [1.30, 0.0, 0.04]))
    assert not robot.wheels_on_steel().all()
    assert robot.drive(0.1, 0.1, 0.5).moved  # up the wall: nothing leaves the steel
    assert robot.T_world_base[2, 3] == pytest.approx(0.09)
    for _ in range(10):
        robot.drive(0.1, 0.1, 0.2)
    assert robot.wheels_on_steel().all()
    # once on, a wheel may not leave it again: backing down stalls at the bottom edge
    results = [robot.drive(-0.1, -0.1, 0.05) for _ in range(100)]
    assert results[-1].blocked.startswith("edge") and robot.wheels_on_steel().all()


def test_locks_block_the_wheels():
    robot = SimRobot(load_world(resolve_world("two_slabs")), IDEAL)
    robot.lock("arm", "arm unfolded")
    r = robot.drive(0.1, 0.1, 0.5)
    assert not r.moved and "arm unfolded" in r.blocked
    np.testing.assert_allclose(robot.T_world_base, robot.world.T_world_start)
    robot.unlock("arm")
    assert robot.drive(0.1, 0.1, 0.5).moved


def test_teleport_onto_the_wall_snaps_and_refuses_the_air():
    world = load_world(resolve_world("two_slabs"))
    robot = SimRobot(world, IDEAL)
    # Foot on the wall: base z = wall normal (-x), x up the wall; 1 cm off the plane, slightly tilted.
    R = np.stack([[0, 0, 1], [0, -1, 0], [-1, 0, 0]], axis=1).astype(float)
    tilt = quat_to_matrix([0, 0, math.sin(math.radians(4) / 2), math.cos(math.radians(4) / 2)])
    s = robot.teleport(make_transform(tilt @ R, [1.29, 0.0, 0.35]))
    assert s.name == "wall" and robot.surface.name == "wall"
    np.testing.assert_allclose(robot.T_world_base[:3, 2], [-1, 0, 0], atol=1e-12)
    assert robot.T_world_base[0, 3] == pytest.approx(1.30)
    before = robot.T_world_base.copy()
    for bad, msg in (
        (make_transform(R, [1.0, 0.0, 0.5]), "no surface plane"),  # in the air
        (make_transform(R, [1.30, 0.0, 0.65]), "not over its steel"),  # the cut-out
        (make_transform(np.eye(3), [1.30, 0.0, 0.35]), "deg off its normal"),
        (np.full((4, 4), np.nan), "finite"),
    ):
        with pytest.raises(OffSurfaceError, match=msg):
            robot.teleport(bad)
        np.testing.assert_array_equal(robot.T_world_base, before)
    # Driving on the wall now integrates in the wall's plane: "forward" is up.
    robot.drive(0.1, 0.1, 1.0)
    assert robot.T_world_base[2, 3] == pytest.approx(0.45) and robot.T_world_base[0, 3] == pytest.approx(1.30)


def test_extrinsic_maps_camera_points_to_base():
    q = [0.683013, 0.683013, -0.183013, 0.183013]  # the lab's published extrinsic (norm 1.0000005)
    T = extrinsic_transform([0.0, 0.551812, 0.161767], q)
    p_cam = np.array([0.1, -0.2, 0.6])
    np.testing.assert_allclose(T[:3, :3] @ p_cam + T[:3, 3], (T @ np.r_[p_cam, 1])[:3])
    np.testing.assert_allclose(T[:3, 3] + T[:3, :3] @ [0, 0, 1.0], T[:3, 3] + T[:3, 2])
    with pytest.raises(GeometryError, match="norm"):
        extrinsic_transform([0, 0, 0], [0.7, 0.7, 0.2, 0.2])
    with pytest.raises(GeometryError, match="finite"):
        extrinsic_transform([0, float("nan"), 0], [0, 0, 0, 1])


def test_pose_after_a_jump_onto_the_lower_slab_is_accepted_by_teleport():
    world = load_world(resolve_world("step_down"))
    robot = SimRobot(world, IDEAL)
    for _ in range(100):
        robot.drive(0.3, 0.3, 0.05)  # to the step's edge (x = 0.73)
    x0 = robot.T_world_base[0, 3]
    # The front foot goes 0.55 m ahead and 7 cm down, flat (as perception's foot pose would say).
    target = make_transform(np.eye(3), [0.55, 0.0, -0.07])
    T = robot.pose_after_jump(target, foot_offset=0.17)
    np.testing.assert_allclose(T[:3, 3], [x0 + 0.38, 0.0, -0.07], atol=1e-9)
    assert robot.teleport(T).name == "lower"
    assert robot.wheels_on_steel().all() and robot.drive(0.1, 0.1, 0.5).moved
    with pytest.raises(ValueError, match="moving_foot"):
        robot.pose_after_jump(target, moving_foot="middle")
