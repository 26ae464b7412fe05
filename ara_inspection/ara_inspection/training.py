"""Training the corrosion segmentation net (paper: Adam; here with a cosine-decayed learning rate).

- Data: real frames (contiguous-block split, see :mod:`corrosion_data`) plus synthetic samples
  (:mod:`synthetic_corrosion`) mixed into every epoch, with flips, scale/crop, colour and blur
  augmentation. Hue is barely jittered: it is the main cue that tells rust from yellow paint.
- Loss: binary cross-entropy + soft Dice. Rust is ~5 % of the pixels, so per-pixel BCE is
  dominated by healthy pixels; Dice rewards overlap directly (what IoU measures).
- Learning rate: the paper's fixed 1e-4 was for 150 epochs on 3000 images; on 2 shared CPU cores
  the budget is minutes, so 1e-3 with cosine decay to 1e-5 (the paper's value was not tried here).
- Model selection: per epoch the validation blocks are scored one by one; the kept checkpoint
  maximises the mean IoU over the rust blocks, penalised when a rust-free block gets more than
  0.1 % of its pixels called rust. (A single validation block of thin streaks picks bad
  checkpoints: its IoU jumps 0.1-0.56 between epochs.)
- Determinism: every random draw comes from generators seeded by (seed, epoch), so a run is
  reproducible and a resumed run continues exactly as an uninterrupted one would.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np
import torch
import torch.nn.functional as F

from .corrosion_data import KIND_RUST_FREE, Frame, Split, split_by_blocks
from .inspector import REFERENCE_PIXELS, batch_to_tensor, find_regions
from .metrics import PixelCounts
from .segmentation_net import EncoderDecoderNet, NetConfig, save_model
from .synthetic_corrosion import SyntheticConfig, generate_sample


class TrainingError(RuntimeError):
    """Training cannot start or continue (bad settings, a checkpoint that does not match)."""


@dataclass
class TrainConfig:
    """Training settings (see the module doc for the choices)."""

    epochs: int = 40
    batch_size: int = 8
    lr: float = 1e-3
    weight_decay: float = 1e-5
    seed: int = 0
    crop: tuple[int, int] = (256, 192)  # training crop (W, H), multiples of 32, <= input size
    synthetic_per_epoch: int = 32
    synthetic_pool: int = 96
    scale_range: tuple[float, float] = (0.85, 1.6)  # zoom-in helps small patches
    threshold: float = 0.5
    min_region_px: int = 20  # [px at 640x480] post-processing stored with the model
    threads: int = 1

    def validate(self, net: NetConfig) -> None:
        if self.epochs < 1 or self.batch_size < 1:
            raise TrainingError(f"epochs and batch_size must be >= 1, got {self.epochs}, {self.batch_size}")
        cw, ch = self.crop
        w, h = net.input_size
        if cw % 32 or ch % 32 or cw > w or ch > h or cw < 32 or ch < 32:
            raise TrainingError(f"crop {cw}x{ch} must be multiples of 32 and fit the input size {w}x{h}")
        if not self.lr > 0:
            raise TrainingError(f"lr must be > 0, got {self.lr}")


@dataclass
class EpochReport:
    """One epoch: mean training loss, validation scores (pooled and per block), seconds."""

    epoch: int
    loss: float
    val_iou: float | None
    val_f1: float | None
    score: float
    blocks: list[dict] = field(default_factory=list)
    seconds: float = 0.0


def seg_loss(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """BCE + soft Dice (the Dice over the whole batch, so empty frames do not blow it up)."""
    bce = F.binary_cross_entropy_with_logits(logits, target)
    p = torch.sigmoid(logits)
    inter = (p * target).sum()
    dice = 1.0 - (2.0 * inter + 1.0) / (p.sum() + target.sum() + 1.0)
    return bce + dice


def augment(image: np.ndarray, mask: np.ndarray, rng: np.random.Generator, crop: tuple[int, int],
            scale_range: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Random scale + crop, flip, brightness/contrast/saturation, slight hue, blur."""
    cw, ch = crop
    h, w = image.shape[:2]
    s = float(rng.uniform(*scale_range))
    s = max(s, cw / w, ch / h)
    nw, nh = int(math.ceil(w * s)), int(math.ceil(h * s))
    if (nw, nh) != (w, h):
        image = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_LINEAR)
        mask = cv2.resize(mask.astype(np.uint8), (nw, nh), interpolation=cv2.INTER_NEAREST) > 0
    x0 = int(rng.integers(0, nw - cw + 1))
    y0 = int(rng.integers(0, nh - ch + 1))
    image = image[y0:y0 + ch, x0:x0 + cw]
    mask = mask[y0:y0 + ch, x0:x0 + cw]
    if rng.random() < 0.5:
        image, mask = image[:, ::-1], mask[:, ::-1]
    if rng.random() < 0.3:
        image, mask = image[::-1], mask[::-1]
    img = image.astype(np.float32)
    # brightness / contrast / saturation
    img = (img - img.mean()) * rng.uniform(0.75, 1.3) + img.mean() * rng.uniform(0.7, 1.3)
    grey = img.mean(axis=2, keepdims=True)
    img = grey + (img - grey) * rng.uniform(0.8, 1.2)
    img = img * rng.uniform(0.95, 1.05, 3)  # slight white-balance (= slight hue) change
    if rng.random() < 0.3:
        img = cv2.GaussianBlur(img, (0, 0), float(rng.uniform(0.5, 2.0)))
    img = np.clip(img, 0, 255).astype(np.uint8)
    return np.ascontiguousarray(img), np.ascontiguousarray(mask)


