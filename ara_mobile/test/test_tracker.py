"""The mixed PID tracker on the simulator: Eq. 7, convergence, corners, limits, goals vs pure pursuit."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ara_mobile.diff_drive_sim import SimParams
from ara_mobile.paths import STANDARD_PATHS, Path, standard_path
from ara_mobile.pure_pursuit import PurePursuit
from ara_mobile.tracker import MixedPidTracker, Pid, PidGains, TrackerError, TrackerParams, mix
from ara_mobile.tracking_run import RunConfig, run_tracking


def test_eq7_tracking_error_in_the_robot_frame():
    tr = MixedPidTracker()
    tr.set_path(Path([[0, 0], [10, 0]]), 0.1)
    # robot at (0, -0.1) heading +90 deg: the point ahead on the path is to its front-right
    out = tr.step(0.0, -0.1, math.pi / 2, 0.02)
    L = tr.lookahead
    # e = R(phi_c) (p_r - p_c): e1 = dy = 0.1 (forward), e2 = -dx = -L (right), e3 = 0 - pi/2
    assert out.e1 == pytest.approx(0.1, abs=1e-9)
    assert out.e2 == pytest.approx(-L, abs=1e-9)
    assert out.e3 == pytest.approx(-math.pi / 2)
    assert out.omega < 0.0  # loop 2 turns towards atan2(y_r - y_c, x_r - x_c)


def test_mixer_keeps_curvature_when_a_wheel_saturates():
    vl, vr, v, w, sat = mix(0.3, 2.0, 0.30, 0.3)
    assert sat and max(abs(vl), abs(vr)) == pytest.approx(0.3)
    assert w / v == pytest.approx(2.0 / 0.3)  # same arc, slower
    vl, vr, v, w, sat = mix(0.1, 0.5, 0.30, 0.3)
    assert not sat and (vl, vr) == pytest.approx((0.1 - 0.075, 0.1 + 0.075))


@settings(database=None)  # no .hypothesis folder in the repo
@given(v=st.floats(-2, 2), w=st.floats(-10, 10), lim=st.floats(0.05, 1.0))
def test_mixer_never_exceeds_the_wheel_limit_and_keeps_the_arc(v, w, lim):
    vl, vr, v2, w2, sat = mix(v, w, 0.30, lim)
    assert max(abs(vl), abs(vr)) <= lim + 1e-12
    assert v2 * w == pytest.approx(v * w2, abs=1e-9)  # same curvature omega / v
    assert sat == (max(abs(v - 0.15 * w), abs(v + 0.15 * w)) > lim)


def test_pid_anti_windup_recovers_immediately_after_saturation():
    pid = Pid(PidGains(kp=1.0, ki=2.0), -1.0, 1.0)
    for _ in range(500):  # 10 s pinned at the limit by a large error
        u, sat = pid.step(5.0, 0.02)
    assert sat and u == 1.0
    assert pid.integral <= 1.0 + 1e-9  # did not integrate while saturated
    u, _ = pid.step(-0.5, 0.02)
    assert u < 0.6  # responds at once; a wound-up integrator (~100) would hold +1 for seconds
    clamped = Pid(PidGains(kp=0.1, ki=10.0, i_limit=0.2), -5.0, 5.0)
    for _ in range(100):
        clamped.step(1.0, 0.02)
    assert clamped.integral == pytest.approx(0.2)


def test_invalid_inputs_raise_typed_errors():
    tr = MixedPidTracker()
    with pytest.raises(TrackerError, match="no path"):
        tr.step(0, 0, 0, 0.02)
    with pytest.raises(TrackerError, match="speed"):
        tr.set_path(Path([[0, 0], [1, 0]]), 5.0)
    tr.set_path(Path([[0, 0], [1, 0]]), 0.1)
    with pytest.raises(TrackerError, match="invalid tracker input"):
        tr.step(float("nan"), 0, 0, 0.02)
    with pytest.raises(TrackerError, match="turn_exit_angle"):
        MixedPidTracker(TrackerParams(turn_exit_angle=1.0, turn_in_place_angle=0.5))
    with pytest.raises(TrackerError, match="behind"):
        MixedPidTracker(TrackerParams(behind="sideways"))


@pytest.mark.parametrize("offset, heading", [(0.05, 0.0), (-0.08, 0.4), (0.03, -0.6)])
def test_converges_from_lateral_and_heading_offsets(offset, heading):
    path = Path([[0, 0], [2.0, 0]])
    r = run_tracking(path, "mixed_pid", RunConfig(seed=3), start_pose=(0.0, offset, heading))
    assert r.completed
    xt = path.distance(r.trajectory[:, :2])
    x = r.trajectory[:, 0]
    assert np.max(xt[x > 0.5]) < 0.005  # converged within half a metre
    # no overshoot to the other side larger than a few mm
    signed = np.array([path.project(p[:2]).cross_track for p in r.trajectory[::5]])
    assert np.min(signed * np.sign(offset)) > -0.006
    assert r.final_error_m < 0.012


def test_picks_the_path_up_where_the_robot_is_not_where_it_was():
    # the robot starts (or is pushed) 0.8 m along a 2 m line, beyond the projection window: the
    # window slides forward each step (in order: a coverage path is never skipped across a loop)
    path = Path([[0, 0], [2.0, 0]])
    r = run_tracking(path, "mixed_pid", RunConfig(seed=1), start_pose=(0.8, 0.03, 0.0))
    assert r.completed
    assert np.min(r.trajectory[:, 0]) > 0.79  # never drove back to the start
    assert r.time_s < 1.2 * 1.2 / 0.1 + 2.0


def test_target_behind_turns_on_the_spot_or_reverses():
    path = Path([[0, 0], [1.0, 0]])
    tr = MixedPidTracker()
    tr.set_path(path, 0.1)
    out = tr.step(0.0, 0.0, math.pi, 0.02)  # facing away from the path
    assert out.mode == "turn" and out.v == 0.0 and abs(out.omega) > 0.5
    r = run_tracking(path, tr, RunConfig(seed=1), start_pose=(0.0, 0.0, math.pi))
    assert r.completed and r.max_cross_track_m < 0.01
    rev = MixedPidTracker(TrackerParams(behind="reverse"))
    rev.set_path(Path([[0, 0], [-1.0, 0]]), 0.1)
    for _ in range(50):
        out = rev.step(0.0, 0.0, 0.0, 0.02)
    assert out.v < 0.0 and out.mode == "track"


def test_sharp_corners_stop_and_turn_without_cutting():
    sq = standard_path("square")
    r = run_tracking(sq, "mixed_pid", RunConfig(seed=2))
    pp = run_tracking(sq, "pure_pursuit", RunConfig(seed=2))
    assert r.completed
    assert r.max_cross_track_m < 0.01  # corners included
    assert pp.max_cross_track_m > 2 * r.max_cross_track_m  # pure pursuit cuts them
    # the robot passes each corner within a centimetre
    for c in ([1, 0], [1, 1], [0, 1]):
        assert np.min(np.hypot(*(r.trajectory[:, :2] - c).T)) < 0.012


def test_speed_and_wheel_limits_hold():
    params = TrackerParams(max_wheel_speed=0.12, max_speed=0.2)
    tr = MixedPidTracker(params)
    r = run_tracking(standard_path("circle"), tr, RunConfig(speed=0.12, seed=4))
    assert r.completed
    v, w = r.commands[:, 0], r.commands[:, 1]
    wheels = np.abs(np.column_stack((v - w * 0.15, v + w * 0.15)))
    assert wheels.max() <= 0.12 + 1e-9
    assert v.max() <= 0.12 + 1e-9
    # at the wheel limit the robot slows down on the same arc: still on the circle
    assert r.rms_cross_track_m < 0.005
    # a yaw-rate limit keeps the arc too: omega / v unchanged, both scaled
    tr = MixedPidTracker(TrackerParams(max_yaw_rate=0.2))
    tr.set_path(Path([[0, 0], [0.5, 0], [0.5, 0.01], [1.0, 0.3]]), 0.1)
    out = tr.step(0.0, 0.005, 0.3, 0.02)
    free = MixedPidTracker()
    free.set_path(Path([[0, 0], [0.5, 0], [0.5, 0.01], [1.0, 0.3]]), 0.1)
    ref = free.step(0.0, 0.005, 0.3, 0.02)
    assert abs(ref.omega) > 0.2 and abs(out.omega) == pytest.approx(0.2)
    assert out.omega / out.v == pytest.approx(ref.omega / ref.v)


def test_ideal_plant_tracks_a_circle_exactly():
    r = run_tracking(standard_path("circle"), "mixed_pid", RunConfig(noise=False, marker_rate=0.0))
    assert r.completed and r.rms_cross_track_m < 0.001 and r.final_error_m < 0.006


@pytest.fixture(scope="module")
def goal_runs():
    out = {}
    for name in STANDARD_PATHS:
        p = standard_path(name)
        out[name] = {c: run_tracking(p, c, RunConfig(speed=0.1, seed=11)) for c in ("mixed_pid", "pure_pursuit")}
    return out


@pytest.mark.parametrize("name", ["circle", "lemniscate"])
def test_goal_rms_cross_track_at_most_5mm_with_noise_and_slip(goal_runs, name):
    r = goal_runs[name]["mixed_pid"]
    assert r.completed
    assert r.rms_cross_track_m <= 0.005
    assert SimParams().slip_mean > 0 and SimParams().gyro_noise_std > 0  # the run had slip and noise


@pytest.mark.parametrize("name", STANDARD_PATHS)
def test_better_than_pure_pursuit_on_every_standard_path(goal_runs, name):
    pid, pp = goal_runs[name]["mixed_pid"], goal_runs[name]["pure_pursuit"]
    assert pid.completed and pp.completed
    assert pid.rms_cross_track_m < pp.rms_cross_track_m


def test_pure_pursuit_interface_and_arrival():
    pp = PurePursuit()
    with pytest.raises(TrackerError):
        pp.step(0, 0, 0, 0.02)
    r = run_tracking(Path([[0, 0], [0.5, 0.2]]), pp, RunConfig(noise=False, marker_rate=0.0))
    assert r.completed and r.final_error_m < 0.006
