import pytest
import torch

from ara_inspection.segmentation_net import (
    EncoderDecoderNet,
    ModelLoadError,
    NetConfig,
    NetConfigError,
    fuse_for_inference,
    load_model,
    save_model,
    shipped_model_path,
)


@pytest.mark.parametrize("skip", [True, False])
@pytest.mark.parametrize("size", [(64, 32), (320, 256), (96, 160)])
def test_output_shape_matches_input(skip, size):
    net = EncoderDecoderNet(NetConfig(widths=(4, 4, 8, 8, 8), skip=skip, input_size=(64, 64))).eval()
    w, h = size
    with torch.no_grad():
        out = net(torch.randn(2, 3, h, w))
    assert out.shape == (2, 1, h, w)


def test_paper_structure_five_down_five_up_7x7():
    net = EncoderDecoderNet(NetConfig(skip=False))
    assert len(net.encoder) == 5 and len(net.decoder) == 5
    assert all(b[0].kernel_size == (7, 7) for b in net.encoder)
    assert all(isinstance(b[1], torch.nn.BatchNorm2d) and isinstance(b[2], torch.nn.ReLU) for b in net.encoder)


def test_skip_variant_has_more_decoder_inputs():
    paper = EncoderDecoderNet(NetConfig(skip=False))
    skip = EncoderDecoderNet(NetConfig(skip=True))
    assert skip.decoder[0][0].in_channels == paper.decoder[0][0].in_channels + skip.config.widths[4]
    assert skip.num_parameters() > paper.num_parameters()


@pytest.mark.parametrize(
    "bad",
    [
        dict(widths=(8, 16)),
        dict(widths=(8, 16, 0, 8, 8)),
        dict(encoder_kernel=4),
        dict(input_size=(100, 64)),
        dict(input_size=(16, 64)),
    ],
)
def test_bad_config_is_refused(bad):
    with pytest.raises(NetConfigError):
        EncoderDecoderNet(NetConfig(**bad))


def test_same_seed_same_weights_and_output():
    outs = []
    for _ in range(2):
        torch.manual_seed(3)
        net = EncoderDecoderNet(NetConfig(widths=(4, 4, 8, 8, 8))).eval()
        torch.manual_seed(9)
        x = torch.randn(1, 3, 64, 64)
        with torch.no_grad():
            outs.append(net(x))
    assert torch.equal(outs[0], outs[1])


def test_fused_net_gives_the_same_logits():
    torch.manual_seed(0)
    net = EncoderDecoderNet(NetConfig(widths=(4, 8, 8, 8, 8)))
    # give the batch norms non-trivial statistics
    net.train()
    with torch.no_grad():
        for _ in range(3):
            net(torch.randn(4, 3, 64, 64) * 2 + 1)
    net.eval()
    x = torch.randn(1, 3, 64, 96)
    with torch.no_grad():
        a = net(x)
        b = fuse_for_inference(net)(x.contiguous(memory_format=torch.channels_last))
    assert torch.allclose(a, b, atol=1e-4)


def test_save_load_roundtrip(tmp_path):
    net = EncoderDecoderNet(NetConfig(widths=(4, 4, 8, 8, 8), skip=False, input_size=(64, 96))).eval()
    save_model(tmp_path / "m.pt", net, threshold=0.4, min_region_px=7, meta={"epoch": 3})
    net2, info = load_model(tmp_path / "m.pt")
    assert info["threshold"] == pytest.approx(0.4) and info["min_region_px"] == 7 and info["meta"]["epoch"] == 3
    assert net2.config.skip is False and net2.config.input_size == (64, 96)
    x = torch.randn(1, 3, 96, 64)
    with torch.no_grad():
        assert torch.equal(net(x), net2(x))


def test_load_errors_are_typed(tmp_path):
    with pytest.raises(ModelLoadError, match="no such model"):
        load_model(tmp_path / "missing.pt")
    (tmp_path / "garbage.pt").write_bytes(b"\x00\x01garbage" * 10)
    with pytest.raises(ModelLoadError):
        load_model(tmp_path / "garbage.pt")
    torch.save({"format": "other"}, str(tmp_path / "other.pt"))
    with pytest.raises(ModelLoadError, match="not an ara_inspection model"):
        load_model(tmp_path / "other.pt")


def test_shipped_model_loads_offline_and_is_small():
    path = shipped_model_path()
    assert path.is_file()
    size = path.stat().st_size if hasattr(path, "stat") else len(path.read_bytes())
    assert size <= 10 * 1024 * 1024
    net, info = load_model()
    assert net.config.skip and not net.training
    assert info["meta"]["val_blocks"], "the model card's validation scores travel with the model"
