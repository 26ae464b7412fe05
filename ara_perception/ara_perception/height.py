"""Height availability S_hc: is the target plane the standing surface (drivable)?

The paper compares the plane centroid's base-frame height with the base height for equality.
Equality never holds with noise, and a wall whose centroid happens to sit at the base height
would pass: here S_hc needs ``|z - base_height| <= tolerance`` AND the plane normal within
``max_tilt_deg`` of the base z axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class HeightResult:
    """S_hc and the quantities it was decided from."""

    available: bool
    height_difference: float  # [m] plane height minus standing surface height
    tilt_deg: float  # [deg] angle between plane normal and base z
    reason: str


def height_check(centroid_base, normal_base, base_height: float, tolerance: float, max_tilt_deg: float) -> HeightResult:
    """S_hc from the plane centroid and normal, both in base_link."""
    c = np.asarray(centroid_base, dtype=np.float64)
    n = np.asarray(normal_base, dtype=np.float64)
    n = n / np.linalg.norm(n)
    dz = float(c[2] - base_height)
    tilt = float(np.degrees(np.arccos(np.clip(n[2], -1.0, 1.0))))
    if abs(dz) > tolerance:
        where = "above" if dz > 0 else "below"
        return HeightResult(
            False,
            dz,
            tilt,
            f"plane {abs(dz) * 100:.1f} cm {where} the standing surface (tolerance {tolerance * 100:.1f} cm)",
        )
    if tilt > max_tilt_deg:
        return HeightResult(False, dz, tilt, f"plane tilted {tilt:.1f} deg from base z (max {max_tilt_deg:.1f})")
    return HeightResult(True, dz, tilt, "plane level with the standing surface")
