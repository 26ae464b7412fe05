"""Algorithm 2 (``area.method: paper``): the paper's area check and foot pose, corrected.

Corrections to the printed pseudo-code (each one would make the rectangle wrong):

* ``e_y = e_x x e_y`` is circular: the intended axis is ``e_y = e_z x e_x`` (right-handed,
  in the plane).  ``e_x = N_i - C`` is also projected onto the plane, so the frame is
  orthonormal even when the boundary point lies off the fitted plane (noise).
* ``k_w = w / |e_x| * e_y`` gives a rectangle of width 2w and ``k_l = b / |e_y| * e_x`` uses an
  undefined ``b``: with unit axes the half-width offset is ``(w/2) e_y`` and the length offset
  ``l e_x``.
* ``R1 + k_l`` extends the rectangle *outward* (``e_x`` points from the centroid to the edge):
  the far corners are ``R - k_l``, so the rectangle extends inward from the boundary point.
* ``d_r = ||d_r, C||`` means ``||r - C||``; ``d_Q`` is the mean distance of the m neighbours to
  the centroid.
* The position ``(x, y - l/4, z)`` shifts along the camera's y axis whatever the plane's
  orientation; the foot centre is the rectangle's centroid, so no shift is applied.

The check itself is kept as published (the benchmark shows why it is unsafe on non-convex
surfaces: it only compares distances to the centroid, assuming a star-shaped outline).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .geometry import frame_from_axes


class AreaError(ValueError):
    """Bad input to the area check (too few boundary points, bad sizes)."""


@dataclass
class FootPlacement:
    """A foot rectangle on a plane (frame of the inputs)."""

    position: np.ndarray  # (3,) centre of the rectangle
    rotation: np.ndarray  # (3, 3) columns x (along length), y, z (normal)
    corners: np.ndarray  # (4, 3)
    clearance: float = float("nan")  # [m] distance to the surface edge (NaN: unknown)


def rectangle_corners(center: np.ndarray, rotation: np.ndarray, length: float, width: float) -> np.ndarray:
    """The 4 corners (cyclic order) of a ``length`` x ``width`` rectangle."""
    x = rotation[:, 0] * (length / 2)
    y = rotation[:, 1] * (width / 2)
    return np.stack([center + x + y, center - x + y, center - x - y, center + x - y])


def paper_area_check(
    boundary: np.ndarray,
    centroid: np.ndarray,
    normal: np.ndarray,
    length: float,
    width: float,
    tolerance: float,
    candidates: int = 5,
    neighbors: int = 3,
) -> tuple[FootPlacement | None, list[np.ndarray]]:
    """Algorithm 2 with the corrections above.

    Args:
        boundary: ``(b, 3)`` boundary points B_s (Algorithm 1).
        centroid, normal: the plane's centroid C and unit normal n.
        length, width: foot rectangle l x w [m]; tolerance: t; candidates: n; neighbors: m.

    Returns:
        ``(placement or None, rectangles tried)``; each tried rectangle is its ``(8, 3)`` point
        set R (4 corners + 4 mid-points), for visualisation.
    """
    b = np.asarray(boundary, dtype=np.float64)
    if b.ndim != 2 or b.shape[1] != 3 or b.shape[0] < max(neighbors, 1):
        raise AreaError(f"need at least {max(neighbors, 1)} boundary points, got {b.shape}")
    c = np.asarray(centroid, dtype=np.float64)
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    m = min(neighbors, b.shape[0])
    tree = cKDTree(b)
    d_b = np.linalg.norm(b - c, axis=1)
    order = np.argsort(d_b)[:candidates]
    tried: list[np.ndarray] = []
    for i in order:
        ex = b[i] - c
        ex = ex - np.dot(ex, n) * n
        if np.linalg.norm(ex) < 1e-9:
            continue  # boundary point on the centroid: no direction
        rot = frame_from_axes(ex, n)
        exu, eyu = rot[:, 0], rot[:, 1]
        r1 = b[i] + (width / 2) * eyu
        r2 = b[i] - (width / 2) * eyu
        corners = np.stack([r1, r2, r2 - length * exu, r1 - length * exu])
        mids = (corners + np.roll(corners, -1, axis=0)) / 2
        rect = np.vstack([corners, mids])
        tried.append(rect)
        _, q = tree.query(rect, k=m)
        q = np.asarray(q).reshape(len(rect), m)
        d_r = np.linalg.norm(rect - c, axis=1)
        d_q = np.linalg.norm(b[q] - c, axis=2).mean(axis=1)
        ok = (d_r < d_q) | ((d_r - d_q) / np.maximum(d_r, 1e-12) < tolerance)
        if ok.all():
            center = rect[:4].mean(axis=0)
            # foot x axis along foot.length, pointing inward from the boundary point
            foot_rot = frame_from_axes(-exu, n)
            return FootPlacement(center, foot_rot, corners), tried
    return None, tried