def _progress(epoch: int, epochs: int, done: int, total: int, loss: float, stream) -> None:
    width = 24
    filled = int(width * done / max(total, 1))
    stream.write(f"\repoch {epoch:3d}/{epochs} [{'#' * filled}{'.' * (width - filled)}] {done}/{total} loss {loss:.4f}")
    stream.flush()


@torch.no_grad()
def evaluate_blocks(net: EncoderDecoderNet, frames: list[Frame], split: Split, threshold: float = 0.5,
                    batch: int = 8, min_region_px: int = 0) -> tuple[PixelCounts, list[dict]]:
    """Score ``net`` on each validation block (frames at the net's input size); pooled and per block.

    ``min_region_px`` (at 640x480, scaled to the frames' size) applies the same region filter as
    :class:`CorrosionInspector`, so the scores are those of the deployed pipeline.
    """
    net.eval()
    total = PixelCounts()
    per_block = []
    for blk in split.val_blocks:
        c = PixelCounts()
        idx = list(range(blk.start, blk.stop))
        for k in range(0, len(idx), batch):
            chunk = [frames[i] for i in idx[k:k + batch]]
            x = batch_to_tensor(np.stack([f.image for f in chunk]))
            pred = torch.sigmoid(net(x))[:, 0].numpy() > threshold
            for p, f in zip(pred, chunk):
                if min_region_px > 0:
                    p, _ = find_regions(p, int(round(min_region_px * p.size / REFERENCE_PIXELS)))
                c.add(p, f.mask)
        total += c
        per_block.append({"block": blk.label, "kind": blk.kind, "frames": len(idx), "iou": c.iou, "f1": c.f1,
                          "precision": c.precision, "recall": c.recall,
                          "predicted_fraction": c.predicted_fraction})
    return total, per_block


def selection_score(per_block: list[dict]) -> float:
    """Mean IoU over rust blocks, minus a penalty for rust called on rust-free blocks (> 0.1 %).

    The penalty is 10x the excess fraction: 1 % of a rust-free frame called rust costs 0.09 IoU.
    Much steeper, and an epoch that calls nothing rust at all (IoU 0) wins over good ones.
    """
    ious = [b["iou"] or 0.0 for b in per_block if b["kind"] != KIND_RUST_FREE]
    score = float(np.mean(ious)) if ious else 0.0
    for b in per_block:
        if b["kind"] == KIND_RUST_FREE:
            score -= 10.0 * max(0.0, (b["predicted_fraction"] or 0.0) - 0.001)
    return score


