"""Parameters of the surface assessment (shared by the node and ``ara-assess``).

The names are the ROS parameter names of ``surface_assessor`` (dotted groups, e.g.
``foot.length``).  A YAML file may give them nested (``foot: {length: 0.24}``) or dotted
(``foot.length: 0.24``), under ``surface_assessor: ros__parameters:`` (or ``/**:``), as ROS 2
accepts both.  Defaults are the ARA lab's values (see ``config/surface_assessor.yaml``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

NODE_NAME = "surface_assessor"
AREA_METHODS = ("footprint", "paper")
REACH_METHODS = ("table", "none")


class ParameterError(ValueError):
    """A parameter value is missing, of the wrong type or outside its valid range."""


def _default_rotation() -> list[float]:
    # Camera optical frame (z forward, x right, y down) pitched 60 deg down, looking along
    # base x: the optical axis meets the standing surface ~0.58 m ahead of the lens, inside the
    # lab's 0.5..0.72 m depth pass-through band.
    return [0.6830127, -0.6830127, 0.1830127, -0.1830127]


@dataclass
class AssessorParams:
    """Every tunable of the pipeline, flat, with the ROS names given by :data:`PARAM_NAMES`."""

    camera_to_base_translation: list[float] = field(default_factory=lambda: [0.10, 0.0, 0.50])
    camera_to_base_rotation: list[float] = field(default_factory=_default_rotation)
    passthrough_min: list[float] = field(default_factory=lambda: [-1.0, -1.0, 0.5])
    passthrough_max: list[float] = field(default_factory=lambda: [1.0, 1.0, 0.72])
    voxel_size: float = 0.0
    ransac_distance_threshold: float = 0.01
    ransac_iterations: int = 100
    ransac_seed: int = 42
    ransac_sample_points: int = 4096
    plane_max_planes: int = 4
    plane_min_remaining_ratio: float = 0.3
    plane_min_inliers: int = 100
    boundary_slice_width: float = 0.02
    foot_length: float = 0.24
    foot_width: float = 0.28
    area_method: str = "footprint"
    area_candidates: int = 5
    area_neighbors: int = 3
    area_tolerance: float = 0.02
    foothold_cell_size: float = 0.005
    foothold_yaw_step_deg: float = 15.0
    foothold_min_clearance: float = 0.0
    foothold_fill_cells: int = 2
    foothold_max_gap: float = 0.02
    height_base_height: float = 0.0
    height_tolerance: float = 0.02
    height_max_tilt_deg: float = 10.0
    reach_method: str = "table"
    reach_table: str = ""
    reach_margin: float = 0.005
    reach_yaw_tolerance: float = 0.05
    reach_foot_separation: float = 0.22
    reach_wheel_contact_x: float = 0.17
    reach_wheel_contact_y: float = 0.10
    reach_edge_margin: float = 0.01
    reach_approach_step: float = 0.005
    reach_candidate_step: float = 0.005

    # -- conversion -------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Return ``{dotted ROS name: value}``."""
        return {name: getattr(self, attr) for name, attr in PARAM_NAMES.items()}

    def replace(self, **changes: Any) -> AssessorParams:
        """Return a validated copy with some attributes changed (attribute names)."""
        p = dataclasses.replace(self, **changes)
        p.validate()
        return p

    def validate(self) -> None:
        """Raise :class:`ParameterError` for any value outside its range."""
        for name, (lo, hi) in RANGES.items():
            v = getattr(self, PARAM_NAMES[name])
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ParameterError(f"{name} must be a number, got {v!r}")
            if not math.isfinite(v) or not lo <= v <= hi:
                raise ParameterError(f"{name}={v!r} outside [{lo}, {hi}]")
        for name in ("camera_to_base.translation", "passthrough.min", "passthrough.max"):
            _check_vector(name, getattr(self, PARAM_NAMES[name]), 3)
        q = _check_vector("camera_to_base.rotation", self.camera_to_base_rotation, 4)
        if abs(math.sqrt(sum(c * c for c in q)) - 1.0) > 1e-3:
            raise ParameterError(f"camera_to_base.rotation={q!r} is not a unit quaternion")
        if any(a >= b for a, b in zip(self.passthrough_min, self.passthrough_max)):
            raise ParameterError(
                f"passthrough.min {self.passthrough_min} must be below passthrough.max "
                f"{self.passthrough_max} on every axis"
            )
        if self.reach_method not in REACH_METHODS:
            raise ParameterError(f"reach.method={self.reach_method!r} not one of {REACH_METHODS}")
        if self.area_method not in AREA_METHODS:
            raise ParameterError(f"area.method={self.area_method!r} not one of {AREA_METHODS}")
        for name in (
            "ransac.iterations",
            "ransac.seed",
            "ransac.sample_points",
            "plane.max_planes",
            "plane.min_inliers",
            "area.candidates",
            "area.neighbors",
            "foothold.fill_cells",
        ):
            v = getattr(self, PARAM_NAMES[name])
            if not isinstance(v, int) or isinstance(v, bool):
                raise ParameterError(f"{name} must be an integer, got {v!r}")
        if self.foothold_cell_size > min(self.foot_length, self.foot_width) / 4:
            raise ParameterError(
                f"foothold.cell_size={self.foothold_cell_size} too coarse for a "
                f"{self.foot_length} x {self.foot_width} m foot (at most a quarter of its side)"
            )


