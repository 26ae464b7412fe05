"""Inverse kinematics for a foot pose: bounded damped Newton with random restarts, free-yaw mode.

Why not the lab's KDL solver: a single-seed Newton-Raphson on this chain fails on most poses (the
chain is rank 5 wherever J2 = J5 = 0, and the limits of J1/J3/J4 are narrow), and MoveIt's answer was to
try again. Here, as in TRAC-IK's KDL-RR, every iteration is clamped to the joint limits and a stuck or
slow solve restarts from a random seed until a wall-clock budget runs out.

The iteration is Levenberg-Marquardt with error-dependent damping (Sugihara 2011):
``(J^T J + (|e|^2/2 + eps) I) dq = J^T e``, which stays well-conditioned at the rank-5 configurations.

Free-yaw mode: for a foot on a surface the yaw about the surface normal is often not reachable exactly
(sideways offset and yaw are coupled on this chain), so the rotation error's component about the
target's z axis is ignored up to ``yaw_tolerance``. The foot rectangle is symmetric, so the target turned
by 180 deg about its normal is accepted as the same foothold (``accept_flip``).
"""

from __future__ import annotations

import math
import random
import time
from dataclasses import dataclass

import numpy as np

from .fast_kinematics import FastChain
from .robot_model import ArmModel, make_transform


class IKError(RuntimeError):
    """No IK solution was found within the budget."""


@dataclass
class IKResult:
    """One IK solution and what it cost."""

    q: np.ndarray
    position_error: float  # [m]
    rotation_error: float  # [rad] after the free-yaw projection
    yaw_deviation: float  # [rad] rotation about the target normal left over (0 in exact mode)
    iterations: int
    restarts: int
    time_s: float
    flipped: bool  # solved for the target turned 180 deg about its normal


def _flip_target(target: np.ndarray) -> np.ndarray:
    """The target turned by 180 deg about its own z axis (the same foothold for a symmetric foot)."""
    rz = np.diag([-1.0, -1.0, 1.0])
    out = target.copy()
    out[:3, :3] = target[:3, :3] @ rz
    return out


def _log_error(Rt, R):
    """World-frame rotation vector of Rt * R^T (both 9-tuples, row-major)."""
    # E = Rt R^T
    e00 = Rt[0] * R[0] + Rt[1] * R[1] + Rt[2] * R[2]
    e01 = Rt[0] * R[3] + Rt[1] * R[4] + Rt[2] * R[5]
    e02 = Rt[0] * R[6] + Rt[1] * R[7] + Rt[2] * R[8]
    e10 = Rt[3] * R[0] + Rt[4] * R[1] + Rt[5] * R[2]
    e11 = Rt[3] * R[3] + Rt[4] * R[4] + Rt[5] * R[5]
    e12 = Rt[3] * R[6] + Rt[4] * R[7] + Rt[5] * R[8]
    e20 = Rt[6] * R[0] + Rt[7] * R[1] + Rt[8] * R[2]
    e21 = Rt[6] * R[3] + Rt[7] * R[4] + Rt[8] * R[5]
    e22 = Rt[6] * R[6] + Rt[7] * R[7] + Rt[8] * R[8]
    cos_a = max(-1.0, min(1.0, (e00 + e11 + e22 - 1.0) * 0.5))
    vx, vy, vz = e21 - e12, e02 - e20, e10 - e01
    s2 = math.sqrt(vx * vx + vy * vy + vz * vz)  # = 2 sin(a)
    a = math.atan2(0.5 * s2, cos_a)
    if s2 > 1e-6:
        k = a / s2
        return vx * k, vy * k, vz * k
    if cos_a > 0:  # tiny angle
        return 0.5 * vx, 0.5 * vy, 0.5 * vz
    # Near a half turn: the axis is the dominant column of (E + I) / 2.
    diag = ((e00 + 1) * 0.5, (e11 + 1) * 0.5, (e22 + 1) * 0.5)
    i = max(range(3), key=lambda n: diag[n])
    col = [(e00 + 1, e01 + e10, e02 + e20), (e01 + e10, e11 + 1, e12 + e21), (e02 + e20, e12 + e21, e22 + 1)][i]
    n = math.sqrt(sum(c * c for c in col)) or 1.0
    return col[0] / n * math.pi, col[1] / n * math.pi, col[2] / n * math.pi


