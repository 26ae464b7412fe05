"""Synthetic corrosion images: steel textures with rust-like patches, lighting and blur.

Used for augmentation (the real set has only ~150 frames) and by tests that must run without the
shared data. Each sample is a painted or bare steel plate with

- rust patches: blobs from thresholded smooth noise (irregular, fractal-ish edges), in the
  brown-orange-dark-red range of real corrosion, with their own grainy texture;
- distractors that are NOT rust and are labelled healthy: dark bolt holes, soft shadows, dark
  scratches and specular highlights: the common false positives of a colour-based detector;
- a lighting gradient, vignetting, sensor noise and (motion) blur.

Everything is driven by one ``numpy.random.Generator``, so a seed reproduces a sample exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

# RGB paint colours of the steel (the lab's mock-up is yellow; bridges are also grey/green).
_BASE_COLOURS = np.array(
    [
        [196, 178, 70],  # safety yellow (the ASBIR mock-up)
        [210, 190, 90],
        [180, 165, 60],
        [150, 152, 150],  # grey primer / bare steel
        [110, 115, 118],  # dark bare steel
        [90, 120, 100],  # green bridge paint
    ],
    dtype=np.float32,
)
# Rust colours: dark brown to orange-red.
_RUST_COLOURS = np.array(
    [[70, 35, 20], [110, 50, 25], [140, 70, 30], [90, 40, 30], [55, 30, 25], [160, 85, 40]],
    dtype=np.float32,
)


class SyntheticConfigError(ValueError):
    """Bad generator parameters (size, patch counts)."""


@dataclass
class SyntheticConfig:
    """Generator settings.

    Attributes:
        size: (width, height) of the images.
        max_patches: at most this many rust patches per image (0 or more, uniformly drawn).
        rust_free_prob: probability that an image has no rust at all (teaches 'no rust' frames).
        distractor_prob: probability of each distractor kind (bolt holes, shadow, scratches, glare).
    """

    size: tuple[int, int] = (320, 256)
    max_patches: int = 4
    rust_free_prob: float = 0.25
    distractor_prob: float = 0.5

    def validate(self) -> None:
        w, h = self.size
        if w < 16 or h < 16:
            raise SyntheticConfigError(f"size must be at least 16x16, got {w}x{h}")
        if self.max_patches < 0:
            raise SyntheticConfigError(f"max_patches must be >= 0, got {self.max_patches}")
        for name in ("rust_free_prob", "distractor_prob"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise SyntheticConfigError(f"{name} must be in [0, 1], got {v}")


def _smooth_noise(rng: np.random.Generator, h: int, w: int, scale: float) -> np.ndarray:
    """Band-limited noise in [0, 1]: upsampled white noise (scale = feature size in pixels)."""
    gh, gw = max(2, int(h / scale) + 2), max(2, int(w / scale) + 2)
    g = rng.random((gh, gw), dtype=np.float32)
    n = cv2.resize(g, (w, h), interpolation=cv2.INTER_CUBIC)
    n -= n.min()
    return n / max(float(n.max()), 1e-6)


def _fractal_noise(rng: np.random.Generator, h: int, w: int, base_scale: float, octaves: int = 3) -> np.ndarray:
    acc = np.zeros((h, w), np.float32)
    amp, total = 1.0, 0.0
    for o in range(octaves):
        acc += amp * _smooth_noise(rng, h, w, max(2.0, base_scale / (2**o)))
        total += amp
        amp *= 0.5
    return acc / total


def _rust_patch_mask(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """One irregular blob: an ellipse envelope times fractal noise, thresholded."""
    rmin = max(3.0, 0.015 * min(h, w))
    # Mostly small patches (the hard, common case), sometimes a large close-up region.
    r = rmin + (0.45 * min(h, w) - rmin) * rng.random() ** 2.5
    cx, cy = rng.uniform(0, w), rng.uniform(0, h)
    ax, ay = r * rng.uniform(0.5, 1.6), r * rng.uniform(0.4, 1.2)
    ang = rng.uniform(0, np.pi)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    dx, dy = xx - cx, yy - cy
    u = (dx * np.cos(ang) + dy * np.sin(ang)) / ax
    v = (-dx * np.sin(ang) + dy * np.cos(ang)) / ay
    env = np.clip(1.0 - np.sqrt(u * u + v * v), 0.0, 1.0)
    noise = _fractal_noise(rng, h, w, base_scale=max(4.0, r / 2))
    return (env * (0.6 + 0.8 * noise)) > 0.35


def generate_sample(rng: np.random.Generator, config: SyntheticConfig | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One synthetic (image, mask): RGB uint8 (H, W, 3) and bool (H, W), True = rust.

    Raises:
        SyntheticConfigError: on bad ``config``.
    """
    cfg = config or SyntheticConfig()
    cfg.validate()
    w, h = cfg.size
    # --- steel plate: paint colour, low-frequency mottling and fine grain
    base = _BASE_COLOURS[rng.integers(len(_BASE_COLOURS))] * rng.uniform(0.85, 1.1)
    mottle = _fractal_noise(rng, h, w, base_scale=rng.uniform(20, 80))
    grain = rng.normal(0, 1, (h, w)).astype(np.float32)
    img = base[None, None, :] * (0.85 + 0.3 * mottle[..., None]) + 4.0 * grain[..., None]
    # Sometimes a background (floor/lab) occupies part of the frame beyond the plate's edge.
    region = np.zeros((h, w), bool)
    if rng.random() < 0.3:
        edge = rng.uniform(0.15, 0.85)
        bg = rng.uniform(120, 235, 3).astype(np.float32)
        speck = _smooth_noise(rng, h, w, 3.0) > 0.7
        if rng.random() < 0.5:
            region[:, int(edge * w) :] = True
        else:
            region[: int(edge * h), :] = True
        bgimg = bg[None, None, :] * np.ones((h, w, 1), np.float32)
        bgimg[speck] *= 0.35
        img[region] = bgimg[region]

    # --- rust patches (only on the plate, not on a background region)
    mask = np.zeros((h, w), bool)
    if rng.random() >= cfg.rust_free_prob and cfg.max_patches > 0:
        for _ in range(int(rng.integers(1, cfg.max_patches + 1))):
            mask |= _rust_patch_mask(rng, h, w)
        mask &= ~region
        colour = _RUST_COLOURS[rng.integers(len(_RUST_COLOURS))] * rng.uniform(0.8, 1.2)
        tex = _fractal_noise(rng, h, w, base_scale=rng.uniform(3, 12))
        rust = colour[None, None, :] * (0.6 + 0.8 * tex[..., None])
        # Soft edge for the colour blend, hard edge for the label (the label is what a human
        # annotator would draw: the visibly corroded area).
        alpha = cv2.GaussianBlur(mask.astype(np.float32), (0, 0), 1.2)[..., None]
        img = img * (1 - alpha) + rust * alpha

    # --- distractors, labelled healthy
    p = cfg.distractor_prob
    if rng.random() < p:  # bolt holes: dark discs with a bright rim
        for _ in range(int(rng.integers(1, 5))):
            c = (int(rng.uniform(0, w)), int(rng.uniform(0, h)))
            r = int(rng.uniform(0.015, 0.05) * min(w, h)) + 2
            cv2.circle(img, c, r + 2, tuple(float(v) for v in np.clip(base * 1.15, 0, 255)), -1)
            cv2.circle(img, c, r, tuple(float(v) for v in rng.uniform(10, 45, 3)), -1)
            hole = np.zeros((h, w), np.uint8)
            cv2.circle(hole, c, r + 2, 1, -1)
            mask[hole > 0] = False
    if rng.random() < p:  # soft shadow: a darkened half-plane or blob
        sh = _smooth_noise(rng, h, w, rng.uniform(60, 160))
        shade = np.clip((sh - rng.uniform(0.4, 0.7)) * 4, 0, 1) * rng.uniform(0.35, 0.65)
        img = img * (1 - shade[..., None])
    if rng.random() < p:  # dark scratches / marker lines
        for _ in range(int(rng.integers(1, 4))):
            p1 = (int(rng.uniform(0, w)), int(rng.uniform(0, h)))
            p2 = (p1[0] + int(rng.normal(0, w / 6)), p1[1] + int(rng.normal(0, h / 12)))
            cv2.line(img, p1, p2, tuple(float(v) for v in rng.uniform(30, 80, 3)), int(rng.integers(1, 3)))
    if rng.random() < p * 0.5:  # specular glare
        c = (int(rng.uniform(0, w)), int(rng.uniform(0, h)))
        glare = np.zeros((h, w), np.float32)
        cv2.circle(glare, c, int(rng.uniform(0.05, 0.2) * min(w, h)), 1.0, -1)
        glare = cv2.GaussianBlur(glare, (0, 0), 8)
        img = img + glare[..., None] * rng.uniform(40, 100)

    # --- lighting gradient, vignette, white balance, noise, blur
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    gx, gy = rng.normal(0, 0.3, 2)
    light = 1.0 + gx * (xx / w - 0.5) + gy * (yy / h - 0.5)
    vig = 1.0 - rng.uniform(0, 0.35) * (((xx / w - 0.5) ** 2 + (yy / h - 0.5) ** 2) * 2)
    gain = rng.uniform(0.7, 1.3) * rng.uniform(0.92, 1.08, 3)
    img = img * (light * vig)[..., None] * gain[None, None, :]
    img = img + rng.normal(0, rng.uniform(1, 5), img.shape).astype(np.float32)
    if rng.random() < 0.6:
        if rng.random() < 0.5:
            k = int(rng.integers(3, 13))
            kern = np.zeros((k, k), np.float32)
            kern[k // 2, :] = 1.0 / k
            rot = cv2.getRotationMatrix2D((k / 2 - 0.5, k / 2 - 0.5), float(rng.uniform(0, 180)), 1.0)
            kern = cv2.warpAffine(kern, rot, (k, k))
            kern /= max(float(kern.sum()), 1e-6)
            img = cv2.filter2D(img, -1, kern)
        else:
            img = cv2.GaussianBlur(img, (0, 0), float(rng.uniform(0.5, 2.5)))
    return np.clip(img, 0, 255).astype(np.uint8), mask


def generate_batch(n: int, seed: int = 0, config: SyntheticConfig | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``n`` samples as arrays (n, H, W, 3) uint8 and (n, H, W) bool, reproducible from ``seed``."""
    if n < 1:
        raise SyntheticConfigError(f"n must be >= 1, got {n}")
    rng = np.random.default_rng(seed)
    imgs, masks = zip(*(generate_sample(rng, config) for _ in range(n)))
    return np.stack(imgs), np.stack(masks)
