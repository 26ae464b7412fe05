"""Training the corrosion segmentation net (paper: Adam; here with a cosine-decayed learning rate).

- Data: real frames (contiguous-block split, see :mod:`corrosion_data`) plus synthetic samples
  (:mod:`synthetic_corrosion`) mixed into every epoch, with flips, scale/crop, colour and blur
  augmentation. Hue is barely jittered: it is the main cue that tells rust from yellow paint.
- Loss: binary cross-entropy + soft Dice (default). Rust is ~5 % of the pixels, so per-pixel BCE
  is dominated by healthy pixels; Dice rewards overlap directly (what IoU measures). Also
  available: BCE + Lovasz hinge (a convex surrogate of the IoU itself) and focal + Dice.
- Augmentation ``strong`` adds what the validation failures show: specular highlights (white
  glare blobs), washed-out defocused frames (low contrast, bright, desaturated, blurred), wider
  blur; ``base`` is the original recipe (draws the same random numbers as before).
- Fine-tuning: ``init_model`` starts from a saved model's weights (same architecture).
- Batch-norm recalibration (``bn_recalibrate``): after each epoch the batch-norm statistics are
  recomputed on the real training frames, un-augmented, before validation and saving. The
  running averages otherwise follow the last batches of synthetic and strongly augmented
  samples, and the validation IoU swings (0.85 -> 0.45 between two epochs) with them.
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
from .segmentation_net import EncoderDecoderNet, ModelLoadError, NetConfig, load_model, save_model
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
    loss: str = "bce_dice"  # one of LOSSES
    augment: str = "base"  # "base" | "strong"
    init_model: str = ""  # start from this model's weights (fine-tuning); "" = random init
    bn_recalibrate: bool = False  # recompute batch-norm statistics on the real training frames per epoch
    washout_saturation: tuple[float, float] = (0.4, 0.8)  # colour kept in washed-out frames (strong)
    rust_free_penalty: float = 10.0  # selection: IoU lost per unit of rust-free pixels called rust above 0.1 %

    def validate(self, net: NetConfig) -> None:
        if self.epochs < 1 or self.batch_size < 1:
            raise TrainingError(f"epochs and batch_size must be >= 1, got {self.epochs}, {self.batch_size}")
        cw, ch = self.crop
        w, h = net.input_size
        if cw % 32 or ch % 32 or cw > w or ch > h or cw < 32 or ch < 32:
            raise TrainingError(f"crop {cw}x{ch} must be multiples of 32 and fit the input size {w}x{h}")
        if not self.lr > 0:
            raise TrainingError(f"lr must be > 0, got {self.lr}")
        if self.loss not in LOSSES:
            raise TrainingError(f"loss must be one of {sorted(LOSSES)}, got {self.loss!r}")
        if self.augment not in ("base", "strong"):
            raise TrainingError(f"augment must be 'base' or 'strong', got {self.augment!r}")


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


def _soft_dice(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    # over the whole batch, so empty frames do not blow it up
    p = torch.sigmoid(logits)
    inter = (p * target).sum()
    return 1.0 - (2.0 * inter + 1.0) / (p.sum() + target.sum() + 1.0)


def lovasz_hinge(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Lovasz hinge over all pixels of the batch (Berman et al. 2018): a convex surrogate of 1 - IoU."""
    lg = logits.reshape(-1)
    gt = target.reshape(-1)
    if gt.sum() == 0:  # no rust in the batch: the IoU is undefined, the hinge on healthy pixels is the loss
        return F.relu(1.0 + lg).mean()
    signs = 2.0 * gt - 1.0
    errors = 1.0 - lg * signs
    errors_sorted, perm = torch.sort(errors, descending=True)
    gt_sorted = gt[perm]
    gts = gt_sorted.sum()
    inter = gts - gt_sorted.cumsum(0)
    union = gts + (1.0 - gt_sorted).cumsum(0)
    jaccard = 1.0 - inter / union
    jaccard = torch.cat([jaccard[:1], jaccard[1:] - jaccard[:-1]])
    return torch.dot(F.relu(errors_sorted), jaccard)


