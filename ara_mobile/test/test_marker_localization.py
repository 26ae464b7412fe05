"""ArUco localization on rendered images: perspective, blur, noise, partial occlusion, bad input."""

import math

import numpy as np
import pytest

from ara_common.transforms import matrix_to_quat, quat_to_matrix
from ara_mobile.marker_localization import (
    CameraIntrinsics,
    CameraModelError,
    ImageFormatError,
    MarkerLocalizationError,
    MarkerLocalizer,
    image_to_gray,
    marker_on_surface,
)
from ara_mobile.marker_render import look_at, render_markers

K = np.array([[525.0, 0, 319.5], [0, 525.0, 239.5], [0, 0, 1]])
CAM = CameraIntrinsics.from_lists(K.ravel(), [0.0] * 5, 640, 480)
T_BASE_CAM = look_at((0.05, 0.0, 0.25), (0.30, 0.0, 0.0))  # 25 cm up, looking down-forward
LENGTH = 0.06
MAP = {0: marker_on_surface(0.45, 0.06, 0.3), 1: marker_on_surface(0.45, -0.08, -0.2)}


def _view(base, markers=None, **kw):
    Tb = marker_on_surface(*base)
    mm = MAP if markers is None else {i: MAP[i] for i in markers}
    return render_markers(K, (640, 480), Tb @ T_BASE_CAM, mm, LENGTH, **kw)


@pytest.fixture(scope="module")
def loc():
    return MarkerLocalizer(MAP, LENGTH, T_BASE_CAM)


@pytest.mark.parametrize("base", [(0.15, 0.0, 0.0), (0.10, 0.04, 0.25), (0.20, -0.03, -0.35), (0.05, 0.0, 0.1)])
def test_base_pose_from_perspective_views(loc, base):
    est = loc.localize(_view(base), CAM)
    assert est is not None
    assert math.hypot(est.x - base[0], est.y - base[1]) < 0.003
    assert abs(math.remainder(est.yaw - base[2], 2 * math.pi)) < math.radians(0.5)
    assert abs(est.z) < 0.004 and est.reprojection_error_px < 1.0


def test_single_marker_ambiguity_resolved_upright(loc):
    base = (0.12, 0.02, 0.15)
    est = loc.localize(_view(base, markers=[0]), CAM)
    assert est is not None and est.marker_ids == [0]
    assert est.T_odom_base[2, 2] > math.cos(math.radians(3))  # base z along the surface normal
    assert math.hypot(est.x - base[0], est.y - base[1]) < 0.004


def test_blur_and_noise(loc):
    base = (0.15, 0.01, 0.1)
    est = loc.localize(_view(base, blur_sigma=1.5, noise_std=5.0, seed=3), CAM)
    assert est is not None
    assert math.hypot(est.x - base[0], est.y - base[1]) < 0.005


def test_partial_occlusion(loc):
    base = (0.15, 0.0, 0.0)
    # a corner of marker 0 hidden: it cannot be decoded, marker 1 alone still localizes
    est = loc.localize(_view(base, occluders={0: (-0.3, -0.3, 0.3, 0.3)}), CAM)
    assert est is not None and est.marker_ids == [1]
    assert math.hypot(est.x - base[0], est.y - base[1]) < 0.004
    # one data cell of each marker hidden: ArUco's error correction still decodes both
    est = loc.localize(_view(base, occluders={0: (0.52, 0.19, 0.65, 0.31), 1: (0.52, 0.19, 0.65, 0.31)}), CAM)
    assert est is not None and sorted(est.marker_ids) == [0, 1]
    # both markers' corners hidden: no fix rather than a wrong one
    both = {0: (-0.3, -0.3, 0.3, 0.3), 1: (-0.3, -0.3, 0.3, 0.3)}
    assert loc.localize(_view(base, occluders=both), CAM) is None


def test_unknown_markers_and_empty_images_give_no_fix():
    only1 = MarkerLocalizer({7: MAP[0]}, LENGTH, T_BASE_CAM)
    assert only1.localize(_view((0.15, 0.0, 0.0)), CAM) is None
    assert "no mapped marker" in only1.last_rejection and "[" in only1.last_rejection
    assert only1.localize(np.full((480, 640), 128, np.uint8), CAM) is None
    assert only1.last_rejection == "no marker in view"


