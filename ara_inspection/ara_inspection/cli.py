"""Command lines: ``ara-train-inspection`` (train a model) and ``ara-inspect`` (run one on images).

Exit status: 0 ok; 1 some images could not be inspected (listed under ``"errors"``, the others
are still scored); 2 bad arguments, an unusable data folder or model.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import cv2
import numpy as np

from .corrosion_data import (
    InspectionDataError,
    check_image,
    list_images,
    load_dataset,
    read_image,
    read_mask,
    split_by_blocks,
)
from .inspector import CorrosionInspector, InspectorConfigError, make_overlay
from .metrics import PixelCounts
from .segmentation_net import ModelLoadError, NetConfig, NetConfigError


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected WxH (e.g. 320x256), got {text!r}") from exc
    if w % 32 or h % 32 or w < 32 or h < 32:
        raise argparse.ArgumentTypeError(f"width and height must be multiples of 32 (five 2x poolings), got {text}")
    return w, h


def _widths(text: str) -> tuple[int, ...]:
    try:
        ws = tuple(int(v) for v in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected five comma-separated widths, got {text!r}") from exc
    if len(ws) != 5 or min(ws) < 1:
        raise argparse.ArgumentTypeError(f"expected five positive widths, got {text!r}")
    return ws


def _pair(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected LO,HI (e.g. 0.8,1.0), got {text!r}") from exc
    if not 0.0 <= lo <= hi:
        raise argparse.ArgumentTypeError(f"expected 0 <= LO <= HI, got {text!r}")
    return lo, hi


def train_main(argv=None) -> int:
    """``ara-train-inspection --data DIR --out MODEL.pt [--epochs E] [--size WxH] [--seed S] ...``."""
    from .training import Trainer, TrainConfig, TrainingError

    ap = argparse.ArgumentParser(
        prog="ara-train-inspection",
        description=(
            "Train the corrosion segmentation net on DIR/images + DIR/masks (contiguous-block validation split). "
            "Saves the best epoch to --out and the last epoch's state to OUT.ckpt (--resume continues from it)."
        ),
    )
    ap.add_argument("--data", required=True, help="folder with images/ and masks/ (same file names)")
    ap.add_argument("--out", required=True, help="model file to write (.pt)")
    ap.add_argument("--epochs", type=int, default=40)
    ap.add_argument("--size", type=_size, default=(320, 256), help="net input WxH, multiples of 32 [px]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--variant",
        choices=("skip", "paper"),
        default="skip",
        help="skip: with encoder-decoder skip connections; paper: the paper's plain encoder-decoder",
    )
    ap.add_argument(
        "--widths", type=_widths, default=(8, 16, 24, 32, 48), help="five encoder widths, e.g. 8,16,24,32,48"
    )
    ap.add_argument("--decoder-kernel", type=int, default=3)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--batch-size", type=int, default=8)
    ap.add_argument("--crop", type=_size, default=None, help="training crop WxH (default: 256x192 or the input size)")
    ap.add_argument("--synthetic", type=int, default=32, help="synthetic samples mixed into every epoch (0 = none)")
    ap.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    ap.add_argument("--blocks", type=int, default=16, help="contiguous blocks the sorted frames are cut into")
    ap.add_argument("--val-blocks", type=str, default=None, help="validation block indices, e.g. 4,8,12,13")
    ap.add_argument("--loss", choices=("bce_dice", "bce_lovasz", "focal_dice"), default="bce_dice")
    ap.add_argument(
        "--augment",
        choices=("base", "strong"),
        default="base",
        help="strong: + specular highlights, washed-out defocused frames, wider blur",
    )
    ap.add_argument("--init", default="", help="start from this model's weights (fine-tuning; same architecture)")
    ap.add_argument(
        "--bn-recalibrate",
        action="store_true",
        help="recompute batch-norm statistics on the real training frames after every epoch",
    )
    ap.add_argument(
        "--washout-saturation",
        type=_pair,
        default=(0.4, 0.8),
        help="LO,HI colour saturation kept in washed-out frames (--augment strong)",
    )
    ap.add_argument(
        "--rust-free-penalty",
        type=float,
        default=10.0,
        help="checkpoint selection: IoU lost per unit of rust-free pixels called rust above 0.1 %%",
    )
    ap.add_argument("--curve", default=None, help="training curve PNG, redrawn after every epoch")
    ap.add_argument("--resume", action="store_true", help="continue from OUT.ckpt")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar (per-epoch lines only)")
    args = ap.parse_args(argv)

    crop = args.crop or (min(256, args.size[0]), min(192, args.size[1]))
    try:
        ncfg = NetConfig(
            widths=args.widths, skip=args.variant == "skip", input_size=args.size, decoder_kernel=args.decoder_kernel
        )
        ncfg.validate()
        tcfg = TrainConfig(
            epochs=args.epochs,
            batch_size=args.batch_size,
            lr=args.lr,
            seed=args.seed,
            crop=crop,
            synthetic_per_epoch=args.synthetic,
            threads=args.threads,
            loss=args.loss,
            augment=args.augment,
            init_model=args.init,
            bn_recalibrate=args.bn_recalibrate,
            washout_saturation=args.washout_saturation,
            rust_free_penalty=args.rust_free_penalty,
        )
        frames = load_dataset(args.data, size=args.size)
        val = [int(v) for v in args.val_blocks.split(",")] if args.val_blocks else None
        split = split_by_blocks(frames, n_blocks=args.blocks, val_blocks=val)
        print(f"data: {len(frames)} frames; split: {split.describe()}", file=sys.stderr)
        trainer = Trainer(frames, ncfg, tcfg, args.out, split=split)
        print(
            f"net: {args.variant}, widths {ncfg.widths}, {trainer.net.num_parameters()} parameters, "
            f"input {args.size[0]}x{args.size[1]}",
            file=sys.stderr,
        )
        if args.resume:
            trainer.resume()
        on_epoch = None
        if args.curve:
            from .training_curve import plot_history

            title = f"{Path(args.out).name}: {args.variant}, loss {args.loss}, augment {args.augment}" + (
                f", from {Path(args.init).name}" if args.init else ""
            )
            on_epoch = lambda hist: plot_history(hist, args.curve, title)  # noqa: E731
        trainer.fit(progress_stream=None if args.no_progress else sys.stderr, on_epoch=on_epoch)
    except (InspectionDataError, NetConfigError, TrainingError, ValueError) as exc:
        print(f"ara-train-inspection: error: {exc}", file=sys.stderr)
        return 2
    if trainer.history:
        best = max(trainer.history, key=lambda r: r.score)
        print(
            json.dumps(
                {
                    "out": str(args.out),
                    "best_epoch": best.epoch,
                    "val_iou": best.val_iou,
                    "val_f1": best.val_f1,
                    "val_blocks": best.blocks,
                },
                indent=1,
            )
        )
    return 0


def inspect_main(argv=None) -> int:
    """``ara-inspect IMAGE_OR_DIR [--model M] [--masks DIR] [--overlay OUTDIR] --json``."""
    ap = argparse.ArgumentParser(
        prog="ara-inspect",
        description=(
            "Segment corrosion in an image or a folder of images. With --masks (binary PNGs of the same names, "
            "1 or 255 = rust) also scores IoU/F1/precision/recall pooled over all pixels."
        ),
    )
    ap.add_argument("path", help="an image file or a folder of images")
    ap.add_argument("--model", default=None, help="model file (default: the model shipped in the package)")
    ap.add_argument("--masks", default=None, help="folder of ground-truth masks (same file names)")
    ap.add_argument("--overlay", default=None, help="folder to write <name>_overlay.png into")
    ap.add_argument("--threshold", type=float, default=None, help="rust probability threshold (default: the model's)")
    ap.add_argument("--json", action="store_true", help="print one JSON object (else a readable table)")
    args = ap.parse_args(argv)

    try:
        inspector = CorrosionInspector(args.model, threshold=args.threshold)
        files = list_images(args.path)
    except (ModelLoadError, InspectorConfigError, InspectionDataError) as exc:
        print(f"ara-inspect: error: {exc}", file=sys.stderr)
        return 2
    mask_dir = Path(args.masks) if args.masks else None
    if mask_dir is not None and not mask_dir.is_dir():
        print(f"ara-inspect: error: --masks {mask_dir}: no such folder", file=sys.stderr)
        return 2
    overlay_dir = Path(args.overlay) if args.overlay else None
    if overlay_dir is not None:
        overlay_dir.mkdir(parents=True, exist_ok=True)

    images, errors, times = [], [], []
    counts = PixelCounts()
    rust_px = all_px = 0
    for f in files:
        try:
            img = read_image(f)
            truth = read_mask(mask_dir / f.name, shape=img.shape[:2]) if mask_dir is not None else None
            if truth is not None:
                raw = cv2.imread(str(mask_dir / f.name), cv2.IMREAD_UNCHANGED)
                check_image(img, name=str(f), mask=raw)
            res = inspector.inspect(img, name=str(f))
        except InspectionDataError as exc:
            errors.append({"file": f.name, "error": str(exc)})
            continue
        times.append(res.inference_ms)
        rust_px += int(np.count_nonzero(res.mask))
        all_px += res.mask.size
        entry = {"file": f.name, "defect_fraction": res.defect_fraction, "regions": len(res.regions)}
        if truth is not None:
            counts.add(res.mask, truth)
        images.append(entry)
        if overlay_dir is not None:
            ov = make_overlay(img, res.mask, res.regions)
            cv2.imwrite(str(overlay_dir / f"{f.stem}_overlay.png"), ov[..., ::-1])

    out = {
        "images": images,
        "defect_fraction": (rust_px / all_px) if all_px else None,
        "mean_inference_ms": float(np.mean(times)) if times else None,
        "model": inspector.info.get("path"),
        "threshold": inspector.threshold,
        "errors": errors,
    }
    if mask_dir is not None:
        out.update(counts.as_dict())
    if args.json:
        print(json.dumps(out, indent=1))
    else:
        for e in images:
            print(f"{e['file']}: {100 * e['defect_fraction']:.2f} % rust, {e['regions']} regions")
        for e in errors:
            print(f"{e['file']}: ERROR {e['error']}")
        df = out["defect_fraction"]
        df_txt = "n/a" if df is None else f"{100 * df:.2f} %"
        print(f"set: {df_txt} rust, mean {out['mean_inference_ms'] or 0:.1f} ms/image")
        if mask_dir is not None:
            print(
                "pooled: "
                + ", ".join(
                    f"{k} {'null' if out[k] is None else f'{out[k]:.3f}'}" for k in ("iou", "f1", "precision", "recall")
                )
            )
    return 1 if errors else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(inspect_main())
