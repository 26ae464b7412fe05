import json

import cv2
import numpy as np
import pytest
import torch
from ara_inspection_testutil import write_dataset

from ara_inspection.cli import train_main
from ara_inspection.corrosion_data import load_dataset, split_by_blocks
from ara_inspection.inspector import batch_to_tensor
from ara_inspection.segmentation_net import NetConfig, load_model
from ara_inspection.synthetic_corrosion import SyntheticConfig, generate_batch
from ara_inspection.training import (
    LOSSES,
    Trainer,
    TrainConfig,
    TrainingError,
    _specular,
    augment,
    lovasz_hinge,
    seg_loss,
    selection_score,
)
from ara_inspection.training_curve import plot_history

NCFG = NetConfig(widths=(4, 8, 8, 8, 8), input_size=(64, 64))


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory):
    root = tmp_path_factory.mktemp("tinydata")
    imgs, masks = generate_batch(24, seed=11, config=SyntheticConfig(size=(64, 64), rust_free_prob=0.1))
    write_dataset(root, imgs, masks)
    frames = load_dataset(root)
    split = split_by_blocks(frames, n_blocks=6, val_blocks=[2, 5], guard=0)
    return root, frames, split


def _tcfg(**kw):
    base = dict(
        epochs=2,
        batch_size=4,
        crop=(64, 64),
        synthetic_per_epoch=4,
        synthetic_pool=4,
        lr=3e-3,
        scale_range=(1.0, 1.2),
        min_region_px=0,
    )
    base.update(kw)
    return TrainConfig(**base)


def _loss_on(net, frames, idx):
    net.eval()
    with torch.no_grad():
        x = batch_to_tensor(np.stack([frames[i].image for i in idx]))
        y = torch.from_numpy(np.stack([frames[i].mask for i in idx])).float().unsqueeze(1)
        return float(seg_loss(net(x), y))


def test_tiny_training_run_reduces_the_loss(tiny_data, tmp_path):
    _, frames, split = tiny_data
    tr = Trainer(frames, NCFG, _tcfg(epochs=5), tmp_path / "m.pt", split=split, log=lambda s: None)
    before = _loss_on(tr.net, frames, split.train)
    hist = tr.fit()
    after = _loss_on(tr.net, frames, split.train)
    assert len(hist) == 5
    assert after < 0.9 * before, (before, after)
    assert hist[-1].loss < hist[0].loss
    net, info = load_model(tmp_path / "m.pt")  # the best epoch was saved in the model format
    assert info["meta"]["epoch"] in range(1, 6) and info["meta"]["val_blocks"]


def test_training_is_deterministic_and_resume_continues_exactly(tiny_data, tmp_path):
    _, frames, split = tiny_data
    a = Trainer(frames, NCFG, _tcfg(), tmp_path / "a.pt", split=split, log=lambda s: None)
    a.fit()
    b = Trainer(frames, NCFG, _tcfg(), tmp_path / "b.pt", split=split, log=lambda s: None)
    b.fit()
    c = Trainer(frames, NCFG, _tcfg(), tmp_path / "c.pt", split=split, log=lambda s: None)
    c.fit(epochs=1)  # "interrupted" after one epoch
    c2 = Trainer(frames, NCFG, _tcfg(), tmp_path / "c.pt", split=split, log=lambda s: None)
    assert c2.resume() and c2.epoch == 1
    c2.fit()
    for k, v in a.net.state_dict().items():
        assert torch.equal(v, b.net.state_dict()[k]), k
        assert torch.equal(v, c2.net.state_dict()[k]), k
    assert [h.loss for h in c2.history] == [h.loss for h in a.history]


def test_resume_refuses_another_architecture(tiny_data, tmp_path):
    _, frames, split = tiny_data
    Trainer(frames, NCFG, _tcfg(epochs=1), tmp_path / "m.pt", split=split, log=lambda s: None).fit()
    other = NetConfig(widths=(4, 4, 4, 4, 4), input_size=(64, 64))
    with pytest.raises(TrainingError, match="another architecture"):
        Trainer(frames, other, _tcfg(epochs=1), tmp_path / "m.pt", split=split, log=lambda s: None).resume()


