"""The virtual RGB-D camera: analytic plane depth, holes, noise statistics, colours and markers."""

import math

import cv2
import numpy as np
import pytest

from ara_sim.camera import NO_NOISE, CameraError, CameraIntrinsics, DepthNoise, VirtualRgbdCamera
from ara_sim.geometry import extrinsic_transform, invert_transform, make_transform, matrix_to_quat
from ara_sim.geometry import yaw_pitch_camera_rotation
from ara_sim.sim_world_params import SimWorldParams
from ara_sim.world import load_world, parse_world, resolve_world

SMALL = CameraIntrinsics(width=160, height=120, fx=142.6, fy=142.6, cx=79.5, cy=59.5)
# Looking straight down (optical z = world -z), image x along world x.
DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def floor_world(holes=(), size=4.0, rust=(), texel=0.002):
    h = size / 2
    return parse_world(
        {
            "surfaces": [
                {
                    "name": "floor",
                    "normal": [0, 0, 1],
                    "vertices": [[-h, -h, 0], [h, -h, 0], [h, h, 0], [-h, h, 0]],
                    "holes": list(holes),
                    "rust": list(rust),
                    "colour": [180, 150, 60],
                }
            ],
            "robot": {"surface": "floor", "position": [0, 0, 0] if not holes else [-h + 0.3, -h + 0.3, 0]},
            "texel_size": texel,
        }
    )


def analytic_depth(intr, T_world_cam, n_world, d_world):
    """z of the ray of each pixel meeting the plane n.p = d (world), in float64."""
    T_cw = invert_transform(T_world_cam)
    n = T_cw[:3, :3] @ n_world
    d = d_world + n @ T_cw[:3, 3]  # n_c . p_c = d_c
    xs, ys = np.meshgrid((np.arange(intr.width) - intr.cx) / intr.fx, (np.arange(intr.height) - intr.cy) / intr.fy)
    return d / (n[0] * xs + n[1] * ys + n[2]), xs, ys


def test_plane_depth_is_analytic():
    cam = VirtualRgbdCamera(floor_world(), SMALL, NO_NOISE)
    for pitch, height in ((90.0, 0.6), (45.0, 0.4), (30.0, 0.9)):
        R = yaw_pitch_camera_rotation(pitch, yaw_deg=20.0)
        T = make_transform(R, [0.1, -0.2, height])
        frame = cam.render(T, noise=False)
        z, xs, ys = analytic_depth(SMALL, T, np.array([0.0, 0.0, 1.0]), 0.0)
        hit = (T[:3, :3] @ np.stack([xs * z, ys * z, z], axis=-1).reshape(-1, 3).T).T + T[:3, 3]
        seen = (z > 0) & np.all(np.abs(hit[:, :2]) < 2.0, axis=1).reshape(z.shape)
        assert seen.mean() > 0.3
        assert np.all(np.isfinite(frame.depth[seen]))
        np.testing.assert_allclose(frame.depth[seen], z[seen], rtol=2e-6, atol=1e-6)
        # Points lie on their pixel's ray: x/z and y/z are the normalised image coordinates.
        np.testing.assert_allclose(frame.xyz[seen][:, 0] / frame.depth[seen], xs[seen], atol=1e-6)
        np.testing.assert_allclose(frame.xyz[seen][:, 1] / frame.depth[seen], ys[seen], atol=1e-6)
        assert np.all(np.isnan(frame.depth[~seen]))  # above the horizon: no return
    straight = cam.render(make_transform(DOWN, [0, 0, 0.6]), noise=False)
    np.testing.assert_allclose(straight.depth, 0.6, rtol=1e-6)


def test_holes_are_nan_exactly_where_the_rays_fall_in_them():
    rect = [[-0.20, -0.10, 0], [0.10, -0.10, 0], [0.10, 0.05, 0], [-0.20, 0.05, 0]]
    circle = {"circle": {"center": [0.15, 0.15, 0], "radius": 0.06, "segments": 24}}
    world = floor_world(holes=[rect, circle])
    cam = VirtualRgbdCamera(world, SMALL, NO_NOISE)
    T = make_transform(DOWN, [0.0, 0.0, 0.7])
    frame = cam.render(T, noise=False)
    z, xs, ys = analytic_depth(SMALL, T, np.array([0.0, 0.0, 1.0]), 0.0)
    hit = (T[:3, :3] @ np.stack([xs * z, ys * z, z], axis=-1).reshape(-1, 3).T).T + T[:3, 3]
    expected = world.surface("floor").contains_uv(world.surface("floor").to_local(hit)[:, :2]).reshape(z.shape)
    assert (~expected).sum() > 500  # the holes cover a good part of the view
    np.testing.assert_array_equal(np.isfinite(frame.depth), expected)
    # With the full noise model too, no return ever comes from inside a hole.
    noisy = VirtualRgbdCamera(world, SMALL, DepthNoise(), textures=cam.textures).render(T, np.random.default_rng(1))
    assert np.all(np.isnan(noisy.depth[~expected]))


