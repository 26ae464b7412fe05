"""A steel structure for the simulator: planar surfaces (3-D polygons with holes), rust, ArUco markers.

A world is a YAML file (see ``worlds/*.yaml`` and the package README)::

    name: two_slabs
    texel_size: 0.001            # [m] resolution of the painted surfaces
    surfaces:
      - name: slab_a
        vertices: [[x, y, z], ...]          # [m] outer boundary; normal by the right-hand rule
        normal: [0, 0, 1]                   # optional: orients the ring (the side the robot stands on)
        holes: [[[x, y, z], ...], {circle: {center: [x, y, z], radius: 0.02}}]
        colour: [190, 160, 40]              # steel paint, RGB
        rust: [{polygon: [[x, y, z], ...]}, {circle: {center: [x, y, z], radius: 0.05}}]
    markers:
      - {id: 0, dictionary: DICT_4X4_50, surface: slab_a, center: [x, y, z], size: 0.08, x_axis: [1, 0, 0]}
    robot: {surface: slab_a, position: [x, y, z], heading: [1, 0, 0]}

Everything is checked when loading; a bad world raises :class:`WorldError` naming the offending
entry (``surfaces[1] 'wall'.holes[0]: ...``), so a typo never renders as a silently wrong scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from ara_common.share import package_share

from ara_sim.geometry import (
    circle_ring,
    make_transform,
    points_in_rings,
    polygon_area,
    rings_cross,
    self_intersection,
)

#: ArUco dictionaries a marker may name (OpenCV's predefined ones).
ARUCO_DICTIONARIES = (
    "DICT_4X4_50",
    "DICT_4X4_100",
    "DICT_4X4_250",
    "DICT_5X5_50",
    "DICT_5X5_100",
    "DICT_5X5_250",
    "DICT_6X6_50",
    "DICT_6X6_250",
    "DICT_ARUCO_ORIGINAL",
)

PLANE_TOLERANCE = 1e-3  # [m] how far a vertex may lie off its surface's plane
DEFAULT_STEEL = (176, 150, 60)  # painted bridge steel (the lab's mock-up is yellow)
DEFAULT_RUST = (120, 62, 28)
DEFAULT_BACKGROUND = (36, 40, 46)


class WorldError(ValueError):
    """A world file or description that is malformed; the message names the offending entry."""


@dataclass
class RustPatch:
    """A corroded region painted on a surface; ``ring`` is in the surface's 2-D frame [m]."""

    ring: np.ndarray
    colour: tuple[int, int, int] = DEFAULT_RUST


@dataclass
class Marker:
    """An ArUco marker lying on a surface.

    ``size`` is the side of the black square [m]; a white quiet zone of ``border_cells`` cells
    surrounds it. The marker frame follows OpenCV: origin at the centre, x to the right, y up
    (towards the marker image's top row), z out of the surface.
    """

    id: int
    dictionary: str
    surface: str
    size: float
    border_cells: int
    T_world_marker: np.ndarray

    def corners_world(self) -> np.ndarray:
        """The black square's corners (4, 3) in OpenCV's order: top-left, top-right, bottom-right, bottom-left."""
        h = self.size / 2.0
        local = np.array([[-h, h, 0, 1], [h, h, 0, 1], [h, -h, 0, 1], [-h, -h, 0, 1]], dtype=float)
        return (self.T_world_marker @ local.T).T[:, :3]


