"""Foxglove messages of the robot's data, for the live view (no rclpy).

Plain arrays and ROS-message-like objects (duck-typed: visualization_msgs markers, the defect map)
become ``foxglove.messages`` objects: the camera image and the inspector's overlay as RawImage,
clouds as PointCloud (float32 x, y, z), markers and the defect map as SceneUpdate entities, poses
as FrameTransforms, the robot as boxes in base_link.
"""

from __future__ import annotations

import numpy as np
from foxglove.messages import (
    ArrowPrimitive,
    Color,
    CubePrimitive,
    FrameTransform,
    FrameTransforms,
    LinePrimitive,
    LinePrimitiveLineType,
    PackedElementField,
    PackedElementFieldNumericType,
    Point3,
    PointCloud,
    Pose,
    Quaternion,
    RawImage,
    SceneEntity,
    SceneEntityDeletion,
    SceneEntityDeletionType,
    SceneUpdate,
    SpherePrimitive,
    TextPrimitive,
    Timestamp,
    Vector3,
)

# visualization_msgs/Marker types and actions
ARROW, CUBE, SPHERE, LINE_STRIP, LINE_LIST, CUBE_LIST, SPHERE_LIST, POINTS, TEXT = 0, 1, 2, 4, 5, 6, 7, 8, 9
DELETE, DELETEALL = 2, 3

#: The robot drawn as boxes in base_link [m]: (centre x, y, z), (size x, y, z), RGBA.
ROBOT_BOXES = (
    ((0.17, 0.0, 0.04), (0.28, 0.24, 0.08), (0.25, 0.35, 0.8, 0.9)),  # front foot
    ((-0.17, 0.0, 0.04), (0.28, 0.24, 0.08), (0.25, 0.35, 0.8, 0.9)),  # rear foot
    ((0.0, 0.0, 0.14), (0.50, 0.16, 0.10), (0.6, 0.6, 0.65, 0.9)),  # body / arm base
)


def stamp(t: float) -> Timestamp:
    sec = int(np.floor(t))
    return Timestamp(sec, min(int(round((t - sec) * 1e9)), 999_999_999))


def raw_image(rgb: np.ndarray, t: float, frame_id: str) -> RawImage:
    """An rgb8 RawImage of an (H, W, 3) uint8 array."""
    h, w = rgb.shape[:2]
    return RawImage(
        timestamp=stamp(t),
        frame_id=frame_id,
        width=w,
        height=h,
        encoding="rgb8",
        step=3 * w,
        data=np.ascontiguousarray(rgb, dtype=np.uint8).tobytes(),
    )


def point_cloud(xyz: np.ndarray, t: float, frame_id: str, max_points: int = 40000) -> PointCloud:
    """A PointCloud of the finite points of ``xyz`` (..., 3), decimated evenly to ``max_points``."""
    pts = np.asarray(xyz, np.float32).reshape(-1, 3)
    pts = pts[np.isfinite(pts).all(axis=1)]
    if len(pts) > max_points > 0:
        pts = pts[:: int(np.ceil(len(pts) / max_points))]
    f32 = PackedElementFieldNumericType.Float32
    fields = [PackedElementField(name=n, offset=4 * i, type=f32) for i, n in enumerate("xyz")]
    return PointCloud(
        timestamp=stamp(t),
        frame_id=frame_id,
        pose=_pose(),
        point_stride=12,
        fields=fields,
        data=np.ascontiguousarray(pts).tobytes(),
    )


def _pose(p=(0.0, 0.0, 0.0), q=(0.0, 0.0, 0.0, 1.0)) -> Pose:
    return Pose(
        position=Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
        orientation=Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])),
    )


def _color(c) -> Color:
    return Color(r=float(c.r), g=float(c.g), b=float(c.b), a=float(c.a) if c.a > 0 else 1.0)


def transforms(items: list[tuple[str, str, tuple, tuple]], t: float) -> FrameTransforms:
    """FrameTransforms of (parent, child, translation, quaternion xyzw) tuples."""
    return FrameTransforms(
        transforms=[
            FrameTransform(
                timestamp=stamp(t),
                parent_frame_id=p,
                child_frame_id=c,
                translation=Vector3(x=float(tr[0]), y=float(tr[1]), z=float(tr[2])),
                rotation=Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])),
            )
            for p, c, tr, q in items
        ]
    )


