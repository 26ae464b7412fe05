"""Render camera images of ArUco markers lying on the surface (tests, benchmarks, demos).

A true perspective rendering: each marker (with its white quiet zone) is mapped into the image
by the homography of its plane under the pinhole model, then optional blur, sensor noise and an
occluder are applied. Used to test :mod:`ara_mobile.marker_localization` against known poses.
"""

from __future__ import annotations

import cv2
import numpy as np

from ara_mobile.marker_localization import DICTIONARIES, marker_corners_local, pose_matrix


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """T_world_cam of an optical camera (z forward, x right, y down) at ``eye`` looking at ``target``."""
    eye = np.asarray(eye, dtype=float)
    z = np.asarray(target, dtype=float) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=float))
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, np.array([1.0, 0.0, 0.0]))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return pose_matrix(np.column_stack((x, y, z)), eye)


def render_markers(
    K: np.ndarray,
    size: tuple[int, int],
    T_world_cam: np.ndarray,
    markers: dict[int, np.ndarray],
    marker_length: float,
    dictionary: str = "DICT_4X4_50",
    *,
    background: int = 150,
    blur_sigma: float = 0.0,
    noise_std: float = 0.0,
    occluders: dict | None = None,
    seed: int = 0,
    marker_px: int = 240,
) -> np.ndarray:
    """Grey image (uint8, ``size`` = (width, height)) of markers (id -> T_world_marker).

    ``occluders``: marker id -> (u0, v0, u1, v1), a rectangle in fractions of the marker's black
    square (0..1, may extend into the quiet zone with values < 0 or > 1) painted dark: a cable,
    a wheel, a shadow over part of the marker; ``blur_sigma`` [px]: Gaussian blur (defocus, motion);
    ``noise_std``: Gaussian sensor noise in grey levels.
    """
    w, h = size
    rng = np.random.default_rng(seed)
    # a mottled steel plate as background
    base = rng.normal(background, 12.0, (h // 8 + 1, w // 8 + 1)).astype(np.float32)
    img = cv2.resize(base, (w, h), interpolation=cv2.INTER_CUBIC)
    d = cv2.aruco.getPredefinedDictionary(DICTIONARIES[dictionary])
    T_cam_world = np.linalg.inv(T_world_cam)
    for mid, T_wm in markers.items():
        bits = cv2.aruco.generateImageMarker(d, int(mid), marker_px)
        quiet = marker_px // 4
        tile = np.full((marker_px + 2 * quiet, marker_px + 2 * quiet), 255, np.uint8)
        tile[quiet : quiet + marker_px, quiet : quiet + marker_px] = bits
        if occluders and int(mid) in occluders:
            u0, v0, u1, v1 = occluders[int(mid)]
            c0, c1 = (int(round(quiet + f * marker_px)) for f in (u0, u1))
            r0, r1 = (int(round(quiet + f * marker_px)) for f in (v0, v1))
            tile[max(r0, 0) : max(r1, 0), max(c0, 0) : max(c1, 0)] = 40
        # tile corners in the marker frame (quiet zone included), ArUco corner order
        scale = (marker_px + 2 * quiet) / marker_px
        local = marker_corners_local(marker_length * scale)
        pw = (T_wm[:3, :3] @ local.T).T + T_wm[:3, 3]
        pc = (T_cam_world[:3, :3] @ pw.T).T + T_cam_world[:3, 3]
        if np.any(pc[:, 2] <= 1e-3):
            continue  # behind the camera
        uv = (K @ (pc / pc[:, 2:3]).T).T[:, :2]
        # pixel centres are integers: the tile's outer edges are at -0.5 and size - 0.5
        n = tile.shape[0] - 0.5
        src = np.array([[-0.5, -0.5], [n, -0.5], [n, n], [-0.5, n]], dtype=np.float32)
        H = cv2.getPerspectiveTransform(src, uv.astype(np.float32))
        warped = cv2.warpPerspective(tile.astype(np.float32), H, (w, h), flags=cv2.INTER_LINEAR)
        mask = cv2.warpPerspective(np.ones_like(tile, dtype=np.float32), H, (w, h), flags=cv2.INTER_LINEAR)
        img = img * (1.0 - mask) + warped
    if blur_sigma > 0.0:
        img = cv2.GaussianBlur(img, (0, 0), blur_sigma)
    if noise_std > 0.0:
        img = img + rng.normal(0.0, noise_std, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)
