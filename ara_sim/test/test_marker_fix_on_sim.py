"""ara_mobile's marker localizer on the sim's rendered frames, with the marker map the mission demo
gives it (``write_params_dir``): the world's markers in the odom frame of the start pose.

The conventions (marker frame, corner order, black-square size, quaternion order, odom frame,
extrinsic) are checked exactly on the true corners; the rendered frames check the accuracy of the
fixes the odometry gets wherever a floor marker is well in view, with the demo's camera (0.6 m up,
50 deg down; its 640 x 480 and the 320 x 240 it ran at for a while, markers 20-30 px wide there)
and ara_sim's default one: within 3 mm and 0.3 deg (1 cm and 1 deg at 320 x 240), where the
6-DOF solve with sub-pixel corners of before was off by up to 7 mm and 0.6 deg (3.2 cm and 2.8 deg).
"""

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from ara_common.transforms import pose_to_matrix
from ara_sim.camera import CameraIntrinsics, DepthNoise, VirtualRgbdCamera
from ara_sim.geometry import extrinsic_transform, invert_transform, make_transform, yaw_pitch_camera_rotation
from ara_sim.demo_setup import write_params_dir
from ara_sim.mission_demo import parse_args
from ara_sim.texture import paint_world
from ara_sim.world import aruco_bits, load_world, marker_quiet_zone, resolve_world

ml = pytest.importorskip("ara_mobile.marker_localization", reason="ara_mobile is not installed")

SIM_CONFIG = Path(__file__).resolve().parents[2] / "ara_bringup" / "config" / "sim" / "sim_world.yaml"
PACKAGE_CONFIG = Path(__file__).resolve().parents[1] / "config" / "sim_world.yaml"
# ara_sim's default mount (config/sim_world.yaml, SimWorldParams; the marker localizer's default too).
DEFAULT_MOUNT = ([0.25, 0.0, 0.40], [-0.6532815, 0.6532815, -0.2705981, 0.2705981])
# The mission's mount and image (ara_bringup/config/sim/sim_world.yaml), used when that file is absent.
MISSION_MOUNT = ([0.03, 0.0, 0.60], [-0.664463, 0.664463, -0.2418448, 0.2418448])
MISSION_IMAGE = dict(width=640, height=480, fx=570.3, fy=570.3, cx=319.5, cy=239.5)


def sim_config() -> dict:
    return yaml.safe_load(SIM_CONFIG.read_text())["sim_world"]["ros__parameters"] if SIM_CONFIG.is_file() else {}


def mission_camera() -> tuple[np.ndarray, CameraIntrinsics]:
    cfg = sim_config()
    mount = cfg.get("camera_to_base") or {"translation": MISSION_MOUNT[0], "rotation": MISSION_MOUNT[1]}
    cam = {k: (cfg.get("camera") or {}).get(k, v) for k, v in MISSION_IMAGE.items()}
    return extrinsic_transform(mount["translation"], mount["rotation"]), CameraIntrinsics(**cam)


def default_camera() -> tuple[np.ndarray, CameraIntrinsics]:
    mount = {"translation": DEFAULT_MOUNT[0], "rotation": DEFAULT_MOUNT[1]}
    if PACKAGE_CONFIG.is_file():  # no rclpy here: not SimWorldParams
        mount = yaml.safe_load(PACKAGE_CONFIG.read_text())["sim_world"]["ros__parameters"]["camera_to_base"]
    return extrinsic_transform(mount["translation"], mount["rotation"]), CameraIntrinsics()


def half_resolution(intr: CameraIntrinsics) -> CameraIntrinsics:
    """The same field of view at half the pixels (the demo ran 320 x 240 for a while)."""
    return CameraIntrinsics(
        intr.width // 2, intr.height // 2, intr.fx / 2, intr.fy / 2, (intr.cx - 0.5) / 2, (intr.cy - 0.5) / 2
    )


def mount_camera(kind: str) -> tuple[np.ndarray, CameraIntrinsics]:
    if kind == "default":
        return default_camera()
    T, intr = mission_camera()
    return (T, half_resolution(intr)) if kind == "mission_half" else (T, intr)


