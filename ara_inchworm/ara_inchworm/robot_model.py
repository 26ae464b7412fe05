"""The arm chain parsed from the URDF: forward kinematics, Jacobian, base swap.

The model is read from ``urdf/ara.urdf`` (never hard-coded): a serial chain of revolute joints from
``base_link`` (the standing foot's sole) to ``end_effector`` (the moving foot's sole), each joint
``origin(xyz, rpy) * Rot(axis, q)``. Joint positions exclude the fixed offsets in the origins, as in the
lab's xacro, so the lab's joint configurations carry over.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

# Quaternions, poses and URDF rpy are ara_common's (one validation rule); re-exported for the package.
from ara_common.transforms import matrix_to_quat, pose_to_matrix, quat_to_matrix, rpy_to_matrix  # noqa: F401

from .paths import share_path

DEFAULT_URDF = share_path("urdf", "ara.urdf")


class UrdfError(ValueError):
    """The URDF is missing, malformed or not a single serial chain."""


class JointLimitError(ValueError):
    """A joint vector has the wrong length, is not finite or leaves the joint limits."""


def axis_angle_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues rotation about a unit axis (hand-written: forward kinematics calls it per joint per
    IK iteration, where a scipy Rotation costs several times more)."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return np.array(
        [
            [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
            [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
            [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
        ]
    )


def make_transform(rotation: np.ndarray, translation) -> np.ndarray:
    """4x4 homogeneous transform from a 3x3 rotation and a translation (no checks: the FK hot path)."""
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


def rotation_angle(r: np.ndarray) -> float:
    """Angle [rad] of a rotation matrix."""
    return math.acos(max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0)))


@dataclass
class Geometry:
    """One collision shape of a link: ``kind`` 'box' (size = lx, ly, lz) or 'cylinder' (radius, length)."""

    kind: str
    dims: tuple
    origin: np.ndarray  # 4x4 pose in the link frame

    @property
    def bounding_radius(self) -> float:
        if self.kind == "box":
            return 0.5 * math.sqrt(sum(d * d for d in self.dims))
        r, length = self.dims
        return math.sqrt(r * r + 0.25 * length * length)


@dataclass
class Joint:
    name: str
    parent: str
    child: str
    origin: np.ndarray  # 4x4 parent -> joint frame at q = 0
    axis: np.ndarray
    lower: float
    upper: float
    velocity: float
    revolute: bool


@dataclass
class ArmModel:
    """A serial chain base_link -> end_effector read from a URDF."""

    joints: list[Joint]  # every joint along the chain, fixed ones included
    link_names: list[str]  # base link first, then each joint's child
    geometry: dict[str, list[Geometry]] = field(default_factory=dict)

    def __post_init__(self):
        self.active = [j for j in self.joints if j.revolute]
        self.joint_names = [j.name for j in self.active]
        self.dof = len(self.active)
        self.lower = np.array([j.lower for j in self.active])
        self.upper = np.array([j.upper for j in self.active])
        self.velocity = np.array([j.velocity for j in self.active])
        # Precomputed per joint: origin rotation/translation and the axis cross-product matrix.
        self._o_rot = [j.origin[:3, :3].copy() for j in self.joints]
        self._o_pos = [j.origin[:3, 3].copy() for j in self.joints]
        self._axes = [j.axis for j in self.joints]

    # ---- construction -------------------------------------------------------------------------
    @classmethod
    def from_urdf(cls, path: str | Path = DEFAULT_URDF, base: str = "base_link", tip: str = "end_effector"):
        """Parse ``path`` and keep the chain ``base`` -> ``tip``. Raises UrdfError."""
        try:
            root = ET.parse(str(path)).getroot()
        except (OSError, ET.ParseError) as exc:
            raise UrdfError(f"cannot read URDF {path}: {exc}") from exc
        by_child: dict[str, Joint] = {}
        for el in root.findall("joint"):
            jtype = el.get("type")
            if jtype not in ("revolute", "fixed", "continuous"):
                raise UrdfError(f"joint {el.get('name')}: type {jtype} not supported")
            origin = _parse_origin(el.find("origin"))
            axis_el = el.find("axis")
            axis = np.array([float(v) for v in (axis_el.get("xyz") if axis_el is not None else "1 0 0").split()])
            if np.linalg.norm(axis) < 1e-9:
                raise UrdfError(f"joint {el.get('name')}: zero axis")
            axis = axis / np.linalg.norm(axis)
            lim = el.find("limit")
            lower, upper, vel = -math.pi, math.pi, 1.0
            if lim is not None:
                lower = float(lim.get("lower", lower))
                upper = float(lim.get("upper", upper))
                vel = float(lim.get("velocity", vel))
            parent = el.find("parent").get("link")
            child = el.find("child").get("link")
            by_child[child] = Joint(el.get("name"), parent, child, origin, axis, lower, upper, vel, jtype != "fixed")
        chain: list[Joint] = []
        link = tip
        while link != base:
            if link not in by_child:
                raise UrdfError(f"no joint chain from {base} to {tip} (stuck at {link})")
            j = by_child[link]
            chain.append(j)
            link = j.parent
        chain.reverse()
        links = [base] + [j.child for j in chain]
        geometry: dict[str, list[Geometry]] = {name: [] for name in links}
        for el in root.findall("link"):
            name = el.get("name")
            if name not in geometry:
                continue
            for col in el.findall("collision"):
                g = col.find("geometry")
                org = _parse_origin(col.find("origin"))
                box, cyl = g.find("box"), g.find("cylinder")
                if box is not None:
                    dims = tuple(float(v) for v in box.get("size").split())
                    geometry[name].append(Geometry("box", dims, org))
                elif cyl is not None:
                    dims = (float(cyl.get("radius")), float(cyl.get("length")))
                    geometry[name].append(Geometry("cylinder", dims, org))
                else:
                    raise UrdfError(f"link {name}: only box/cylinder collision shapes are supported")
        return cls(chain, links, geometry)

    # ---- kinematics -----------------------------------------------------------------------------
    def check_joints(self, q) -> np.ndarray:
        """Validate a joint vector (length, finite, within limits); returns it as an array."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.dof,):
            raise JointLimitError(f"expected {self.dof} joint positions, got shape {q.shape}")
        if not np.all(np.isfinite(q)):
            raise JointLimitError(f"joint positions not finite: {q.tolist()}")
        bad = np.nonzero((q < self.lower - 1e-6) | (q > self.upper + 1e-6))[0]
        if bad.size:
            i = int(bad[0])
            raise JointLimitError(
                f"{self.joint_names[i]} = {q[i]:.4f} rad outside [{self.lower[i]:.4f}, {self.upper[i]:.4f}]"
            )
        return q

    def within_limits(self, q, tol: float = 1e-6) -> bool:
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    def link_frames(self, q) -> list[np.ndarray]:
        """4x4 pose of every link frame (base first, tip last) in the base frame."""
        rot = np.eye(3)
        pos = np.zeros(3)
        frames = [make_transform(rot, pos)]
        k = 0
        for i, j in enumerate(self.joints):
            pos = pos + rot @ self._o_pos[i]
            rot = rot @ self._o_rot[i]
            if j.revolute:
                rot = rot @ axis_angle_matrix(self._axes[i], q[k])
                k += 1
            frames.append(make_transform(rot, pos))
        return frames

    def fk(self, q) -> np.ndarray:
        """4x4 pose of the tip (moving foot's sole) in the base frame."""
        rot, pos, _, _ = self._fk_full(q)
        return make_transform(rot, pos)

    def _fk_full(self, q):
        """Tip rotation, tip position, and the world axis / position of every active joint."""
        rot = np.eye(3)
        pos = np.zeros(3)
        axes = np.empty((self.dof, 3))
        origins = np.empty((self.dof, 3))
        k = 0
        for i, j in enumerate(self.joints):
            pos = pos + rot @ self._o_pos[i]
            rot = rot @ self._o_rot[i]
            if j.revolute:
                axes[k] = rot @ self._axes[i]
                origins[k] = pos
                rot = rot @ axis_angle_matrix(self._axes[i], q[k])
                k += 1
        return rot, pos, axes, origins

    def fk_jacobian(self, q):
        """(tip 4x4, 6 x dof geometric Jacobian [linear; angular] in the base frame)."""
        rot, pos, axes, origins = self._fk_full(q)
        jac = np.empty((6, self.dof))
        jac[:3] = np.cross(axes, pos - origins).T
        jac[3:] = axes.T
        return make_transform(rot, pos), jac

    def random_joints(self, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
        """Uniform joint samples within the limits."""
        size = (self.dof,) if n is None else (n, self.dof)
        return rng.uniform(self.lower, self.upper, size=size)

    def clamp(self, q) -> np.ndarray:
        return np.minimum(np.maximum(q, self.lower), self.upper)


# The flip between the two sole conventions: the standing sole's z points into the robot, the moving
# sole's z out of its sole; a half turn about x maps one onto the other.
SOLE_FLIP = make_transform(rpy_to_matrix(math.pi, 0.0, 0.0), np.zeros(3))


def swap_base(model: ArmModel, q) -> np.ndarray:
    """Joint vector of the same physical pose with the other foot as the base.

    The chain is symmetric: conjugating the inverse chain with the sole flip (a half turn about x, which
    maps Tz(d) -> Tz(-d), Ry(a) -> Ry(-a), Rz(a) -> Rz(-a)) gives the same chain with the joint order
    reversed. The fixed pitch offsets of the origins move with it: reading the total pitch of each y-joint
    (offset + q) off the reversed chain gives the mapping below. It is computed from the model's own
    offsets, and its correctness is checked in the tests against forward kinematics.
    """
    q = np.asarray(q, dtype=float)
    pitch = _origin_pitches(model)  # fixed pitch offset in front of every active joint
    total = q + pitch
    rev = total[::-1]
    return rev - pitch


def base_swapped_model(model: ArmModel) -> ArmModel:
    """The chain as seen with the other foot as the base (:func:`swap_base`), joint limits included.

    Links, offsets and kinematics are the same; each joint's limits are those of the physical joint
    it drives, mapped through :func:`swap_base`. The limits are not quite symmetric (J3 [-1.1858,
    0.2642] and J4 [-0.6204, 0.8496] differ by 0.02 rad once their pitch offsets are added), so a plan
    made with the URDF's own limits for the other base could end 0.02 rad past J3's physical limit
    (the demo's rear-foot follow step did). Planning in this model keeps every mapped joint within
    the physical limits.
    """
    lo = swap_base(model, model.lower)  # affine with slope +1 per component: bounds stay ordered
    hi = swap_base(model, model.upper)
    it = iter(zip(lo, hi))
    joints = []
    for j in model.joints:
        if j.revolute:
            a, b = next(it)
            j = replace(j, lower=float(a), upper=float(b))
        joints.append(j)
    return ArmModel(joints, list(model.link_names), model.geometry)


def _origin_pitches(model: ArmModel) -> np.ndarray:
    out = []
    for j in model.active:
        r = j.origin[:3, :3]
        if abs(j.axis[1]) > 0.99:  # y axis: the origin's pitch is an offset on the joint
            out.append(math.atan2(r[0, 2], r[0, 0]))
        else:
            out.append(0.0)
    return np.array(out)


def _parse_origin(el) -> np.ndarray:
    if el is None:
        return np.eye(4)
    xyz = [float(v) for v in el.get("xyz", "0 0 0").split()]
    rpy = [float(v) for v in el.get("rpy", "0 0 0").split()]
    return make_transform(rpy_to_matrix(*rpy), xyz)


_DEFAULT: ArmModel | None = None


def default_model() -> ArmModel:
    """The package's URDF model (parsed once)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = ArmModel.from_urdf(DEFAULT_URDF)
    return _DEFAULT