def test_bad_camera_and_parameters_are_refused():
    with pytest.raises(CameraModelError, match="focal"):
        CameraIntrinsics.from_lists([0.0] * 9, [])
    with pytest.raises(CameraModelError, match="9 entries"):
        CameraIntrinsics.from_lists([1.0] * 4, [])
    with pytest.raises(MarkerLocalizationError, match="dictionary"):
        MarkerLocalizer(MAP, LENGTH, T_BASE_CAM, dictionary="DICT_NOPE")
    with pytest.raises(MarkerLocalizationError, match="orthonormal"):
        MarkerLocalizer(MAP, LENGTH, np.diag([2.0, 1.0, 1.0, 1.0]))


def test_image_conversion():
    rgb = np.zeros((4, 5, 3), np.uint8)
    rgb[..., 0] = 255  # pure red
    g = image_to_gray(rgb.tobytes(), 5, 4, "rgb8")
    assert g.shape == (4, 5) and int(g[0, 0]) == 76
    assert int(image_to_gray(rgb.tobytes(), 5, 4, "bgr8")[0, 0]) == 29  # the same bytes read as blue
    padded = np.zeros((4, 8), np.uint8)
    padded[:, :5] = 200
    assert np.all(image_to_gray(padded.tobytes(), 5, 4, "mono8", step=8) == 200)
    with pytest.raises(ImageFormatError, match="encoding"):
        image_to_gray(b"\0" * 20, 5, 4, "yuv422")
    with pytest.raises(ImageFormatError, match="too small"):
        image_to_gray(b"\0" * 7, 5, 4, "mono8")


def test_quaternion_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        R = quat_to_matrix(q)
        assert np.allclose(quat_to_matrix(matrix_to_quat(R)), R, atol=1e-9)


def test_base_off_the_map_plane_gives_no_planar_fix():
    # A base pitched 25 deg (standing on another surface than the odom plane): the planar solve
    # (x, y, yaw upright on z = 0) cannot explain the corners, so no fix; the 6-DOF solve finds it.
    pitch = math.radians(25.0)
    Tb = marker_on_surface(0.15, 0.0, 0.0) @ np.array(
        [
            [math.cos(pitch), 0.0, math.sin(pitch), 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [-math.sin(pitch), 0.0, math.cos(pitch), 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    T_cam = look_at((0.05, 0.0, 0.25), (0.45, 0.0, 0.0))
    img = render_markers(K, (640, 480), Tb @ T_cam, MAP, LENGTH)
    planar = MarkerLocalizer(MAP, LENGTH, T_cam)
    assert len(planar.detect(img)) == 2
    assert planar.localize(img, CAM) is None and "reprojection error" in planar.last_rejection
    full = MarkerLocalizer(MAP, LENGTH, T_cam, planar=False).localize(img, CAM)
    assert full is not None and np.allclose(full.T_odom_base[:3, 3], Tb[:3, 3], atol=0.004)
    assert abs(math.degrees(math.acos(full.T_odom_base[2, 2])) - 25.0) < 1.0


def test_planar_fix_is_upright_on_the_odom_plane(loc):
    est = loc.localize(_view((0.10, 0.04, 0.25)), CAM)
    assert est is not None and est.z == 0.0
    np.testing.assert_allclose(est.T_odom_base[2, :3], [0.0, 0.0, 1.0], atol=1e-12)


class _FakeDetector:
    def __init__(self, corners, ids):
        self.out = ([np.asarray(c, np.float32).reshape(1, 4, 2) for c in corners], np.asarray(ids).reshape(-1, 1), [])

    def detectMarkers(self, gray):  # noqa: N802 (OpenCV's name)
        return self.out


def test_markers_cut_by_the_image_border_are_ignored(loc):
    # A marker cut by the border can still be decoded; its corner there is where the border cut it.
    inside = [[100, 100], [140, 100], [140, 140], [100, 140]]
    cut = [[0.4, 300], [40, 300], [40, 340], [1.0, 340]]
    low = [[600, 440], [639.5, 440], [639.5, 478.5], [600, 478.5]]
    saved = loc.detector
    try:
        loc.detector = _FakeDetector([inside, cut, low], [0, 1, 2])
        assert [d.marker_id for d in loc.detect(np.zeros((480, 640), np.uint8))] == [0]
    finally:
        loc.detector = saved


def test_corner_refinements():
    base = (0.15, 0.01, 0.1)
    for name in ("contour", "subpix", "apriltag", "none"):
        est = MarkerLocalizer(MAP, LENGTH, T_BASE_CAM, corner_refinement=name).localize(_view(base), CAM)
        assert est is not None, name
        assert math.hypot(est.x - base[0], est.y - base[1]) < (0.006 if name == "none" else 0.003), name
    with pytest.raises(MarkerLocalizationError, match="corner_refinement"):
        MarkerLocalizer(MAP, LENGTH, T_BASE_CAM, corner_refinement="best")
