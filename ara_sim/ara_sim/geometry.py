"""Small exact 2-D/3-D geometry used by the world, the camera and the robot plant.

Quaternions are (x, y, z, w), the ROS order. Homogeneous transforms are 4x4 numpy arrays;
``T_a_b`` maps points of frame b into frame a (p_a = T_a_b @ p_b); the quaternion and transform
helpers are :mod:`ara_common.transforms`, re-exported here for the simulator's modules.
"""

from __future__ import annotations

import numpy as np
from ara_common.transforms import TransformError, invert_transform, make_transform, matrix_to_quat, quat_to_matrix


# Quaternions and rigid transforms are ara_common's (one validation rule for the whole stack);
# GeometryError is its TransformError, so a bad quaternion and a bad polygon are caught alike.
GeometryError = TransformError


def extrinsic_transform(translation, rotation) -> np.ndarray:
    """T_base_cam of the ``camera_to_base`` parameters: p_base = R(rotation) p_cam + translation."""
    t = np.asarray(translation, dtype=float).reshape(-1)
    if t.shape != (3,) or not np.all(np.isfinite(t)):
        raise GeometryError(f"camera_to_base.translation must be 3 finite numbers [m], got {t.tolist()}")
    return make_transform(quat_to_matrix(rotation), t)


def yaw_pitch_camera_rotation(pitch_down_deg: float, yaw_deg: float = 0.0) -> np.ndarray:
    """Rotation camera-optical -> base of a camera looking along base +x (yawed), pitched down.

    Optical frame: z forward, x right, y down. Handy to write extrinsics in configs and tests.
    """
    r0 = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    p = np.radians(pitch_down_deg)
    ry = np.array([[np.cos(p), 0.0, np.sin(p)], [0.0, 1.0, 0.0], [-np.sin(p), 0.0, np.cos(p)]])
    y = np.radians(yaw_deg)
    rz = np.array([[np.cos(y), -np.sin(y), 0.0], [np.sin(y), np.cos(y), 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ r0


def points_in_rings(points: np.ndarray, rings: list[np.ndarray]) -> np.ndarray:
    """Even-odd point-in-polygon test of 2-D ``points`` (N, 2) against several closed rings.

    With an outer ring and non-overlapping holes inside it, even-odd over all their edges is
    exactly "inside the outer ring and in no hole". Points exactly on an edge count as inside on
    the lower/left edges and outside on the upper/right ones (the usual half-open convention),
    so that two surfaces sharing an edge never both claim a point.
    """
    pts = np.asarray(points)
    inside = np.zeros(len(pts), dtype=bool)
    for ring in rings:
        a = np.asarray(ring, dtype=pts.dtype if pts.dtype.kind == "f" else float)
        # A closed ring changes the parity only of points inside its bounding box (a ray from
        # a point outside it crosses the ring an even number of times): test only those.
        lo, hi = a.min(axis=0), a.max(axis=0)
        box = (pts[:, 0] >= lo[0]) & (pts[:, 0] <= hi[0]) & (pts[:, 1] >= lo[1]) & (pts[:, 1] <= hi[1])
        sel = np.nonzero(box)[0]
        if sel.size == 0:
            continue
        x = pts[sel, 0:1]
        y = pts[sel, 1:2]
        b = np.roll(a, -1, axis=0)
        ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
        # The edge straddles the horizontal line through the point (half-open in y) ...
        straddle = (ay <= y) != (by <= y)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = ax + (y - ay) * (bx - ax) / (by - ay)
        # ... and crosses it to the right of the point.
        crossing = straddle & (x < x_cross)
        inside[sel] ^= (np.count_nonzero(crossing, axis=1) % 2).astype(bool)
    return inside


def polygon_area(ring: np.ndarray) -> float:
    """Signed area (shoelace): positive for a counter-clockwise ring."""
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _segments_cross(p1, p2, q1, q2) -> bool:
    """True when the closed segments p1p2 and q1q2 intersect (touching counts)."""

    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return 0 if abs(v) < 1e-15 else (1 if v > 0 else -1)

    def on_seg(a, b, c):
        return (
            min(a[0], b[0]) - 1e-12 <= c[0] <= max(a[0], b[0]) + 1e-12
            and min(a[1], b[1]) - 1e-12 <= c[1] <= max(a[1], b[1]) + 1e-12
        )

    o1, o2, o3, o4 = orient(p1, p2, q1), orient(p1, p2, q2), orient(q1, q2, p1), orient(q1, q2, p2)
    if o1 != o2 and o3 != o4:
        return True
    return (
        (o1 == 0 and on_seg(p1, p2, q1))
        or (o2 == 0 and on_seg(p1, p2, q2))
        or (o3 == 0 and on_seg(q1, q2, p1))
        or (o4 == 0 and on_seg(q1, q2, p2))
    )


def self_intersection(ring: np.ndarray) -> tuple[int, int] | None:
    """The first pair of non-adjacent edges (i, j) of a closed ring that intersect, or None."""
    n = len(ring)
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue  # adjacent edges share a vertex
            if _segments_cross(ring[i], ring[(i + 1) % n], ring[j], ring[(j + 1) % n]):
                return i, j
    return None


def rings_cross(a: np.ndarray, b: np.ndarray) -> tuple[int, int] | None:
    """The first pair of edges (i of a, j of b) of two closed rings that intersect, or None."""
    for i in range(len(a)):
        for j in range(len(b)):
            if _segments_cross(a[i], a[(i + 1) % len(a)], b[j], b[(j + 1) % len(b)]):
                return i, j
    return None


def circle_ring(center2d, radius: float, segments: int = 32) -> np.ndarray:
    """A counter-clockwise regular polygon approximating a circle (vertices on the circle)."""
    ang = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    c = np.asarray(center2d, dtype=float)
    return np.stack([c[0] + radius * np.cos(ang), c[1] + radius * np.sin(ang)], axis=1)


__all__ = [
    "GeometryError",
    "circle_ring",
    "extrinsic_transform",
    "invert_transform",
    "make_transform",
    "matrix_to_quat",
    "points_in_rings",
    "polygon_area",
    "quat_to_matrix",
    "rings_cross",
    "self_intersection",
    "yaw_pitch_camera_rotation",
]
