"""Segmentation scores pooled over all pixels of a set (IoU, F1, precision, recall).

Pooled, not averaged per image: a set's IoU is TP / (TP + FP + FN) summed over every pixel, so a
frame with a few rust pixels weighs as much as its pixels do. A score whose denominator is zero
(IoU on a set with no rust and none predicted, precision with nothing predicted, ...) is ``None``
(JSON null), never a made-up 0 or 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class MetricShapeError(ValueError):
    """Prediction and ground truth of different shapes."""


@dataclass
class PixelCounts:
    """Confusion counts accumulated over pixels."""

    tp: int = 0
    fp: int = 0
    fn: int = 0
    tn: int = 0

    def add(self, pred: np.ndarray, truth: np.ndarray) -> PixelCounts:
        """Accumulate one prediction/ground-truth pair (bool arrays of equal shape); returns self."""
        pred = np.asarray(pred, bool)
        truth = np.asarray(truth, bool)
        if pred.shape != truth.shape:
            raise MetricShapeError(f"prediction shape {pred.shape} != ground truth shape {truth.shape}")
        tp = int(np.count_nonzero(pred & truth))
        npred = int(np.count_nonzero(pred))
        ntrue = int(np.count_nonzero(truth))
        self.tp += tp
        self.fp += npred - tp
        self.fn += ntrue - tp
        self.tn += pred.size - npred - ntrue + tp
        return self

    def __iadd__(self, other: PixelCounts) -> PixelCounts:
        self.tp += other.tp
        self.fp += other.fp
        self.fn += other.fn
        self.tn += other.tn
        return self

    @property
    def total(self) -> int:
        return self.tp + self.fp + self.fn + self.tn

    @staticmethod
    def _ratio(num: int, den: int) -> float | None:
        return None if den == 0 else num / den

    @property
    def iou(self) -> float | None:
        return self._ratio(self.tp, self.tp + self.fp + self.fn)

    @property
    def f1(self) -> float | None:
        return self._ratio(2 * self.tp, 2 * self.tp + self.fp + self.fn)

    @property
    def precision(self) -> float | None:
        return self._ratio(self.tp, self.tp + self.fp)

    @property
    def recall(self) -> float | None:
        return self._ratio(self.tp, self.tp + self.fn)

    @property
    def predicted_fraction(self) -> float | None:
        """Pixels called rust / all pixels (the false-positive rate on a rust-free set)."""
        return self._ratio(self.tp + self.fp, self.total)

    def as_dict(self) -> dict:
        return {"iou": self.iou, "f1": self.f1, "precision": self.precision, "recall": self.recall}


def pooled_scores(preds, truths) -> dict:
    """IoU/F1/precision/recall pooled over pairs of bool masks; ``None`` where undefined."""
    c = PixelCounts()
    for p, t in zip(preds, truths, strict=True):
        c.add(p, t)
    return c.as_dict()