def _check_vector(name: str, v: Any, n: int) -> list[float]:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise ParameterError(f"{name} must be a list of {n} numbers, got {v!r}")
    out = []
    for c in v:
        if isinstance(c, bool) or not isinstance(c, (int, float)) or not math.isfinite(c):
            raise ParameterError(f"{name} must hold finite numbers, got {v!r}")
        out.append(float(c))
    return out


# ROS name -> dataclass attribute
PARAM_NAMES: dict[str, str] = {
    "camera_to_base.translation": "camera_to_base_translation",
    "camera_to_base.rotation": "camera_to_base_rotation",
    "passthrough.min": "passthrough_min",
    "passthrough.max": "passthrough_max",
    "voxel_size": "voxel_size",
    "ransac.distance_threshold": "ransac_distance_threshold",
    "ransac.iterations": "ransac_iterations",
    "ransac.seed": "ransac_seed",
    "ransac.sample_points": "ransac_sample_points",
    "plane.max_planes": "plane_max_planes",
    "plane.min_remaining_ratio": "plane_min_remaining_ratio",
    "plane.min_inliers": "plane_min_inliers",
    "boundary.slice_width": "boundary_slice_width",
    "foot.length": "foot_length",
    "foot.width": "foot_width",
    "area.method": "area_method",
    "area.candidates": "area_candidates",
    "area.neighbors": "area_neighbors",
    "area.tolerance": "area_tolerance",
    "foothold.cell_size": "foothold_cell_size",
    "foothold.yaw_step_deg": "foothold_yaw_step_deg",
    "foothold.min_clearance": "foothold_min_clearance",
    "foothold.fill_cells": "foothold_fill_cells",
    "foothold.max_gap": "foothold_max_gap",
    "height.base_height": "height_base_height",
    "height.tolerance": "height_tolerance",
    "height.max_tilt_deg": "height_max_tilt_deg",
    "reach.method": "reach_method",
    "reach.table": "reach_table",
    "reach.margin": "reach_margin",
    "reach.yaw_tolerance": "reach_yaw_tolerance",
    "reach.foot_separation": "reach_foot_separation",
    "reach.wheel_contact_x": "reach_wheel_contact_x",
    "reach.wheel_contact_y": "reach_wheel_contact_y",
    "reach.edge_margin": "reach_edge_margin",
    "reach.approach_step": "reach_approach_step",
    "reach.candidate_step": "reach_candidate_step",
}

