"""Wheel + IMU odometry with marker corrections, on the simulator."""

import math

import numpy as np
import pytest

from ara_mobile.diff_drive_sim import DiffDriveSim, SimParams
from ara_mobile.odometry import OdometryError, OdometryParams, WheelImuOdometry


def _drive(sim, odo, v, w, seconds, dt=0.02):
    sim.command_twist(v, w)
    t = sim.t
    for _ in range(int(round(seconds / dt))):
        sim.step(dt)
        t += dt
        odo.update_gyro(t, sim.gyro())
        odo.update_wheels(t, *sim.encoders())


def _start(sim, params=None):
    odo = WheelImuOdometry(params or OdometryParams(), x=sim.x, y=sim.y, yaw=sim.yaw)
    odo.update_gyro(0.0, sim.gyro())
    odo.update_wheels(0.0, *sim.encoders())
    return odo


def test_ideal_plant_dead_reckoning_is_exact():
    sim = DiffDriveSim(SimParams.ideal())
    odo = _start(sim)
    _drive(sim, odo, 0.1, 0.0, 2.0)
    _drive(sim, odo, 0.1, 0.4, 3.0)
    assert (odo.x, odo.y) == pytest.approx((sim.x, sim.y), abs=1e-4)
    assert odo.yaw == pytest.approx(sim.yaw, abs=1e-4)
    assert odo.v == pytest.approx(0.1, abs=1e-3)


def test_gyro_fusion_beats_encoder_heading_under_slip():
    errs = {}
    for w in (1.0, 0.0):
        sim = DiffDriveSim(SimParams(gyro_bias=0.0), seed=5)
        odo = _start(sim, OdometryParams(gyro_weight=w))
        for _ in range(4):
            _drive(sim, odo, 0.1, 0.0, 2.0)
            _drive(sim, odo, 0.0, 0.8, 1.96)
        errs[w] = abs(math.remainder(odo.yaw - sim.yaw, 2 * math.pi))
    assert errs[1.0] < 0.25 * errs[0.0], errs


def test_gyro_bias_is_learned_at_standstill():
    sim = DiffDriveSim(SimParams(gyro_bias=0.02, gyro_noise_std=0.002), seed=1)
    odo = _start(sim)
    _drive(sim, odo, 0.0, 0.0, 4.0)
    assert odo.gyro_bias == pytest.approx(0.02, abs=0.003)
    assert odo.yaw == pytest.approx(0.0, abs=1e-9)  # standstill integrates no gyro noise
    _drive(sim, odo, 0.1, 0.0, 5.0)
    assert abs(odo.yaw - sim.yaw) < 0.01  # the bias no longer turns the estimate


def test_marker_fix_with_latency_and_gating():
    sim = DiffDriveSim(SimParams.ideal())
    odo = WheelImuOdometry(x=-0.02)  # the estimate is 2 cm behind the truth all along
    odo.update_wheels(0.0, *sim.encoders())
    odo.localized = True
    _drive(sim, odo, 0.1, 0.0, 1.0)
    # a fix of an image taken 0.2 s ago (the robot was then 2 cm behind where it is now):
    # compared with the estimate *then* it shows the 2 cm error; compared with the estimate now
    # it would show none
    res = odo.correct(sim.t - 0.2, sim.x - 0.02, sim.y, sim.yaw)
    assert res.accepted
    assert odo.x == pytest.approx(sim.x - 0.01, abs=1e-3)  # half the innovation (gain 0.5), not polluted by motion
    res = odo.correct(sim.t, sim.x + 1.0, sim.y, sim.yaw)  # an outlier 1 m away
    assert not res.accepted and "gate" in res.reason
    assert not odo.correct(sim.t - 10.0, sim.x, sim.y, sim.yaw).accepted  # older than the history
    with pytest.raises(OdometryError):
        odo.correct(sim.t, float("nan"), 0.0, 0.0)


