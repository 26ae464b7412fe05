"""Scalar (pure-Python float) forward kinematics and Jacobian for the IK inner loop.

NumPy's per-call overhead dominates on 3x3 matrices: this scalar version of the same chain (built from
the parsed ArmModel, nothing hard-coded) is about twice as fast as the NumPy one. Origin rotations that
turn about the joint's own axis (the chain's fixed pitch offsets) are folded into the joint angle, and
rotations about a coordinate axis use the sparse product.
"""

from __future__ import annotations

import math

import numpy as np

from .robot_model import ArmModel

_IDENTITY = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


def _mul(a, b):
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = a
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = b
    return (
        a0 * b0 + a1 * b3 + a2 * b6,
        a0 * b1 + a1 * b4 + a2 * b7,
        a0 * b2 + a1 * b5 + a2 * b8,
        a3 * b0 + a4 * b3 + a5 * b6,
        a3 * b1 + a4 * b4 + a5 * b7,
        a3 * b2 + a4 * b5 + a5 * b8,
        a6 * b0 + a7 * b3 + a8 * b6,
        a6 * b1 + a7 * b4 + a8 * b7,
        a6 * b2 + a7 * b5 + a8 * b8,
    )


def _rot_about(R, axis_kind, axis, c, s):
    """R * Rot(axis, angle) with cos c, sin s."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = R
    if axis_kind == 0:  # x
        return (
            r0,
            c * r1 + s * r2,
            -s * r1 + c * r2,
            r3,
            c * r4 + s * r5,
            -s * r4 + c * r5,
            r6,
            c * r7 + s * r8,
            -s * r7 + c * r8,
        )
    if axis_kind == 1:  # y
        return (
            c * r0 - s * r2,
            r1,
            s * r0 + c * r2,
            c * r3 - s * r5,
            r4,
            s * r3 + c * r5,
            c * r6 - s * r8,
            r7,
            s * r6 + c * r8,
        )
    if axis_kind == 2:  # z
        return (
            c * r0 + s * r1,
            -s * r0 + c * r1,
            r2,
            c * r3 + s * r4,
            -s * r3 + c * r4,
            r5,
            c * r6 + s * r7,
            -s * r6 + c * r7,
            r8,
        )
    x, y, z = axis
    t = 1.0 - c
    return _mul(
        R,
        (
            t * x * x + c,
            t * x * y - s * z,
            t * x * z + s * y,
            t * x * y + s * z,
            t * y * y + c,
            t * y * z - s * x,
            t * x * z - s * y,
            t * y * z + s * x,
            t * z * z + c,
        ),
    )


class FastChain:
    """fk / fk_jacobian on Python floats for one ArmModel."""

    def __init__(self, model: ArmModel):
        self.model = model
        self.dof = model.dof
        self.lower = [float(v) for v in model.lower]
        self.upper = [float(v) for v in model.upper]
        steps = []
        for j in model.joints:
            o_pos = tuple(float(v) for v in j.origin[:3, 3])
            o_rot = j.origin[:3, :3]
            axis = tuple(float(v) for v in j.axis)
            kind = next((i for i in range(3) if abs(abs(axis[i]) - 1.0) < 1e-12), 3)
            if kind < 3 and axis[kind] < 0:  # negative coordinate axis: generic path keeps the sign right
                kind = 3
            offset = 0.0
            rot = tuple(float(v) for v in o_rot.ravel())
            if j.revolute and kind < 3:
                # Is the origin rotation a turn about the joint axis? Then fold it into the angle.
                ang = _angle_about_axis(o_rot, kind)
                if ang is not None:
                    offset, rot = ang, None
            if rot is not None and np.allclose(o_rot, np.eye(3), atol=1e-15):
                rot = None
            steps.append((o_pos, rot, j.revolute, kind, axis, offset))
        self._steps = steps

    def fk_jacobian(self, q):
        """(R as 9-tuple row-major, p as 3-tuple, J as list of dof (vx, vy, vz, wx, wy, wz) columns)."""
        R = _IDENTITY
        px = py = pz = 0.0
        cols = []
        k = 0
        for o_pos, rot, revolute, kind, axis, offset in self._steps:
            ox, oy, oz = o_pos
            px += R[0] * ox + R[1] * oy + R[2] * oz
            py += R[3] * ox + R[4] * oy + R[5] * oz
            pz += R[6] * ox + R[7] * oy + R[8] * oz
            if rot is not None:
                R = _mul(R, rot)
            if revolute:
                if kind < 3:
                    ax, ay, az = R[kind], R[3 + kind], R[6 + kind]
                else:
                    x, y, z = axis
                    ax = R[0] * x + R[1] * y + R[2] * z
                    ay = R[3] * x + R[4] * y + R[5] * z
                    az = R[6] * x + R[7] * y + R[8] * z
                cols.append((ax, ay, az, px, py, pz))
                a = q[k] + offset
                k += 1
                R = _rot_about(R, kind, axis, math.cos(a), math.sin(a))
        jac = []
        for ax, ay, az, ox, oy, oz in cols:
            dx, dy, dz = px - ox, py - oy, pz - oz
            jac.append((ay * dz - az * dy, az * dx - ax * dz, ax * dy - ay * dx, ax, ay, az))
        return R, (px, py, pz), jac

    def fk(self, q):
        R, p, _ = self.fk_jacobian(q)
        return R, p


def _angle_about_axis(r: np.ndarray, kind: int):
    """Angle a with r == Rot(e_kind, a), or None when r is not such a rotation."""
    i, j = [(1, 2), (2, 0), (0, 1)][kind]
    a = math.atan2(r[j, i], r[i, i])
    c, s = math.cos(a), math.sin(a)
    m = np.eye(3)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return a if np.allclose(m, r, atol=1e-12) else None


def link_frames_fast(chain: FastChain, q):
    """Every link frame (base first) as (R 9-tuple, p 3-tuple), in the base frame."""
    R = _IDENTITY
    px = py = pz = 0.0
    out = [(R, (0.0, 0.0, 0.0))]
    k = 0
    for o_pos, rot, revolute, kind, axis, offset in chain._steps:
        ox, oy, oz = o_pos
        px += R[0] * ox + R[1] * oy + R[2] * oz
        py += R[3] * ox + R[4] * oy + R[5] * oz
        pz += R[6] * ox + R[7] * oy + R[8] * oz
        if rot is not None:
            R = _mul(R, rot)
        if revolute:
            a = q[k] + offset
            k += 1
            R = _rot_about(R, kind, axis, math.cos(a), math.sin(a))
        out.append((R, (px, py, pz)))
    return out