# numeric ranges [lo, hi] (units as in the YAML comments)
RANGES: dict[str, tuple[float, float]] = {
    "voxel_size": (0.0, 0.1),  # 0 disables the voxel filter
    "ransac.distance_threshold": (1e-4, 0.2),
    "ransac.iterations": (1, 100000),
    "ransac.seed": (0, 2**31 - 1),
    "ransac.sample_points": (0, 10**6),
    "plane.max_planes": (1, 20),
    "plane.min_remaining_ratio": (0.0, 1.0),
    "plane.min_inliers": (3, 10**7),
    "boundary.slice_width": (1e-3, 1.0),
    "foot.length": (0.01, 2.0),
    "foot.width": (0.01, 2.0),
    "area.candidates": (1, 1000),
    "area.neighbors": (1, 100),
    "area.tolerance": (0.0, 1.0),
    "foothold.cell_size": (1e-3, 0.05),
    "foothold.yaw_step_deg": (1.0, 90.0),
    "foothold.min_clearance": (0.0, 0.5),
    "foothold.fill_cells": (0, 10),
    "foothold.max_gap": (0.0, 0.1),
    "height.base_height": (-10.0, 10.0),
    "height.tolerance": (1e-4, 1.0),
    "height.max_tilt_deg": (0.0, 90.0),
    "reach.margin": (0.0, 0.1),
    "reach.yaw_tolerance": (0.0, 0.5),
    "reach.foot_separation": (0.1, 1.0),
    "reach.wheel_contact_x": (0.0, 1.0),
    "reach.wheel_contact_y": (0.0, 1.0),
    "reach.edge_margin": (0.0, 0.5),
    "reach.approach_step": (1e-3, 0.05),
    "reach.candidate_step": (1e-3, 0.05),
}

DESCRIPTIONS: dict[str, str] = {
    "camera_to_base.translation": "[m] camera origin in base_link (p_base = R p_cam + t)",
    "camera_to_base.rotation": "[qx,qy,qz,qw] camera -> base_link rotation",
    "passthrough.min": "[m] lower corner of the pass-through box, camera frame",
    "passthrough.max": "[m] upper corner of the pass-through box, camera frame",
    "voxel_size": "[m] voxel leaf for downsampling (0 = off: the foothold raster is the grid)",
    "ransac.distance_threshold": "[m] RANSAC inlier distance",
    "ransac.iterations": "RANSAC iterations per plane",
    "ransac.seed": "seed of the RANSAC sampling (reproducible planes)",
    "ransac.sample_points": "RANSAC on a subsample of this many points, inliers selected at "
    "full resolution (0 = Open3D RANSAC on all points)",
    "plane.max_planes": "most planes extracted in turn",
    "plane.min_remaining_ratio": "extract another plane while this fraction of points remains",
    "plane.min_inliers": "planes with fewer inliers (full resolution; after the voxel grid "
    "when voxel_size > 0) are ignored",
    "boundary.slice_width": "[m] slice width alpha_s of Algorithm 1",
    "foot.length": "[m] foot rectangle length (foot pose x axis)",
    "foot.width": "[m] foot rectangle width",
    "area.method": "footprint (safe raster search) or paper (Algorithm 2)",
    "area.candidates": "n: boundary points nearest the centroid tried (paper)",
    "area.neighbors": "m: boundary neighbours per rectangle point (paper)",
    "area.tolerance": "t: relative distance tolerance (paper)",
    "foothold.cell_size": "[m] occupancy raster cell (footprint)",
    "foothold.yaw_step_deg": "[deg] foot yaw search step (footprint)",
    "foothold.min_clearance": "[m] required clearance from foot to surface edge (footprint)",
    "foothold.fill_cells": "empty specks up to this many cells are dropouts, filled (footprint)",
    "foothold.max_gap": "[m] unmeasured gaps narrower than this, measured on both sides on "
    "the plane, are bridged (footprint; 0 = never)",
    "height.base_height": "[m] standing surface height in base_link",
    "height.tolerance": "[m] allowed plane height difference for S_hc",
    "height.max_tilt_deg": "[deg] allowed plane normal tilt from base z for S_hc",
    "reach.method": "table (a foothold the arm reaches, ara_inchworm's reach table) or none (most clearance)",
    "reach.table": "reach table .npz (empty: the one installed with ara_inchworm)",
    "reach.margin": "[m] kept from the border of the arm's reachable region",
    "reach.yaw_tolerance": "[rad] free yaw of the jump planner (its yaw_tolerance)",
    "reach.foot_separation": "[m] distance between the feet in the mobile configuration",
    "reach.wheel_contact_x": "[m] front wheel contacts ahead of base_link",
    "reach.wheel_contact_y": "[m] wheel contacts either side of base_link",
    "reach.edge_margin": "[m] an approach stops the front wheels this short of the standing edge",
    "reach.approach_step": "[m] resolution of the approach distance",
    "reach.candidate_step": "[m] spacing of the foot centres tried for reach",
}

