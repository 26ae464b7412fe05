"""The inspection framework: segment a camera image into corroded and healthy steel.

Pipeline per image: validate -> resize to the net's input size -> normalise -> CNN -> up-sample the
logits to the image size -> threshold -> drop regions smaller than ``min_region_px`` -> regions
(connected components) and the defect fraction. The timing reported covers all of it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import cv2
import numpy as np
import torch

from .corrosion_data import check_image
from .segmentation_net import RGB_MEAN, RGB_STD, EncoderDecoderNet, fuse_for_inference, load_model

#: The reference frame size for ``min_region_px`` (the camera's 640x480).
REFERENCE_PIXELS = 640 * 480


class InspectorConfigError(ValueError):
    """A bad threshold, region size or region count."""


@dataclass
class Region:
    """One connected corroded region (pixel units of the inspected image)."""

    x: int
    y: int
    width: int
    height: int
    area_px: int
    area_fraction: float


@dataclass
class InspectionResult:
    """What one image's inspection found."""

    mask: np.ndarray  # bool (H, W), True = rust
    defect_fraction: float
    regions: list[Region] = field(default_factory=list)
    inference_ms: float = 0.0
    logits: np.ndarray | None = None  # float32 (H, W) rust logits (probability = sigmoid)
    inspected_fraction: float = 1.0  # fraction of the image inspected (the steel)

    def probability(self) -> np.ndarray:
        """Per-pixel rust probability (H, W) float32."""
        if self.logits is None:
            return self.mask.astype(np.float32)
        return (1.0 / (1.0 + np.exp(-self.logits))).astype(np.float32)


def preprocess(image_rgb: np.ndarray, input_size: tuple[int, int]) -> torch.Tensor:
    """RGB uint8 (H, W, 3) -> normalised float tensor (1, 3, h, w) at ``input_size`` = (w, h)."""
    small = cv2.resize(image_rgb, tuple(input_size), interpolation=cv2.INTER_AREA)
    x = small.astype(np.float32) * (1.0 / 255.0)
    x -= np.asarray(RGB_MEAN, np.float32)
    x /= np.asarray(RGB_STD, np.float32)
    return torch.from_numpy(x).permute(2, 0, 1).unsqueeze(0)


def batch_to_tensor(images: np.ndarray) -> torch.Tensor:
    """(N, h, w, 3) uint8 at the net's input size -> normalised (N, 3, h, w) float tensor."""
    x = torch.from_numpy(np.ascontiguousarray(images)).float().div_(255.0)
    x = (x - torch.tensor(RGB_MEAN)) / torch.tensor(RGB_STD)
    return x.permute(0, 3, 1, 2).contiguous()


def find_regions(mask: np.ndarray, min_region_px: int = 0, max_regions: int = 0) -> tuple[np.ndarray, list[Region]]:
    """Connected components (8-connected) of ``mask``; those under ``min_region_px`` are removed.

    Returns the cleaned mask and its regions, largest first (at most ``max_regions`` if > 0;
    the mask keeps every region above the size limit, the list is only shortened).
    """
    m8 = mask.astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(m8, connectivity=8)
    keep = np.zeros(n, bool)
    total = mask.size
    regions: list[Region] = []
    for i in range(1, n):
        x, y, w, h, a = (int(v) for v in stats[i])
        if a < min_region_px:
            continue
        keep[i] = True
        regions.append(Region(x=x, y=y, width=w, height=h, area_px=a, area_fraction=a / total))
    cleaned = keep[labels] if n > 1 else np.zeros_like(mask, bool)
    regions.sort(key=lambda r: r.area_px, reverse=True)
    if max_regions > 0:
        regions = regions[:max_regions]
    return cleaned, regions


def make_overlay(
    image_rgb: np.ndarray, mask: np.ndarray, regions: list[Region] | None = None, alpha: float = 0.45
) -> np.ndarray:
    """RGB overlay for a human: rust tinted red, region boxes outlined."""
    out = image_rgb.copy()
    if mask.any():
        red = np.array([255, 0, 0], np.float32)
        px = out[mask].astype(np.float32)
        out[mask] = (px * (1 - alpha) + red * alpha).astype(np.uint8)
    for r in regions or []:
        cv2.rectangle(out, (r.x, r.y), (r.x + r.width - 1, r.y + r.height - 1), (255, 40, 40), 1)
    return out