def _focal(logits: torch.Tensor, target: torch.Tensor, gamma: float = 2.0) -> torch.Tensor:
    bce = F.binary_cross_entropy_with_logits(logits, target, reduction="none")
    pt = torch.exp(-bce)
    return ((1.0 - pt) ** gamma * bce).mean()


#: Training losses by name (``TrainConfig.loss``).
LOSSES = {
    "bce_dice": lambda lg, y: F.binary_cross_entropy_with_logits(lg, y) + _soft_dice(lg, y),
    "bce_lovasz": lambda lg, y: F.binary_cross_entropy_with_logits(lg, y) + lovasz_hinge(lg, y),
    "focal_dice": lambda lg, y: 10.0 * _focal(lg, y) + _soft_dice(lg, y),
}


def seg_loss(logits: torch.Tensor, target: torch.Tensor, kind: str = "bce_dice") -> torch.Tensor:
    """The training loss ``kind`` (see :data:`LOSSES`); default BCE + soft Dice."""
    return LOSSES[kind](logits, target)


def _specular(img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """1-4 soft white glare blobs (specular reflections on paint and wet rust); mask unchanged."""
    h, w = img.shape[:2]
    blob = np.zeros((h, w), np.float32)
    for _ in range(int(rng.integers(1, 5))):
        c = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        ax = (int(rng.integers(3, max(4, w // 6))), int(rng.integers(2, max(3, h // 10))))
        cv2.ellipse(blob, c, ax, float(rng.uniform(0, 180)), 0, 360, float(rng.uniform(0.5, 1.0)), -1)
    blob = cv2.GaussianBlur(blob, (0, 0), float(rng.uniform(1.5, 6.0)))[..., None]
    return img + (255.0 - img) * blob


def _washed_out(img: np.ndarray, rng: np.random.Generator, saturation: tuple[float, float] = (0.4, 0.8)) -> np.ndarray:
    """An out-of-focus, over-exposed frame: blurred, low contrast, brighter, paler (``saturation``)."""
    img = cv2.GaussianBlur(img, (0, 0), float(rng.uniform(1.5, 4.0)))
    m = img.mean()
    img = (img - m) * rng.uniform(0.45, 0.8) + m + rng.uniform(10.0, 60.0)
    grey = img.mean(axis=2, keepdims=True)
    return grey + (img - grey) * rng.uniform(*saturation)


def augment(
    image: np.ndarray,
    mask: np.ndarray,
    rng: np.random.Generator,
    crop: tuple[int, int],
    scale_range: tuple[float, float],
    strong: bool = False,
    washout_saturation: tuple[float, float] = (0.4, 0.8),
) -> tuple[np.ndarray, np.ndarray]:
    """Random scale + crop, flip, brightness/contrast/saturation, slight hue, blur.

    ``strong`` adds specular highlights (p 0.4), washed-out defocused frames (p 0.25, colour
    saturation scaled by ``washout_saturation``) and a second, wider blur (p 0.2); without it the
    random draws are those of the base recipe.
    """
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
    image = image[y0 : y0 + ch, x0 : x0 + cw]
    mask = mask[y0 : y0 + ch, x0 : x0 + cw]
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
    if strong:
        if rng.random() < 0.4:
            img = _specular(img, rng)
        if rng.random() < 0.25:
            img = _washed_out(img, rng, washout_saturation)
        elif rng.random() < 0.2:
            img = cv2.GaussianBlur(img, (0, 0), float(rng.uniform(2.0, 3.5)))
    img = np.clip(img, 0, 255).astype(np.uint8)
    return np.ascontiguousarray(img), np.ascontiguousarray(mask)


def _progress(epoch: int, epochs: int, done: int, total: int, loss: float, stream) -> None:
    width = 24
    filled = int(width * done / max(total, 1))
    stream.write(f"\repoch {epoch:3d}/{epochs} [{'#' * filled}{'.' * (width - filled)}] {done}/{total} loss {loss:.4f}")
    stream.flush()


@torch.no_grad()
def evaluate_blocks(
    net: EncoderDecoderNet,
    frames: list[Frame],
    split: Split,
    threshold: float = 0.5,
    batch: int = 8,
    min_region_px: int = 0,
) -> tuple[PixelCounts, list[dict]]:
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
            chunk = [frames[i] for i in idx[k : k + batch]]
            x = batch_to_tensor(np.stack([f.image for f in chunk]))
            pred = torch.sigmoid(net(x))[:, 0].numpy() > threshold
            for p, f in zip(pred, chunk):
                if min_region_px > 0:
                    p, _ = find_regions(p, int(round(min_region_px * p.size / REFERENCE_PIXELS)))
                c.add(p, f.mask)
        total += c
        per_block.append(
            {
                "block": blk.label,
                "kind": blk.kind,
                "frames": len(idx),
                "iou": c.iou,
                "f1": c.f1,
                "precision": c.precision,
                "recall": c.recall,
                "predicted_fraction": c.predicted_fraction,
            }
        )
    return total, per_block


def selection_score(per_block: list[dict], penalty: float = 10.0) -> float:
    """Mean IoU over rust blocks, minus a penalty for rust called on rust-free blocks (> 0.1 %).

    The penalty is ``penalty`` x the excess fraction; at 10, 1 % of a rust-free frame called rust
    costs 0.09 IoU. Much steeper from scratch, and an epoch that calls nothing rust at all (IoU 0)
    wins over good ones; when fine-tuning a good model, 100 keeps the false rust near 0.1 %.
    """
    ious = [b["iou"] or 0.0 for b in per_block if b["kind"] != KIND_RUST_FREE]
    score = float(np.mean(ious)) if ious else 0.0
    for b in per_block:
        if b["kind"] == KIND_RUST_FREE:
            score -= penalty * max(0.0, (b["predicted_fraction"] or 0.0) - 0.001)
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

    def __init__(
        self,
        frames: list[Frame],
        net_config: NetConfig,
        train_config: TrainConfig,
        out: str | Path,
        split: Split | None = None,
        log=None,
    ):
        train_config.validate(net_config)
        self.frames = frames
        self.split = split if split is not None else split_by_blocks(frames)
        self.ncfg, self.tcfg = net_config, train_config
        self.out = Path(out)
        self.ckpt = Path(str(self.out) + ".ckpt")
        self.log = log or (lambda s: print(s, file=sys.stderr, flush=True))
        torch.manual_seed(train_config.seed)
        self.net = EncoderDecoderNet(net_config)
        if train_config.init_model:
            self._init_from(train_config.init_model)
        self.opt = torch.optim.Adam(self.net.parameters(), lr=train_config.lr, weight_decay=train_config.weight_decay)
        self.epoch = 0
        self.best_score = -math.inf
        self.history: list[EpochReport] = []
        syn_cfg = SyntheticConfig(size=tuple(net_config.input_size))
        rng = np.random.default_rng([train_config.seed, 7919])
        self.synthetic = (
            [generate_sample(rng, syn_cfg) for _ in range(train_config.synthetic_pool)]
            if train_config.synthetic_per_epoch > 0
            else []
        )

    def _init_from(self, path: str) -> None:
        try:
            net, _ = load_model(path)
        except ModelLoadError as exc:
            raise TrainingError(f"init model: {exc}") from exc
        if net.config.to_dict() != self.ncfg.to_dict():
            raise TrainingError(
                f"init model {path}: another architecture ({net.config.to_dict()}), expected {self.ncfg.to_dict()}"
            )
        self.net.load_state_dict(net.state_dict())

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
        torch.save(
            {
                "net_config": self.ncfg.to_dict(),
                "seed": self.tcfg.seed,
                "epoch": self.epoch,
                "state_dict": self.net.state_dict(),
                "optimizer": self.opt.state_dict(),
                "best_score": self.best_score,
                "history": [asdict(h) for h in self.history],
            },
            str(tmp),
        )
        tmp.replace(self.ckpt)  # atomic: an interrupted save never leaves a broken checkpoint

    def _epoch_samples(self, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
        samples = [(self.frames[i].image, self.frames[i].mask) for i in self.split.train]
        if self.synthetic:
            pick = rng.choice(
                len(self.synthetic), size=min(self.tcfg.synthetic_per_epoch, len(self.synthetic)), replace=False
            )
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
            chunk = samples[k : k + t.batch_size]
            if len(chunk) < 2:  # batch norm needs more than one sample
                continue
            aug = [
                augment(img, m, rng, t.crop, t.scale_range, t.augment == "strong", tuple(t.washout_saturation))
                for img, m in chunk
            ]
            x = batch_to_tensor(np.stack([a[0] for a in aug]))
            y = torch.from_numpy(np.stack([a[1] for a in aug])).float().unsqueeze(1)
            loss = seg_loss(self.net(x), y, t.loss)
            self.opt.zero_grad(set_to_none=True)
            loss.backward()
            self.opt.step()
            losses.append(loss.item())
            if progress is not None:
                progress(e + 1, t.epochs, min(k + t.batch_size, len(samples)), len(samples), float(np.mean(losses)))
        return float(np.mean(losses)) if losses else float("nan")

    @torch.no_grad()
    def recalibrate_bn(self, batch: int = 8) -> None:
        """Batch-norm running statistics recomputed (cumulative average) on the real training frames."""
        bns = [m for m in self.net.modules() if isinstance(m, torch.nn.modules.batchnorm._BatchNorm)]
        momenta = [m.momentum for m in bns]
        for m in bns:
            m.reset_running_stats()
            m.momentum = None
        self.net.train()
        idx = list(self.split.train)
        for k in range(0, len(idx), batch):
            self.net(batch_to_tensor(np.stack([self.frames[i].image for i in idx[k : k + batch]])))
        for m, mom in zip(bns, momenta):
            m.momentum = mom
        self.net.eval()

    def fit(self, epochs: int | None = None, progress_stream=None, on_epoch=None) -> list[EpochReport]:
        """Train up to ``epochs`` (default: the config's) epochs, validating and checkpointing each.

        ``on_epoch(history)`` is called after each epoch's checkpoint (e.g. to draw the curve).
        """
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
            if self.tcfg.bn_recalibrate:
                self.recalibrate_bn()
            counts, per_block = evaluate_blocks(
                self.net, self.frames, self.split, self.tcfg.threshold, min_region_px=self.tcfg.min_region_px
            )
            score = selection_score(per_block, self.tcfg.rust_free_penalty)
            rep = EpochReport(
                epoch=self.epoch,
                loss=loss,
                val_iou=counts.iou,
                val_f1=counts.f1,
                score=score,
                blocks=per_block,
                seconds=time.perf_counter() - t0,
            )
            self.history.append(rep)
            # rust blocks show their IoU, rust-free blocks the fraction of pixels called rust
            blocks_txt = " ".join(
                f"{b['kind'][:5]}:{_fmt(b['iou'] if b['kind'] != KIND_RUST_FREE else b['predicted_fraction'])}"
                for b in per_block
            )
            best = score > self.best_score
            self.log(
                f"epoch {self.epoch}/{epochs} loss {loss:.4f} val IoU {_fmt(counts.iou)} F1 {_fmt(counts.f1)} "
                f"score {score:.3f} [{blocks_txt}] {rep.seconds:.1f}s{' *best' if best else ''}"
            )
            if best:
                self.best_score = score
                self.save_best(rep)
            self._save_ckpt()
            if on_epoch is not None:
                on_epoch(self.history)
        return self.history

    def save_best(self, rep: EpochReport) -> None:
        meta = {
            "epoch": rep.epoch,
            "train_config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self.tcfg).items()},
            "split": self.split.describe(),
            "train_frames": len(self.split.train),
            "val_blocks": rep.blocks,
            "val_iou": rep.val_iou,
            "val_f1": rep.val_f1,
            "parameters": self.net.num_parameters(),
        }
        tmp = Path(str(self.out) + ".tmp")
        save_model(tmp, self.net, threshold=self.tcfg.threshold, min_region_px=self.tcfg.min_region_px, meta=meta)
        tmp.replace(self.out)


def _fmt(v) -> str:
    return "null" if v is None else f"{v:.3f}"
