"""The classical baseline: a box of HSV thresholds searched on the training frames.

Rust is brown-orange-dark red: a range of hue, a minimum saturation and a band of value. The search
is exhaustive over boxes on a quantised HSV grid and exact: one 3-D histogram of rust and of
healthy pixels, summed-area tables over it, and every box's TP/FP read off in O(1), so all
~10^6 boxes are scored in about a second. The score maximised is the pooled IoU on the training
pixels. OpenCV's hue runs 0..179; it is rotated so that red (which wraps at 0/180) is contiguous.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import cv2
import numpy as np

HUE_SHIFT = 30  # rotate hue so that 150..179 (purple-red) and 0..40 (red-orange-yellow) are contiguous


class BaselineError(ValueError):
    """No training pixels, or no rust at all to fit thresholds to."""


@dataclass
class HsvThresholds:
    """A box in (rotated hue, saturation, value), OpenCV 8-bit units, bounds inclusive-exclusive."""

    h_lo: int
    h_hi: int
    s_lo: int
    s_hi: int
    v_lo: int
    v_hi: int
    train_iou: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)


def _hsv(image_rgb: np.ndarray) -> np.ndarray:
    hsv = cv2.cvtColor(image_rgb, cv2.COLOR_RGB2HSV)
    hsv[..., 0] = (hsv[..., 0].astype(np.int16) + HUE_SHIFT) % 180
    return hsv


def predict(image_rgb: np.ndarray, t: HsvThresholds) -> np.ndarray:
    """Bool rust mask of an RGB uint8 image under thresholds ``t``."""
    hsv = _hsv(image_rgb)
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    return (h >= t.h_lo) & (h < t.h_hi) & (s >= t.s_lo) & (s < t.s_hi) & (v >= t.v_lo) & (v < t.v_hi)


def fit(images, masks, *, bins: tuple[int, int, int] = (36, 16, 16)) -> HsvThresholds:
    """Search the HSV box maximising pooled IoU on (image, mask) training pairs.

    Raises:
        BaselineError: no pixels or no rust pixels.
    """
    nh, ns, nv = bins
    pos = np.zeros(bins, np.int64)
    neg = np.zeros(bins, np.int64)
    for img, m in zip(images, masks, strict=True):
        hsv = _hsv(img)
        hi = (hsv[..., 0].astype(np.int32) * nh) // 180
        si = (hsv[..., 1].astype(np.int32) * ns) // 256
        vi = (hsv[..., 2].astype(np.int32) * nv) // 256
        flat = (hi * ns + si) * nv + vi
        m = np.asarray(m, bool)
        pos += np.bincount(flat[m], minlength=nh * ns * nv).reshape(bins)
        neg += np.bincount(flat[~m], minlength=nh * ns * nv).reshape(bins)
    n_pos = int(pos.sum())
    if n_pos == 0:
        raise BaselineError("no rust pixels in the training frames: nothing to fit HSV thresholds to")

    def sat(a: np.ndarray) -> np.ndarray:  # summed-area table with a zero border
        out = np.zeros((nh + 1, ns + 1, nv + 1), np.int64)
        out[1:, 1:, 1:] = a.cumsum(0).cumsum(1).cumsum(2)
        return out

    P, N = sat(pos), sat(neg)
    s0, s1 = np.triu_indices(ns + 1, 1)  # all (lo, hi) pairs, lo < hi
    v0, v1 = np.triu_indices(nv + 1, 1)
    best = (-1.0, None)

    def box(T, h0, h1):
        # 3-D inclusion-exclusion over every (s, v) box at once for one hue range.
        a = T[h1] - T[h0]  # (ns+1, nv+1)
        return a[s1][:, v1] - a[s0][:, v1] - a[s1][:, v0] + a[s0][:, v0]

    for h0 in range(nh):
        for h1 in range(h0 + 1, nh + 1):
            tp = box(P, h0, h1)
            fp = box(N, h0, h1)
            iou = tp / (n_pos + fp)  # TP / (TP + FP + FN) with FN = n_pos - TP
            k = int(np.argmax(iou))
            if iou.flat[k] > best[0]:
                i, j = divmod(k, len(v0))
                best = (float(iou.flat[k]), (h0, h1, s0[i], s1[i], v0[j], v1[j]))
    h0, h1, a0, a1, b0, b1 = best[1]
    # Bin edges back to 8-bit units (upper edges exclusive; the top bin's edge is past 255).
    return HsvThresholds(
        h_lo=int(np.ceil(h0 * 180 / nh)),
        h_hi=int(np.ceil(h1 * 180 / nh)),
        s_lo=int(np.ceil(a0 * 256 / ns)),
        s_hi=int(np.ceil(a1 * 256 / ns)) + (1 if a1 == ns else 0),
        v_lo=int(np.ceil(b0 * 256 / nv)),
        v_hi=int(np.ceil(b1 * 256 / nv)) + (1 if b1 == nv else 0),
        train_iou=best[0],
    )
