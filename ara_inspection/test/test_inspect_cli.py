import json
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from ara_inspection_testutil import ASBIR, needs_data

from ara_inspection.cli import inspect_main
from ara_inspection.corrosion_data import ImageFormatError, MaskCopyError, list_images
from ara_inspection.inspector import CorrosionInspector

KEYS = {"images", "defect_fraction", "mean_inference_ms"}


def _link_subset(tmp_path: Path, indices) -> tuple[Path, Path]:
    img_dir, mask_dir = tmp_path / "img", tmp_path / "msk"
    img_dir.mkdir()
    mask_dir.mkdir()
    files = list_images(ASBIR / "images")
    for i in indices:
        os.symlink(files[i], img_dir / files[i].name)
        os.symlink(ASBIR / "masks" / files[i].name, mask_dir / files[i].name)
    return img_dir, mask_dir


def _run(capsys, argv):
    rc = inspect_main(argv)
    out = capsys.readouterr()
    return rc, json.loads(out.out) if "--json" in argv else out.out


@needs_data
def test_inspect_cli_scores_heavy_rust_frames(tmp_path, capsys):
    # frames 111-116: heavy-rust close-ups from the validation block the shipped model never saw
    img_dir, mask_dir = _link_subset(tmp_path, range(111, 117))
    rc, res = _run(capsys, [str(img_dir), "--masks", str(mask_dir), "--overlay", str(tmp_path / "ov"), "--json"])
    assert rc == 0 and res["errors"] == []
    assert KEYS | {"iou", "f1", "precision", "recall"} <= set(res)
    assert [set(e) >= {"file", "defect_fraction"} for e in res["images"]] == [True] * 6
    # the set's fraction is predicted rust pixels / all pixels (all frames are 640x480)
    assert res["defect_fraction"] == pytest.approx(np.mean([e["defect_fraction"] for e in res["images"]]))
    assert res["iou"] > 0.7 and res["f1"] > 0.8
    assert 0 < res["mean_inference_ms"] < 2000
    assert len(list((tmp_path / "ov").glob("*_overlay.png"))) == 6


@needs_data
def test_inspect_cli_rust_free_frames_call_almost_nothing_rust(tmp_path, capsys):
    img_dir, mask_dir = _link_subset(tmp_path, range(74, 83))  # the rust-free validation block
    rc, res = _run(capsys, [str(img_dir), "--masks", str(mask_dir), "--json"])
    assert rc == 0
    assert res["defect_fraction"] < 0.001  # the must: <= 0.1 % of a rust-free surface called rust
    assert res["recall"] is None  # no rust in the set: recall is undefined, not 0 or 1


def test_undefined_scores_are_null(tmp_path, capsys):
    (tmp_path / "img").mkdir()
    (tmp_path / "msk").mkdir()
    flat = np.full((480, 640, 3), (150, 150, 150), np.uint8)  # flat grey steel, no rust
    cv2.imwrite(str(tmp_path / "img" / "a.png"), flat)
    cv2.imwrite(str(tmp_path / "msk" / "a.png"), np.zeros((480, 640), np.uint8))
    rc, res = _run(capsys, [str(tmp_path / "img"), "--masks", str(tmp_path / "msk"), "--json"])
    assert rc == 0 and res["defect_fraction"] == 0.0
    assert res["iou"] is None and res["f1"] is None and res["precision"] is None and res["recall"] is None


def test_bad_images_are_listed_and_the_good_ones_still_scored(tmp_path, capsys):
    d = tmp_path / "img"
    m = tmp_path / "msk"
    d.mkdir()
    m.mkdir()
    good = np.random.default_rng(0).integers(0, 256, (96, 128, 3), dtype=np.uint8)
    cv2.imwrite(str(d / "good.png"), good)
    cv2.imwrite(str(m / "good.png"), np.zeros((96, 128), np.uint8))
    cv2.imwrite(str(d / "grey.png"), np.full((96, 128), 90, np.uint8))
    (d / "zero.png").write_bytes(b"")
    mask = np.zeros((96, 128), np.uint8)
    mask[10:30, 10:40] = 255
    cv2.imwrite(str(d / "copy.png"), np.stack([mask] * 3, axis=2))  # the image is its own mask
    cv2.imwrite(str(m / "copy.png"), mask)
    cv2.imwrite(str(d / "ones.png"), np.stack([(mask > 0).astype(np.uint8)] * 3, axis=2))
    cv2.imwrite(str(m / "ones.png"), mask)
    rc, res = _run(capsys, [str(d), "--masks", str(m), "--json"])
    assert rc == 1
    errs = {e["file"]: e["error"] for e in res["errors"]}
    assert "grayscale" in errs["grey.png"] and "zero-size" in errs["zero.png"]
    assert "identical to its mask" in errs["copy.png"] and "0/1" in errs["ones.png"]
    assert [e["file"] for e in res["images"]] == ["good.png"]


def test_inspector_core_refuses_bad_arrays():
    ins = CorrosionInspector()
    with pytest.raises(ImageFormatError, match="grayscale"):
        ins.inspect(np.zeros((48, 64), np.uint8))
    with pytest.raises(ImageFormatError, match="zero-size"):
        ins.inspect(np.zeros((0, 64, 3), np.uint8))
    with pytest.raises(MaskCopyError):
        ins.inspect(np.ones((48, 64, 3), np.uint8))


def test_inspect_cli_usage_errors(tmp_path, capsys):
    assert inspect_main([str(tmp_path / "nothing")]) == 2
    assert "no such file or folder" in capsys.readouterr().err
    assert inspect_main([str(tmp_path), "--model", str(tmp_path / "missing.pt")]) == 2
    assert "no such model file" in capsys.readouterr().err


def test_console_script_runs(tmp_path):
    img = np.random.default_rng(1).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    cv2.imwrite(str(tmp_path / "x.png"), img)
    exe = Path(sys.executable).parent / "ara-inspect"
    out = subprocess.run([str(exe), str(tmp_path / "x.png"), "--json"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    assert KEYS <= set(res) and res["images"][0]["file"] == "x.png" and "iou" not in res


def test_flip_tta_averages_the_image_and_its_mirror():
    rng = np.random.default_rng(5)
    img = rng.integers(0, 256, (96, 128, 3), dtype=np.uint8)
    plain, tta = CorrosionInspector(), CorrosionInspector(flip_tta=True)
    mirrored = np.ascontiguousarray(img[:, ::-1])
    expect = 0.5 * (plain.logits(img) + plain.logits(mirrored)[:, ::-1])
    assert np.allclose(tta.logits(img), expect, atol=1e-4)
    # the averaged answer is mirror-symmetric; the plain net's is not
    assert np.allclose(tta.logits(mirrored)[:, ::-1], tta.logits(img), atol=1e-4)
    assert not np.allclose(plain.logits(mirrored)[:, ::-1], plain.logits(img), atol=1e-4)
    res = tta.inspect(img)
    assert res.mask.shape == img.shape[:2]