def test_bad_train_config(tiny_data, tmp_path):
    _, frames, split = tiny_data
    with pytest.raises(TrainingError, match="crop"):
        Trainer(frames, NCFG, _tcfg(crop=(96, 64)), tmp_path / "m.pt", split=split)


def test_train_cli_end_to_end(tiny_data, tmp_path, capsys):
    root, _, _ = tiny_data
    out = tmp_path / "cli.pt"
    rc = train_main(
        [
            "--data",
            str(root),
            "--out",
            str(out),
            "--epochs",
            "1",
            "--size",
            "64x64",
            "--seed",
            "1",
            "--widths",
            "4,8,8,8,8",
            "--blocks",
            "6",
            "--val-blocks",
            "2,5",
            "--synthetic",
            "4",
            "--variant",
            "paper",
        ]
    )
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "epoch 1/1" in cap.err and "val IoU" in cap.err and "[" in cap.err  # progress bar + per-epoch line
    res = json.loads(cap.out)
    assert res["best_epoch"] == 1 and "val_f1" in res
    net, _ = load_model(out)
    assert net.config.skip is False
    assert (tmp_path / "cli.pt.ckpt").is_file()
    # resume with more epochs continues from the checkpoint
    rc = train_main(
        [
            "--data",
            str(root),
            "--out",
            str(out),
            "--epochs",
            "2",
            "--size",
            "64x64",
            "--seed",
            "1",
            "--widths",
            "4,8,8,8,8",
            "--blocks",
            "6",
            "--val-blocks",
            "2,5",
            "--synthetic",
            "4",
            "--variant",
            "paper",
            "--resume",
            "--no-progress",
        ]
    )
    cap = capsys.readouterr()
    assert rc == 0 and "resumed from" in cap.err and "epoch 2/2" in cap.err and "epoch 1/2" not in cap.err


def test_train_cli_bad_arguments(tmp_path, capsys):
    assert train_main(["--data", str(tmp_path), "--out", str(tmp_path / "x.pt"), "--epochs", "1"]) == 2
    assert "images/ and masks/" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        train_main(["--data", str(tmp_path), "--out", "x.pt", "--size", "100x50"])


def test_lovasz_hinge_is_zero_for_a_confident_right_answer_and_grows_with_the_error():
    y = torch.zeros(2, 1, 16, 16)
    y[:, :, 4:10, 4:10] = 1.0
    right = (2 * y - 1) * 3.0  # every pixel on the right side with a margin > 1
    assert float(lovasz_hinge(right, y)) == pytest.approx(0.0, abs=1e-6)
    half = right.clone()
    half[:, :, 4:7, 4:10] = -3.0  # half the rust missed
    worse = right.clone()
    worse[:, :, 4:10, 4:10] = -3.0  # all of it missed
    assert 0.0 < float(lovasz_hinge(half, y)) < float(lovasz_hinge(worse, y))
    lg = torch.zeros(1, 1, 8, 8, requires_grad=True)
    seg_loss(lg, torch.zeros(1, 1, 8, 8), "bce_lovasz").backward()  # a rust-free batch has a loss and a gradient
    assert lg.grad is not None and float(lg.grad.abs().sum()) > 0
    for kind in LOSSES:
        assert torch.isfinite(seg_loss(right, y, kind))


def test_strong_augmentation_keeps_the_mask_on_the_image_and_adds_glare():
    rng = np.random.default_rng(3)
    img = np.full((64, 64, 3), (200, 170, 40), np.uint8)  # yellow paint
    mask = np.zeros((64, 64), bool)
    mask[10:30, 5:25] = True
    img[mask] = (90, 50, 30)  # a rust patch
    for _ in range(20):
        a, m = augment(img, mask, rng, (64, 64), (1.0, 1.0), strong=True)
        assert a.shape == (64, 64, 3) and a.dtype == np.uint8 and m.shape == (64, 64)
        # flips move the mask with the patch: the patch's pixels stay darker than the paint
        assert a[m].mean() < a[~m].mean()
    glare = _specular(img.astype(np.float32), np.random.default_rng(0))
    assert glare.max() > 230 and (glare >= img - 1e-3).all()  # only brighter, towards white


