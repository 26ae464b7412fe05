"""Densification and time parameterisation within the limits."""

import numpy as np
import pytest

from ara_inchworm.trajectory import Trajectory, TrajectoryError, check_trajectory, densify, time_parameterize


def test_densify_bounds_the_joint_step_and_keeps_waypoints():
    pts = [[0, 0, 0], [1, 0.2, 0], [1, 1, -0.5]]
    dense, idx = densify(pts, 0.05)
    assert np.max(np.abs(np.diff(dense, axis=0))) <= 0.05 + 1e-12
    for i, k in enumerate(idx):
        np.testing.assert_allclose(dense[k], pts[i])


def test_time_parameterisation_respects_velocity_and_acceleration():
    rng = np.random.default_rng(0)
    pts = np.cumsum(rng.uniform(-0.3, 0.3, size=(12, 6)), axis=0)
    dense, _ = densify(pts, 0.05)
    tr = time_parameterize(dense, 0.5, 1.0)
    check_trajectory(tr, 0.5)
    assert tr.times[0] == 0 and np.all(np.diff(tr.times) > 0)
    np.testing.assert_allclose(tr.positions[0], pts[0])
    np.testing.assert_allclose(tr.positions[-1], pts[-1])
    np.testing.assert_allclose(tr.velocities[0], 0)
    np.testing.assert_allclose(tr.velocities[-1], 0)
    # Average speeds within the limit, accelerations between points bounded (corners allow a small jump).
    speed = np.abs(np.diff(tr.positions, axis=0)) / np.diff(tr.times)[:, None]
    assert speed.max() <= 0.5 + 1e-9
    # One straight 1 rad move: accelerate at 1 rad/s^2 to 0.5 rad/s, cruise, decelerate: 2.5 s.
    tr1 = time_parameterize(densify([[0.0], [1.0]], 0.01)[0], 0.5, 1.0)
    assert tr1.duration == pytest.approx(2.5, abs=1e-6)


def test_sample_interpolates_and_clamps():
    tr = Trajectory(["a"], np.array([[0.0], [1.0]]), np.array([0.0, 2.0]))
    assert tr.sample(1.0)[0] == pytest.approx(0.5)
    assert tr.sample(-1)[0] == 0.0 and tr.sample(5)[0] == 1.0


def test_checks_catch_bad_trajectories():
    with pytest.raises(TrajectoryError):
        time_parameterize([[0.0, float("nan")]], 0.5, 1.0)
    with pytest.raises(TrajectoryError):
        time_parameterize([[0.0], [1.0]], 0.0, 1.0)
    bad_t = Trajectory(["a"], np.array([[0.0], [0.1]]), np.array([0.0, 0.0]))
    with pytest.raises(TrajectoryError, match="strictly"):
        check_trajectory(bad_t, 0.5)
    fast = Trajectory(["a"], np.array([[0.0], [1.0]]), np.array([0.0, 1.0]))
    with pytest.raises(TrajectoryError, match="speed"):
        check_trajectory(fast, 0.5)
    out = Trajectory(["a"], np.array([[0.0], [1.0]]), np.array([0.0, 3.0]))
    with pytest.raises(TrajectoryError, match="limits"):
        check_trajectory(out, 0.5, [-0.5], [0.5])
