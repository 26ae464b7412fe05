"""Shared helpers of the ara_inspection tests (imported through conftest.py's sys.path entry)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"
ASBIR = DATA / "asbir_rust"
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason=f"real data folder {DATA} is absent (present on CI)")


def write_dataset(root: Path, images, masks, names=None) -> Path:
    """Write (RGB image, bool mask) pairs as PNGs into root/images and root/masks (masks 0/1)."""
    (root / "images").mkdir(parents=True, exist_ok=True)
    (root / "masks").mkdir(parents=True, exist_ok=True)
    for i, (img, m) in enumerate(zip(images, masks)):
        name = names[i] if names else f"frame_{i:04d}.png"
        cv2.imwrite(str(root / "images" / name), np.ascontiguousarray(img[..., ::-1]))
        cv2.imwrite(str(root / "masks" / name), m.astype(np.uint8))
    return root
