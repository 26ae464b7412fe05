"""Collision checking of the arm against the scene and itself: python-fcl behind a bounding-sphere test.

Every collision shape of every link (from the URDF) is an fcl object. A pair is handed to fcl only when
the shapes' bounding spheres overlap, which rejects most pairs at the cost of one distance.

What is checked:
- every moving link (all but the standing foot, which never moves and rests on its surface) against
  every scene box;
- link pairs that are not adjacent in the chain and do not touch in the zero configuration (the
  allowed-collision matrix MoveIt's setup assistant would also compute for adjacent links).
Contact of the moving foot with a surface (the approach's end, a start lying on the floor) is allowed by
naming the surface in ``allow_contact``: that surface is then checked against the foot lowered by
``contact_depth``, so touching passes and digging in does not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import fcl
import numpy as np

from .fast_kinematics import FastChain, link_frames_fast
from .robot_model import ArmModel
from .scene import Box, Scene


class CollisionError(RuntimeError):
    """A configuration or motion is in collision (carries the colliding pair)."""


@dataclass
class _Shape:
    link_index: int
    obj: fcl.CollisionObject
    origin_r: np.ndarray
    origin_p: np.ndarray
    radius: float  # bounding sphere about the shape's centre


def _fcl_shape(kind: str, dims, pad: float):
    if kind == "box":
        return fcl.Box(*(d + 2 * pad for d in dims))
    r, length = dims
    return fcl.Cylinder(r + pad, length + 2 * pad)


def _box_object(box: Box, pad: float = 0.0):
    obj = fcl.CollisionObject(fcl.Box(*(box.size + 2 * pad)), fcl.Transform(box.pose[:3, :3], box.pose[:3, 3]))
    return obj, float(np.linalg.norm(box.size) * 0.5 + pad)


class CollisionChecker:
    """Validity of joint configurations in one scene.

    Args:
        model: the arm model (its URDF collision shapes are used).
        scene: surfaces and obstacles.
        padding: [m] inflation of every robot shape (planning uses a margin, checking uses 0).
        allow_contact: names of scene boxes ('standing_surface', 'target_surface') the moving foot may touch.
        contact_depth: [m] how far into an allowed surface the foot may reach (numerical slack of a touch).
    """

    def __init__(
        self, model: ArmModel, scene: Scene, padding: float = 0.0, allow_contact=(), contact_depth: float = 0.002
    ):
        self.model = model
        self.scene = scene
        self.padding = padding
        self.chain = FastChain(model)
        self.link_names = model.link_names
        tip = len(self.link_names) - 1
        self._tip = tip
        self._shapes: list[_Shape] = []
        for li, name in enumerate(self.link_names):
            for g in model.geometry.get(name, []):
                obj = fcl.CollisionObject(_fcl_shape(g.kind, g.dims, padding), fcl.Transform())
                shape = _Shape(
                    li, obj, g.origin[:3, :3].copy(), g.origin[:3, 3].copy(), g.bounding_radius + padding * math.sqrt(3)
                )
                shape.origin_p_t = tuple(float(v) for v in g.origin[:3, 3])
                self._shapes.append(shape)
        self._req = fcl.CollisionRequest()
        # Environment: each box; the allowed-contact surfaces also as a lowered copy used for the foot.
        self._env = []
        allow = set(allow_contact)
        for box in scene.boxes():
            obj, rad = _box_object(box)
            low = None
            if box.name in allow:
                lb = box.lowered(contact_depth)
                low = _box_object(lb)
            # For the sphere pre-check: centre, rotation (rows = box axes) and half sizes, as floats.
            rt = tuple(float(v) for v in box.pose[:3, :3].T.ravel())
            half = tuple(float(v) * 0.5 for v in box.size)
            self._env.append((box.name, obj, (rt, half), tuple(float(v) for v in box.pose[:3, 3]), low))
        # Self-collision pairs: non-adjacent links whose shapes do not already touch at q = 0.
        self._self_pairs: list[tuple[int, int]] = []
        zero_centers = self._place(np.zeros(model.dof).tolist())
        for i in range(len(self._shapes)):
            self._ensure(i, zero_centers)
        for a in range(len(self._shapes)):
            for b in range(a + 1, len(self._shapes)):
                la, lb = self._shapes[a].link_index, self._shapes[b].link_index
                if abs(la - lb) <= 1:
                    continue
                if self._collide_objs(self._shapes[a].obj, self._shapes[b].obj):
                    continue  # touching in the reference pose: a modelling overlap, not a collision
                self._self_pairs.append((a, b))

    # ---- placing the shapes --------------------------------------------------------------------------
    def _place(self, q):
        """Shape centres (pure floats, for the sphere test); fcl transforms are set lazily."""
        frames = link_frames_fast(self.chain, q)
        self._frames = frames
        self._placed = [False] * len(self._shapes)
        centers = []
        for s in self._shapes:
            R, p = frames[s.link_index]
            ox, oy, oz = s.origin_p_t
            centers.append(
                (
                    R[0] * ox + R[1] * oy + R[2] * oz + p[0],
                    R[3] * ox + R[4] * oy + R[5] * oz + p[1],
                    R[6] * ox + R[7] * oy + R[8] * oz + p[2],
                )
            )
        return centers

    def _ensure(self, i: int, centers) -> fcl.CollisionObject:
        s = self._shapes[i]
        if not self._placed[i]:
            R = np.array(self._frames[s.link_index][0]).reshape(3, 3)
            s.obj.setTransform(fcl.Transform(R @ s.origin_r, np.array(centers[i])))
            self._placed[i] = True
        return s.obj

    def _collide_objs(self, a, b) -> bool:
        return fcl.collide(a, b, self._req, fcl.CollisionResult()) > 0

    # ---- queries -----------------------------------------------------------------------------------
    def first_collision(self, q) -> tuple[str, str] | None:
        """The first colliding pair (link, link-or-box) at ``q``, or None when collision-free."""
        centers = self._place([float(v) for v in q])
        shapes = self._shapes
        for i, s in enumerate(shapes):
            if s.link_index == 0:
                continue  # the standing foot never moves; it rests on its surface
            cx, cy, cz = centers[i]
            r = s.radius
            for name, obj, (rt, half), bc, low in self._env:
                # Exact sphere-vs-box pre-check: the shape's bounding sphere against the (larger) box.
                dx, dy, dz = cx - bc[0], cy - bc[1], cz - bc[2]
                ex = abs(rt[0] * dx + rt[1] * dy + rt[2] * dz) - half[0]
                ey = abs(rt[3] * dx + rt[4] * dy + rt[5] * dz) - half[1]
                ez = abs(rt[6] * dx + rt[7] * dy + rt[8] * dz) - half[2]
                ex, ey, ez = max(ex, 0.0), max(ey, 0.0), max(ez, 0.0)
                if ex * ex + ey * ey + ez * ez > r * r:
                    continue
                target_obj = obj
                if low is not None and s.link_index == self._tip:
                    target_obj = low[0]  # inside the original box: the pre-check still bounds it
                if self._collide_objs(self._ensure(i, centers), target_obj):
                    return self.link_names[s.link_index], name
        for a, b in self._self_pairs:
            ca, cb = centers[a], centers[b]
            dx, dy, dz = ca[0] - cb[0], ca[1] - cb[1], ca[2] - cb[2]
            rr = shapes[a].radius + shapes[b].radius
            if dx * dx + dy * dy + dz * dz > rr * rr:
                continue
            if self._collide_objs(self._ensure(a, centers), self._ensure(b, centers)):
                return self.link_names[shapes[a].link_index], self.link_names[shapes[b].link_index]
        return None

    def is_valid(self, q) -> bool:
        """Within the joint limits and collision-free."""
        if not self.model.within_limits(q):
            return False
        return self.first_collision(q) is None

    def motion_valid(self, q1, q2, resolution: float = 0.02) -> bool:
        """Every point of the straight joint-space line q1 -> q2 at most ``resolution`` [rad] apart is valid."""
        q1 = np.asarray(q1, float)
        q2 = np.asarray(q2, float)
        n = max(1, int(math.ceil(float(np.max(np.abs(q2 - q1))) / resolution)))
        for k in range(1, n + 1):
            if not self.is_valid(q1 + (q2 - q1) * (k / n)):
                return False
        return True

    def clearance(self, q) -> float:
        """Smallest distance [m] of a moving link to a scene box (negative/zero in contact)."""
        centers = self._place([float(v) for v in q])
        best = math.inf
        req = fcl.DistanceRequest()
        for i, s in enumerate(self._shapes):
            if s.link_index == 0:
                continue
            for _name, obj, _rad, _bc, low in self._env:
                o = low[0] if (low is not None and s.link_index == self._tip) else obj
                res = fcl.DistanceResult()
                best = min(best, fcl.distance(self._ensure(i, centers), o, req, res))
        return best

    def nearest(self, q) -> tuple[float, tuple[str, str]]:
        """The smallest distance [m] over every checked pair (scene boxes and self pairs) and that pair.

        Uses this checker's shapes (padded ones when ``padding`` > 0); 0 or less means contact. The
        benchmark draws starts near contact with it; planning never needs it.
        """
        centers = self._place([float(v) for v in q])
        best, pair = math.inf, ("", "")
        req = fcl.DistanceRequest()
        for i, s in enumerate(self._shapes):
            if s.link_index == 0:
                continue
            for name, obj, _rad, _bc, low in self._env:
                o = low[0] if (low is not None and s.link_index == self._tip) else obj
                d = fcl.distance(self._ensure(i, centers), o, req, fcl.DistanceResult())
                if d < best:
                    best, pair = d, (self.link_names[s.link_index], name)
        for a, b in self._self_pairs:
            d = fcl.distance(self._ensure(a, centers), self._ensure(b, centers), req, fcl.DistanceResult())
            if d < best:
                best = d
                pair = (self.link_names[self._shapes[a].link_index], self.link_names[self._shapes[b].link_index])
        return best, pair