@dataclass
class Surface:
    """One planar steel face: an outer ring and holes, in a 2-D frame on the plane.

    ``R`` has the frame's axes as columns (u, v, normal); a world point p has surface
    coordinates ``(p - origin) @ R`` (u, v, height above the plane).
    """

    name: str
    index: int
    origin: np.ndarray
    R: np.ndarray
    outer: np.ndarray
    holes: list[np.ndarray]
    colour: tuple[int, int, int]
    rust: list[RustPatch] = field(default_factory=list)

    @property
    def normal(self) -> np.ndarray:
        return self.R[:, 2]

    @property
    def rings(self) -> list[np.ndarray]:
        return [self.outer, *self.holes]

    @property
    def area(self) -> float:
        """Steel area [m^2]: the outer ring minus the holes."""
        return abs(polygon_area(self.outer)) - sum(abs(polygon_area(h)) for h in self.holes)

    def to_local(self, points) -> np.ndarray:
        """Surface coordinates (N, 3) of world points (N, 3): u, v and the height above the plane."""
        return (np.asarray(points, dtype=float).reshape(-1, 3) - self.origin) @ self.R

    def to_world(self, uv) -> np.ndarray:
        """World points (N, 3) of 2-D surface coordinates (N, 2) on the plane."""
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        return self.origin + uv[:, 0:1] * self.R[:, 0] + uv[:, 1:2] * self.R[:, 1]

    def contains_uv(self, uv) -> np.ndarray:
        """Exact test: which 2-D surface points lie on steel (inside the outer ring, in no hole)."""
        return points_in_rings(np.asarray(uv).reshape(-1, 2), self.rings)

    def on_steel(self, points, tolerance: float = PLANE_TOLERANCE) -> np.ndarray:
        """Which world points lie on this surface: within ``tolerance`` of the plane and on steel."""
        local = self.to_local(points)
        return (np.abs(local[:, 2]) <= tolerance) & self.contains_uv(local[:, :2])


@dataclass
class World:
    """A loaded, validated steel structure."""

    name: str
    surfaces: list[Surface]
    markers: list[Marker]
    T_world_start: np.ndarray
    start_surface: str
    texel_size: float = 0.001
    background: tuple[int, int, int] = DEFAULT_BACKGROUND
    seed: int = 0
    description: str = ""
    source: str = "<dict>"
    # The outcome the mission demo must reach here: "cross" (the paper's cycle: jump onto another
    # surface and drive on) or "hold" (a crossing this robot cannot make: it must stop in HOLD on the
    # start surface with both feet held), and why.
    expect: str = "cross"
    expect_why: str = ""

    def surface(self, name: str) -> Surface:
        """The surface called ``name``; :class:`WorldError` when there is none."""
        for s in self.surfaces:
            if s.name == name:
                return s
        raise WorldError(f"world '{self.name}' has no surface '{name}' (has {[s.name for s in self.surfaces]})")

    def surface_under(self, point, tolerance: float = 0.02) -> tuple[Surface, float] | None:
        """The surface whose steel lies closest under a world point (within ``tolerance`` of its
        plane), with the signed height of the point above it; None when no surface is that close."""
        best = None
        for s in self.surfaces:
            local = s.to_local(point)[0]
            if abs(local[2]) <= tolerance and s.contains_uv(local[None, :2])[0]:
                if best is None or abs(local[2]) < abs(best[1]):
                    best = (s, float(local[2]))
        return best

    def marker_poses(self) -> dict[int, np.ndarray]:
        """T_world_marker of every marker, by id (the marker localizer's map)."""
        return {m.id: m.T_world_marker.copy() for m in self.markers}


# ----------------------------------------------------------------------------------------------
# Loading


