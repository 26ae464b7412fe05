"""A virtual RGB-D camera (ASUS Xtion Pro Live-like) ray-casting the world's surfaces in numpy.

Every pixel's ray is intersected with every visible surface plane at once (the rays' directions
are separable in the pixel row and column, so a plane costs a few broadcast multiply-adds per
pixel), the hit is looked up in the surface's painted raster, and a z-buffer keeps the nearest.
Depth then gets the Xtion's axial noise (sigma = k z^2), random dropouts, grazing-angle and
range dropouts, and shadow dropouts at depth discontinuities.

The output is what the driver of a registered RGB-D camera publishes: an organized xyz cloud in
the optical frame (z forward, x right, y down; NaN where there is no return) and the rgb8
image of the same pixels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ara_sim.geometry import invert_transform, points_in_rings
from ara_sim.texture import BAND, MARKER, RUST, STEEL, SurfaceTexture, paint_world
from ara_sim.world import World

NEAR = 0.01  # [m] rays closer than this do not hit (the lens)


class CameraError(ValueError):
    """Bad camera intrinsics, noise parameters or pose."""


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics [px] of the depth-registered image (Xtion Pro Live defaults)."""

    width: int = 640
    height: int = 480
    fx: float = 570.3
    fy: float = 570.3
    cx: float = 319.5
    cy: float = 239.5

    def validate(self) -> None:
        """Raise :class:`CameraError` unless the intrinsics describe a usable camera."""
        if not (8 <= self.width <= 8192 and 8 <= self.height <= 8192):
            raise CameraError(f"image size {self.width}x{self.height} out of range [8, 8192]")
        for name in ("fx", "fy", "cx", "cy"):
            if not math.isfinite(getattr(self, name)):
                raise CameraError(f"{name} = {getattr(self, name)} is not finite")
        if self.fx <= 0 or self.fy <= 0:
            raise CameraError(f"focal lengths must be positive, got fx={self.fx} fy={self.fy}")

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class DepthNoise:
    """The depth sensor's error model.

    ``axial_coefficient`` k gives sigma_z = k z^2 [m] (z in m): the structured-light disparity
    error of the Kinect/Xtion family. The others remove returns the sensor cannot give.
    """

    axial_coefficient: float = 1.425e-3  # [1/m]
    dropout_probability: float = 0.005  # random missing pixels
    min_range: float = 0.35  # [m] closer: no return (the Xtion's near limit)
    max_range: float = 3.5  # [m]
    max_incidence_deg: float = 80.0  # [deg] steeper grazing: the pattern is not seen
    shadow_jump: float = 0.04  # [m] depth jump between neighbours that shadows the far pixel; 0 = off
    rgb_noise: float = 2.0  # sigma of the colour noise [0-255 levels]; 0 = off

    def validate(self) -> None:
        """Raise :class:`CameraError` for values the model cannot use."""
        checks = [
            ("axial_coefficient", 0.0 <= self.axial_coefficient <= 0.1),
            ("dropout_probability", 0.0 <= self.dropout_probability <= 1.0),
            ("min_range", 0.0 <= self.min_range),
            ("max_range", self.max_range > self.min_range),
            ("max_incidence_deg", 0.0 < self.max_incidence_deg <= 90.0),
            ("shadow_jump", self.shadow_jump >= 0.0),
            ("rgb_noise", 0.0 <= self.rgb_noise <= 50.0),
        ]
        for name, ok in checks:
            value = getattr(self, name)
            if not (ok and math.isfinite(value)):
                raise CameraError(f"depth noise {name} = {value} is out of range")


NO_NOISE = DepthNoise(
    axial_coefficient=0.0,
    dropout_probability=0.0,
    min_range=0.0,
    max_range=1e6,
    max_incidence_deg=90.0,
    shadow_jump=0.0,
    rgb_noise=0.0,
)