def localizer_params(tmp_path: Path, world_path: Path, markers: bool = True) -> dict:
    d = write_params_dir(tmp_path, world_path, load_world(world_path), markers=markers)
    return yaml.safe_load((d / "marker_localizer.yaml").read_text())["marker_localizer"]["ros__parameters"]


def localizer(prm: dict, T_base_cam=None, **kw):
    """The localizer the node builds from these parameters (as marker_localizer_node.build_localizer)."""
    ids, poses = prm["marker_ids"], prm["marker_poses"]
    mmap = {int(i): pose_to_matrix(poses[7 * k : 7 * k + 3], poses[7 * k + 3 : 7 * k + 7]) for k, i in enumerate(ids)}
    if T_base_cam is None:  # the node's default extrinsic is ara_sim's default mount
        cam = prm.get("camera_to_base") or {"translation": DEFAULT_MOUNT[0], "rotation": DEFAULT_MOUNT[1]}
        T_base_cam = pose_to_matrix(cam["translation"], cam["rotation"])
    return ml.MarkerLocalizer(mmap, prm["marker_length"], T_base_cam, prm.get("dictionary", "DICT_4X4_50"), **kw)


def base_pose(x, y, yaw_deg, z=0.0) -> np.ndarray:
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    return make_transform(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), [x, y, z])


def project(intr: CameraIntrinsics, T_world_cam, points) -> np.ndarray:
    pc = (invert_transform(T_world_cam) @ np.c_[points, np.ones(len(points))].T).T[:, :3]
    px = (intr.K @ pc.T).T
    return np.where(pc[:, 2:3] > 0.05, px[:, :2] / px[:, 2:3], np.nan)


def well_in_view(world, intr: CameraIntrinsics, T_world_cam, margin_px=8.0, min_side_px=18.0) -> list[int]:
    """Ids of markers wholly in the image with their quiet zone, at least ``min_side_px`` wide."""
    ids = []
    for m in world.markers:
        h = marker_quiet_zone(m, aruco_bits(m.dictionary)) / 2.0
        quiet = (m.T_world_marker @ np.array([[-h, h, 0, 1], [h, h, 0, 1], [h, -h, 0, 1], [-h, -h, 0, 1]]).T).T[:, :3]
        q = project(intr, T_world_cam, quiet)
        px = project(intr, T_world_cam, m.corners_world())
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(px))):
            continue
        inside = np.all((q >= margin_px) & (q <= [intr.width - 1 - margin_px, intr.height - 1 - margin_px]))
        if inside and np.min(np.linalg.norm(px - np.roll(px, 1, axis=0), axis=1)) >= min_side_px:
            ids.append(m.id)
    return ids


def errors(est, T_odom_base_true) -> tuple[float, float]:
    d_xy = math.hypot(est.x - T_odom_base_true[0, 3], est.y - T_odom_base_true[1, 3])
    d_yaw = math.remainder(est.yaw - math.atan2(T_odom_base_true[1, 0], T_odom_base_true[0, 0]), 2 * math.pi)
    return d_xy, abs(math.degrees(d_yaw))


@pytest.fixture(scope="module")
def two_slabs():
    path = resolve_world("two_slabs")
    world = load_world(path)
    return path, world, paint_world(world)


def test_the_demo_maps_the_worlds_markers_in_the_start_frame(tmp_path):
    # A start moved and turned, so that the odom frame is not the world frame.
    doc = yaml.safe_load(resolve_world("two_slabs").read_text())
    doc["robot"].update(position=[0.05, 0.04, 0.0], heading=[math.cos(0.3), math.sin(0.3), 0.0])
    path = tmp_path / "turned.yaml"
    path.write_text(yaml.safe_dump(doc))
    world = load_world(path)
    prm = localizer_params(tmp_path, path)
    assert prm["marker_ids"] == [m.id for m in world.markers] == [0, 1, 2]
    # marker_length is the black square's side, as ara_sim's size (the quiet zone is extra).
    assert prm["marker_length"] == pytest.approx(0.08) and prm["dictionary"] == "DICT_4X4_50"
    loc = localizer(prm)
    for m in world.markers:
        T = invert_transform(world.T_world_start) @ m.T_world_marker
        np.testing.assert_allclose(loc.marker_map[m.id], T, atol=1e-9)
        # the localizer's corners (ArUco order) of the map are the world's black-square corners
        mapped = (T[:3, :3] @ ml.marker_corners_local(prm["marker_length"]).T).T + T[:3, 3]
        world_corners = (invert_transform(world.T_world_start) @ np.c_[m.corners_world(), np.ones(4)].T).T[:, :3]
        np.testing.assert_allclose(mapped, world_corners, atol=1e-9)
    mission_T, _ = mission_camera()
    np.testing.assert_allclose(loc.T_base_cam, mission_T, atol=1e-6)  # the extrinsic sim_world renders with
    # --no-markers: an id the world lacks, no corrections
    off = localizer_params(tmp_path, path, markers=False)
    assert off["marker_ids"] == [49] and 49 not in {m.id for m in world.markers}
    assert parse_args([]).markers is True and parse_args(["--no-markers"]).markers is False


