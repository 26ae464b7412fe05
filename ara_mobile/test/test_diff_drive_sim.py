"""The wheel plant (DiffDriveSim): exact arcs, exact motor lag, saturation, wheel angles, refusals."""

import math

import numpy as np
import pytest

from ara_mobile.diff_drive_sim import DiffDriveSim, SimError, SimParams, wheel_speeds

IDEAL = SimParams.ideal(track_width=0.2, wheel_radius=0.025, max_wheel_speed=1.0)


def run(sim, vl, vr, seconds, dt):
    T = np.eye(4)
    for _ in range(int(round(seconds / dt))):
        T = T @ sim.advance(vl, vr, dt).as_transform()
    return T


def test_straight_turn_and_arc_are_exact_in_the_body_frame():
    T = run(DiffDriveSim(IDEAL), 0.1, 0.1, 1.0, 0.01)
    np.testing.assert_allclose(T[:3, 3], [0.1, 0, 0], atol=1e-12)
    T = run(DiffDriveSim(IDEAL, yaw=2.0), -0.05, 0.05, 1.0, 0.01)  # omega = 0.1 / 0.2 = 0.5 rad/s
    assert math.atan2(T[1, 0], T[0, 0]) == pytest.approx(0.5)
    np.testing.assert_allclose(T[:2, 3], 0, atol=1e-12)
    # Arc: v = 0.1, omega = 0.25 -> R = 0.4; the closed form regardless of the step size and of
    # where the plant starts (body frame).
    vl, vr = wheel_speeds(0.1, 0.25, 0.2)
    for dt, start in ((0.2, (0.0, 0.0, 0.0)), (0.013, (1.0, -2.0, 3.0))):
        sim = DiffDriveSim(IDEAL, x=start[0], y=start[1], yaw=start[2])
        T = run(sim, vl, vr, 2.6, dt)
        th = 0.25 * 2.6
        np.testing.assert_allclose(T[:2, 3], [0.4 * math.sin(th), 0.4 * (1 - math.cos(th))], atol=1e-9)


def test_motor_lag_is_exact_for_any_step_and_saturates():
    for dt in (0.001, 0.0125):
        sim = DiffDriveSim(SimParams.ideal(motor_time_constant=0.05, max_wheel_speed=0.3))
        for _ in range(int(round(0.05 / dt))):
            sim.advance(0.2, 0.2, dt)
        assert sim.wheel_speed[0] == pytest.approx(0.2 * (1 - math.exp(-1)), rel=1e-6)
    for _ in range(200):
        sim.advance(5.0, -5.0, 0.01)
    assert sim.wheel_speed[0] == pytest.approx(0.3) and sim.wheel_speed[1] == pytest.approx(-0.3)
    sim = DiffDriveSim(IDEAL)
    run(sim, 0.1, 0.05, 1.0, 0.01)
    assert sim.wheel_angle[0] == pytest.approx(0.1 / 0.025) and sim.wheel_angle[1] == pytest.approx(0.05 / 0.025)
    sim.stop()
    assert list(sim.wheel_speed) == [0.0, 0.0]


@pytest.mark.parametrize(
    "vl,vr,dt",
    [
        (float("nan"), 0.0, 0.01),
        (0.0, float("inf"), 0.01),
        (0.1, 0.1, 0.0),
        (0.1, 0.1, -0.01),
        (0.1, 0.1, float("nan")),
    ],
)
def test_bad_commands_refused_without_changing_state(vl, vr, dt):
    sim = DiffDriveSim(IDEAL)
    sim.advance(0.1, 0.1, 0.1)
    before = (sim.pose, sim.wheel_speed.tolist(), sim.wheel_angle.tolist(), sim.cmd.tolist())
    with pytest.raises(SimError):
        sim.advance(vl, vr, dt)
    assert (sim.pose, sim.wheel_speed.tolist(), sim.wheel_angle.tolist(), sim.cmd.tolist()) == before
    with pytest.raises(SimError, match="track_width"):
        DiffDriveSim(SimParams(track_width=0.0))