@dataclass
class RgbdFrame:
    """One rendered frame. ``xyz``: (H, W, 3) float32 in the optical frame, NaN = no return;
    ``rgb``: (H, W, 3) uint8; ``true_depth``: noiseless z [m] of the visible surface (NaN = none);
    ``surface_id``: index of the visible surface (-1 = none); ``rust``/``marker``: what is seen."""

    xyz: np.ndarray
    rgb: np.ndarray
    true_depth: np.ndarray
    surface_id: np.ndarray
    rust: np.ndarray
    marker: np.ndarray

    @property
    def depth(self) -> np.ndarray:
        return self.xyz[..., 2]


class VirtualRgbdCamera:
    """Renders :class:`RgbdFrame` s of a :class:`World` from camera poses (T_world_cam, optical frame)."""

    def __init__(
        self,
        world: World,
        intrinsics: CameraIntrinsics | None = None,
        noise: DepthNoise | None = None,
        textures: list[SurfaceTexture] | None = None,
        two_sided: bool = True,
        ambient: float = 0.35,
    ) -> None:
        self.world = world
        self.intrinsics = intrinsics or CameraIntrinsics()
        self.intrinsics.validate()
        self.noise = noise or DepthNoise()
        self.noise.validate()
        self.textures = textures if textures is not None else paint_world(world)
        if len(self.textures) != len(world.surfaces):
            raise CameraError("one texture per surface is needed")
        self.two_sided = two_sided
        self.ambient = float(ambient)
        k = self.intrinsics
        self._xn = ((np.arange(k.width, dtype=np.float64) - k.cx) / k.fx).astype(np.float32)
        self._yn = ((np.arange(k.height, dtype=np.float64) - k.cy) / k.fy).astype(np.float32)
        self._ray_x = np.broadcast_to(self._xn[None, :], (k.height, k.width))
        self._ray_y = np.broadcast_to(self._yn[:, None], (k.height, k.width))
        self._inv_norm = (1.0 / np.sqrt(self._ray_x**2 + self._ray_y**2 + 1.0)).astype(np.float32)
        self._rgb_noise = None
        # All textures in one flat table (texel 0 = the background, flags 0), colours packed in
        # a uint32: the final colour and flag lookups are then one np.take each for the whole
        # image, instead of a masked gather per surface.
        self._offsets = []
        packed, flags = [np.array([0], np.uint32)], [np.zeros(1, np.uint8)]
        bg = np.zeros(4, np.uint8)
        bg[:3] = world.background
        packed[0][:] = bg.view(np.uint32)
        offset = 1
        for tex in self.textures:
            rgba = np.zeros(tex.flags.shape + (4,), np.uint8)
            rgba[..., :3] = tex.rgb
            packed.append(rgba.reshape(-1, 4).view(np.uint32).ravel())
            flags.append(tex.flags.ravel())
            self._offsets.append(offset)
            offset += tex.flags.size
        if offset >= 2**31:
            raise CameraError(f"{offset} texels do not fit a 32-bit index: use a larger texel_size")
        self._packed = np.concatenate(packed)
        self._flags = np.concatenate(flags)
        self._cache = None  # (pose bytes, geometry of that pose)
        self._rings32 = [[r.astype(np.float64) for r in s.rings] for s in world.surfaces]

    # ------------------------------------------------------------------------------------------
    def _pixel_box(self, pts_cam: np.ndarray) -> tuple[int, int, int, int] | None:
        """Image rows/cols [r0, r1) x [c0, c1) that can see a polygon with camera-frame vertices."""
        k = self.intrinsics
        z = pts_cam[:, 2]
        if np.all(z <= NEAR):
            return None  # wholly behind the camera
        if np.any(z <= NEAR):
            return 0, k.height, 0, k.width  # straddles the camera plane: no finite projection
        u = k.fx * pts_cam[:, 0] / z + k.cx
        v = k.fy * pts_cam[:, 1] / z + k.cy
        c0, c1 = max(int(math.floor(u.min())) - 1, 0), min(int(math.ceil(u.max())) + 2, k.width)
        r0, r1 = max(int(math.floor(v.min())) - 1, 0), min(int(math.ceil(v.max())) + 2, k.height)
        if c0 >= c1 or r0 >= r1:
            return None
        return r0, r1, c0, c1

    def render(self, T_world_cam: np.ndarray, rng: np.random.Generator | None = None, noise: bool = True) -> RgbdFrame:
        """Render the frame seen from ``T_world_cam`` (4x4, camera optical frame -> world).

        ``rng`` drives the noise (a fresh unseeded one when None); ``noise=False`` gives the exact
        geometry (no depth noise, no dropouts, no colour noise).
        """
        T_world_cam = np.asarray(T_world_cam, dtype=float)
        if T_world_cam.shape != (4, 4) or not np.all(np.isfinite(T_world_cam)):
            raise CameraError("camera pose must be a finite 4x4 transform")
        key = T_world_cam.tobytes()
        if self._cache is not None and self._cache[0] == key:
            # The robot stands still (assessing, jumping): the geometry is the same, only the
            # sensor noise is new. The world is static, so this is exact.
            true_depth, sid, shade, rgb16_clean, flags = self._cache[1:]
        else:
            true_depth, sid, shade, rgb16_clean, flags = self._geometry(T_world_cam)
            for a in (true_depth, sid, shade, rgb16_clean, flags):
                a.setflags(write=False)
            self._cache = (key, true_depth, sid, shade, rgb16_clean, flags)
        return self._sense(true_depth, sid, shade, rgb16_clean, flags, rng, noise)

    def _geometry(self, T_world_cam: np.ndarray):
        """Noise-free ray casting: (true depth, surface id, |cos incidence|, shaded rgb int16, flags)."""
        k = self.intrinsics
        H, W = k.height, k.width
        T_cam_world = invert_transform(T_world_cam)
        Rcw, tcw = T_cam_world[:3, :3], T_cam_world[:3, 3]

        depth = np.full((H, W), np.inf, dtype=np.float32)
        sid = np.full((H, W), -1, dtype=np.int16)
        den = np.zeros((H, W), dtype=np.float32)  # n . ray of the visible surface (shading)
        texel = np.zeros((H, W), dtype=np.int32)  # index into the texel table (0 = background)
        f32 = np.float32

        for s, tex, rings, offset in zip(self.world.surfaces, self.textures, self._rings32, self._offsets):
            box = self._pixel_box((s.to_world(s.outer) @ Rcw.T) + tcw)
            if box is None:
                continue
            r0, r1, c0, c1 = box
            n = Rcw @ s.normal
            o = Rcw @ s.origin + tcw
            num = float(n @ o)  # n.(o - camera): negative when the camera is on the normal's side
            if not self.two_sided and num >= 0:
                continue
            if abs(num) < 1e-9:
                continue  # the camera lies in the plane: the surface is seen edge-on
            xn, yn = self._xn[c0:c1][None, :], self._yn[r0:r1][:, None]
            rows, cols = tex.flags.shape
            inv = 1.0 / tex.texel
            # Texel coordinates straight from the ray parameter: fu = ((p - o).u - u0) / texel
            # with p = t * ray, i.e. t * (ray . u / texel) - (o . u + u0) / texel (and v alike).
            u_cam, v_cam = Rcw @ s.R[:, 0], Rcw @ s.R[:, 1]  # the surface's axes in the camera frame
            au, av = u_cam * inv, v_cam * inv
            ku, kv = f32((o @ u_cam + tex.u0) * inv), f32((o @ v_cam + tex.v0) * inv)
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                # Rays have d_z = 1, so the ray parameter t is the depth z itself.
                denom = (xn * f32(n[0]) + f32(n[2])) + yn * f32(n[1])
                t = f32(num) / denom
                d_region = depth[r0:r1, c0:c1]
                cand = t > NEAR
                cand &= t < d_region
                if not cand.any():
                    continue
                fu = (xn * f32(au[0]) + f32(au[2])) + yn * f32(au[1])
                fu *= t
                fu -= ku
                fv = (xn * f32(av[0]) + f32(av[2])) + yn * f32(av[1])
                fv *= t
                fv -= kv
                # Truncation is floor for the in-range (non-negative) values; negative, NaN and
                # huge ones become huge as unsigned and fall out of range. The raster has a
                # one-texel off-steel margin, so (-1, 0) landing in column 0 is harmless.
                iu = fu.astype(np.int32)
                iv = fv.astype(np.int32)
                cand &= iu.view(np.uint32) < cols
                cand &= iv.view(np.uint32) < rows
                idx = iv * np.int32(cols)
                idx += iu
            f = np.take(tex.flags.ravel(), idx, mode="clip")
            on = (f & STEEL).view(np.bool_)
            on &= cand
            band = (f & BAND) != 0
            band &= cand
            if band.any():
                # The boundary crosses these texels: decide them by the exact polygon test.
                br, bc = np.nonzero(band)
                uv = np.stack(
                    [
                        fu[br, bc].astype(np.float64) * tex.texel + tex.u0,
                        fv[br, bc].astype(np.float64) * tex.texel + tex.v0,
                    ],
                    axis=1,
                )
                on[br, bc] = points_in_rings(uv, rings)
            if not on.any():
                continue
            np.copyto(d_region, t, where=on)
            sid[r0:r1, c0:c1][on] = s.index
            np.copyto(den[r0:r1, c0:c1], denom, where=on)
            idx += np.int32(offset)
            np.copyto(texel[r0:r1, c0:c1], idx, where=on)

        shade = np.abs(den)
        shade *= self._inv_norm  # |cos| of the incidence angle, 0 where nothing is hit
        hit = sid >= 0
        true_depth = np.where(hit, depth, np.float32(np.nan))
        rgb = np.take(self._packed, texel, mode="clip").view(np.uint8).reshape(H, W, 4)[..., :3]
        flags = np.take(self._flags, texel, mode="clip")
        # Headlight shading in 8.8 fixed point: ambient + (1 - ambient) |cos|.
        lit = np.where(hit, np.float32(self.ambient) + np.float32(1.0 - self.ambient) * shade, np.float32(1.0))
        rgb16 = ((rgb.astype(np.uint16) * (lit * 256.0).astype(np.uint16)[..., None]) >> 8).astype(np.int16)
        return true_depth, sid, shade, rgb16, flags

    def _sense(self, true_depth, sid, shade, rgb16_clean, flags, rng, noise: bool) -> RgbdFrame:
        """The sensor on top of the geometry: depth noise, dropouts, colour noise; the xyz cloud."""
        k = self.intrinsics
        H, W = k.height, k.width
        hit = sid >= 0
        rgb16 = rgb16_clean.copy()
        z = true_depth.copy()
        if noise:
            rng = rng if rng is not None else np.random.default_rng()
            nz = self.noise
            if nz.axial_coefficient > 0:
                z = z + np.float32(nz.axial_coefficient) * z * z * rng.standard_normal((H, W), dtype=np.float32)
            drop = ~hit
            if nz.dropout_probability > 0:
                drop |= rng.random((H, W), dtype=np.float32) < np.float32(nz.dropout_probability)
            drop |= shade < np.float32(math.cos(math.radians(nz.max_incidence_deg)))
            with np.errstate(invalid="ignore"):
                drop |= (true_depth < nz.min_range) | (true_depth > nz.max_range)
            if nz.shadow_jump > 0:
                drop |= self._shadows(true_depth, nz.shadow_jump)
            z[drop] = np.nan
            if nz.rgb_noise > 0:
                rgb16 += self._colour_noise(rng, nz.rgb_noise)
        np.clip(rgb16, 0, 255, out=rgb16)

        xyz = np.empty((H, W, 3), dtype=np.float32)
        np.multiply(z, self._ray_x, out=xyz[..., 0])
        np.multiply(z, self._ray_y, out=xyz[..., 1])
        xyz[..., 2] = z
        return RgbdFrame(
            xyz=xyz,
            rgb=rgb16.astype(np.uint8),
            true_depth=true_depth,
            surface_id=sid,
            rust=(flags & RUST) != 0,
            marker=(flags & MARKER) != 0,
        )

    @staticmethod
    def _shadows(true_depth: np.ndarray, jump: float) -> np.ndarray:
        """Pixels on the far side of a depth discontinuity (the projector's shadow in the Xtion)."""
        z = np.where(np.isnan(true_depth), np.float32(np.inf), true_depth)
        out = np.zeros(z.shape, dtype=bool)
        with np.errstate(invalid="ignore"):
            for a, b in (
                ((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
                ((slice(1, None), slice(None)), (slice(None, -1), slice(None))),
            ):
                d = z[a] - z[b]
                far_a = d > jump  # z[a] is the far one
                far_b = d < -jump
                out[a] |= far_a & np.isfinite(z[a])
                out[b] |= far_b & np.isfinite(z[b])
        return out

    def _colour_noise(self, rng: np.random.Generator, sigma: float) -> np.ndarray:
        # Drawing 921k normals per frame costs more than the ray casting: draw a larger field
        # once and take a random window of it each frame.
        # The field has its own fixed seed so that a frame depends on ``rng`` alone.
        k = self.intrinsics
        if self._rgb_noise is None or self._rgb_noise[0] != sigma:  # integer levels, like the sensor's
            field_rng = np.random.default_rng(0x5EED)
            field = np.round(field_rng.standard_normal((k.height + 64, k.width + 64, 3)) * sigma).astype(np.int16)
            self._rgb_noise = (sigma, field)
        dr, dc = rng.integers(0, 64, size=2)
        return self._rgb_noise[1][dr : dr + k.height, dc : dc + k.width]

    # ------------------------------------------------------------------------------------------
    def render_reference(self, T_world_cam: np.ndarray, chunk: int = 16384) -> tuple[np.ndarray, np.ndarray]:
        """The plain, exact ray caster (float64, unit rays, exact polygon test for every pixel and
        surface, no raster, no culling): (true depth z, surface id). The oracle of the tests and
        the baseline of the benchmark."""
        k = self.intrinsics
        T_cam_world = invert_transform(np.asarray(T_world_cam, dtype=float))
        Rcw, tcw = T_cam_world[:3, :3], T_cam_world[:3, 3]
        xs, ys = np.meshgrid((np.arange(k.width) - k.cx) / k.fx, (np.arange(k.height) - k.cy) / k.fy)
        d = np.stack([xs, ys, np.ones_like(xs)], axis=-1).reshape(-1, 3)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        best = np.full(len(d), np.inf)
        sid = np.full(len(d), -1, dtype=np.int16)
        for s in self.world.surfaces:
            n = Rcw @ s.normal
            o = Rcw @ s.origin + tcw
            num = n @ o
            if not self.two_sided and num >= 0:
                continue
            for a in range(0, len(d), chunk):
                dd = d[a : a + chunk]
                with np.errstate(divide="ignore", invalid="ignore"):
                    lam = num / (dd @ n)  # distance along the unit ray
                p = lam[:, None] * dd
                uv = (p - o) @ np.stack([Rcw @ s.R[:, 0], Rcw @ s.R[:, 1]], axis=1)
                z = p[:, 2]
                ok = np.isfinite(lam) & (z > NEAR) & (z < best[a : a + chunk])
                if ok.any():
                    inside = np.zeros(len(dd), dtype=bool)
                    inside[ok] = points_in_rings(uv[ok], s.rings)
                    best[a : a + chunk][inside] = z[inside]
                    sid[a : a + chunk][inside] = s.index
        best[sid < 0] = np.nan
        return best.reshape(k.height, k.width), sid.reshape(k.height, k.width)