@pytest.mark.parametrize("planar", [True, False])
def test_true_corners_give_the_exact_base_pose(two_slabs, tmp_path, planar):
    """Corner order, marker axes, size, quaternions, odom frame and extrinsic agree exactly: the
    true image corners of the world's markers (floor and wall) give the true base pose."""
    path, world, _ = two_slabs
    prm = localizer_params(tmp_path, path)
    T_mission, intr = mission_camera()
    level = make_transform(yaw_pitch_camera_rotation(5.0), [0.0, 0.0, 0.45])  # sees the wall's marker 2
    cases = [
        (T_mission, base_pose(0.05, 0.02, 7.0)),
        (T_mission, base_pose(0.2, -0.04, -12.0)),
        (level, base_pose(0.85, 0.03, 8.0)),
        (level, base_pose(0.75, -0.05, -5.0)),
    ]
    for T_base_cam, T_world_base in cases:
        loc = localizer(prm, T_base_cam, planar=planar)
        T_world_cam = T_world_base @ T_base_cam
        seen = [ml.MarkerDetection(m.id, project(intr, T_world_cam, m.corners_world())) for m in world.markers]
        seen = [
            d
            for d in seen
            if np.all(np.isfinite(d.corners))
            and np.all((d.corners > 0) & (d.corners < [intr.width - 1, intr.height - 1]))
        ]
        assert seen
        loc.detect = lambda gray, seen=seen: seen
        est = loc.localize(
            np.zeros((intr.height, intr.width), np.uint8),
            ml.CameraIntrinsics.from_lists(intr.K.ravel(), [0.0] * 5, intr.width, intr.height),
        )
        assert est is not None, loc.last_rejection
        np.testing.assert_allclose(est.T_odom_base, invert_transform(world.T_world_start) @ T_world_base, atol=1e-6)


# (camera, bound [m], [deg]): the 6-DOF solve with sub-pixel corners of before was off by up to
# 7.0 mm / 0.60 deg (mission), 6.4 mm / 0.49 deg (default) and 32 mm / 2.8 deg (mission_half).
ACCURACY = [("mission", 0.003, 0.3), ("default", 0.003, 0.3), ("mission_half", 0.01, 1.0)]


@pytest.mark.parametrize("mount,max_xy,max_yaw_deg", ACCURACY)
def test_base_pose_from_rendered_frames(two_slabs, tmp_path, mount, max_xy, max_yaw_deg):
    path, world, textures = two_slabs
    T_base_cam, intr = mount_camera(mount)
    loc = localizer(localizer_params(tmp_path, path), T_base_cam)
    cam = VirtualRgbdCamera(world, intr, DepthNoise(), textures=textures)
    camera_model = ml.CameraIntrinsics.from_lists(intr.K.ravel(), [0.0] * 5, intr.width, intr.height)
    rng = np.random.default_rng(5)
    xs = (-0.1, 0.0, 0.1) if mount == "default" else (0.0, 0.1, 0.2, 0.3)
    results = []  # (base x, y, yaw), error [m], [deg], the estimate
    for x in xs:
        for y in (-0.08, 0.0, 0.08):
            for yaw in (-15.0, 0.0, 15.0):
                T_world_base = world.T_world_start @ base_pose(x, y, yaw)
                T_world_cam = T_world_base @ T_base_cam  # as sim_world: robot.camera_pose(T_base_cam)
                if not well_in_view(world, intr, T_world_cam):
                    continue
                frame = cam.render(T_world_cam, rng)
                est = loc.localize(cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2GRAY), camera_model)
                assert est is not None, f"no fix at {(x, y, yaw)}: {loc.last_rejection}"
                results.append(((x, y, yaw), *errors(est, invert_transform(world.T_world_start) @ T_world_base), est))
    assert len(results) >= 15, len(results)  # the markers were in view often enough to mean something
    worst_xy = max(results, key=lambda r: r[1])
    worst_yaw = max(results, key=lambda r: r[2])
    assert worst_xy[1] < max_xy, f"base {worst_xy[0]}: {worst_xy[1] * 1000:.1f} mm off"
    assert worst_yaw[2] < max_yaw_deg, f"base {worst_yaw[0]}: {worst_yaw[2]:.2f} deg off"
    for _, _, _, est in results:
        assert abs(est.z) < 1e-9 and est.reprojection_error_px < 1.5  # upright on the odom plane


