"""Seeded worlds as users meet them, for the mission benchmark (no rclpy).

Each generated world is a plain world document (the YAML format of ``worlds/``, checked by
``parse_world``) of one *kind*:

| kind | structure | the mission |
|---|---|---|
| ``wall`` | a floor and a perpendicular wall 0.9-1.8 m ahead (two_slabs' layout) | cross |
| ``step_down`` | an upper slab, a 3-7 cm step down 0.9-1.5 m ahead, a lower slab | cross |
| ``step_up`` | a lower slab, a 3-6 cm step up 0.9-1.5 m ahead, an upper slab | cross if the arm reaches, else hold |
| ``gap`` | ibeam's deck, a 0.10 m gap and a flange 5 cm lower | hold |
| ``deep_step`` | a 20 cm step down | hold |

The robot starts at the origin up to 8 cm off to the side and up to 8 deg off in heading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: kind -> what the mission must do: "cross", "hold", or "either" (cross where the reach allows,
#: else hold with the reason)
KINDS = {"wall": "cross", "step_down": "cross", "step_up": "either", "gap": "hold", "deep_step": "hold"}
HALF_WIDTH = 0.45  # [m] half the slabs' width (the shipped worlds')
MAX_OFFSET = 0.08  # [m] sideways start offset bound
MAX_HEADING_DEG = 8.0  # [deg] start heading bound


class WorldGenError(ValueError):
    """An unknown kind or a parameter outside the generator's ranges."""


@dataclass(frozen=True)
class WorldSpec:
    """The drawn parameters of one generated world."""

    kind: str
    seed: int
    distance: float  # [m] from the start to the next surface's edge (wall face, step, deck edge)
    height: float  # [m] the next surface's height relative to the standing one (wall: its top)
    offset: float  # [m] start position along world y
    heading_deg: float  # [deg] start heading about z

    @property
    def expect(self) -> str:
        return KINDS[self.kind]

    @property
    def name(self) -> str:
        return f"{self.kind}_{self.seed:03d}"


def draw(kind: str, seed: int) -> WorldSpec:
    """The parameters of world ``seed`` of ``kind`` (deterministic)."""
    if kind not in KINDS:
        raise WorldGenError(f"unknown kind {kind!r}; one of {sorted(KINDS)}")
    rng = np.random.default_rng([seed, sorted(KINDS).index(kind)])
    offset = float(rng.uniform(-MAX_OFFSET, MAX_OFFSET))
    heading = float(rng.uniform(-MAX_HEADING_DEG, MAX_HEADING_DEG))
    if kind == "wall":
        distance, height = float(rng.uniform(0.9, 1.8)), 0.9
    elif kind == "step_down":
        distance, height = float(rng.uniform(0.9, 1.5)), -float(rng.uniform(0.03, 0.07))
    elif kind == "step_up":
        distance, height = float(rng.uniform(0.9, 1.5)), float(rng.uniform(0.03, 0.06))
    elif kind == "gap":
        distance, height = float(rng.uniform(0.85, 1.2)), -0.05
    else:
        distance, height = float(rng.uniform(0.9, 1.5)), -0.20
    return WorldSpec(kind, seed, round(distance, 3), round(height, 3), round(offset, 3), round(heading, 2))


def _rect(x0: float, x1: float, z: float, y0: float = -HALF_WIDTH, y1: float = HALF_WIDTH) -> list:
    return [[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]]


def world_doc(spec: WorldSpec) -> dict:
    """The world document (``parse_world``'s input) of ``spec``."""
    d, h = spec.distance, spec.height
    start = -0.45
    surfaces: list[dict] = []
    if spec.kind == "wall":
        surfaces.append(
            {
                "name": "floor",
                "normal": [0, 0, 1],
                "vertices": _rect(start, d, 0.0),
                "rust": [{"circle": {"center": [0.5 * d, 0.2, 0.0], "radius": 0.04}}],
            }
        )
        surfaces.append(
            {
                "name": "wall",
                "normal": [-1, 0, 0],
                "vertices": [[d, -HALF_WIDTH, 0.0], [d, HALF_WIDTH, 0.0], [d, HALF_WIDTH, h], [d, -HALF_WIDTH, h]],
                "rust": [{"circle": {"center": [d, 0.2, 0.4], "radius": 0.05}}],
            }
        )
        standing = "floor"
    elif spec.kind in ("step_down", "deep_step", "step_up"):
        lo, hi = min(0.0, h), max(0.0, h)
        surfaces.append(
            {
                "name": "near",
                "normal": [0, 0, 1],
                "vertices": _rect(start, d, 0.0),
                "rust": [{"circle": {"center": [0.5 * d, -0.2, 0.0], "radius": 0.04}}],
            }
        )
        surfaces.append(
            {
                "name": "riser",
                "normal": [1 if h < 0 else -1, 0, 0],
                "vertices": [[d, -HALF_WIDTH, lo], [d, HALF_WIDTH, lo], [d, HALF_WIDTH, hi], [d, -HALF_WIDTH, hi]],
            }
        )
        surfaces.append(
            {
                "name": "far",
                "normal": [0, 0, 1],
                "vertices": _rect(d, d + 1.2, h),
                "rust": [{"circle": {"center": [d + 0.6, 0.25, h], "radius": 0.05}}],
            }
        )
        standing = "near"
    elif spec.kind == "gap":
        surfaces.append({"name": "deck", "normal": [0, 0, 1], "vertices": _rect(start, d, 0.0, -0.5, 0.5)})
        f0, f1 = d + 0.10, d + 0.46
        surfaces.append({"name": "flange_top", "normal": [0, 0, 1], "vertices": _rect(f0, f1, h, -0.8, 0.8)})
        surfaces.append(
            {
                "name": "flange_edge",
                "normal": [-1, 0, 0],
                "vertices": [[f0, -0.8, h - 0.015], [f0, 0.8, h - 0.015], [f0, 0.8, h], [f0, -0.8, h]],
            }
        )
        standing = "deck"
    else:  # pragma: no cover - draw() refuses unknown kinds
        raise WorldGenError(f"unknown kind {spec.kind!r}")
    yaw = math.radians(spec.heading_deg)
    why = {
        "cross": "generated: crossable (mission benchmark)",
        "hold": "generated: no foothold the arm reaches across it",
        "either": "generated: crossed where the reach model allows, else HOLD with its reason",
    }[spec.expect]
    return {
        "name": spec.name,
        "description": (
            f"generated {spec.kind}: next surface {d:.3f} m ahead, height {h:+.3f} m, start "
            f"{spec.offset:+.3f} m sideways, heading {spec.heading_deg:+.1f} deg"
        ),
        "texel_size": 0.002,
        "seed": int(spec.seed),
        "surfaces": surfaces,
        # the world format has cross | hold; "either" worlds are judged by the benchmark itself
        "mission": {"expect": "hold" if spec.expect == "hold" else "cross", "why": why},
        "robot": {
            "surface": standing,
            "position": [0.0, spec.offset, 0.0],
            "heading": [round(math.cos(yaw), 6), round(math.sin(yaw), 6), 0.0],
        },
    }


def generate(n: int, seed: int = 0, kinds: tuple[str, ...] = tuple(KINDS)) -> list[WorldSpec]:
    """``n`` world specs cycling through ``kinds`` (seeds ``seed``, ``seed + 1``, ...)."""
    if n < 1:
        raise WorldGenError(f"n must be >= 1, got {n}")
    return [draw(kinds[i % len(kinds)], seed + i) for i in range(n)]


__all__ = ["KINDS", "WorldGenError", "WorldSpec", "draw", "generate", "world_doc"]
