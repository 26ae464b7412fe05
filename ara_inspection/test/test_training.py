import json

import numpy as np
import pytest
import torch
from ara_inspection_testutil import write_dataset

from ara_inspection.cli import train_main
from ara_inspection.corrosion_data import load_dataset, split_by_blocks
from ara_inspection.inspector import batch_to_tensor
from ara_inspection.segmentation_net import NetConfig, load_model
from ara_inspection.synthetic_corrosion import SyntheticConfig, generate_batch
from ara_inspection.training import Trainer, TrainConfig, TrainingError, seg_loss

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
    base = dict(epochs=2, batch_size=4, crop=(64, 64), synthetic_per_epoch=4, synthetic_pool=4, lr=3e-3,
                scale_range=(1.0, 1.2), min_region_px=0)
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
    rc = train_main(["--data", str(root), "--out", str(out), "--epochs", "1", "--size", "64x64", "--seed", "1",
                     "--widths", "4,8,8,8,8", "--blocks", "6", "--val-blocks", "2,5", "--synthetic", "4",
                     "--variant", "paper"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "epoch 1/1" in cap.err and "val IoU" in cap.err and "[" in cap.err  # progress bar + per-epoch line
    res = json.loads(cap.out)
    assert res["best_epoch"] == 1 and "val_f1" in res
    net, _ = load_model(out)
    assert net.config.skip is False
    assert (tmp_path / "cli.pt.ckpt").is_file()
    # resume with more epochs continues from the checkpoint
    rc = train_main(["--data", str(root), "--out", str(out), "--epochs", "2", "--size", "64x64", "--seed", "1",
                     "--widths", "4,8,8,8,8", "--blocks", "6", "--val-blocks", "2,5", "--synthetic", "4",
                     "--variant", "paper", "--resume", "--no-progress"])
    cap = capsys.readouterr()
    assert rc == 0 and "resumed from" in cap.err and "epoch 2/2" in cap.err and "epoch 1/2" not in cap.err


def test_train_cli_bad_arguments(tmp_path, capsys):
    assert train_main(["--data", str(tmp_path), "--out", str(tmp_path / "x.pt"), "--epochs", "1"]) == 2
    assert "images/ and masks/" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        train_main(["--data", str(tmp_path), "--out", "x.pt", "--size", "100x50"])