def load_world(path: str | Path) -> World:
    """Load and validate a world YAML file; :class:`WorldError` on any problem."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise WorldError(f"cannot read world file {path}: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise WorldError(f"world file {path} is not UTF-8 text: {exc}") from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise WorldError(f"world file {path} is not valid YAML: {exc}") from exc
    return parse_world(data, source=str(path))


def parse_world(data, source: str = "<dict>") -> World:
    """Validate a world description (the parsed YAML) and build the :class:`World`."""
    where = f"world {source}"
    if not isinstance(data, dict):
        raise WorldError(f"{where}: top level must be a mapping, got {type(data).__name__}")
    _check_keys(
        data,
        where,
        required={"surfaces", "robot"},
        optional={"name", "description", "texel_size", "background", "seed", "markers", "mission"},
    )
    name = str(data.get("name", Path(source).stem))
    texel = _number(data.get("texel_size", 0.001), f"{where}.texel_size", lo=1e-4, hi=0.02)
    seed = int(_number(data.get("seed", 0), f"{where}.seed", lo=0, hi=2**31))
    background = _colour(data.get("background", DEFAULT_BACKGROUND), f"{where}.background")

    raw_surfaces = data["surfaces"]
    if not isinstance(raw_surfaces, list) or not raw_surfaces:
        raise WorldError(f"{where}.surfaces: must be a non-empty list of surfaces")
    surfaces: list[Surface] = []
    for i, raw in enumerate(raw_surfaces):
        s = _parse_surface(raw, i, where)
        if any(o.name == s.name for o in surfaces):
            raise WorldError(f"{where}.surfaces[{i}]: duplicate surface name '{s.name}'")
        surfaces.append(s)
    by_name = {s.name: s for s in surfaces}

    markers: list[Marker] = []
    raw_markers = data.get("markers", []) or []
    if not isinstance(raw_markers, list):
        raise WorldError(f"{where}.markers: must be a list")
    for i, raw in enumerate(raw_markers):
        m = _parse_marker(raw, f"{where}.markers[{i}]", by_name)
        for other in markers:
            if other.id == m.id and other.dictionary == m.dictionary:
                raise WorldError(f"{where}.markers[{i}]: duplicate marker id {m.id} in {m.dictionary}")
            if other.surface == m.surface and _squares_overlap(other, m, by_name[m.surface]):
                raise WorldError(f"{where}.markers[{i}]: marker {m.id} overlaps marker {other.id}")
        markers.append(m)

    T_start, start_surface = _parse_robot(data["robot"], f"{where}.robot", by_name)
    expect, why = _parse_mission(data.get("mission", {}), f"{where}.mission")
    return World(
        name=name,
        surfaces=surfaces,
        markers=markers,
        T_world_start=T_start,
        start_surface=start_surface,
        texel_size=texel,
        background=background,
        seed=seed,
        description=str(data.get("description", "")),
        source=source,
        expect=expect,
        expect_why=why,
    )


def _parse_mission(raw, where: str) -> tuple[str, str]:
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise WorldError(f"{where}: must be a mapping {{expect: cross|hold, why: text}}")
    _check_keys(raw, where, required=set(), optional={"expect", "why"})
    expect = str(raw.get("expect", "cross"))
    if expect not in ("cross", "hold"):
        raise WorldError(f"{where}.expect: must be 'cross' or 'hold', got {expect!r}")
    why = str(raw.get("why", "")).strip()
    if expect == "hold" and not why:
        raise WorldError(f"{where}.why: a world that expects HOLD must say why the crossing cannot be made")
    return expect, why


def _check_keys(d: dict, where: str, required: set[str], optional: set[str]) -> None:
    missing = sorted(required - d.keys())
    if missing:
        raise WorldError(f"{where}: missing key(s) {missing}")
    unknown = sorted(set(d) - required - optional)
    if unknown:
        raise WorldError(f"{where}: unknown key(s) {unknown} (allowed: {sorted(required | optional)})")


def _number(v, where: str, lo: float = -math.inf, hi: float = math.inf) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise WorldError(f"{where}: expected a number, got {v!r}")
    f = float(v)
    if not math.isfinite(f) or not lo <= f <= hi:
        raise WorldError(f"{where}: {v!r} is not a finite number in [{lo}, {hi}]")
    return f


def _vec3(v, where: str) -> np.ndarray:
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise WorldError(f"{where}: expected [x, y, z], got {v!r}")
    return np.array([_number(x, where) for x in v])


def _colour(v, where: str) -> tuple[int, int, int]:
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise WorldError(f"{where}: expected an RGB triple [r, g, b], got {v!r}")
    return tuple(int(_number(x, where, 0, 255)) for x in v)


def _ring3d(raw, where: str) -> np.ndarray | tuple[np.ndarray, float, int]:
    """A ring as written: a list of [x, y, z] points, or {circle: {center, radius, segments}}."""
    if isinstance(raw, dict):
        _check_keys(raw, where, required={"circle"}, optional=set())
        c = raw["circle"]
        if not isinstance(c, dict):
            raise WorldError(f"{where}.circle: expected {{center: [x, y, z], radius: r}}")
        _check_keys(c, f"{where}.circle", required={"center", "radius"}, optional={"segments"})
        segs = int(_number(c.get("segments", 32), f"{where}.circle.segments", 6, 256))
        radius = _number(c["radius"], f"{where}.circle.radius", 1e-3, 100)
        return _vec3(c["center"], f"{where}.circle.center"), radius, segs
    if not isinstance(raw, (list, tuple)) or len(raw) < 3:
        raise WorldError(f"{where}: a polygon needs at least 3 vertices [[x, y, z], ...], got {raw!r}")
    return np.stack([_vec3(p, f"{where}[{k}]") for k, p in enumerate(raw)])


def _project_ring(raw, where: str, origin, R) -> np.ndarray:
    """A written ring in the surface's 2-D frame, checking that it lies on the plane."""
    ring = _ring3d(raw, where)
    if isinstance(ring, tuple):
        center, radius, segs = ring
        local = (center - origin) @ R
        if abs(local[2]) > PLANE_TOLERANCE:
            raise WorldError(
                f"{where}: circle centre is {local[2]:+.4f} m off the surface plane (tolerance {PLANE_TOLERANCE} m)"
            )
        return circle_ring(local[:2], radius, segs)
    local = (ring - origin) @ R
    off = np.abs(local[:, 2])
    k = int(np.argmax(off))
    if off[k] > PLANE_TOLERANCE:
        raise WorldError(
            f"{where}: vertex {k} {ring[k].tolist()} is {off[k]:.4f} m off the surface plane "
            f"(tolerance {PLANE_TOLERANCE} m)"
        )
    _check_simple(local[:, :2], where)
    return local[:, :2]