class CorrosionInspector:
    """Segments RGB images with a trained :class:`EncoderDecoderNet`.

    Args:
        model_path: a model file (default: the one shipped in the package).
        threshold: probability above which a pixel is rust (default: the model's own).
        min_region_px: regions smaller than this (in 640x480 pixels; scaled with the image's
            area) are dropped (default: the model's own).
        max_regions: most regions listed per image (0 = all).
        net: use this (trained) net instead of loading a file.
        flip_tta: test-time flips: the logits are the mean of the image's and its left-right
            mirror's (one batch of two; about 1.6-2x the net's time).
    """

    def __init__(
        self,
        model_path=None,
        *,
        threshold: float | None = None,
        min_region_px: int | None = None,
        max_regions: int = 0,
        net: EncoderDecoderNet | None = None,
        flip_tta: bool = False,
    ):
        if net is None:
            net, info = load_model(model_path)
        else:
            info = {"threshold": 0.5, "min_region_px": 0, "meta": {}, "path": None}
        self.info = info
        self.config = net.config
        self.flip_tta = bool(flip_tta)
        self.set_postprocessing(
            float(info["threshold"] if threshold is None else threshold),
            int(info["min_region_px"] if min_region_px is None else min_region_px),
            int(max_regions),
        )
        # BN folded into the convolutions, channels-last: half the inference time on one core.
        self._net = fuse_for_inference(net)

    def set_postprocessing(self, threshold: float, min_region_px: int, max_regions: int) -> None:
        """Change threshold / region filter; validates all three before changing any.

        Raises:
            InspectorConfigError: threshold outside (0, 1), negative sizes or counts.
        """
        if not (math.isfinite(threshold) and 0.0 < threshold < 1.0):
            raise InspectorConfigError(f"threshold must be in (0, 1), got {threshold}")
        if min_region_px < 0 or max_regions < 0:
            raise InspectorConfigError(
                f"min_region_px and max_regions must be >= 0, got {min_region_px}, {max_regions}"
            )
        self.threshold = float(threshold)
        self.min_region_px = int(min_region_px)
        self.max_regions = int(max_regions)
        # Thresholding the logit (not the sigmoid) skips a sigmoid over every pixel.
        self._logit_threshold = math.log(self.threshold / (1.0 - self.threshold))

    @torch.inference_mode()
    def logits(self, image_rgb: np.ndarray) -> np.ndarray:
        """Per-pixel rust logits (H, W) float32 at the image's own size."""
        h, w = image_rgb.shape[:2]
        x = preprocess(image_rgb, self.config.input_size)
        if self.flip_tta:
            x = torch.cat([x, x.flip(3)])
        out = self._net(x.contiguous(memory_format=torch.channels_last))
        out = (0.5 * (out[0, 0] + out[1, 0].flip(1)) if self.flip_tta else out[0, 0]).numpy()
        return cv2.resize(out, (w, h), interpolation=cv2.INTER_LINEAR)

    def inspect(
        self, image_rgb: np.ndarray, *, name: str = "image", steel: np.ndarray | None = None
    ) -> InspectionResult:
        """Segment one RGB uint8 image (H, W, 3).

        ``steel`` (bool, H x W): only these pixels are inspected; rust elsewhere (background,
        holes, objects off the surface) is cleared before regions are counted, and the defect
        fraction is the fraction of the steel pixels.

        Raises:
            ImageFormatError: zero-size, grayscale, non-uint8 or non-3-channel input.
            MaskCopyError: an 'image' with only the values 0/1 (a mask).
        """
        t0 = time.perf_counter()
        check_image(image_rgb, name=name)
        if steel is not None and steel.shape == image_rgb.shape[:2] and steel.any() and not steel.all():
            # The net sees only steel: off-steel pixels take the steel's median colour, so the
            # dark void beside a slab's edge does not make the edge look like a rust rim.
            image_rgb = image_rgb.copy()
            image_rgb[~steel] = np.median(image_rgb[steel][:: max(1, int(steel.sum()) // 20000)], axis=0)
        lg = self.logits(image_rgb)
        raw = lg > self._logit_threshold
        inspected = raw.size
        if steel is not None:
            if steel.shape != raw.shape:
                raise InspectorConfigError(f"steel mask {steel.shape} does not match the image {raw.shape}")
            raw &= steel
            inspected = int(np.count_nonzero(steel))
        min_px = int(round(self.min_region_px * raw.size / REFERENCE_PIXELS))
        mask, regions = find_regions(raw, min_px, self.max_regions)
        frac = float(np.count_nonzero(mask)) / inspected if inspected else 0.0
        ms = (time.perf_counter() - t0) * 1000.0
        return InspectionResult(
            mask=mask,
            defect_fraction=frac,
            regions=regions,
            inference_ms=ms,
            logits=lg,
            inspected_fraction=inspected / raw.size,
        )
