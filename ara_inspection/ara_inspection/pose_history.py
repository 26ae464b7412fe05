"""The robot pose at an image's capture time, from a short history of odometry.

An image is inspected some tens of milliseconds after it was taken, and the robot keeps driving:
tagging a defect with the *latest* odometry would misplace it by speed x latency. The history
keeps the last few seconds of (stamp, pose) and answers the pose at a given stamp: interpolated
between the two odometry samples around it when they are close together (position linearly,
orientation by normalised linear interpolation of the quaternions), or the nearest sample when
the stamp is just outside the history or inside a gap in the odometry. Nothing is returned when
no sample lies within ``tolerance`` of the stamp: a defect with no position is reported as such
(``robot_pose_valid = false``), never with a stale one.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass


class PoseHistoryError(ValueError):
    """Bad history settings or a non-finite pose/stamp."""


@dataclass(frozen=True)
class StampedPose:
    """Position [m] and unit quaternion (x, y, z, w) at time ``t`` [s]."""

    t: float
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]


def _nlerp(q0, q1, a: float) -> tuple[float, float, float, float]:
    dot = sum(x * y for x, y in zip(q0, q1))
    if dot < 0.0:  # take the short way round
        q1 = tuple(-v for v in q1)
    q = [x + a * (y - x) for x, y in zip(q0, q1)]
    n = math.sqrt(sum(v * v for v in q)) or 1.0
    return tuple(v / n for v in q)


class PoseHistory:
    """Recent odometry poses, queried by time.

    Args:
        horizon_s: how much history is kept [s].
        tolerance_s: the largest gap between the query time and an odometry sample that still
            gives a pose [s].
    """

    def __init__(self, horizon_s: float = 5.0, tolerance_s: float = 0.25):
        self.horizon_s = horizon_s
        self.tolerance_s = tolerance_s
        self.validate()
        self._t: list[float] = []
        self._p: list[StampedPose] = []

    def validate(self) -> None:
        if not (math.isfinite(self.horizon_s) and self.horizon_s > 0):
            raise PoseHistoryError(f"horizon_s must be > 0, got {self.horizon_s}")
        if not (math.isfinite(self.tolerance_s) and self.tolerance_s >= 0):
            raise PoseHistoryError(f"tolerance_s must be >= 0, got {self.tolerance_s}")

    def __len__(self) -> int:
        return len(self._p)

    def add(self, t: float, position, orientation) -> None:
        """Add one odometry sample (out-of-order samples are inserted in order).

        Raises:
            PoseHistoryError: a non-finite stamp, position or orientation, or a zero quaternion.
        """
        vals = [t, *position, *orientation]
        if not all(math.isfinite(v) for v in vals):
            raise PoseHistoryError(f"non-finite odometry sample at t={t}: {position}, {orientation}")
        n = math.sqrt(sum(v * v for v in orientation))
        if n < 1e-9:
            raise PoseHistoryError(f"zero quaternion in the odometry sample at t={t}")
        sp = StampedPose(float(t), tuple(float(v) for v in position), tuple(float(v) / n for v in orientation))
        i = bisect.bisect_right(self._t, sp.t)
        self._t.insert(i, sp.t)
        self._p.insert(i, sp)
        cut = bisect.bisect_left(self._t, self._t[-1] - self.horizon_s)
        if cut:
            del self._t[:cut]
            del self._p[:cut]

    def at(self, t: float) -> StampedPose | None:
        """The pose at time ``t``, or ``None`` when no sample is within ``tolerance_s`` of it."""
        if not self._p or not math.isfinite(t):
            return None
        i = bisect.bisect_left(self._t, t)
        before = self._p[i - 1] if i > 0 else None
        after = self._p[i] if i < len(self._p) else None
        if before is not None and after is not None and after.t - before.t <= 2.0 * self.tolerance_s:
            span = after.t - before.t
            a = 0.0 if span <= 0 else (t - before.t) / span
            pos = tuple(x + a * (y - x) for x, y in zip(before.position, after.position))
            return StampedPose(t, pos, _nlerp(before.orientation, after.orientation, a))
        # Outside the history, or inside a gap in the odometry: the nearest sample, if close enough
        # (interpolating across a long gap would invent a path the robot may not have taken).
        cands = [p for p in (before, after) if p is not None]
        near = min(cands, key=lambda p: abs(t - p.t))
        if abs(t - near.t) > self.tolerance_s:
            return None
        return StampedPose(t, near.position, near.orientation)