def _check_simple(ring2d: np.ndarray, where: str) -> None:
    if abs(polygon_area(ring2d)) < 1e-8:
        raise WorldError(f"{where}: the polygon has no area (collinear or repeated vertices)")
    d = np.linalg.norm(ring2d - np.roll(ring2d, -1, axis=0), axis=1)
    if np.any(d < 1e-6):
        raise WorldError(f"{where}: repeated vertex {int(np.argmin(d))} (a zero-length edge)")
    crossing = self_intersection(ring2d)
    if crossing:
        raise WorldError(f"{where}: the polygon intersects itself (edges {crossing[0]} and {crossing[1]})")


def _parse_surface(raw, i: int, where: str) -> Surface:
    here = f"{where}.surfaces[{i}]"
    if not isinstance(raw, dict):
        raise WorldError(f"{here}: must be a mapping with name and vertices")
    _check_keys(raw, here, required={"name", "vertices"}, optional={"holes", "colour", "rust", "normal"})
    name = raw["name"]
    if not isinstance(name, str) or not name:
        raise WorldError(f"{here}.name: must be a non-empty string, got {name!r}")
    here = f"{here} '{name}'"
    verts = _ring3d(raw["vertices"], f"{here}.vertices")
    if isinstance(verts, tuple):
        raise WorldError(f"{here}.vertices: the outer boundary must be a polygon, not a circle")
    # Newell's normal: robust for any planar polygon, orientation by the right-hand rule.
    nrm = np.zeros(3)
    for a, b in zip(verts, np.roll(verts, -1, axis=0)):
        nrm += np.cross(a, b)
    if np.linalg.norm(nrm) < 1e-9:
        raise WorldError(f"{here}.vertices: degenerate polygon (no area)")
    nrm /= np.linalg.norm(nrm)
    if "normal" in raw:
        hint = _vec3(raw["normal"], f"{here}.normal")
        if np.linalg.norm(hint) < 1e-9:
            raise WorldError(f"{here}.normal: zero vector")
        hint /= np.linalg.norm(hint)
        c = float(np.dot(hint, nrm))
        if abs(c) < math.cos(math.radians(5.0)):
            raise WorldError(
                f"{here}.normal: {hint.round(3).tolist()} is not perpendicular to the polygon "
                f"(polygon normal {nrm.round(3).tolist()})"
            )
        if c < 0:
            verts = verts[::-1].copy()
            nrm = -nrm
    origin = verts[0]
    u = verts[1] - verts[0]
    u -= np.dot(u, nrm) * nrm
    u /= np.linalg.norm(u)
    R = np.stack([u, np.cross(nrm, u), nrm], axis=1)
    outer = _project_ring(verts.tolist(), f"{here}.vertices", origin, R)
    if polygon_area(outer) < 0:  # cannot happen with Newell's normal; guards the frame maths
        outer = outer[::-1].copy()

    holes: list[np.ndarray] = []
    raw_holes = raw.get("holes", []) or []
    if not isinstance(raw_holes, list):
        raise WorldError(f"{here}.holes: must be a list of polygons or circles")
    for k, rh in enumerate(raw_holes):
        hw = f"{here}.holes[{k}]"
        hole = _project_ring(rh, hw, origin, R)
        if not np.all(points_in_rings(hole, [outer])) or rings_cross(hole, outer):
            raise WorldError(f"{hw}: the hole is not wholly inside the surface's outer boundary")
        for j, other in enumerate(holes):
            if (
                rings_cross(hole, other)
                or np.any(points_in_rings(hole, [other]))
                or np.any(points_in_rings(other, [hole]))
            ):
                raise WorldError(f"{hw}: the hole overlaps holes[{j}]")
        holes.append(hole)

    rust: list[RustPatch] = []
    raw_rust = raw.get("rust", []) or []
    if not isinstance(raw_rust, list):
        raise WorldError(f"{here}.rust: must be a list of {{polygon: ...}} or {{circle: ...}} patches")
    for k, rr in enumerate(raw_rust):
        rw = f"{here}.rust[{k}]"
        if not isinstance(rr, dict):
            raise WorldError(f"{rw}: expected {{polygon: [[x, y, z], ...]}} or {{circle: {{center, radius}}}}")
        _check_keys(rr, rw, required=set(), optional={"polygon", "circle", "colour"})
        if ("polygon" in rr) == ("circle" in rr):
            raise WorldError(f"{rw}: give exactly one of polygon or circle")
        shape = rr["polygon"] if "polygon" in rr else {"circle": rr["circle"]}
        ring = _project_ring(shape, rw, origin, R)
        if not np.all(points_in_rings(ring, [outer])):
            raise WorldError(f"{rw}: the rust patch reaches outside the surface")
        rust.append(RustPatch(ring=ring, colour=_colour(rr.get("colour", DEFAULT_RUST), f"{rw}.colour")))

    colour = _colour(raw.get("colour", DEFAULT_STEEL), f"{here}.colour")
    return Surface(name=name, index=i, origin=origin, R=R, outer=outer, holes=holes, colour=colour, rust=rust)