def test_the_wall_marker_seen_face_on(two_slabs, tmp_path):
    """The wall's marker (a vertical one) from 0.3-0.5 m: within 1 cm and 1 deg (the 6-DOF solve of
    before: 5.5 cm). One marker seen face-on is the localizer's hardest case: turning the base and
    moving it sideways look alike, only the perspective separates them (from 0.6 m: up to 3 cm and
    3 deg off, with any corner refinement)."""
    path, world, textures = two_slabs
    T_base_cam = make_transform(yaw_pitch_camera_rotation(0.0), [0.0, 0.0, 0.45])
    intr = CameraIntrinsics()
    loc = localizer(localizer_params(tmp_path, path), T_base_cam)
    cam = VirtualRgbdCamera(world, intr, DepthNoise(), textures=textures)
    camera_model = ml.CameraIntrinsics.from_lists(intr.K.ravel(), [0.0] * 5, intr.width, intr.height)
    rng = np.random.default_rng(2)
    checked = 0
    for x in (0.8, 0.9, 1.0):
        for y, yaw in ((0.0, 0.0), (0.06, 10.0), (-0.06, -10.0), (0.0, 12.0)):
            T_world_base = base_pose(x, y, yaw)
            if 2 not in well_in_view(world, intr, T_world_base @ T_base_cam):
                continue
            frame = cam.render(T_world_base @ T_base_cam, rng)
            est = loc.localize(cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2GRAY), camera_model)
            assert est is not None and est.marker_ids == [2], loc.last_rejection
            d_xy, d_yaw = errors(est, T_world_base)
            assert d_xy < 0.01 and d_yaw < 1.0, f"base {(x, y, yaw)}: {d_xy * 1000:.1f} mm, {d_yaw:.2f} deg"
            checked += 1
    assert checked >= 8


def test_a_base_on_the_wall_gives_no_fix(two_slabs, tmp_path):
    """After the inch-worm jump the base stands on the wall, off the odom plane the (planar)
    odometry and the marker map share: the wall's marker in view gives no fix, rather than a
    tilted pose whose heading the odometry would take (before: yaw 180 deg, x = 1.3 m)."""
    path, world, textures = two_slabs
    T_base_cam, intr = mission_camera()
    loc = localizer(localizer_params(tmp_path, path), T_base_cam)
    cam = VirtualRgbdCamera(world, intr, DepthNoise(), textures=textures)
    camera_model = ml.CameraIntrinsics.from_lists(intr.K.ravel(), [0.0] * 5, intr.width, intr.height)
    on_wall = np.column_stack(([0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]))  # x up, z out of the wall
    seen = 0
    for h in (0.0, 0.05, 0.10, 0.15):
        T_world_cam = make_transform(on_wall, [1.30, 0.0, h]) @ T_base_cam
        gray = cv2.cvtColor(cam.render(T_world_cam, np.random.default_rng(0)).rgb, cv2.COLOR_RGB2GRAY)
        if 2 in [d.marker_id for d in loc.detect(gray)]:
            seen += 1
            assert loc.localize(gray, camera_model) is None
            assert "reprojection error" in loc.last_rejection
    assert seen >= 3
