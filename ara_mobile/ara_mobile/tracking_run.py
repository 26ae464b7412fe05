"""Closed-loop tracking runs on the simulator: the harness behind ``ara-track-bench`` and the bench.

One run: the :class:`~ara_mobile.diff_drive_sim.DiffDriveSim` plant; the controller sees the pose
of :class:`~ara_mobile.odometry.WheelImuOdometry` (quantized encoders + noisy, biased gyro),
corrected by marker fixes (the paper's ArUco localization: the true pose plus noise, at
``marker_rate``, delayed by ``marker_latency``), exactly what it sees on the robot. Errors are
measured on the *true* pose: cross-track = distance to the path, sampled every control period.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from ara_mobile.diff_drive_sim import DiffDriveSim, SimParams
from ara_mobile.odometry import OdometryParams, WheelImuOdometry
from ara_mobile.paths import Path
from ara_mobile.pure_pursuit import PurePursuit, PurePursuitParams
from ara_mobile.tracker import MixedPidTracker, TrackerError, TrackerParams

CONTROLLERS = ("mixed_pid", "pure_pursuit")


@dataclass
class RunConfig:
    """Conditions of one run (units in brackets)."""

    speed: float = 0.1  # [m/s] cruise speed
    seed: int = 0
    noise: bool = True  # slip, lag, quantization, gyro noise on (SimParams defaults)
    control_rate: float = 50.0  # [Hz]
    marker_rate: float = 10.0  # [Hz] marker fixes (0: none, odometry only)
    marker_noise: float = 0.0015  # [m] std of a marker fix's position
    marker_yaw_noise: float = 0.004  # [rad]
    marker_latency: float = 0.05  # [s] image-to-fix delay
    time_limit: float | None = None  # [s] default: 3 x path length / speed + 20 s
    sim: SimParams | None = None  # plant override


@dataclass
class RunResult:
    """Metrics of one run (the ``ara-track-bench`` JSON) plus the recorded traces."""

    rms_cross_track_m: float
    max_cross_track_m: float
    final_error_m: float
    time_s: float
    completed: bool
    step_time_us: float = 0.0
    trajectory: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    commands: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    def metrics(self) -> dict:
        """The five benchmark keys, JSON-ready."""
        return {
            "rms_cross_track_m": round(self.rms_cross_track_m, 6),
            "max_cross_track_m": round(self.max_cross_track_m, 6),
            "final_error_m": round(self.final_error_m, 6),
            "time_s": round(self.time_s, 3),
            "completed": bool(self.completed),
        }


def make_controller(name: str, speed: float, track_width: float):
    """A controller by name, with the robot's track width."""
    if name == "mixed_pid":
        return MixedPidTracker(TrackerParams(track_width=track_width))
    if name == "pure_pursuit":
        return PurePursuit(PurePursuitParams(track_width=track_width))
    raise TrackerError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")


def run_tracking(
    path: Path,
    controller="mixed_pid",
    config: RunConfig | None = None,
    *,
    start_pose: tuple[float, float, float] | None = None,
) -> RunResult:
    """Drive ``path`` closed-loop; the robot starts at the first point facing the second.

    ``start_pose`` overrides the start pose (x, y, yaw), e.g. off the path, for tests of
    convergence from an offset; the odometry starts there too (the robot knows where it is).
    """
    cfg = config or RunConfig()
    sim_p = cfg.sim or (SimParams() if cfg.noise else SimParams.ideal())
    ctrl = make_controller(controller, cfg.speed, sim_p.track_width) if isinstance(controller, str) else controller
    p0 = path.start
    yaw0 = math.atan2(path.points[1][1] - p0[1], path.points[1][0] - p0[0])
    sx, sy, syaw = start_pose if start_pose is not None else (p0[0], p0[1], yaw0)
    sim = DiffDriveSim(sim_p, x=sx, y=sy, yaw=syaw, seed=cfg.seed)
    odo = WheelImuOdometry(
        OdometryParams(wheel_radius=sim_p.wheel_radius, track_width=sim_p.track_width), x=sx, y=sy, yaw=syaw
    )
    odo.localized = True  # the run starts from a known pose; fixes are then gated corrections
    rng = np.random.default_rng(cfg.seed + 7919)
    ctrl.set_path(path, cfg.speed)
    dt = 1.0 / cfg.control_rate
    limit = cfg.time_limit if cfg.time_limit is not None else 3.0 * path.length / cfg.speed + 20.0
    marker_period = 1.0 / cfg.marker_rate if cfg.marker_rate > 0 else math.inf
    next_marker = marker_period
    pending: deque = deque()  # (deliver_time, stamp, x, y, yaw)
    traj = []
    cmds = []
    step_ns = 0
    steps = 0
    done = False
    t = 0.0
    odo.update_gyro(0.0, sim.gyro())
    odo.update_wheels(0.0, *sim.encoders())
    while t < limit:
        traj.append(sim.pose)
        if t >= next_marker - 1e-9:
            noise = cfg.noise
            mx = sim.x + (rng.normal(0.0, cfg.marker_noise) if noise else 0.0)
            my = sim.y + (rng.normal(0.0, cfg.marker_noise) if noise else 0.0)
            myaw = sim.yaw + (rng.normal(0.0, cfg.marker_yaw_noise) if noise else 0.0)
            pending.append((t + cfg.marker_latency, t, mx, my, myaw))
            next_marker += marker_period
        while pending and pending[0][0] <= t + 1e-9:
            _, stamp, mx, my, myaw = pending.popleft()
            odo.correct(stamp, mx, my, myaw)
        t0 = time.perf_counter_ns()
        out = ctrl.step(odo.x, odo.y, odo.yaw, dt)
        step_ns += time.perf_counter_ns() - t0
        steps += 1
        if out.done:
            done = True
            sim.command_wheels(0.0, 0.0)
            break
        sim.command_wheels(out.v_left, out.v_right)
        cmds.append((out.v, out.omega))
        sim.step(dt)
        t += dt
        odo.update_gyro(t, sim.gyro())
        odo.update_wheels(t, *sim.encoders())
    traj_a = np.array(traj)
    xt = path.distance(traj_a[:, :2])
    final = float(np.hypot(sim.x - path.end[0], sim.y - path.end[1]))
    return RunResult(
        rms_cross_track_m=float(np.sqrt(np.mean(xt**2))),
        max_cross_track_m=float(np.max(xt)),
        final_error_m=final,
        time_s=t,
        completed=bool(done),
        step_time_us=step_ns / max(steps, 1) / 1000.0,
        trajectory=traj_a,
        commands=np.array(cmds) if cmds else np.zeros((0, 2)),
    )
