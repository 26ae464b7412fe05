"""Benchmark: inference time per 640x480 frame on one core, and validation IoU/F1 side by side.

    .venv/bin/python ara_inspection/bench/bench_inspection.py [--frames N] [--candidate MODEL.pt ...]

1. Time per 640x480 frame (pre-processing + net + post-processing, one torch thread) of the
   shipped skip model, the paper net, and the HSV baseline; the baseline of the ratios is the same
   skip net run the plain way (eval mode, batch norm unfolded, NCHW), measured in this run.
2. On the validation blocks of the shipped model's split (frames it never saw), IoU / F1 per block
   and per kind for the paper net, the skip variant and the HSV baseline (thresholds searched on
   the same split's training frames), at full 640x480 resolution through the deployed pipeline.
   The spread over the blocks of a kind is printed with it.
3. ``--candidate``: other models of the same split (e.g. a new training run) beside the shipped
   one, with and without test-time flips (``--tta``), timed and scored the same way: a new model
   is shipped only if it beats the shipped one on these blocks without more false rust or time.

Times: the median wall time per frame and the median CPU time of this process per frame (the
CPU time is what the frame costs on a shared machine; the wall time includes waiting for a core).
"""

from __future__ import annotations

import argparse
import re
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch

from ara_inspection import hsv_baseline
from ara_inspection.corrosion_data import (
    KIND_HEAVY,
    KIND_RUST_FREE,
    KIND_SMALL,
    list_images,
    read_image,
    read_mask,
    split_by_blocks,
)
from ara_inspection.inspector import CorrosionInspector, find_regions, preprocess
from ara_inspection.metrics import PixelCounts
from ara_inspection.segmentation_net import load_model, shipped_model_path
from ara_inspection.synthetic_corrosion import SyntheticConfig, generate_sample

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT.parent / "shared" / "data" / "asbir_rust"
PAPER_MODEL = shipped_model_path("corrosion_paper.pt")


def _time(fn, frames, repeat: int) -> tuple[list[float], list[float]]:
    fn(frames[0])  # warm-up (allocations, oneDNN kernel selection)
    wall, cpu = [], []
    for _ in range(repeat):
        for f in frames:
            t0, c0 = time.perf_counter(), time.process_time()
            fn(f)
            wall.append((time.perf_counter() - t0) * 1000.0)
            cpu.append((time.process_time() - c0) * 1000.0)
    return wall, cpu


def _fmt(v, pct=False) -> str:
    if v is None:
        return "  null"
    return f"{100 * v:6.3f}%" if pct else f"{v:6.3f}"


def _models(candidates: list[str], tta: bool) -> dict[str, CorrosionInspector]:
    """The inspectors compared: shipped, candidates, each also with flips when ``tta``."""
    out = {"skip (shipped)": CorrosionInspector()}
    if tta:
        out["shipped + flips"] = CorrosionInspector(flip_tta=True)
    for c in candidates:
        name = Path(c).stem
        out[name] = CorrosionInspector(c)
        if tta:
            out[f"{name} + flips"] = CorrosionInspector(c, flip_tta=True)
    return out


def timing(frames: list[np.ndarray], repeat: int, candidates: list[str], tta: bool) -> None:
    skip = CorrosionInspector()
    rows = []
    net, _ = load_model()
    net.eval()

    @torch.inference_mode()
    def plain(img):  # the same net, no batch-norm folding, NCHW: the baseline
        x = preprocess(img, net.config.input_size)
        lg = net(x)[0, 0].numpy()
        import cv2

        lg = cv2.resize(lg, (img.shape[1], img.shape[0]))
        find_regions(lg > 0.0, 20)

    rows.append(("skip net, plain eval (baseline)", _time(plain, frames, repeat)))
    rows.append(("skip net, shipped pipeline", _time(skip.inspect, frames, repeat)))
    for name, insp in list(_models(candidates, tta).items())[1:]:
        rows.append((name, _time(insp.inspect, frames, repeat)))
    if PAPER_MODEL.is_file():
        paper = CorrosionInspector(PAPER_MODEL)
        rows.append(("paper net, shipped pipeline", _time(paper.inspect, frames, repeat)))
    th = hsv_baseline.HsvThresholds(40, 60, 128, 257, 0, 64)
    rows.append(("HSV baseline", _time(lambda f: hsv_baseline.predict(f, th), frames, repeat)))
    base = statistics.median(rows[0][1][1])
    print(f"\n## Inference per 640x480 frame, 1 torch thread ({len(frames)} frames x {repeat})")
    print(f"{'pipeline':34s} {'wall ms':>8s} {'p90 ms':>8s} {'cpu ms':>8s} {'cpu p90':>8s} {'vs baseline (cpu)':>18s}")
    for name, (ts, cs) in rows:
        med, cmed = statistics.median(ts), statistics.median(cs)
        p90 = sorted(ts)[int(0.9 * (len(ts) - 1))]
        c90 = sorted(cs)[int(0.9 * (len(cs) - 1))]
        print(f"{name:34s} {med:8.1f} {p90:8.1f} {cmed:8.1f} {c90:8.1f} {base / cmed:17.2f}x")
    print(
        f"params: skip {net.num_parameters()}, input {net.config.input_size[0]}x{net.config.input_size[1]}; "
        f"must <= 80 ms, goal <= 40 ms"
    )


