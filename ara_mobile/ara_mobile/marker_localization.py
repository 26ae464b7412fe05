"""ArUco marker localization of the robot base (the paper's ground truth).

The paper: "The robot is localized by aruco marker, which is placed on the robot standing
surface. We performed a geometric calculation to locate the position between aruco marker and
the robot base." Here, with OpenCV's ``cv2.aruco.ArucoDetector`` and ``cv2.solvePnP``:

    p_cam  = T_cam_marker  p_marker          (solvePnP on the marker corners, CameraInfo K, D)
    p_base = T_base_cam    p_cam             (the fixed extrinsic ``camera_to_base``: R p_cam + t)
    T_odom_base = T_odom_marker (T_base_cam T_cam_marker)^-1

``T_odom_marker`` comes from a marker map (id -> pose of the marker on the surface). With several
known markers in view all their corners go into one PnP solve (more points, less noise). A single
square marker has the planar two-fold ambiguity; of IPPE's two solutions we take the one whose
base stands upright on the surface (the base z axis along the marker map's normal), which is
physically certain for a wheeled robot, instead of trusting the smaller reprojection error alone.

Conventions (the same as ara_sim's world markers, checked by ara_sim/test/test_marker_fix_on_sim.py):
a marker frame has its origin at the centre of the black square, x to the right and y up the
marker image (towards its top row), z out of the surface (OpenCV's); ``marker_length`` is the side
of the black square (the quiet zone around it excluded); the image corners are ArUco's order
(top-left, top-right, bottom-right, bottom-left); quaternions are (x, y, z, w); the odom frame is
base_link at its start pose, so the base stands on the plane z = 0 of the marker map.

Planar base (``planar``, default on): the pose is solved for (x, y, yaw) with the base upright on
that plane (z = 0, no roll or pitch) instead of 6-DOF, by Levenberg-Marquardt on the reprojection
error of all mapped corners, started from the 6-DOF solutions. A 6-DOF PnP of small markers trades
height and tilt against position: on ara_sim's frames with the mission camera (0.6 m up, 50 deg
down) it was off by up to 7 mm / 0.6 deg at 640 x 480 and 3.2 cm / 2.8 deg (8 cm in height) at
320 x 240 (markers 20-30 px wide), and such fixes steered the tracker (then tracking a point 3 cm ahead)
tens of degrees off its lane; the planar solve is within 1 mm / 0.07 deg and 6 mm / 0.5 deg
there. The odometry is planar anyway, and a base that does not stand on the map's plane (on
another surface after an inch-worm jump) gives no fix (its reprojection error is large) instead of
a tilted pose read as a heading. Corners are refined by ArUco's contour line fit: on those small
markers it gave 4-6x smaller pose errors than the corner-window (sub-pixel) refinement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from ara_common.transforms import make_transform, yaw_matrix


class MarkerLocalizationError(ValueError):
    """Base of the typed errors of this module."""


class CameraModelError(MarkerLocalizationError):
    """Unusable intrinsics (zero focal length, wrong sizes, non-finite values)."""


class ImageFormatError(MarkerLocalizationError):
    """An image whose encoding, size or buffer cannot be converted to grey."""


DICTIONARIES = {name: getattr(cv2.aruco, name) for name in dir(cv2.aruco) if name.startswith("DICT_")}

#: ArUco corner refinements by name. ``apriltag`` is the most accurate and 5-15x slower; its
#: corners use the pixel-corner origin (a pixel's centre at +0.5) and are shifted by -0.5 px to
#: OpenCV's (a pixel's centre at integer coordinates).
CORNER_REFINEMENTS = {
    "none": cv2.aruco.CORNER_REFINE_NONE,
    "subpix": cv2.aruco.CORNER_REFINE_SUBPIX,
    "contour": cv2.aruco.CORNER_REFINE_CONTOUR,
    "apriltag": cv2.aruco.CORNER_REFINE_APRILTAG,
}


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics from sensor_msgs/CameraInfo (K row-major 3x3, D plumb_bob coefficients)."""

    K: np.ndarray
    D: np.ndarray
    width: int = 0
    height: int = 0

    @staticmethod
    def from_lists(k, d, width: int = 0, height: int = 0) -> CameraIntrinsics:
        K = np.asarray(k, dtype=float).reshape(-1)
        if K.size != 9:
            raise CameraModelError(f"K must have 9 entries, got {K.size}")
        K = K.reshape(3, 3)
        D = np.asarray(d if d is not None else [], dtype=float).reshape(-1)
        if not (np.all(np.isfinite(K)) and np.all(np.isfinite(D))):
            raise CameraModelError("camera intrinsics contain non-finite values")
        if K[0, 0] <= 0.0 or K[1, 1] <= 0.0:
            raise CameraModelError(f"focal lengths must be > 0, got fx={K[0, 0]} fy={K[1, 1]} (uncalibrated camera?)")
        if D.size not in (0, 4, 5, 8, 12, 14):
            raise CameraModelError(f"unsupported distortion vector length {D.size}")
        return CameraIntrinsics(K=K, D=D if D.size else np.zeros(5), width=int(width), height=int(height))


