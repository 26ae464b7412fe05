"""Painting the world's surfaces: steel paint, rust patches and ArUco markers on a texel grid.

Each surface gets a raster over its 2-D bounding box (``texel_size`` per texel) holding its colour
and flags. The flags also make the camera fast: a texel wholly on steel or wholly off it answers
"is this ray on steel?" by one lookup; only texels that a boundary (outer ring or hole) crosses
carry :data:`BAND` and are settled by the exact polygon test, so the raster never costs accuracy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ara_sim.world import Marker, Surface, World, WorldError, aruco_bits, marker_quiet_zone

STEEL = np.uint8(1)  # texel centre on steel
BAND = np.uint8(2)  # a boundary crosses the texel: use the exact test
RUST = np.uint8(4)  # painted with rust
MARKER = np.uint8(8)  # part of a marker (black square or its quiet zone)

MAX_TEXELS = 60_000_000  # all surfaces together: about 240 MB of rasters
_SHIFT = 4  # cv2 sub-pixel bits for polygon rasterisation
MARKER_BLACK = (18, 18, 20)
MARKER_WHITE = (236, 236, 232)


@dataclass
class SurfaceTexture:
    """The painted raster of one surface. Texel (row j, column i) covers
    u in [u0 + i*texel, u0 + (i+1)*texel) and v in [v0 + j*texel, v0 + (j+1)*texel)."""

    u0: float
    v0: float
    texel: float
    flags: np.ndarray  # (rows, cols) uint8: STEEL | BAND | RUST | MARKER
    rgb: np.ndarray  # (rows, cols, 3) uint8

    @property
    def shape(self) -> tuple[int, int]:
        return self.flags.shape

    def index(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flat texel indices of surface points and whether they fall in the raster at all."""
        rows, cols = self.flags.shape
        i = np.floor((u - self.u0) * (1.0 / self.texel)).astype(np.int64)
        j = np.floor((v - self.v0) * (1.0 / self.texel)).astype(np.int64)
        ok = (i >= 0) & (i < cols) & (j >= 0) & (j < rows)
        return np.where(ok, j * cols + i, 0), ok


def _to_px(ring: np.ndarray, u0: float, v0: float, texel: float) -> np.ndarray:
    # Texel centres sit at integer pixel coordinates for cv2: shift by half a texel.
    px = np.stack([(ring[:, 0] - u0) / texel - 0.5, (ring[:, 1] - v0) / texel - 0.5], axis=1)
    return np.round(px * (1 << _SHIFT)).astype(np.int32).reshape(-1, 1, 2)


def _value_noise(rng: np.random.Generator, shape: tuple[int, int], period_texels: float) -> np.ndarray:
    """Smooth noise in about [-1, 1] with features ``period_texels`` wide (bicubic upsampling)."""
    rows, cols = shape
    small = (max(2, int(math.ceil(rows / period_texels)) + 2), max(2, int(math.ceil(cols / period_texels)) + 2))
    coarse = rng.standard_normal(small).astype(np.float32)
    return cv2.resize(coarse, (cols, rows), interpolation=cv2.INTER_CUBIC).clip(-2.5, 2.5) / 2.5


def marker_pattern(m: Marker) -> np.ndarray:
    """The marker's cells (side = bits + 2 + 2*border) as booleans, True = white, row 0 = top."""
    bits = aruco_bits(m.dictionary)
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, m.dictionary))
    img = cv2.aruco.generateImageMarker(dictionary, m.id, bits + 2)
    cells = np.ones((bits + 2 + 2 * m.border_cells,) * 2, dtype=bool)
    b = m.border_cells
    cells[b : b + bits + 2, b : b + bits + 2] = img > 127
    return cells