def _in_plane_axis(v: np.ndarray, surface: Surface, where: str) -> np.ndarray:
    n = surface.normal
    p = v - np.dot(v, n) * n
    if np.linalg.norm(p) < 0.1 * max(np.linalg.norm(v), 1e-12):
        raise WorldError(f"{where}: {v.tolist()} is (nearly) along the surface normal; it must lie in the surface")
    return p / np.linalg.norm(p)


def marker_quiet_zone(m: Marker, bits: int) -> float:
    """Side [m] of a marker's square including its white quiet zone (``bits`` = data cells per side)."""
    return m.size * (bits + 2 + 2 * m.border_cells) / (bits + 2)


def aruco_bits(dictionary: str) -> int:
    """Data cells per side of an ArUco dictionary (4 for DICT_4X4_*, 5 for ARUCO_ORIGINAL)."""
    if dictionary == "DICT_ARUCO_ORIGINAL":
        return 5
    return int(dictionary[5])


def _marker_square(m: Marker, surface: Surface) -> np.ndarray:
    half = marker_quiet_zone(m, aruco_bits(m.dictionary)) / 2.0
    local = np.array([[-half, -half, 0, 1], [half, -half, 0, 1], [half, half, 0, 1], [-half, half, 0, 1]])
    return surface.to_local((m.T_world_marker @ local.T).T[:, :3])[:, :2]


def _squares_overlap(a: Marker, b: Marker, surface: Surface) -> bool:
    sa, sb = _marker_square(a, surface), _marker_square(b, surface)
    return bool(rings_cross(sa, sb) or np.any(points_in_rings(sa, [sb])) or np.any(points_in_rings(sb, [sa])))