# 4x4 transform of (R, t); quaternions are (x, y, z, w) under ara_common's one validation rule.
pose_matrix = make_transform


def marker_on_surface(x: float, y: float, yaw: float = 0.0, z: float = 0.0) -> np.ndarray:
    """Pose of a marker lying flat on the surface (its normal along odom z), centre (x, y, z), rotated by yaw."""
    return pose_matrix(yaw_matrix(yaw), (x, y, z))


def marker_corners_local(length: float) -> np.ndarray:
    """Corner coordinates in the marker frame, in ArUco's order (top-left, top-right, bottom-right, bottom-left)."""
    h = 0.5 * length
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


_CHANNELS = {"mono8": 1, "8uc1": 1, "bgr8": 3, "rgb8": 3, "8uc3": 3, "bgra8": 4, "rgba8": 4, "mono16": 1, "16uc1": 1}


def supported_encoding(encoding: str) -> bool:
    """Whether :func:`image_to_gray` reads this sensor_msgs/Image encoding."""
    return encoding.lower() in _CHANNELS


def image_to_gray(data, width: int, height: int, encoding: str, step: int = 0) -> np.ndarray:
    """Grey uint8 image from a sensor_msgs/Image buffer (mono8/16, bgr8, rgb8, bgra8, rgba8)."""
    enc = encoding.lower()
    channels = _CHANNELS
    if enc not in channels:
        raise ImageFormatError(f"unsupported image encoding {encoding!r}")
    if width <= 0 or height <= 0:
        raise ImageFormatError(f"empty image {width}x{height}")
    bpp = channels[enc] * (2 if enc in ("mono16", "16uc1") else 1)
    step = step or width * bpp
    buf = np.frombuffer(
        bytes(data) if not isinstance(data, (bytes, bytearray, memoryview, np.ndarray)) else data, dtype=np.uint8
    )
    if step < width * bpp or buf.size < step * height:
        raise ImageFormatError(
            f"image buffer of {buf.size} bytes too small for {width}x{height} {encoding} step {step}"
        )
    rows = buf[: step * height].reshape(height, step)[:, : width * bpp]
    if bpp == 2:
        img16 = rows.copy().view("<u2").reshape(height, width)
        return (img16 >> 8).astype(np.uint8)
    img = rows.reshape(height, width, channels[enc]) if channels[enc] > 1 else rows.reshape(height, width)
    if enc in ("bgr8", "8uc3"):
        return cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_BGR2GRAY)
    if enc == "rgb8":
        return cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_RGB2GRAY)
    if enc == "bgra8":
        return cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_BGRA2GRAY)
    if enc == "rgba8":
        return cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_RGBA2GRAY)
    return np.ascontiguousarray(img)


@dataclass
class MarkerDetection:
    """One detected marker: id and its 4 image corners (ArUco order)."""

    marker_id: int
    corners: np.ndarray


@dataclass
class BasePoseEstimate:
    """The base pose in the odom (marker map) frame from one image."""

    T_odom_base: np.ndarray
    marker_ids: list[int]
    reprojection_error_px: float
    detections: list[MarkerDetection] = field(default_factory=list)

    @property
    def x(self) -> float:
        return float(self.T_odom_base[0, 3])

    @property
    def y(self) -> float:
        return float(self.T_odom_base[1, 3])

    @property
    def z(self) -> float:
        return float(self.T_odom_base[2, 3])

    @property
    def yaw(self) -> float:
        return math.atan2(self.T_odom_base[1, 0], self.T_odom_base[0, 0])