def test_first_fix_is_taken_whole_and_bad_samples_are_refused():
    odo = WheelImuOdometry()
    odo.update_wheels(0.0, 0.0, 0.0)
    assert odo.correct(0.0, 3.0, -2.0, 1.0).accepted
    assert (odo.x, odo.y, odo.yaw) == (3.0, -2.0, 1.0)
    with pytest.raises(OdometryError, match="backwards"):
        odo.update_wheels(-1.0, 0.0, 0.0)
    with pytest.raises(OdometryError, match="non-finite"):
        odo.update_wheels(1.0, float("nan"), 0.0)
    # a dropped link (2 s gap, the gyro says nothing about it): the cumulative wheel angles
    # still tell the distance, and their difference the turn (an arc of 0.5 m, 0.2 rad)
    odo.update_gyro(1.9, 3.0)  # a stale spinning gyro must not be integrated over the gap
    dl, dr = 0.5 - 0.15 * 0.2, 0.5 + 0.15 * 0.2
    odo.update_wheels(2.0, dl / 0.05, dr / 0.05)
    assert odo.gaps == 1
    assert odo.yaw == pytest.approx(1.2)
    chord = 2 * (0.5 / 0.2) * math.sin(0.1)
    assert math.hypot(odo.x - 3.0, odo.y + 2.0) == pytest.approx(chord, rel=1e-3)
    with pytest.raises(OdometryError):
        OdometryParams(marker_gain=2.0).validate()


def test_marker_corrections_bound_the_drift():
    drift = {}
    for rate in (0.0, 10.0):
        sim = DiffDriveSim(SimParams(), seed=9)
        odo = _start(sim)
        odo.localized = True
        rng = np.random.default_rng(0)
        worst = 0.0
        for k in range(40):
            _drive(sim, odo, 0.1, 0.3 * math.sin(k / 5), 0.5)
            if rate:
                odo.correct(sim.t, sim.x + rng.normal(0, 0.0015), sim.y + rng.normal(0, 0.0015), sim.yaw)
            worst = max(worst, math.hypot(odo.x - sim.x, odo.y - sim.y))
        drift[rate] = worst
    assert drift[10.0] < 0.005 < drift[0.0]


def _l_path_in_bursts(burst: int, gyro_first: bool):
    """An L (0.4 m, a 90 deg turn in place at 1.5 rad/s, 0.25 m), the samples delivered ``burst`` at
    a time, each burst's gyro samples before (or after) its wheel samples, as a busy executor with two
    subscriptions delivers them; returns the (position, heading) error against the truth."""
    sim = DiffDriveSim(SimParams(slip_mean=0.01, slip_std=0.005, lateral_creep_std=0.0005), seed=4)
    odo = WheelImuOdometry(OdometryParams(wheel_radius=0.05, track_width=0.30))
    dt, t, pending = 0.02, 0.0, []

    def deliver():
        kinds = ("g", "w") if gyro_first else ("w", "g")
        for kind in kinds:
            for k, tt, val in pending:
                if k == kind and k == "g":
                    odo.update_gyro(tt, val)
                elif k == kind:
                    odo.update_wheels(tt, *val)
        pending.clear()

    for v, w, duration in ((0.2, 0.0, 2.0), (0.0, 1.5, math.pi / 3.0), (0.2, 0.0, 1.25)):
        sim.command_twist(v, w)
        for _ in range(int(round(duration / dt))):
            sim.step(dt)
            t += dt
            pending += [("g", t, sim.gyro()), ("w", t, sim.encoders())]
            if len(pending) >= 2 * burst:
                deliver()
    deliver()
    x, y, yaw = sim.pose
    return math.hypot(odo.x - x, odo.y - y), abs(math.degrees(odo.yaw - yaw))


def test_gyro_bursts_ahead_of_the_wheels_do_not_bend_the_heading():
    """Each wheel interval integrates the gyro samples stamped in it, not the newest one: with the
    newest sample, 0.4 s bursts gave 24 mm / 5.7 deg on this path (in step: 1.7 mm / 0.7 deg)."""
    e1, h1 = _l_path_in_bursts(1, gyro_first=True)
    e20, h20 = _l_path_in_bursts(20, gyro_first=True)
    assert e1 < 0.005 and h1 < 1.5
    assert e20 == pytest.approx(e1, abs=1e-3) and h20 == pytest.approx(h1, abs=0.2)
    # wheels ahead of the gyro: the interval has no sample yet, the nearest within gyro_timeout
    # stands for it (or the encoders): bounded, not exact
    e20w, h20w = _l_path_in_bursts(20, gyro_first=False)
    assert e20w < 0.01 and h20w < 1.5
