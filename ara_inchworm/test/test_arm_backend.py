"""Arm driver core: trajectory intake, the simulated backend, ticks."""

import math

import numpy as np
import pytest

from ara_inchworm.arm_backend import (
    Limits,
    SimulatedArm,
    TrajectoryFollower,
    TrajectoryRejected,
    accept_trajectory,
    rad_to_ticks,
    ticks_to_rad,
)
from ara_inchworm.robot_model import default_model

M = default_model()
LIM = Limits(M.joint_names, M.lower, M.upper, M.velocity)


def test_ticks_use_the_labs_scale():
    assert rad_to_ticks(math.pi)[()] == 500000
    assert rad_to_ticks([-math.pi / 2]).tolist() == [-250000]
    np.testing.assert_allclose(ticks_to_rad(rad_to_ticks([0.1234, -1.0])), [0.1234, -1.0], atol=1e-5)


def test_accept_reorders_joints_and_rejects_bad_input():
    names = list(reversed(M.joint_names))
    p = np.zeros((2, 6))
    p[1, 0] = 0.1  # the last joint (link_05__link_06) in the reversed order
    tr = accept_trajectory(names, p, [0.0, 1.0], LIM, current=np.zeros(6))
    assert tr.positions[1, 5] == pytest.approx(0.1)
    with pytest.raises(TrajectoryRejected, match="names"):
        accept_trajectory(["a"] * 6, p, [0, 1], LIM)
    with pytest.raises(TrajectoryRejected, match="non-finite"):
        accept_trajectory(M.joint_names, np.full((2, 6), np.nan), [0, 1], LIM)
    with pytest.raises(TrajectoryRejected, match="increasing"):
        accept_trajectory(M.joint_names, p, [0, 0], LIM)
    with pytest.raises(TrajectoryRejected, match="outside"):
        accept_trajectory(M.joint_names, np.full((2, 6), 2.0), [0, 1], LIM)
    with pytest.raises(TrajectoryRejected, match="speed"):
        accept_trajectory(M.joint_names, np.array([np.zeros(6), np.full(6, 0.2)]), [0, 0.1], LIM)
    with pytest.raises(TrajectoryRejected, match="current"):
        accept_trajectory(M.joint_names, p + 0.1, [0, 1], LIM, current=np.zeros(6))


def test_simulated_arm_follows_within_velocity_limits():
    arm = SimulatedArm(M.joint_names, M.lower, M.upper, M.velocity)
    f = TrajectoryFollower(arm, tolerance=1e-3)
    p = np.array([np.zeros(6), np.full(6, 0.2)])
    p[:, 5] = [0.0, -0.2]
    f.start(accept_trajectory(M.joint_names, p, [0, 1.0], LIM, current=arm.read()))
    done_at = None
    last = arm.read()
    for k in range(200):
        if f.update(0.01):
            done_at = k
            break
        now = arm.read()
        assert np.max(np.abs(now - last)) <= 0.5 * 0.01 + 1e-12
        last = now
    assert done_at is not None and 95 <= done_at <= 110
    np.testing.assert_allclose(arm.read(), p[-1], atol=1e-3)
    arm.command([9.0] * 6)  # a command outside the limits is clamped
    for _ in range(2000):
        arm.step(0.01)
    np.testing.assert_allclose(arm.read(), M.upper)
