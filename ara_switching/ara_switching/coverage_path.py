"""The coverage path the robot follows in mobile transformation (paper Sec. III-C, Fig. 9).

The paper's robot "moves both in x- and y-directions" over the steel to inspect it; the path it
followed is not given. A boustrophedon (lawn-mower) sweep is the standard coverage path for a
rectangle: lanes along the robot's x axis, ``lane_spacing`` apart (the camera footprint width),
joined by short turns. Points are spaced ``step`` apart so that the tracker's discrete set points
(the paper's "discrete tracking positions") are evenly spread.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class PathError(ValueError):
    """Bad coverage-path geometry or pose."""


@dataclass(frozen=True)
class CoverageSpec:
    """A rectangle ahead of and to the left of the start pose, swept in lanes."""

    length: float = 1.0  # [m] along the start pose's x
    width: float = 0.5  # [m] along y (to the left); 0 = a single straight lane
    lane_spacing: float = 0.25  # [m]
    step: float = 0.05  # [m] between path points

    def validate(self) -> "CoverageSpec":
        for name, lo in (("length", 1e-3), ("width", 0.0), ("lane_spacing", 1e-3), ("step", 1e-3)):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v < lo or v > 1000.0:
                raise PathError(f"{name} must be in [{lo}, 1000] m, got {v!r}")
        if self.step > self.length:
            raise PathError(f"step ({self.step} m) must not exceed length ({self.length} m)")
        return self


def _segment(a: np.ndarray, b: np.ndarray, step: float) -> np.ndarray:
    n = max(1, int(math.ceil(np.linalg.norm(b - a) / step)))
    t = np.linspace(0.0, 1.0, n + 1)[1:, None]
    return a + t * (b - a)


def coverage_path(spec: CoverageSpec, x0: float = 0.0, y0: float = 0.0, yaw0: float = 0.0) -> np.ndarray:
    """Boustrophedon waypoints (N x 3: x, y, yaw) in the frame of the start pose (x0, y0, yaw0).

    The first point is the start position itself; yaw is the direction of travel at each point.
    """
    spec.validate()
    for name, v in (("x0", x0), ("y0", y0), ("yaw0", yaw0)):
        if not math.isfinite(v):
            raise PathError(f"start pose {name} must be finite, got {v!r}")
    lanes = int(math.floor(spec.width / spec.lane_spacing + 1e-9)) + 1
    corners = []
    for i in range(lanes):
        y = i * spec.lane_spacing
        ends = [(0.0, y), (spec.length, y)] if i % 2 == 0 else [(spec.length, y), (0.0, y)]
        corners.extend(ends)
    corners_arr = np.asarray(corners, dtype=float)
    pts = [corners_arr[:1]]
    for a, b in zip(corners_arr[:-1], corners_arr[1:]):
        pts.append(_segment(a, b, spec.step))
    local = np.vstack(pts)
    d = np.diff(local, axis=0)
    yaw_local = np.arctan2(d[:, 1], d[:, 0])
    yaw_local = np.concatenate([yaw_local[:1], yaw_local])
    c, s = math.cos(yaw0), math.sin(yaw0)
    xy = local @ np.array([[c, s], [-s, c]]) + np.array([x0, y0])
    yaw = np.arctan2(np.sin(yaw_local + yaw0), np.cos(yaw_local + yaw0))
    return np.column_stack([xy, yaw])


def remaining_path(
    path: np.ndarray, x: float, y: float, start_index: int = 0, window: int = 200
) -> tuple[int, np.ndarray]:
    """The rest of ``path`` from the point nearest (x, y) at or after ``start_index``.

    The search only looks ``window`` points ahead, so a path that passes near itself (adjacent
    lanes) never jumps a lane; the index is monotonic across calls. Returns (index, path[index:]).
    """
    if path.ndim != 2 or path.shape[0] == 0 or path.shape[1] < 2:
        raise PathError(f"path must be a non-empty N x 2+ array, got shape {path.shape}")
    if not (math.isfinite(x) and math.isfinite(y)):
        raise PathError(f"position must be finite, got ({x!r}, {y!r})")
    start = min(max(0, int(start_index)), path.shape[0] - 1)
    seg = path[start:start + window, :2]
    i = start + int(np.argmin(np.hypot(seg[:, 0] - x, seg[:, 1] - y)))
    return i, path[i:]