class IKSolver:
    """Bounded multi-seed IK for the tip (moving foot's sole) pose.

    Args:
        model: the arm model.
        position_tolerance: [m] accepted position error.
        rotation_tolerance: [rad] accepted orientation error (after the free-yaw projection).
        max_iterations: iterations per seed before a restart. 12 measured best on 1500 random poses:
            converging seeds need a median of 8, and slow seeds are better restarted than continued
            (99.9th percentile of total iterations 550 at 12, 1360 at 30, 2660 at 60).
        timeout: [s] default budget of one ``solve``.
        clock: the clock of the budget: wall time (default) or e.g. ``time.process_time`` (CPU time, for
            benchmarks on a shared machine).
    """

    def __init__(
        self,
        model: ArmModel,
        position_tolerance: float = 1e-4,
        rotation_tolerance: float = 1e-3,
        max_iterations: int = 12,
        timeout: float = 0.05,
        clock=time.perf_counter,
    ):
        if position_tolerance <= 0 or rotation_tolerance <= 0 or max_iterations < 1 or timeout <= 0:
            raise ValueError("IK tolerances, iterations and timeout must be positive")
        self.model = model
        self.chain = FastChain(model)
        self.position_tolerance = position_tolerance
        self.rotation_tolerance = rotation_tolerance
        self.max_iterations = max_iterations
        self.timeout = timeout
        self.clock = clock
        self._lo = list(self.chain.lower)
        self._hi = list(self.chain.upper)
        self._mid = [0.5 * (a + b) for a, b in zip(self._lo, self._hi)]

    # ---- single-seed iteration ----------------------------------------------------------------
    def _iterate(self, target, q, yaw_tol, max_iter):
        """Damped Newton from ``q``; returns (q, pos_err, rot_err, yaw_dev, iterations, converged)."""
        Rt = tuple(float(v) for v in target[:3, :3].ravel())
        tx, ty, tz = (float(v) for v in target[:3, 3])
        nx, ny, nz = Rt[2], Rt[5], Rt[8]  # target z axis (the surface normal) in the base frame
        lo, hi, dof = self._lo, self._hi, self.chain.dof
        ptol, rtol = self.position_tolerance, self.rotation_tolerance
        fkj = self.chain.fk_jacobian
        eye = np.eye(dof)
        best = None
        for it in range(max_iter + 1):
            R, p, J = fkj(q)
            ex, ey, ez = tx - p[0], ty - p[1], tz - p[2]
            wx, wy, wz = _log_error(Rt, R)
            yaw = wx * nx + wy * ny + wz * nz
            if yaw_tol > 0.0:
                # Drop the part of the error about the normal that the tolerance allows.
                keep = yaw - max(-yaw_tol, min(yaw_tol, yaw))
                wx -= nx * (yaw - keep)
                wy -= ny * (yaw - keep)
                wz -= nz * (yaw - keep)
            perr = math.sqrt(ex * ex + ey * ey + ez * ez)
            rerr = math.sqrt(wx * wx + wy * wy + wz * wz)
            if perr < ptol and rerr < rtol:
                return q, perr, rerr, abs(yaw), it, True
            err2 = ex * ex + ey * ey + ez * ez + wx * wx + wy * wy + wz * wz
            if best is None or err2 < best[0]:
                best = (err2, q, perr, rerr, abs(yaw))
            if it == max_iter:
                break
            Jm = np.array(J)  # dof x 6 (rows = joints)
            e = np.array((ex, ey, ez, wx, wy, wz))
            a = Jm @ Jm.T
            a += eye * (0.5 * err2 + 1e-6)
            dq = np.linalg.solve(a, Jm @ e)
            q = [min(hi[i], max(lo[i], q[i] + float(dq[i]))) for i in range(dof)]
        _, q, perr, rerr, yaw = best
        return q, perr, rerr, yaw, max_iter, False

    # ---- public API ---------------------------------------------------------------------------------
    def solve(
        self,
        target: np.ndarray,
        seed=None,
        *,
        yaw_tolerance: float = 0.0,
        accept_flip: bool = True,
        timeout: float | None = None,
        rng: random.Random | None = None,
    ) -> IKResult:
        """One solution for the 4x4 ``target`` (tip pose in the base frame), within the joint limits.

        The first attempt starts at ``seed`` (e.g. the current joints; default: mid-range), later ones at
        random joint vectors, until ``timeout`` [s]. Raises IKError when none converged.
        """
        target = np.asarray(target, dtype=float)
        if target.shape != (4, 4) or not np.all(np.isfinite(target)):
            raise ValueError("IK target must be a finite 4x4 transform")
        if yaw_tolerance < 0:
            raise ValueError(f"yaw_tolerance {yaw_tolerance} < 0")
        rng = rng or random.Random()
        budget = self.timeout if timeout is None else timeout
        t0 = self.clock()
        targets = [target, _flip_target(target)] if accept_flip else [target]
        q0 = list(self._mid) if seed is None else [float(v) for v in self.model.clamp(np.asarray(seed, float))]
        restarts = 0
        iters = 0
        while True:
            # Solve for whichever foothold variant the seed's foot is closer to.
            k = 0
            if len(targets) > 1:
                R, _ = self.chain.fk(q0)
                k = 0 if _rot_dist(targets[0], R) <= _rot_dist(targets[1], R) else 1
            q, perr, rerr, yaw, n, ok = self._iterate(targets[k], q0, yaw_tolerance, self.max_iterations)
            iters += n
            if ok:
                return IKResult(
                    np.array(q),
                    perr,
                    rerr,
                    yaw if yaw_tolerance > 0 else 0.0,
                    iters,
                    restarts,
                    self.clock() - t0,
                    k == 1,
                )
            if self.clock() - t0 > budget:
                raise IKError(
                    f"no IK solution in {budget * 1e3:.0f} ms ({restarts + 1} seeds; best position error "
                    f"{perr * 1e3:.1f} mm, rotation error {math.degrees(rerr):.1f} deg)"
                )
            restarts += 1
            q0 = [rng.uniform(a, b) for a, b in zip(self._lo, self._hi)]

    def solve_many(
        self,
        target: np.ndarray,
        count: int,
        seed=None,
        *,
        yaw_tolerance: float = 0.0,
        accept_flip: bool = True,
        timeout: float = 0.2,
        min_distance: float = 0.1,
        rng: random.Random | None = None,
        accept=None,
        patience: int = 8,
    ) -> list[IKResult]:
        """Up to ``count`` distinct solutions (pairwise joint distance >= ``min_distance`` [rad]).

        ``accept(q) -> bool`` filters solutions (e.g. collision-free, approach feasible) before they
        count. Stops after ``timeout`` [s] or ``patience`` solves in a row that brought nothing new (an
        exact foothold of this chain has only a few distinct solutions: searching on would only find
        them again). Returns the solutions found (possibly none).
        """
        rng = rng or random.Random()
        t0 = self.clock()
        out: list[IKResult] = []
        seen: list[np.ndarray] = []  # every distinct solution, accepted or not
        first = True
        idle = 0
        while len(out) < count and idle < patience:
            left = timeout - (self.clock() - t0)
            if left <= 0:
                break
            idle += 1
            try:
                res = self.solve(
                    target,
                    seed if first else [rng.uniform(a, b) for a, b in zip(self._lo, self._hi)],
                    yaw_tolerance=yaw_tolerance,
                    accept_flip=accept_flip,
                    timeout=min(left, self.timeout),
                    rng=rng,
                )
            except IKError:
                first = False
                continue
            first = False
            if any(np.linalg.norm(res.q - o) < min_distance for o in seen):
                continue
            seen.append(res.q)
            idle = 0
            if accept is not None and not accept(res.q):
                continue
            out.append(res)
        return out


