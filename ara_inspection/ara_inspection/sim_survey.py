"""A simulated survey: ara_sim's camera driven over a world, every frame through the map pipeline.

The world's painted rust polygons are the ground truth of :mod:`ara_inspection.defect_scoring`.
Used by the map test and ``bench/bench_defect_map.py``; needs ara_sim (a test dependency).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .defect_map import DefectMap, DefectMapParams
from .fiducials import MarkerMasker
from .defect_scoring import MapScore, TruthPatch, score_map
from .inspector import CorrosionInspector
from .mapping_pipeline import inspect_and_map
from .steel_registration import CameraModel, RegistrationError, RegistrationParams

#: The mission demo's camera mount (ara_bringup/config/sim): p_base = R p_cam + t.
MISSION_CAMERA = ([0.03, 0.0, 0.60], [-0.664463, 0.664463, -0.2418448, 0.2418448])


def truth_patches(world) -> list[TruthPatch]:
    """Every rust patch of an ara_sim ``World`` as a map-frame (= world-frame) outline."""
    out = []
    for s in world.surfaces:
        for k, patch in enumerate(s.rust):
            out.append(TruthPatch(name=f"{s.name}.rust[{k}]", ring=s.to_world(patch.ring)))
    return out


def on_steel_of(world, tolerance: float = 0.01):
    """``on_steel(points)`` for :func:`score_map`: points on some surface's steel of ``world``."""

    def on_steel(points: np.ndarray) -> np.ndarray:
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        hit = np.zeros(len(pts), bool)
        for s in world.surfaces:
            hit |= s.on_steel(pts, tolerance)
        return hit

    return on_steel


def drive_poses(world, start: float, stop: float, step: float, lateral: float = 0.0) -> list[np.ndarray]:
    """Base poses T_world_base straight ahead from the world's start pose (base x), every ``step`` [m]."""
    poses = []
    for x in np.arange(start, stop + 1e-9, step):
        T = world.T_world_start.copy()
        T[:3, 3] = T[:3, 3] + T[:3, 0] * x + T[:3, 1] * lateral
        poses.append(T)
    return poses


@dataclass
class SurveyResult:
    dmap: DefectMap
    score: MapScore
    frames: int
    refused: int
    seconds: float
    cpu_seconds: float
    background_rust_px: int = 0  # rust pixels left where the sim shows no steel (must be 0)
    frame_ms: list[float] = field(default_factory=list)


def survey(
    world,
    poses: list[np.ndarray],
    inspector: CorrosionInspector | None = None,
    registration: RegistrationParams | None = None,
    map_params: DefectMapParams | None = None,
    camera_mount=MISSION_CAMERA,
    seed: int = 0,
    pose_noise: float = 0.0,
    noise: bool = True,
    map_threshold: float = 0.7,
    markers: str = "DICT_4X4_50",
) -> SurveyResult:
    """Render a frame at each base pose, map them all, score against the world's rust.

    ``pose_noise`` [m]: a random-walk error (per frame, sigma) on the pose handed to the map,
    as odometry drifts; the camera renders from the true pose.
    """
    from ara_sim.camera import VirtualRgbdCamera
    from ara_sim.geometry import extrinsic_transform

    inspector = inspector or CorrosionInspector()
    registration = (registration or RegistrationParams()).validate()
    cam = VirtualRgbdCamera(world)
    k = cam.intrinsics
    camera = CameraModel(k.width, k.height, k.fx, k.fy, k.cx, k.cy)
    T_base_cam = extrinsic_transform(*camera_mount)
    rng = np.random.default_rng(seed)
    masker = MarkerMasker(markers) if markers else None
    dmap = DefectMap(map_params)
    drift = np.zeros(3)
    bg = 0
    ms = []
    t0, c0 = time.perf_counter(), time.process_time()
    for i, T in enumerate(poses):
        T_cam = T @ T_base_cam
        frame = cam.render(T_cam, rng, noise=noise)
        T_est = T_cam.copy()
        if pose_noise > 0:
            drift[:2] += rng.normal(0.0, pose_noise, 2)
            T_est[:3, 3] += drift
        f0 = time.perf_counter()
        try:
            mf = inspect_and_map(
                inspector,
                dmap,
                frame.rgb,
                frame.xyz,
                camera,
                T_est,
                float(i) * 0.2,
                registration,
                map_threshold=map_threshold,
                markers=masker,
            )
        except RegistrationError:
            continue
        ms.append((time.perf_counter() - f0) * 1000)
        bg += int(np.count_nonzero(mf.result.mask & (frame.surface_id < 0)))
    return SurveyResult(
        dmap=dmap,
        score=score_map(dmap, truth_patches(world), on_steel_of(world)),
        frames=len(poses),
        refused=dmap.frames_refused,
        seconds=time.perf_counter() - t0,
        cpu_seconds=time.process_time() - c0,
        background_rust_px=bg,
        frame_ms=ms,
    )
