"""Shapes with known answers for the foothold tests (foot 0.24 x 0.28 m)."""

from __future__ import annotations

import math

import numpy as np

from ara_perception.synthetic import Shape

L, W = 0.24, 0.28

# name -> (shape, feasible)
SHAPES = {
    "plate": (Shape([(0, 0, 0.40, 0.45)]), True),
    "narrow_plate": (Shape([(0, 0, 0.22, 0.5)]), False),
    "flange": (Shape([(0, 0, 1.0, 0.12)]), False),
    "L_thin": (Shape([(0, 0, 0.6, 0.2), (0, 0, 0.2, 0.6)]), False),
    "L_wide_arm": (Shape([(0, 0, 0.6, 0.34), (0, 0, 0.2, 0.6)]), True),
    "T_thin": (Shape([(0, 0.45, 0.6, 0.6), (0.225, 0, 0.375, 0.6)]), False),
    "hole_big": (Shape([(0, 0, 0.5, 0.5)], circles=[(0.25, 0.25, 0.08)]), False),
    "hole_small_big_plate": (Shape([(0, 0, 0.7, 0.7)], circles=[(0.35, 0.35, 0.06)]), True),
    "notch_deep": (Shape([(0, 0, 0.5, 0.45)], cutouts=[(0.2, -0.1, 0.3, 0.3)]), False),
    "notch_room": (Shape([(0, 0, 0.7, 0.45)], cutouts=[(0.3, -0.1, 0.4, 0.3)]), True),
    "gap_two_plates": (Shape([(0, 0, 0.2, 0.5), (0.23, 0, 0.43, 0.5)]), False),
}


def sample_uv(
    shape: Shape, rng: np.random.Generator, spacing: float = 0.002, dropout: float = 0.02, yaw: float = 0.0
) -> np.ndarray:
    """Jittered grid samples of a shape (plane coordinates), rotated by ``yaw``."""
    u0, v0, u1, v1 = shape.bounds()
    uu, vv = np.meshgrid(np.arange(u0, u1 + 1e-9, spacing), np.arange(v0, v1 + 1e-9, spacing))
    uv = np.stack([uu.ravel(), vv.ravel()], 1) + rng.uniform(-spacing / 2, spacing / 2, (uu.size, 2))
    uv = uv[shape.contains(uv)]
    uv = uv[rng.random(len(uv)) >= dropout]
    c, s = math.cos(yaw), math.sin(yaw)
    return uv @ np.array([[c, s], [-s, c]])


def unrotate(uv: np.ndarray, yaw: float) -> np.ndarray:
    c, s = math.cos(-yaw), math.sin(-yaw)
    return np.atleast_2d(uv) @ np.array([[c, s], [-s, c]])