def select_solution(solutions: list[IKResult], current, clearance=None, clearance_weight: float = 2.0):
    """The solution closest to ``current`` in joint space, rewarded for clearance.

    ``clearance(q) -> float`` [m] (e.g. the smallest distance to the environment); a solution's cost is
    ``|q - current| - clearance_weight * min(clearance, 0.1)``: beyond 10 cm more clearance buys nothing.
    """
    if not solutions:
        raise IKError("no IK solutions to choose from")
    cur = np.asarray(current, dtype=float)

    def cost(s):
        c = float(np.linalg.norm(s.q - cur))
        if clearance is not None:
            c -= clearance_weight * min(float(clearance(s.q)), 0.1)
        return c

    return min(solutions, key=cost)


def _rot_dist(target: np.ndarray, R) -> float:
    Rt = target[:3, :3]
    tr = sum(Rt[i, j] * R[3 * i + j] for i in range(3) for j in range(3))
    return -tr  # larger trace of Rt^T R = smaller angle


class NewtonIK:
    """The baseline: single-seed Newton-Raphson with joint-limit clamping, as KDL's ChainIkSolverPos_NR_JL.

    ``q += pinv(J) e`` (SVD pseudo-inverse), clamped to the limits, up to ``max_iterations``; one seed
    (the mid-range of the limits, like TRAC-IK's benchmark nominal), no restarts.
    """

    def __init__(
        self,
        model: ArmModel,
        position_tolerance: float = 1e-4,
        rotation_tolerance: float = 1e-3,
        max_iterations: int = 100,
    ):
        self.model = model
        self.chain = FastChain(model)
        self.position_tolerance = position_tolerance
        self.rotation_tolerance = rotation_tolerance
        self.max_iterations = max_iterations

    def solve(self, target: np.ndarray, seed=None) -> np.ndarray:
        """Joint vector reaching ``target`` or IKError."""
        Rt = tuple(float(v) for v in target[:3, :3].ravel())
        t = target[:3, 3]
        lo, hi = self.model.lower, self.model.upper
        q = 0.5 * (lo + hi) if seed is None else np.asarray(seed, float).copy()
        for _ in range(self.max_iterations):
            R, p, J = self.chain.fk_jacobian(q.tolist())
            e = np.empty(6)
            e[:3] = t - p
            e[3:] = _log_error(Rt, R)
            if np.linalg.norm(e[:3]) < self.position_tolerance and np.linalg.norm(e[3:]) < self.rotation_tolerance:
                return q
            q = np.clip(q + np.linalg.pinv(np.array(J).T, rcond=1e-5) @ e, lo, hi)
        raise IKError("Newton IK did not converge")


def pose_error(model: ArmModel, q, target: np.ndarray, accept_flip: bool = True) -> tuple[float, float]:
    """(position error [m], orientation error [rad]) of FK(q) against ``target`` (or its 180 deg twin)."""
    t = model.fk(np.asarray(q, float))
    perr = float(np.linalg.norm(t[:3, 3] - target[:3, 3]))
    cands = [target, _flip_target(target)] if accept_flip else [target]
    rerr = min(_angle(c[:3, :3].T @ t[:3, :3]) for c in cands)
    return perr, rerr


def _angle(r: np.ndarray) -> float:
    return math.acos(max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0)))


__all__ = ["IKError", "IKResult", "IKSolver", "NewtonIK", "select_solution", "pose_error", "make_transform"]