@pytest.mark.parametrize("name", ["two_slabs", "step_down", "ibeam"])
def test_fast_renderer_matches_the_exact_reference(name):
    world = load_world(resolve_world(name))
    cam = VirtualRgbdCamera(world, SMALL, NO_NOISE)
    p = SimWorldParams()
    T_base_cam = extrinsic_transform(p.camera_to_base__translation, p.camera_to_base__rotation)
    rng = np.random.default_rng(5)
    poses = [world.T_world_start @ T_base_cam]
    for _ in range(2):  # and from random poses above the structure
        R = yaw_pitch_camera_rotation(rng.uniform(20, 80), rng.uniform(-60, 60))
        poses.append(make_transform(R, [rng.uniform(-0.2, 0.4), rng.uniform(-0.2, 0.2), rng.uniform(0.2, 0.6)]))
    for T in poses:
        frame = cam.render(T, noise=False)
        z_ref, sid_ref = cam.render_reference(T)
        mismatch = frame.surface_id != sid_ref
        assert mismatch.sum() <= 2, f"{mismatch.sum()} pixels see a different surface"
        both = ~mismatch & (sid_ref >= 0)
        np.testing.assert_allclose(frame.true_depth[both], z_ref[both], rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("z0", [0.8, 2.0])
def test_depth_noise_statistics_follow_sigma_k_z_squared(z0):
    noise = DepthNoise(dropout_probability=0.02, shadow_jump=0.0, rgb_noise=0.0)
    cam = VirtualRgbdCamera(floor_world(size=20.0, texel=0.01), CameraIntrinsics(), noise)
    frame = cam.render(make_transform(DOWN, [0, 0, z0]), np.random.default_rng(42))
    r = (frame.depth - frame.true_depth)[np.isfinite(frame.depth)]
    sigma = 1.425e-3 * z0**2
    assert abs(r.mean()) < 4 * sigma / math.sqrt(r.size)  # unbiased
    assert r.std() == pytest.approx(sigma, rel=0.02)
    # Dropouts: binomial, 307200 pixels at 2 %.
    frac = np.isnan(frame.depth).mean()
    assert abs(frac - 0.02) < 4 * math.sqrt(0.02 * 0.98 / frame.depth.size)
    # The noisy point stays on its pixel's ray (depth noise is along the ray, as in the sensor).
    ok = np.isfinite(frame.depth)
    np.testing.assert_allclose(
        frame.xyz[..., 0][ok] / frame.depth[ok], np.broadcast_to(cam._xn[None, :], ok.shape)[ok], atol=1e-6
    )


def test_range_and_grazing_dropouts():
    world = floor_world(size=20.0, texel=0.01)
    cam = VirtualRgbdCamera(world, SMALL, DepthNoise(dropout_probability=0.0))
    near = cam.render(make_transform(DOWN, [0, 0, 0.3]), np.random.default_rng(0))
    assert np.isnan(near.depth).all() and np.isfinite(near.true_depth).all()  # under min_range 0.35 m
    grazing = cam.render(make_transform(yaw_pitch_camera_rotation(5.0), [0, 0, 0.5]), np.random.default_rng(0))
    cos_inc = np.abs(np.sin(np.radians(5.0)))  # at the image centre
    assert cos_inc < math.cos(math.radians(80.0))
    assert np.isnan(grazing.depth[SMALL.height // 2, SMALL.width // 2])
    # max_range too: the far floor seen at 5 deg lies beyond 3.5 m.
    far = np.isfinite(grazing.true_depth) & (grazing.true_depth > 3.5)
    assert far.any() and np.isnan(grazing.depth[far]).all()


def test_shadows_at_depth_discontinuities():
    world = load_world(resolve_world("step_down"))
    cam = VirtualRgbdCamera(world, SMALL, DepthNoise(dropout_probability=0.0, axial_coefficient=0.0))
    # From the upper slab towards the step: its edge hides the lower slab's strip under it.
    T = make_transform(yaw_pitch_camera_rotation(30.0), [0.2, 0.0, 0.25])
    frame = cam.render(T, np.random.default_rng(0))
    zt = np.where(np.isnan(frame.true_depth), np.inf, frame.true_depth)
    far = np.zeros(zt.shape, bool)
    near = np.zeros(zt.shape, bool)
    for a, b in (
        ((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
        ((slice(1, None), slice(None)), (slice(None, -1), slice(None))),
    ):
        with np.errstate(invalid="ignore"):  # inf - inf (sky beside sky) is NaN: no edge there
            d = zt[a] - zt[b]
        far[a] |= d > 0.04
        far[b] |= d < -0.04
        near[a] |= (d < -0.04) & np.isfinite(d)
        near[b] |= (d > 0.04) & np.isfinite(d)
    far &= np.isfinite(zt)
    near &= ~far
    assert far.sum() > 50  # the step's occluding edge spans the image
    assert np.isnan(frame.depth[far]).all()  # the far side of the jump is shadowed ...
    assert np.isfinite(frame.depth[near]).all()  # ... the near side is kept


def test_colours_rust_and_background():
    rust = [{"circle": {"center": [0.1, 0.0, 0], "radius": 0.08}}]
    world = floor_world(size=1.0, rust=rust)
    cam = VirtualRgbdCamera(world, SMALL, NO_NOISE)
    frame = cam.render(make_transform(yaw_pitch_camera_rotation(35.0), [-0.3, 0, 0.5]), noise=False)
    assert frame.rust.sum() > 100
    rust_rgb = frame.rgb[frame.rust].astype(float).mean(axis=0)
    steel_rgb = frame.rgb[(frame.surface_id == 0) & ~frame.rust].astype(float).mean(axis=0)
    assert rust_rgb[0] > rust_rgb[2] * 2 and rust_rgb.sum() < steel_rgb.sum() * 0.75  # darker, brown
    assert steel_rgb[0] > 100 and steel_rgb[1] > 90  # yellow paint
    none = frame.surface_id < 0
    assert none.any()
    np.testing.assert_array_equal(frame.rgb[none], np.broadcast_to(world.background, (none.sum(), 3)))


def test_markers_are_detected_where_they_are():
    world = load_world(resolve_world("two_slabs"))
    intr = CameraIntrinsics()
    cam = VirtualRgbdCamera(world, intr, DepthNoise())
    p = SimWorldParams()
    T_world_cam = world.T_world_start @ extrinsic_transform(p.camera_to_base__translation, p.camera_to_base__rotation)
    frame = cam.render(T_world_cam, np.random.default_rng(3))
    gray = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2GRAY)
    det = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), cv2.aruco.DetectorParameters()
    )
    corners, ids, _ = det.detectMarkers(gray)
    assert ids is not None
    found = {int(i): c.reshape(4, 2) for i, c in zip(ids.ravel(), corners)}
    assert {0, 1} <= set(found)
    T_cam_world = invert_transform(T_world_cam)
    for m in world.markers:
        if m.id not in found:
            continue
        pc = (T_cam_world @ np.c_[m.corners_world(), np.ones(4)].T).T[:, :3]
        expected_px = (intr.K @ pc.T).T
        expected_px = expected_px[:, :2] / expected_px[:, 2:3]
        # The corners are where the world says, in OpenCV's order (top-left first): pose estimation works.
        np.testing.assert_allclose(found[m.id], expected_px, atol=1.5)
        h = m.size / 2
        obj = np.array([[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]], dtype=np.float64)
        ok, rvec, tvec = cv2.solvePnP(obj, found[m.id].astype(np.float64), intr.K, None, flags=cv2.SOLVEPNP_IPPE_SQUARE)
        assert ok
        T_true = T_cam_world @ m.T_world_marker
        assert np.linalg.norm(tvec.ravel() - T_true[:3, 3]) < 0.01
        R_est = cv2.Rodrigues(rvec)[0]
        angle = math.degrees(math.acos(np.clip((np.trace(R_est.T @ T_true[:3, :3]) - 1) / 2, -1, 1)))
        assert angle < 5.0


def test_seeded_noise_is_reproducible_and_bad_inputs_refused():
    world = floor_world()
    cam = VirtualRgbdCamera(world, SMALL)
    T = make_transform(DOWN, [0, 0, 0.6])
    a = cam.render(T, np.random.default_rng(9))
    b = cam.render(T, np.random.default_rng(9))
    np.testing.assert_array_equal(a.xyz, b.xyz)  # b came from the cached geometry of the same pose ...
    np.testing.assert_array_equal(a.rgb, b.rgb)
    fresh = VirtualRgbdCamera(world, SMALL, textures=cam.textures).render(T, np.random.default_rng(9))
    np.testing.assert_array_equal(fresh.xyz, b.xyz)  # ... and equals a fresh camera's
    moved = cam.render(make_transform(DOWN, [0, 0, 0.7]), np.random.default_rng(9))
    assert np.nanmean(moved.depth) == pytest.approx(0.7, abs=1e-3)  # a new pose is rendered anew
    assert a.xyz.dtype == np.float32 and a.xyz.shape == (120, 160, 3) and a.rgb.dtype == np.uint8
    with pytest.raises(CameraError, match="not finite"):
        VirtualRgbdCamera(world, CameraIntrinsics(fx=float("nan")))
    with pytest.raises(CameraError, match="positive"):
        VirtualRgbdCamera(world, CameraIntrinsics(fx=-1.0))
    with pytest.raises(CameraError, match="dropout_probability"):
        VirtualRgbdCamera(world, SMALL, DepthNoise(dropout_probability=1.5))
    with pytest.raises(CameraError, match="finite 4x4"):
        cam.render(np.full((4, 4), np.nan))
    assert matrix_to_quat(np.eye(3))[3] == 1.0