def test_fine_tuning_starts_from_the_model_and_refuses_another_architecture(tiny_data, tmp_path):
    _, frames, split = tiny_data
    Trainer(frames, NCFG, _tcfg(epochs=1), tmp_path / "m.pt", split=split, log=lambda s: None).fit()
    net, _ = load_model(tmp_path / "m.pt")
    ft = Trainer(
        frames, NCFG, _tcfg(init_model=str(tmp_path / "m.pt")), tmp_path / "ft.pt", split=split, log=lambda s: None
    )
    for k, v in net.state_dict().items():
        assert torch.equal(v, ft.net.state_dict()[k]), k
    other = NetConfig(widths=(4, 4, 4, 4, 4), input_size=(64, 64))
    with pytest.raises(TrainingError, match="another architecture"):
        Trainer(frames, other, _tcfg(init_model=str(tmp_path / "m.pt")), tmp_path / "x.pt", split=split)
    with pytest.raises(TrainingError, match="no such model"):
        Trainer(frames, NCFG, _tcfg(init_model=str(tmp_path / "none.pt")), tmp_path / "x.pt", split=split)
    with pytest.raises(TrainingError, match="loss"):
        Trainer(frames, NCFG, _tcfg(loss="hinge"), tmp_path / "x.pt", split=split)


def test_bn_recalibration_sets_the_statistics_of_the_real_training_frames(tiny_data, tmp_path):
    _, frames, split = tiny_data
    tr = Trainer(frames, NCFG, _tcfg(epochs=1, bn_recalibrate=True), tmp_path / "m.pt", split=split, log=lambda s: None)
    tr.fit()
    tr.recalibrate_bn(batch=len(split.train))  # one batch: the running mean is that batch's mean
    conv, bn = tr.net.encoder[0][0], tr.net.encoder[0][1]
    with torch.no_grad():
        x = batch_to_tensor(np.stack([frames[i].image for i in split.train]))
        expect = conv(x).mean(dim=(0, 2, 3))
    assert torch.allclose(bn.running_mean, expect, atol=1e-5)
    assert not tr.net.training


def test_train_cli_writes_the_training_curve(tiny_data, tmp_path, capsys):
    root, _, _ = tiny_data
    out, curve = tmp_path / "c.pt", tmp_path / "curve.png"
    rc = train_main(
        [
            "--data",
            str(root),
            "--out",
            str(out),
            "--epochs",
            "2",
            "--size",
            "64x64",
            "--seed",
            "1",
            "--widths",
            "4,8,8,8,8",
            "--blocks",
            "6",
            "--val-blocks",
            "2,5",
            "--synthetic",
            "4",
            "--loss",
            "bce_lovasz",
            "--augment",
            "strong",
            "--bn-recalibrate",
            "--washout-saturation",
            "0.8,1.0",
            "--rust-free-penalty",
            "100",
            "--curve",
            str(curve),
            "--no-progress",
        ]
    )
    assert rc == 0, capsys.readouterr().err
    png = cv2.imread(str(curve))
    assert png is not None and png.shape[1] > png.shape[0] > 100
    with pytest.raises(ValueError, match="no epochs"):
        plot_history([], tmp_path / "empty.png")


def test_selection_penalises_false_rust_above_a_tenth_of_a_percent():
    blocks = [
        {"kind": "small_patches", "iou": 0.8, "predicted_fraction": 0.05},
        {"kind": "heavy_rust", "iou": 0.9, "predicted_fraction": 0.3},
        {"kind": "rust_free", "iou": None, "predicted_fraction": 0.002},
    ]
    assert selection_score(blocks) == pytest.approx(0.85 - 10 * 0.001)
    assert selection_score(blocks, penalty=100.0) == pytest.approx(0.85 - 100 * 0.001)
    blocks[2]["predicted_fraction"] = 0.0005  # under 0.1 %: no penalty
    assert selection_score(blocks, penalty=100.0) == pytest.approx(0.85)