_ATTR_TO_NAME = {a: n for n, a in PARAM_NAMES.items()}


def _coerce(name: str, value: Any, default: Any) -> Any:
    """Convert a YAML/CLI value to the type of the default, refusing what does not fit."""
    if isinstance(default, list):
        if not isinstance(value, (list, tuple)):
            raise ParameterError(f"{name} must be a list, got {value!r}")
        try:
            return [float(v) for v in value]
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"{name} must hold numbers, got {value!r}") from exc
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ParameterError(f"{name} must be a string, got {value!r}")
        return value
    if isinstance(default, int):
        if isinstance(value, float) and value.is_integer():
            return int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(f"{name} must be an integer, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{name} must be a number, got {value!r}")
    return float(value)


def flatten(tree: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Flatten nested groups into dotted names (``{'a': {'b': 1}}`` -> ``{'a.b': 1}``)."""
    out: dict[str, Any] = {}
    for k, v in tree.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def from_dict(values: dict[str, Any], base: AssessorParams | None = None) -> AssessorParams:
    """Build validated params from ``{dotted name: value}`` (nested dicts allowed).

    Unknown names raise :class:`ParameterError` (a typo must not be silently ignored).
    """
    p = dataclasses.replace(base) if base is not None else AssessorParams()
    for name, value in flatten(values).items():
        if name not in PARAM_NAMES:
            raise ParameterError(f"unknown parameter {name!r}")
        attr = PARAM_NAMES[name]
        setattr(p, attr, _coerce(name, value, getattr(p, attr)))
    p.validate()
    return p


def load_yaml(path: str | Path, base: AssessorParams | None = None, node_name: str = NODE_NAME) -> AssessorParams:
    """Read a ROS 2 params file (``node: ros__parameters: ...``) or a plain mapping."""
    try:
        doc = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ParameterError(f"cannot read params file {path}: {exc}") from exc
    if doc is None:
        return from_dict({}, base)
    if not isinstance(doc, dict):
        raise ParameterError(f"params file {path} is not a mapping")
    section: Any = None
    for key in (node_name, f"/{node_name}", "/**"):
        if key in doc and isinstance(doc[key], dict):
            section = doc[key].get("ros__parameters", {})
            break
    if section is None:
        section = doc.get("ros__parameters", doc)
    if not isinstance(section, dict):
        raise ParameterError(f"params file {path}: ros__parameters is not a mapping")
    return from_dict(section, base)


def parse_assignment(text: str) -> tuple[str, Any]:
    """Parse ``key=value`` (value as YAML: ``foot.length=0.3``, ``passthrough.min=[0,0,0.4]``)."""
    if "=" not in text:
        raise ParameterError(f"expected key=value, got {text!r}")
    key, raw = text.split("=", 1)
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as exc:
        raise ParameterError(f"cannot parse value of {key}: {raw!r}") from exc
    return key.strip(), value