def paint_surface(surface: Surface, markers: list[Marker], texel: float, rng: np.random.Generator) -> SurfaceTexture:
    """Rasterise one surface: steel flags, exact-test band, mottled paint, rust, markers."""
    u0, v0 = surface.outer.min(axis=0) - texel
    u1, v1 = surface.outer.max(axis=0) + texel
    cols, rows = int(math.ceil((u1 - u0) / texel)), int(math.ceil((v1 - v0) / texel))
    flags = np.zeros((rows, cols), dtype=np.uint8)
    steel = np.zeros((rows, cols), dtype=np.uint8)
    rings_px = [_to_px(r, u0, v0, texel) for r in surface.rings]
    # Steel = the outer ring minus the holes. Texels the rasteriser could get either way lie in
    # the band below and are decided by the exact test.
    cv2.fillPoly(steel, rings_px[:1], 1, lineType=cv2.LINE_8, shift=_SHIFT)
    for hole_px in rings_px[1:]:
        cv2.fillPoly(steel, [hole_px], 0, lineType=cv2.LINE_8, shift=_SHIFT)
    flags |= steel * STEEL
    band = np.zeros_like(flags)
    # 3 texels wide: every texel the boundary passes through is within sqrt(2)/2 of the line.
    cv2.polylines(band, rings_px, True, 1, thickness=3, lineType=cv2.LINE_8, shift=_SHIFT)
    flags |= band * BAND

    base = np.array(surface.colour, dtype=np.float32)
    mottle = 1.0 + 0.07 * _value_noise(rng, (rows, cols), 0.03 / texel)
    grain = 1.0 + 0.03 * rng.standard_normal((rows, cols)).astype(np.float32)
    rgb = base[None, None, :] * (mottle * grain)[..., None]

    for patch in surface.rust:
        # Work in the patch's bounding box only: a patch is small, the surface may be large.
        lo = np.floor((patch.ring.min(axis=0) - (u0, v0)) / texel).astype(int) - 1
        hi = np.ceil((patch.ring.max(axis=0) - (u0, v0)) / texel).astype(int) + 2
        i0, j0 = max(lo[0], 0), max(lo[1], 0)
        i1, j1 = min(hi[0], cols), min(hi[1], rows)
        shape = (j1 - j0, i1 - i0)
        m = np.zeros(shape, dtype=np.uint8)
        cv2.fillPoly(
            m, [_to_px(patch.ring, u0 + i0 * texel, v0 + j0 * texel, texel)], 1, lineType=cv2.LINE_8, shift=_SHIFT
        )
        sel = m.astype(bool)
        # Corrosion: blotchy dark/bright brown at two scales, plus pits.
        blotch = 1.0 + 0.25 * _value_noise(rng, shape, 0.012 / texel) + 0.12 * _value_noise(rng, shape, 0.004 / texel)
        pits = np.where(rng.random(shape) < 0.02, 0.55, 1.0).astype(np.float32)
        tone = blotch * pits * grain[j0:j1, i0:i1]
        rust_rgb = np.array(patch.colour, dtype=np.float32)[None, None, :] * tone[..., None]
        rgb[j0:j1, i0:i1][sel] = rust_rgb[sel]
        flags[j0:j1, i0:i1][sel] |= RUST

    for marker in markers:
        _paint_marker(marker, surface, u0, v0, texel, flags, rgb)

    return SurfaceTexture(
        u0=float(u0), v0=float(v0), texel=texel, flags=flags, rgb=np.clip(rgb, 0, 255).astype(np.uint8)
    )


def _paint_marker(m: Marker, s: Surface, u0, v0, texel, flags, rgb) -> None:
    cells = marker_pattern(m)
    n_cells = cells.shape[0]
    side = marker_quiet_zone(m, aruco_bits(m.dictionary))
    cell = side / n_cells
    c = s.to_local(m.T_world_marker[:3, 3])[0, :2]
    mx = (m.T_world_marker[:3, 0] @ s.R)[:2]
    my = (m.T_world_marker[:3, 1] @ s.R)[:2]
    reach = side * math.sqrt(0.5) + texel
    i0, i1 = int((c[0] - reach - u0) / texel), int(math.ceil((c[0] + reach - u0) / texel))
    j0, j1 = int((c[1] - reach - v0) / texel), int(math.ceil((c[1] + reach - v0) / texel))
    rows, cols = flags.shape
    i0, j0, i1, j1 = max(i0, 0), max(j0, 0), min(i1, cols), min(j1, rows)
    jj, ii = np.mgrid[j0:j1, i0:i1]
    du = u0 + (ii + 0.5) * texel - c[0]
    dv = v0 + (jj + 0.5) * texel - c[1]
    a = du * mx[0] + dv * mx[1]  # marker x
    b = du * my[0] + dv * my[1]  # marker y (up)
    col = np.floor((a + side / 2) / cell).astype(int)
    row = np.floor((side / 2 - b) / cell).astype(int)
    inside = (col >= 0) & (col < n_cells) & (row >= 0) & (row < n_cells)
    white = np.zeros_like(inside)
    white[inside] = cells[row[inside], col[inside]]
    region_rgb = rgb[j0:j1, i0:i1]
    region_rgb[inside & white] = MARKER_WHITE
    region_rgb[inside & ~white] = MARKER_BLACK
    flags[j0:j1, i0:i1][inside] |= MARKER


def paint_world(world: World) -> list[SurfaceTexture]:
    """Textures of every surface of ``world`` (deterministic: seeded by ``world.seed``)."""
    total = 0
    for s in world.surfaces:
        ext = s.outer.max(axis=0) - s.outer.min(axis=0)
        total += int((ext[0] / world.texel_size + 3) * (ext[1] / world.texel_size + 3))
    if total > MAX_TEXELS:
        raise WorldError(
            f"world '{world.name}': {total / 1e6:.0f} M texels at texel_size {world.texel_size} m exceed "
            f"{MAX_TEXELS / 1e6:.0f} M: use a larger texel_size"
        )
    rng = np.random.default_rng(world.seed)
    return [
        paint_surface(s, [m for m in world.markers if m.surface == s.name], world.texel_size, rng)
        for s in world.surfaces
    ]
