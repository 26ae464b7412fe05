import numpy as np
import pytest

from ara_inspection import hsv_baseline
from ara_inspection.metrics import MetricShapeError, PixelCounts, pooled_scores
from ara_inspection.synthetic_corrosion import SyntheticConfig, generate_batch


def test_pooled_scores_are_pooled_over_pixels():
    t1 = np.zeros((10, 10), bool)
    t1[:5] = True  # 50 rust
    p1 = np.zeros((10, 10), bool)
    p1[:4] = True  # 40 TP
    t2 = np.zeros((10, 10), bool)
    p2 = np.zeros((10, 10), bool)
    p2[0, :10] = True  # 10 FP
    s = pooled_scores([p1, p2], [t1, t2])
    assert s["iou"] == pytest.approx(40 / 60)
    assert s["precision"] == pytest.approx(40 / 50)
    assert s["recall"] == pytest.approx(40 / 50)
    assert s["f1"] == pytest.approx(80 / 100)


def test_undefined_scores_are_none():
    z = np.zeros((4, 4), bool)
    s = pooled_scores([z], [z])
    assert s == {"iou": None, "f1": None, "precision": None, "recall": None}
    c = PixelCounts().add(z, z)
    assert c.predicted_fraction == 0.0
    with pytest.raises(MetricShapeError):
        PixelCounts().add(np.zeros((2, 2), bool), np.zeros((3, 2), bool))


def test_hsv_baseline_fits_synthetic_rust():
    imgs, masks = generate_batch(12, seed=3, config=SyntheticConfig(size=(96, 64), distractor_prob=0.0))
    t = hsv_baseline.fit(imgs[:8], masks[:8])
    assert t.train_iou > 0.3
    c = PixelCounts()
    for img, m in zip(imgs[8:], masks[8:]):
        c.add(hsv_baseline.predict(img, t), m)
    assert c.iou is not None and c.iou > 0.2


def test_hsv_baseline_needs_rust():
    imgs, masks = generate_batch(2, seed=3, config=SyntheticConfig(size=(64, 64), rust_free_prob=1.0))
    with pytest.raises(hsv_baseline.BaselineError):
        hsv_baseline.fit(imgs, masks)
