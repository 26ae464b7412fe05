"""Corrosion data: validated image/mask loading and contiguous-block train/validation splits.

The real data (``../shared/data/asbir_rust``) are video frames: neighbouring frames are
near-duplicates, so a random split would put copies of the validation frames into training and
report an IoU no unseen stretch would ever give. Splits here are by contiguous blocks of the
time-sorted file names, with a guard gap of frames dropped on each side of a validation block.

Upstream mixed copies of masks into its images; :func:`check_image` refuses an image identical
to its mask, or one whose values are all 0/1 (a mask saved as an image), with a typed error.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")

#: Kinds of frames, scored separately (the issue's judging: each kind on its own).
KIND_RUST_FREE = "rust_free"
KIND_SMALL = "small_patches"
KIND_HEAVY = "heavy_rust"
KINDS = (KIND_SMALL, KIND_HEAVY, KIND_RUST_FREE)


class InspectionDataError(ValueError):
    """Base class of the data errors: the message names the file and what is wrong with it."""


class ImageFormatError(InspectionDataError):
    """An image that is not a usable colour photograph (unreadable, empty, grayscale, wrong dtype)."""


class MaskCopyError(InspectionDataError):
    """An 'image' that is really a mask: identical to its mask, or with only the values 0 and 1."""


class MaskFormatError(InspectionDataError):
    """A mask that is not binary (0 = healthy; 1 or 255 = rust) or does not match its image."""


class DatasetError(InspectionDataError):
    """A data folder that cannot be used (missing folders, no pairs, too few frames to split)."""


def check_image(image: np.ndarray, *, name: str = "image", mask: np.ndarray | None = None) -> np.ndarray:
    """Validate a colour image (H, W, 3) uint8 and return it.

    Raises:
        ImageFormatError: not an array, zero size, not 3 channels (grayscale is refused: the net
            and the HSV baseline need colour), or not uint8.
        MaskCopyError: every value is 0 or 1, or the image equals ``mask`` (a mask copy).
    """
    if not isinstance(image, np.ndarray):
        raise ImageFormatError(f"{name}: expected a numpy array, got {type(image).__name__}")
    if image.size == 0 or image.ndim < 2 or min(image.shape[:2]) == 0:
        raise ImageFormatError(f"{name}: zero-size image (shape {image.shape})")
    if image.ndim == 2 or (image.ndim == 3 and image.shape[2] == 1):
        raise ImageFormatError(f"{name}: grayscale image (shape {image.shape}); corrosion segmentation needs RGB")
    if image.ndim != 3 or image.shape[2] != 3:
        raise ImageFormatError(f"{name}: expected 3 colour channels, got shape {image.shape}")
    if image.dtype != np.uint8:
        raise ImageFormatError(f"{name}: expected 8-bit channels (uint8), got {image.dtype}")
    if int(image.max()) <= 1:
        raise MaskCopyError(f"{name}: only the values 0/1: this is a mask saved as an image, not a photograph")
    if mask is not None:
        m = mask if mask.ndim == 2 else mask[..., 0]
        if m.shape == image.shape[:2]:
            same = all(np.array_equal(image[..., c], m) for c in range(3))
            scaled = all(np.array_equal(image[..., c], (m > 0).astype(np.uint8) * 255) for c in range(3))
            if same or scaled:
                raise MaskCopyError(f"{name}: the image is identical to its mask (an upstream mask copy)")
    return image


def check_mask(mask: np.ndarray, *, name: str = "mask", shape: tuple[int, int] | None = None) -> np.ndarray:
    """Validate a binary mask (0 = healthy, 1 or 255 = rust) and return it as bool (H, W).

    A 3-channel mask is accepted when its channels are equal (PNG masks are often saved as RGB).

    Raises:
        MaskFormatError: other values, unequal channels, zero size or a shape unlike ``shape``.
    """
    if not isinstance(mask, np.ndarray) or mask.size == 0:
        raise MaskFormatError(f"{name}: empty or unreadable mask")
    if mask.ndim == 3:
        if not all(np.array_equal(mask[..., 0], mask[..., c]) for c in range(1, mask.shape[2])):
            raise MaskFormatError(f"{name}: a colour mask whose channels differ; expected a binary mask")
        mask = mask[..., 0]
    if mask.ndim != 2:
        raise MaskFormatError(f"{name}: expected a 2-D mask, got shape {mask.shape}")
    if mask.dtype == np.uint8:  # a histogram is ~20x faster than np.unique on a 640x480 mask
        values = np.flatnonzero(np.bincount(mask.ravel(), minlength=256))
    else:
        values = np.unique(mask)
    if not set(values.tolist()) <= {0, 1, 255}:
        bad = [v for v in values.tolist() if v not in (0, 1, 255)][:5]
        raise MaskFormatError(f"{name}: not binary: values {bad} (expected 0 = healthy, 1 or 255 = rust)")
    if shape is not None and mask.shape != tuple(shape):
        raise MaskFormatError(f"{name}: mask shape {mask.shape} differs from the image's {tuple(shape)}")
    return mask > 0


def read_image(path: str | Path) -> np.ndarray:
    """Read a colour image file as RGB uint8 (H, W, 3); refuses grayscale/16-bit files.

    Raises:
        ImageFormatError: missing, unreadable, grayscale, 16-bit or zero-size file.
        MaskCopyError: a file with only the values 0/1.
    """
    path = Path(path)
    if not path.is_file():
        raise ImageFormatError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise ImageFormatError(f"{path}: zero-size file")
    raw = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if raw is None:
        raise ImageFormatError(f"{path}: not a readable image file")
    if raw.ndim == 3 and raw.shape[2] == 4:
        raw = raw[..., :3]
    if raw.ndim == 3 and raw.shape[2] == 3:
        raw = cv2.cvtColor(raw, cv2.COLOR_BGR2RGB) if raw.dtype == np.uint8 else np.ascontiguousarray(raw[..., ::-1])
    return check_image(raw, name=str(path))


def read_mask(path: str | Path, shape: tuple[int, int] | None = None) -> np.ndarray:
    """Read a binary mask file as bool (H, W); see :func:`check_mask`."""
    path = Path(path)
    raw = cv2.imread(str(path), cv2.IMREAD_UNCHANGED) if path.is_file() else None
    if raw is None:
        raise MaskFormatError(f"{path}: missing or unreadable mask")
    return check_mask(raw, name=str(path), shape=shape)


def list_images(path: str | Path) -> list[Path]:
    """An image file, or the image files of a folder sorted by name (= by time for video frames)."""
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise DatasetError(f"{path}: no such file or folder")
    files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file())
    if not files:
        raise DatasetError(f"{path}: no image files ({', '.join(IMAGE_SUFFIXES)})")
    return files


def frame_kind(mask: np.ndarray, heavy_fraction: float = 0.10) -> str:
    """The kind of one frame from its mask: rust-free, small patches, or heavy rust (> 10 %)."""
    frac = float(np.count_nonzero(mask)) / mask.size
    if frac == 0.0:
        return KIND_RUST_FREE
    return KIND_HEAVY if frac > heavy_fraction else KIND_SMALL


@dataclass
class Frame:
    """One labelled frame: RGB uint8 image, bool mask, its file name and index in the sorted set."""

    name: str
    index: int
    image: np.ndarray
    mask: np.ndarray

    @property
    def rust_fraction(self) -> float:
        return float(np.count_nonzero(self.mask)) / self.mask.size


@dataclass
class Block:
    """A contiguous run of frames ``[start, stop)`` and the kind that dominates it."""

    index: int
    start: int
    stop: int
    kind: str
    rust_fraction: float

    @property
    def label(self) -> str:
        return f"block{self.index:02d}[{self.start}:{self.stop}] {self.kind}"


@dataclass
class Split:
    """Train and validation frame indices, the blocks they came from and the guard frames dropped."""

    train: list[int]
    val: list[int]
    blocks: list[Block]
    val_blocks: list[Block]
    dropped: list[int] = field(default_factory=list)

    def describe(self) -> str:
        v = ", ".join(b.label for b in self.val_blocks)
        return (
            f"{len(self.train)} train / {len(self.val)} validation frames "
            f"({len(self.dropped)} guard frames dropped); validation: {v}"
        )


def load_dataset(root: str | Path, *, size: tuple[int, int] | None = None) -> list[Frame]:
    """Load ``root/images`` and ``root/masks`` (same file names) into validated frames.

    Args:
        root: folder with ``images/`` and ``masks/``.
        size: optional (W, H) to resize to on load (INTER_AREA for images, nearest for masks),
            which keeps training memory small.

    Raises:
        DatasetError: missing folders, an image without a mask, or no frames.
        ImageFormatError, MaskCopyError, MaskFormatError: a bad file (named in the message).
    """
    root = Path(root)
    img_dir, mask_dir = root / "images", root / "masks"
    if not img_dir.is_dir() or not mask_dir.is_dir():
        raise DatasetError(f"{root}: expected the folders images/ and masks/ (same file names)")
    frames: list[Frame] = []
    for i, p in enumerate(list_images(img_dir)):
        mp = mask_dir / p.name
        if not mp.is_file():
            raise DatasetError(f"{p}: no mask {mp}")
        raw_mask = cv2.imread(str(mp), cv2.IMREAD_UNCHANGED)
        image = read_image(p)
        mask = check_mask(raw_mask, name=str(mp), shape=image.shape[:2])
        check_image(image, name=str(p), mask=raw_mask)
        if size is not None:
            image = cv2.resize(image, tuple(size), interpolation=cv2.INTER_AREA)
            mask = cv2.resize(mask.astype(np.uint8), tuple(size), interpolation=cv2.INTER_NEAREST) > 0
        frames.append(Frame(name=p.name, index=i, image=image, mask=mask))
    return frames


def make_blocks(frames: list[Frame], n_blocks: int = 16) -> list[Block]:
    """Cut the time-sorted frames into ``n_blocks`` contiguous blocks and label each by kind.

    A block's kind: rust-free if no frame has rust; heavy if its mean rust fraction > 10 %;
    small patches otherwise.
    """
    n = len(frames)
    if n < n_blocks or n_blocks < 2:
        raise DatasetError(f"{n} frames cannot be cut into {n_blocks} blocks")
    edges = np.linspace(0, n, n_blocks + 1).round().astype(int)
    blocks = []
    for b in range(n_blocks):
        s, e = int(edges[b]), int(edges[b + 1])
        fr = [frames[i].rust_fraction for i in range(s, e)]
        mean = float(np.mean(fr))
        if max(fr) == 0.0:
            kind = KIND_RUST_FREE
        elif mean > 0.10:
            kind = KIND_HEAVY
        else:
            kind = KIND_SMALL
        blocks.append(Block(index=b, start=s, stop=e, kind=kind, rust_fraction=mean))
    return blocks


def split_by_blocks(
    frames: list[Frame],
    *,
    n_blocks: int = 16,
    val_blocks: list[int] | None = None,
    per_kind: dict[str, int] | None = None,
    guard: int = 2,
) -> Split:
    """A contiguous-block train/validation split that covers every kind present.

    Args:
        n_blocks: contiguous blocks to cut the sorted frames into.
        val_blocks: explicit validation block indices; otherwise, for each kind, ``per_kind[kind]``
            blocks (default 2 small-patch, 1 heavy, 1 rust-free) spread over that kind's blocks,
            never a kind's only block (it must also be trained on).
        guard: frames dropped from training on each side of a validation block, because the
            frames at a block edge are near-duplicates of the validation frames beside them.

    Raises:
        DatasetError: bad block indices, or nothing left to train on.
    """
    blocks = make_blocks(frames, n_blocks)
    if val_blocks is None:
        per_kind = per_kind or {KIND_SMALL: 2, KIND_HEAVY: 1, KIND_RUST_FREE: 1}
        chosen: list[int] = []
        for kind in KINDS:
            of_kind = [b.index for b in blocks if b.kind == kind]
            k = min(per_kind.get(kind, 0), len(of_kind) - 1)
            if k <= 0:
                continue
            # Evenly spaced over the kind's blocks (round half up): with the lab's recording
            # this takes one stretch of small patches from each of its two stretches.
            picks = sorted(
                {
                    of_kind[min(len(of_kind) - 1, int(np.floor((j + 1) * len(of_kind) / (k + 1) + 0.5)))]
                    for j in range(k)
                }
            )
            chosen.extend(picks)
        val_blocks = sorted(set(chosen))
    bad = [b for b in val_blocks if not 0 <= b < len(blocks)]
    if bad:
        raise DatasetError(f"validation blocks {bad} out of range 0..{len(blocks) - 1}")
    val_set, drop = set(), set()
    for b in val_blocks:
        blk = blocks[b]
        val_set.update(range(blk.start, blk.stop))
        drop.update(range(max(0, blk.start - guard), blk.start))
        drop.update(range(blk.stop, min(len(frames), blk.stop + guard)))
    drop -= val_set
    train = [i for i in range(len(frames)) if i not in val_set and i not in drop]
    if not train:
        raise DatasetError("the split leaves no training frames")
    return Split(
        train=train,
        val=sorted(val_set),
        blocks=blocks,
        val_blocks=[blocks[b] for b in val_blocks],
        dropped=sorted(drop),
    )
