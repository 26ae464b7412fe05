"""Fiducial markers in the image: not steel to inspect.

The localisation's ArUco markers are black-and-white stickers on the steel; the corrosion net,
trained on bare painted steel, calls their black cells rust. Their squares (with the white quiet
zone, ``grow`` times the black square) are taken out of the inspected area.
"""

from __future__ import annotations

import cv2
import numpy as np


class FiducialError(ValueError):
    """An unknown ArUco dictionary name or a bad grow factor."""


class MarkerMasker:
    """Masks the ArUco markers of one dictionary (e.g. ``DICT_4X4_50``) in RGB images."""

    def __init__(self, dictionary: str = "DICT_4X4_50", grow: float = 1.6) -> None:
        if not hasattr(cv2.aruco, dictionary) or not dictionary.startswith("DICT_"):
            raise FiducialError(f"unknown ArUco dictionary {dictionary!r}")
        if not 1.0 <= grow <= 4.0:
            raise FiducialError(f"grow must be in [1, 4], got {grow}")
        self.grow = float(grow)
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
        self._detector = cv2.aruco.ArucoDetector(d, cv2.aruco.DetectorParameters())

    def mask(self, rgb: np.ndarray) -> tuple[np.ndarray, int]:
        """(bool mask of the markers' grown squares, number of markers found)."""
        gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
        corners, ids, _ = self._detector.detectMarkers(gray)
        out = np.zeros(gray.shape, np.uint8)
        for c in corners or ():
            q = c.reshape(4, 2)
            centre = q.mean(axis=0)
            grown = centre + (q - centre) * self.grow
            cv2.fillConvexPoly(out, np.round(grown).astype(np.int32), 1)
        return out.astype(bool), 0 if ids is None else len(ids)