def markers_scene(markers, t: float, default_frame: str = "") -> SceneUpdate:
    """A SceneUpdate of visualization_msgs markers (any object with ``.markers``): lines, texts,
    cubes, spheres, arrows and point lists become entities ``<ns>/<id>``; DELETEALL clears."""
    entities, deletions = [], []
    for m in markers.markers:
        frame = m.header.frame_id or default_frame
        if m.action == DELETEALL:
            deletions.append(SceneEntityDeletion(timestamp=stamp(t), type=SceneEntityDeletionType.All, id=""))
            continue
        eid = f"{m.ns}/{m.id}"
        if m.action == DELETE:
            deletions.append(SceneEntityDeletion(timestamp=stamp(t), type=SceneEntityDeletionType.MatchingId, id=eid))
            continue
        p, q = m.pose.position, m.pose.orientation
        pose = _pose((p.x, p.y, p.z), (q.x, q.y, q.z, q.w) if (q.x, q.y, q.z, q.w) != (0, 0, 0, 0) else (0, 0, 0, 1))
        col = _color(m.color)
        kw: dict = {}
        pts = [Point3(x=float(a.x), y=float(a.y), z=float(a.z)) for a in m.points]
        if m.type in (LINE_STRIP, LINE_LIST):
            kind = LinePrimitiveLineType.LineStrip if m.type == LINE_STRIP else LinePrimitiveLineType.LineList
            kw["lines"] = [
                LinePrimitive(type=kind, pose=pose, thickness=float(m.scale.x) or 0.005, points=pts, color=col)
            ]
        elif m.type == TEXT:
            kw["texts"] = [
                TextPrimitive(pose=pose, billboard=True, font_size=float(m.scale.z) or 0.03, color=col, text=m.text)
            ]
        elif m.type in (CUBE, CUBE_LIST, POINTS):
            size = Vector3(x=float(m.scale.x), y=float(m.scale.y or m.scale.x), z=float(m.scale.z or m.scale.x))
            if m.type == CUBE:
                kw["cubes"] = [CubePrimitive(pose=pose, size=size, color=col)]
            else:
                kw["cubes"] = [CubePrimitive(pose=_pose((a.x, a.y, a.z)), size=size, color=col) for a in m.points]
        elif m.type in (SPHERE, SPHERE_LIST):
            size = Vector3(x=float(m.scale.x), y=float(m.scale.y), z=float(m.scale.z))
            kw["spheres"] = (
                [SpherePrimitive(pose=pose, size=size, color=col)]
                if m.type == SPHERE
                else [SpherePrimitive(pose=_pose((a.x, a.y, a.z)), size=size, color=col) for a in m.points]
            )
        elif m.type == ARROW:
            kw["arrows"] = [
                ArrowPrimitive(
                    pose=pose,
                    shaft_length=float(m.scale.x),
                    shaft_diameter=float(m.scale.y),
                    head_length=float(m.scale.x) * 0.3,
                    head_diameter=float(m.scale.z) or float(m.scale.y) * 2,
                    color=col,
                )
            ]
        else:
            continue
        entities.append(SceneEntity(timestamp=stamp(t), frame_id=frame, id=eid, **kw))
    return SceneUpdate(deletions=deletions, entities=entities)


def robot_scene(t: float, frame_id: str = "base_link") -> SceneUpdate:
    """The robot as boxes in ``frame_id`` (its pose comes from the transforms)."""
    cubes = [
        CubePrimitive(pose=_pose(c), size=Vector3(x=s[0], y=s[1], z=s[2]), color=Color(r=k[0], g=k[1], b=k[2], a=k[3]))
        for c, s, k in ROBOT_BOXES
    ]
    return SceneUpdate(
        entities=[SceneEntity(timestamp=stamp(t), frame_id=frame_id, id="robot", frame_locked=True, cubes=cubes)]
    )