def _parse_marker(raw, where: str, surfaces: dict[str, Surface]) -> Marker:
    if not isinstance(raw, dict):
        raise WorldError(f"{where}: must be a mapping {{id, surface, center, size}}")
    _check_keys(
        raw, where, required={"id", "surface", "center", "size"}, optional={"dictionary", "x_axis", "border_cells"}
    )
    mid = raw["id"]
    if isinstance(mid, bool) or not isinstance(mid, int) or mid < 0:
        raise WorldError(f"{where}.id: must be a non-negative integer, got {mid!r}")
    dictionary = raw.get("dictionary", "DICT_4X4_50")
    if dictionary not in ARUCO_DICTIONARIES:
        raise WorldError(
            f"{where}.dictionary: unknown ArUco dictionary {dictionary!r} (one of {list(ARUCO_DICTIONARIES)})"
        )
    if dictionary != "DICT_ARUCO_ORIGINAL":
        capacity = int(dictionary.rsplit("_", 1)[1])
        if mid >= capacity:
            raise WorldError(f"{where}.id: {mid} is not in {dictionary} (ids 0..{capacity - 1})")
    sname = raw["surface"]
    if sname not in surfaces:
        raise WorldError(f"{where}.surface: no surface named {sname!r} (have {sorted(surfaces)})")
    s = surfaces[sname]
    size = _number(raw["size"], f"{where}.size", 0.005, 2.0)
    border = int(_number(raw.get("border_cells", 1), f"{where}.border_cells", 0, 10))
    center = _vec3(raw["center"], f"{where}.center")
    local = s.to_local(center)[0]
    if abs(local[2]) > PLANE_TOLERANCE:
        raise WorldError(
            f"{where}.center: {center.tolist()} is {local[2]:+.4f} m off surface '{sname}' "
            f"(tolerance {PLANE_TOLERANCE} m)"
        )
    x = _in_plane_axis(_vec3(raw.get("x_axis", s.R[:, 0].tolist()), f"{where}.x_axis"), s, f"{where}.x_axis")
    z = s.normal
    R = np.stack([x, np.cross(z, x), z], axis=1)
    m = Marker(
        id=mid,
        dictionary=dictionary,
        surface=sname,
        size=size,
        border_cells=border,
        T_world_marker=make_transform(R, s.to_world(local[None, :2])[0]),
    )
    square = _marker_square(m, s)
    if not np.all(s.contains_uv(square)) or any(rings_cross(square, r) for r in s.rings):
        raise WorldError(f"{where}: marker {mid} (with its white border) does not lie wholly on steel of '{sname}'")
    return m


def _parse_robot(raw, where: str, surfaces: dict[str, Surface]) -> tuple[np.ndarray, str]:
    if not isinstance(raw, dict):
        raise WorldError(f"{where}: must be a mapping {{surface, position, heading}}")
    _check_keys(raw, where, required={"surface", "position"}, optional={"heading"})
    sname = raw["surface"]
    if sname not in surfaces:
        raise WorldError(f"{where}.surface: no surface named {sname!r} (have {sorted(surfaces)})")
    s = surfaces[sname]
    pos = _vec3(raw["position"], f"{where}.position")
    local = s.to_local(pos)[0]
    if abs(local[2]) > 0.01:
        raise WorldError(f"{where}.position: {pos.tolist()} is {local[2]:+.3f} m off surface '{sname}'")
    if not s.contains_uv(local[None, :2])[0]:
        raise WorldError(f"{where}.position: {pos.tolist()} is not on the steel of '{sname}' (outside or in a hole)")
    x = _in_plane_axis(_vec3(raw.get("heading", s.R[:, 0].tolist()), f"{where}.heading"), s, f"{where}.heading")
    z = s.normal
    R = np.stack([x, np.cross(z, x), z], axis=1)
    return make_transform(R, s.to_world(local[None, :2])[0]), sname


def shipped_worlds_dir() -> Path:
    """The folder of the worlds shipped with ara_sim (its share directory's worlds/)."""
    return package_share("ara_sim", "worlds")


def resolve_world(name_or_path: str) -> Path:
    """A world file from a path, or from the name of a shipped world ('two_slabs', 'ibeam.yaml')."""
    p = Path(name_or_path).expanduser()
    if p.is_file():
        return p
    shipped = shipped_worlds_dir()
    for candidate in (shipped / name_or_path, shipped / f"{name_or_path}.yaml"):
        if candidate.is_file():
            return candidate
    names = sorted(f.stem for f in shipped.glob("*.yaml"))
    raise WorldError(f"no world file '{name_or_path}' (not a file; shipped worlds: {names})")