class MarkerLocalizer:
    """Detect ArUco markers and solve the base pose.

    Args:
        marker_map: marker id -> 4x4 pose of the marker in the odom frame.
        marker_length: black-square side [m].
        camera_to_base: 4x4 T_base_cam (p_base = R p_cam + t), camera optical frame.
        dictionary: an OpenCV ``DICT_*`` name.
        max_reprojection_error_px: solutions worse than this are refused (misdetections).
        min_marker_side_px: smaller markers are ignored (too few pixels for a good pose).
        planar: solve (x, y, yaw) of a base upright on the odom plane z = 0 (see the module
            docstring); False: the full 6-DOF pose.
        corner_refinement: ArUco's corner refinement, one of :data:`CORNER_REFINEMENTS`.
    """

    def __init__(
        self,
        marker_map: dict[int, np.ndarray],
        marker_length: float,
        camera_to_base: np.ndarray,
        dictionary: str = "DICT_4X4_50",
        max_reprojection_error_px: float = 3.0,
        min_marker_side_px: float = 12.0,
        planar: bool = True,
        corner_refinement: str = "contour",
    ) -> None:
        if dictionary not in DICTIONARIES:
            raise MarkerLocalizationError(f"unknown ArUco dictionary {dictionary!r}")
        if corner_refinement not in CORNER_REFINEMENTS:
            raise MarkerLocalizationError(
                f"unknown corner_refinement {corner_refinement!r} (one of {', '.join(CORNER_REFINEMENTS)})"
            )
        if not (marker_length > 0.0 and math.isfinite(marker_length)):
            raise MarkerLocalizationError(f"marker_length must be > 0, got {marker_length}")
        T = np.asarray(camera_to_base, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise MarkerLocalizationError("camera_to_base must be a finite 4x4 transform")
        if not np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6):
            raise MarkerLocalizationError("camera_to_base rotation is not orthonormal")
        if not marker_map:
            raise MarkerLocalizationError("the marker map is empty")
        self.marker_map = {int(k): np.asarray(v, dtype=float) for k, v in marker_map.items()}
        self.marker_length = float(marker_length)
        self.T_base_cam = T
        self.max_reprojection_error_px = float(max_reprojection_error_px)
        self.min_marker_side_px = float(min_marker_side_px)
        self.planar = bool(planar)
        self.border_px = 2.0  # [px] markers with a corner this close to the image border are ignored
        self.corner_refinement = corner_refinement
        params = cv2.aruco.DetectorParameters()
        # refined corners: the pose accuracy is set by the corner accuracy
        params.cornerRefinementMethod = CORNER_REFINEMENTS[corner_refinement]
        self.detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(DICTIONARIES[dictionary]), params)
        self._local = marker_corners_local(self.marker_length)
        self.last_rejection = ""  # why the last localize() gave no fix (diagnostics)

    def detect(self, gray: np.ndarray) -> list[MarkerDetection]:
        """All markers of the dictionary in a grey image (known or not)."""
        if gray.ndim != 2 or gray.dtype != np.uint8:
            raise ImageFormatError(f"detect needs a 2-D uint8 grey image, got {gray.dtype} {gray.shape}")
        corners, ids, _ = self.detector.detectMarkers(gray)
        if ids is None or len(corners) == 0:
            return []
        out = []
        shift = 0.5 if self.corner_refinement == "apriltag" else 0.0
        h, w = gray.shape
        border = self.border_px
        for c, i in zip(corners, np.asarray(ids).reshape(-1)):
            c = np.asarray(c, dtype=np.float64).reshape(4, 2) - shift
            side = float(np.mean(np.linalg.norm(c - np.roll(c, 1, axis=0), axis=1)))
            # a marker cut by the image border is decoded from the rest, but its corner there is
            # wherever the border cut it (measured: 8 px off): no corner within border_px of it
            cut = np.any(c < border) or np.any(c[:, 0] > w - 1 - border) or np.any(c[:, 1] > h - 1 - border)
            if side >= self.min_marker_side_px and not cut:
                out.append(MarkerDetection(int(i), c))
        return out

    def localize(self, gray: np.ndarray, camera: CameraIntrinsics) -> BasePoseEstimate | None:
        """The base pose from the known markers in view, or None when none is usable."""
        all_dets = self.detect(gray)
        dets = [d for d in all_dets if d.marker_id in self.marker_map]
        if not dets:
            self.last_rejection = (
                f"no mapped marker in view (seen: {[d.marker_id for d in all_dets]})"
                if all_dets
                else "no marker in view"
            )
            return None
        obj = []
        img = []
        for d in dets:
            Tm = self.marker_map[d.marker_id]
            obj.append((Tm[:3, :3] @ self._local.T).T + Tm[:3, 3])
            img.append(d.corners)
        obj_a = np.vstack(obj)
        img_a = np.vstack(img)
        candidates = []
        if len(dets) == 1:
            # IPPE in the marker frame gives both planar solutions
            n, rvecs, tvecs, _ = cv2.solvePnPGeneric(
                self._local, img_a, camera.K, camera.D, flags=cv2.SOLVEPNP_IPPE_SQUARE
            )
            Tm = self.marker_map[dets[0].marker_id]
            for r, t in zip(rvecs[:n], tvecs[:n]):
                T_cam_marker = pose_matrix(cv2.Rodrigues(r)[0], t)
                candidates.append(T_cam_marker @ np.linalg.inv(Tm))  # T_cam_odom
        candidates = [T for T in candidates if np.all(np.isfinite(T))]
        if not candidates:
            # several markers; or IPPE gave NaN (it does on exact, noise-free corners)
            ok, r, t = cv2.solvePnP(obj_a, img_a, camera.K, camera.D, flags=cv2.SOLVEPNP_SQPNP)
            if ok:
                r, t = cv2.solvePnPRefineLM(obj_a, img_a, camera.K, camera.D, r, t)
                candidates.append(pose_matrix(cv2.Rodrigues(r)[0], t))
        best = None
        for T_cam_odom in candidates:
            T_odom_base = np.linalg.inv(self.T_base_cam @ T_cam_odom)
            if self.planar:
                T_odom_base = self._solve_planar(obj_a, img_a, camera, T_odom_base)
                if T_odom_base is None:
                    continue
                T_cam_odom = np.linalg.inv(T_odom_base @ self.T_base_cam)
            r, _ = cv2.Rodrigues(T_cam_odom[:3, :3])
            proj, _ = cv2.projectPoints(obj_a, r, T_cam_odom[:3, 3], camera.K, camera.D)
            err = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - img_a) ** 2, axis=1))))
            tilt = math.acos(min(1.0, max(-1.0, T_odom_base[2, 2])))  # base z vs odom z
            # upright first (within 2 px of the best reprojection), then reprojection error
            score = (tilt > math.radians(20.0), err)
            if best is None or score < best[0]:
                best = (score, T_odom_base, err)
        if best is None:
            self.last_rejection = "PnP found no solution"
            return None
        if best[2] > self.max_reprojection_error_px:
            self.last_rejection = (
                f"reprojection error {best[2]:.2f} px > {self.max_reprojection_error_px} px "
                f"(markers {[d.marker_id for d in dets]})"
            )
            return None
        self.last_rejection = ""
        return BasePoseEstimate(best[1], [d.marker_id for d in dets], best[2], dets)

    def _solve_planar(
        self, obj: np.ndarray, img: np.ndarray, camera: CameraIntrinsics, T_start: np.ndarray, iterations: int = 30
    ) -> np.ndarray | None:
        """T_odom_base of the base upright on the plane z = 0 of odom, (x, y, yaw) minimising the
        reprojection error of ``obj`` (odom points) on ``img`` (pixels), started from ``T_start``.

        Levenberg-Marquardt in undistorted image coordinates (scaled by the focal length, so the
        residuals are pixels); None when a point falls behind the camera at the start.
        """
        und = cv2.undistortPoints(img.reshape(-1, 1, 2).astype(np.float64), camera.K, camera.D).reshape(-1, 2)
        T_cam_base = np.linalg.inv(self.T_base_cam)
        Rc, tc = T_cam_base[:3, :3], T_cam_base[:3, 3]
        f = 0.5 * (camera.K[0, 0] + camera.K[1, 1])

        def residuals(p, jacobian=False):
            x, y, yaw = p
            c, s = math.cos(yaw), math.sin(yaw)
            d = obj - (x, y, 0.0)
            # p_base = Rz(yaw)^T (p_odom - t); p_cam = Rc p_base + tc
            pb = np.column_stack((c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]))
            pc = pb @ Rc.T + tc
            z = pc[:, 2]
            if np.any(z <= 1e-6):
                return None, None
            uv = pc[:, :2] / z[:, None]
            r = (f * (uv - und)).reshape(-1)
            if not jacobian:
                return r, None
            dpb = np.stack(
                (
                    np.broadcast_to([-c, s, 0.0], pb.shape),
                    np.broadcast_to([-s, -c, 0.0], pb.shape),
                    np.column_stack((-s * d[:, 0] + c * d[:, 1], -c * d[:, 0] - s * d[:, 1], np.zeros(len(d)))),
                ),
                axis=2,
            )  # (N, 3 coords, 3 params)
            dpc = np.einsum("ij,njk->nik", Rc, dpb)
            duv = (dpc[:, :2, :] - uv[:, :, None] * dpc[:, 2:3, :]) / z[:, None, None]
            return r, f * duv.reshape(-1, 3)

        p = np.array([T_start[0, 3], T_start[1, 3], math.atan2(T_start[1, 0], T_start[0, 0])])
        r, J = residuals(p, jacobian=True)
        if r is None:
            return None
        lam = 1e-3
        for _ in range(iterations):
            A, g = J.T @ J, J.T @ r
            step = -np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-12), g)
            r_new, J_new = residuals(p + step, jacobian=True)
            if r_new is not None and r_new @ r_new < r @ r:
                p, r, J = p + step, r_new, J_new
                lam = max(lam * 0.3, 1e-9)
                if np.max(np.abs(step)) < 1e-8:  # 10 nm, 1e-8 rad: converged
                    break
            else:
                lam *= 10.0
                if lam > 1e8:
                    break
        c, s = math.cos(p[2]), math.sin(p[2])
        return pose_matrix(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), (p[0], p[1], 0.0))