class Trainer:
    """Train a net on frames with a split; checkpoint every epoch; resume from a checkpoint.

    Args:
        frames: all frames, already at the net's input size (``load_dataset(size=...)``).
        split: train/validation indices; ``None`` makes the default contiguous-block split.
        net_config, train_config: the architecture and the training settings.
        out: where the best model is saved (``save_model`` format); ``out + '.ckpt'`` holds the
            last epoch's full state (weights, optimizer, history) for ``resume``.
    """

    def __init__(self, frames: list[Frame], net_config: NetConfig, train_config: TrainConfig, out: str | Path,
                 split: Split | None = None, log=None):
        train_config.validate(net_config)
        self.frames = frames
        self.split = split if split is not None else split_by_blocks(frames)
        self.ncfg, self.tcfg = net_config, train_config
        self.out = Path(out)
        self.ckpt = Path(str(self.out) + ".ckpt")
        self.log = log or (lambda s: print(s, file=sys.stderr, flush=True))
        torch.manual_seed(train_config.seed)
        self.net = EncoderDecoderNet(net_config)
        self.opt = torch.optim.Adam(self.net.parameters(), lr=train_config.lr, weight_decay=train_config.weight_decay)
        self.epoch = 0
        self.best_score = -math.inf
        self.history: list[EpochReport] = []
        syn_cfg = SyntheticConfig(size=tuple(net_config.input_size))
        rng = np.random.default_rng([train_config.seed, 7919])
        self.synthetic = [generate_sample(rng, syn_cfg) for _ in range(train_config.synthetic_pool)] \
            if train_config.synthetic_per_epoch > 0 else []

    def _lr_at(self, epoch: int) -> float:
        t = self.tcfg
        return 1e-2 * t.lr + 0.5 * (t.lr - 1e-2 * t.lr) * (1 + math.cos(math.pi * epoch / t.epochs))

    def resume(self) -> bool:
        """Continue from ``out.ckpt`` if it exists; True if resumed. Refuses a mismatching checkpoint."""
        if not self.ckpt.is_file():
            return False
        blob = torch.load(str(self.ckpt), map_location="cpu", weights_only=True)
        if blob.get("net_config") != self.ncfg.to_dict() or blob.get("seed") != self.tcfg.seed:
            raise TrainingError(f"{self.ckpt}: checkpoint of another architecture or seed; delete it or change --out")
        self.net.load_state_dict(blob["state_dict"])
        self.opt.load_state_dict(blob["optimizer"])
        self.epoch = int(blob["epoch"])
        self.best_score = float(blob["best_score"])
        self.history = [EpochReport(**h) for h in blob["history"]]
        self.log(f"resumed from {self.ckpt} after epoch {self.epoch}")
        return True

    def _save_ckpt(self) -> None:
        tmp = Path(str(self.ckpt) + ".tmp")
        torch.save({"net_config": self.ncfg.to_dict(), "seed": self.tcfg.seed, "epoch": self.epoch,
                    "state_dict": self.net.state_dict(), "optimizer": self.opt.state_dict(),
                    "best_score": self.best_score, "history": [asdict(h) for h in self.history]}, str(tmp))
        tmp.replace(self.ckpt)  # atomic: an interrupted save never leaves a broken checkpoint

    def _epoch_samples(self, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
        samples = [(self.frames[i].image, self.frames[i].mask) for i in self.split.train]
        if self.synthetic:
            pick = rng.choice(len(self.synthetic), size=min(self.tcfg.synthetic_per_epoch, len(self.synthetic)),
                              replace=False)
            samples += [self.synthetic[int(k)] for k in pick]
        order = rng.permutation(len(samples))
        return [samples[int(k)] for k in order]

    def train_epoch(self, progress=None) -> float:
        """One epoch over the training frames + synthetic samples; returns the mean loss."""
        t = self.tcfg
        e = self.epoch
        rng = np.random.default_rng([t.seed, e])
        torch.manual_seed(t.seed * 100003 + e)
        for g in self.opt.param_groups:
            g["lr"] = self._lr_at(e)
        self.net.train()
        samples = self._epoch_samples(rng)
        losses = []
        for k in range(0, len(samples), t.batch_size):
            chunk = samples[k:k + t.batch_size]
            if len(chunk) < 2:  # batch norm needs more than one sample
                continue
            aug = [augment(img, m, rng, t.crop, t.scale_range) for img, m in chunk]
            x = batch_to_tensor(np.stack([a[0] for a in aug]))
            y = torch.from_numpy(np.stack([a[1] for a in aug])).float().unsqueeze(1)
            loss = seg_loss(self.net(x), y)
            self.opt.zero_grad(set_to_none=True)
            loss.backward()
            self.opt.step()
            losses.append(loss.item())
            if progress is not None:
                progress(e + 1, t.epochs, min(k + t.batch_size, len(samples)), len(samples), float(np.mean(losses)))
        return float(np.mean(losses)) if losses else float("nan")

    def fit(self, epochs: int | None = None, progress_stream=None) -> list[EpochReport]:
        """Train up to ``epochs`` (default: the config's) epochs, validating and checkpointing each."""
        epochs = epochs or self.tcfg.epochs
        torch.set_num_threads(max(1, int(self.tcfg.threads)))
        stream = progress_stream
        prog = (lambda *a: _progress(*a, stream)) if stream is not None else None
        while self.epoch < epochs:
            t0 = time.perf_counter()
            loss = self.train_epoch(prog)
            if stream is not None:
                stream.write("\n")
            self.epoch += 1
            counts, per_block = evaluate_blocks(self.net, self.frames, self.split, self.tcfg.threshold,
                                                min_region_px=self.tcfg.min_region_px)
            score = selection_score(per_block)
            rep = EpochReport(epoch=self.epoch, loss=loss, val_iou=counts.iou, val_f1=counts.f1, score=score,
                              blocks=per_block, seconds=time.perf_counter() - t0)
            self.history.append(rep)
            # rust blocks show their IoU, rust-free blocks the fraction of pixels called rust
            blocks_txt = " ".join(
                f"{b['kind'][:5]}:{_fmt(b['iou'] if b['kind'] != KIND_RUST_FREE else b['predicted_fraction'])}"
                for b in per_block)
            best = score > self.best_score
            self.log(f"epoch {self.epoch}/{epochs} loss {loss:.4f} val IoU {_fmt(counts.iou)} F1 {_fmt(counts.f1)} "
                     f"score {score:.3f} [{blocks_txt}] {rep.seconds:.1f}s{' *best' if best else ''}")
            if best:
                self.best_score = score
                self.save_best(rep)
            self._save_ckpt()
        return self.history

    def save_best(self, rep: EpochReport) -> None:
        meta = {"epoch": rep.epoch, "train_config": {k: (list(v) if isinstance(v, tuple) else v)
                                                     for k, v in asdict(self.tcfg).items()},
                "split": self.split.describe(), "train_frames": len(self.split.train),
                "val_blocks": rep.blocks, "val_iou": rep.val_iou, "val_f1": rep.val_f1,
                "parameters": self.net.num_parameters()}
        tmp = Path(str(self.out) + ".tmp")
        save_model(tmp, self.net, threshold=self.tcfg.threshold, min_region_px=self.tcfg.min_region_px, meta=meta)
        tmp.replace(self.out)


def _fmt(v) -> str:
    return "null" if v is None else f"{v:.3f}"