def accuracy(candidates: list[str], tta: bool) -> None:
    files = list_images(DATA / "images")
    imgs = [read_image(f) for f in files]
    masks = [read_mask(DATA / "masks" / f.name, shape=im.shape[:2]) for f, im in zip(files, imgs)]

    class _F:  # the split only needs the masks
        def __init__(self, m):
            self.mask = m

        @property
        def rust_fraction(self):
            return float(np.count_nonzero(self.mask)) / self.mask.size

    _, info = load_model()
    # the validation blocks the shipped model was selected on (stored in its meta data)
    val = [int(re.match(r"block(\d+)\[", b["block"]).group(1)) for b in info["meta"]["val_blocks"]]
    split = split_by_blocks([_F(m) for m in masks], val_blocks=val)
    print(f"\n## Validation (frames never trained on): {split.describe()}")
    print(f"shipped model: epoch {info['meta'].get('epoch')}, trained on {info['meta'].get('split')}")
    t0 = time.perf_counter()
    th = hsv_baseline.fit([imgs[i] for i in split.train], [masks[i] for i in split.train])
    print(
        f"HSV thresholds searched on the training frames in {time.perf_counter() - t0:.1f} s: "
        f"rotated hue [{th.h_lo},{th.h_hi}) S [{th.s_lo},{th.s_hi}) V [{th.v_lo},{th.v_hi}), "
        f"train IoU {th.train_iou:.3f}"
    )
    methods = {name: insp.inspect for name, insp in _models(candidates, tta).items()}
    if PAPER_MODEL.is_file() and not candidates:
        methods["paper net"] = CorrosionInspector(PAPER_MODEL).inspect
    methods["HSV baseline"] = None

    results: dict[str, list[tuple[str, str, PixelCounts]]] = {}
    for name, fn in methods.items():
        per = []
        for blk in split.val_blocks:
            c = PixelCounts()
            for i in range(blk.start, blk.stop):
                pred = hsv_baseline.predict(imgs[i], th) if fn is None else fn(imgs[i]).mask
                c.add(pred, masks[i])
            per.append((blk.label, blk.kind, c))
        results[name] = per

    print(f"\n{'block':40s} " + " ".join(f"{n:>22s}" for n in methods))
    print(f"{'':40s} " + " ".join(f"{'IoU    F1   called':>22s}" for _ in methods))
    for k, blk in enumerate(split.val_blocks):
        cells = []
        for name in methods:
            c = results[name][k][2]
            cells.append(f"{_fmt(c.iou)} {_fmt(c.f1)} {_fmt(c.predicted_fraction, True)}")
        print(f"{blk.label:40s} " + " ".join(f"{c:>22s}" for c in cells))
    print("\nper kind (pooled over the kind's validation blocks; spread = min..max over its blocks):")
    for kind in (KIND_SMALL, KIND_HEAVY, KIND_RUST_FREE):
        line = f"  {kind:14s}"
        for name in methods:
            blocks = [c for _, kd, c in results[name] if kd == kind]
            if not blocks:
                continue
            tot = PixelCounts()
            for c in blocks:
                tot += c
            if kind == KIND_RUST_FREE:
                line += f" | {name}: {100 * tot.predicted_fraction:.3f} % of pixels called rust"
            else:
                ious = [c.iou or 0.0 for c in blocks]
                line += f" | {name}: IoU {tot.iou:.3f} (blocks {min(ious):.3f}..{max(ious):.3f}) F1 {tot.f1:.3f}"
        print(line)
    print("targets: small patches IoU >= 0.40 (goal 0.60), heavy rust >= 0.85 (goal 0.95), rust-free <= 0.1 %")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=10, help="distinct frames timed")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--part", choices=("all", "timing", "accuracy"), default="all")
    ap.add_argument("--candidate", action="append", default=[], help="another model file to compare (repeatable)")
    ap.add_argument("--tta", action="store_true", help="also each model with test-time flips")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    if DATA.is_dir():
        files = list_images(DATA / "images")
        step = max(1, len(files) // args.frames)
        frames = [read_image(f) for f in files[::step][: args.frames]]
    else:
        rng = np.random.default_rng(0)
        frames = [generate_sample(rng, SyntheticConfig(size=(640, 480)))[0] for _ in range(args.frames)]
    print(
        f"torch {torch.__version__}, {torch.get_num_threads()} thread(s); "
        f"frames: {'real (asbir_rust)' if DATA.is_dir() else 'synthetic (no shared data)'}"
    )
    if args.part in ("all", "timing"):
        timing(frames, args.repeat, args.candidate, args.tta)
    if args.part == "timing":
        return 0
    if DATA.is_dir():
        accuracy(args.candidate, args.tta)
    else:
        print(f"\n(no {DATA}: accuracy part skipped)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
