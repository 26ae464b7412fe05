"""The paper's encoder-decoder corrosion segmentation CNN, and the same net with skip connections.

Paper ("The inspection framework"): five encoder layers of 7x7 convolution + batch norm + ReLU +
2x2 max-pooling, then five decoder layers of bilinear up-sampling + convolution + batch norm +
ReLU. The paper gives neither the widths nor the decoder's kernel size nor the output layer; here:

- widths are configurable (``NetConfig.widths``, one per encoder layer; the decoder mirrors them);
- the decoder kernel is configurable and defaults to 3x3: with a 7x7 decoder the default skip net
  takes 1.8x the inference time (38 vs 21 ms at 320x256 on an idle core); it was not trained here;
- a 1x1 convolution turns the last decoder features into one logit per pixel (a segmentation net
  needs a linear output; a ReLU output could never say "healthy" with confidence);
- ``skip=True`` concatenates each encoder layer's (pre-pooling) features into the decoder layer
  of the same resolution, U-Net style. Without skips the 32x down-sampled bottleneck has to carry
  all spatial detail, which loses small rust patches (measured about +0.2 IoU with the skips).

The input size is free as long as width and height are multiples of 32 (five 2x poolings).
"""

from __future__ import annotations

import copy
import pickle
from pathlib import Path
from dataclasses import asdict, dataclass, field

import torch
import torch.nn as nn
import torch.nn.functional as F

#: Channel statistics used to normalise RGB input in [0, 1] (ImageNet's; the net is trained from
#: scratch, so the exact values matter little, but they centre the data).
RGB_MEAN = (0.485, 0.456, 0.406)
RGB_STD = (0.229, 0.224, 0.225)


class NetConfigError(ValueError):
    """A network configuration that cannot be built (bad widths, kernels or input size)."""


@dataclass
class NetConfig:
    """Architecture of an :class:`EncoderDecoderNet`.

    Attributes:
        widths: output channels of the five encoder layers (the decoder mirrors them).
        encoder_kernel: encoder convolution kernel (the paper: 7).
        decoder_kernel: decoder convolution kernel (paper: unspecified; 3 here, see module doc).
        skip: U-Net style skip connections from encoder to decoder.
        input_size: (width, height) the image is resized to before the net; multiples of 32.
    """

    widths: tuple[int, ...] = (8, 16, 24, 32, 48)
    encoder_kernel: int = 7
    decoder_kernel: int = 3
    skip: bool = True
    input_size: tuple[int, int] = (320, 256)
    extra: dict = field(default_factory=dict)

    def validate(self) -> None:
        """Raise :class:`NetConfigError` if the configuration cannot be built."""
        widths = tuple(int(w) for w in self.widths)
        if len(widths) != 5:
            raise NetConfigError(f"the paper's net has five encoder layers, got widths {self.widths!r}")
        if any(w < 1 for w in widths):
            raise NetConfigError(f"widths must be positive, got {self.widths!r}")
        for name, k in (("encoder_kernel", self.encoder_kernel), ("decoder_kernel", self.decoder_kernel)):
            if k < 1 or k % 2 == 0:
                raise NetConfigError(f"{name} must be odd and >= 1, got {k}")
        w, h = self.input_size
        if w < 32 or h < 32 or w % 32 or h % 32:
            raise NetConfigError(f"input_size (W, H) must be multiples of 32 (five 2x poolings), got {w}x{h}")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["widths"] = list(self.widths)
        d["input_size"] = list(self.input_size)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> NetConfig:
        d = dict(d)
        d["widths"] = tuple(int(w) for w in d["widths"])
        d["input_size"] = tuple(int(v) for v in d["input_size"])
        return cls(**d)


def _conv_bn_relu(c_in: int, c_out: int, k: int) -> nn.Sequential:
    # bias=False: the batch norm's shift makes a conv bias redundant.
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, k, padding=k // 2, bias=False),
        nn.BatchNorm2d(c_out),
        nn.ReLU(inplace=True),
    )


class EncoderDecoderNet(nn.Module):
    """The paper's five-down, five-up segmentation CNN (optionally with skip connections).

    ``forward`` takes a normalised float batch ``(N, 3, H, W)`` and returns logits ``(N, 1, H, W)``.
    """

    def __init__(self, config: NetConfig | None = None):
        super().__init__()
        self.config = copy.deepcopy(config) if config is not None else NetConfig()
        self.config.validate()
        widths = tuple(int(w) for w in self.config.widths)
        ek, dk = self.config.encoder_kernel, self.config.decoder_kernel
        self.encoder = nn.ModuleList()
        c = 3
        for w in widths:
            self.encoder.append(_conv_bn_relu(c, w, ek))
            c = w
        # Decoder layer i restores the resolution of encoder layer (4 - i); its output width is
        # that of the encoder layer one level up (the first decoder layers mirror the encoder).
        self.decoder = nn.ModuleList()
        outs = list(widths[::-1][1:]) + [widths[0]]
        for i, w_out in enumerate(outs):
            c_skip = widths[4 - i] if self.config.skip else 0
            self.decoder.append(_conv_bn_relu(c + c_skip, w_out, dk))
            c = w_out
        self.head = nn.Conv2d(c, 1, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        feats = []
        for enc in self.encoder:
            x = enc(x)
            feats.append(x)
            x = F.max_pool2d(x, 2)
        for i, dec in enumerate(self.decoder):
            skip = feats[4 - i]
            x = F.interpolate(x, size=skip.shape[-2:], mode="bilinear", align_corners=False)
            if self.config.skip:
                x = torch.cat([x, skip], dim=1)
            x = dec(x)
        return self.head(x)

    def num_parameters(self) -> int:
        """Trainable parameters."""
        return sum(p.numel() for p in self.parameters() if p.requires_grad)


def fuse_for_inference(net: EncoderDecoderNet) -> nn.Module:
    """A copy of ``net`` in eval mode with every batch norm folded into its convolution.

    Folding removes a full pass over every feature map; together with channels-last memory format
    it halves inference time on one CPU core. The result gives the same logits as ``net.eval()``
    (to float rounding) and cannot be trained.
    """
    from torch.nn.utils.fusion import fuse_conv_bn_eval

    fused = copy.deepcopy(net).eval()
    for block in list(fused.encoder) + list(fused.decoder):
        block[0] = fuse_conv_bn_eval(block[0], block[1])
        block[1] = nn.Identity()
    return fused.to(memory_format=torch.channels_last)


class ModelLoadError(RuntimeError):
    """A model file that is missing, not a checkpoint of this package, or inconsistent."""


#: The model shipped in the package (package data; loading it needs no network).
SHIPPED_MODEL = "corrosion_skip.pt"


def shipped_model_path(name: str = SHIPPED_MODEL) -> Path:
    """Path of a model shipped as package data in ``ara_inspection/models``.

    Resolved next to this module (the package is installed unzipped, ``zip_safe=False``), not by
    ``importlib.resources.files('ara_inspection')``: in a source checkout the repository's
    ``ara_inspection/`` folder is a namespace portion of the same name, and ``files()`` then
    returns a multiplexed path over both folders.
    """
    return Path(__file__).resolve().parent / "models" / name


def save_model(
    path, net: EncoderDecoderNet, *, threshold: float = 0.5, min_region_px: int = 0, meta: dict | None = None
) -> None:
    """Save weights, architecture and post-processing settings as one torch file.

    Only tensors and plain Python values are stored, so :func:`load_model` can use
    ``torch.load(weights_only=True)``: loading a model never runs code from the file.
    """
    torch.save(
        {
            "format": "ara_inspection/1",
            "config": net.config.to_dict(),
            "state_dict": {k: v.detach().cpu() for k, v in net.state_dict().items()},
            "threshold": float(threshold),
            "min_region_px": int(min_region_px),
            "meta": meta or {},
        },
        str(path),
    )


def load_model(path=None) -> tuple[EncoderDecoderNet, dict]:
    """Load a model saved by :func:`save_model` (default: the shipped one), in eval mode.

    Returns:
        (net, info) where info holds ``threshold``, ``min_region_px``, ``meta`` and ``path``.

    Raises:
        ModelLoadError: missing file, not a checkpoint of this package, or weights that do not fit
            the stored architecture.
    """
    if path is None:
        path = shipped_model_path()
    path_s = str(path)
    try:
        with open(path_s, "rb") as fh:
            blob = torch.load(fh, map_location="cpu", weights_only=True)
    except FileNotFoundError as exc:
        raise ModelLoadError(f"{path_s}: no such model file") from exc
    except (RuntimeError, ValueError, EOFError, OSError, pickle.UnpicklingError) as exc:
        # UnpicklingError also covers a pickle that wants to run code (refused by weights_only).
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ModelLoadError(f"{path_s}: not a readable torch model file ({first})") from exc
    if not isinstance(blob, dict) or blob.get("format") != "ara_inspection/1":
        raise ModelLoadError(f"{path_s}: not an ara_inspection model (no 'format': 'ara_inspection/1')")
    try:
        config = NetConfig.from_dict(blob["config"])
        net = EncoderDecoderNet(config)
        net.load_state_dict(blob["state_dict"])
    except (KeyError, TypeError, NetConfigError, RuntimeError) as exc:
        raise ModelLoadError(f"{path_s}: inconsistent model file ({exc})") from exc
    net.eval()
    info = {
        "threshold": float(blob.get("threshold", 0.5)),
        "min_region_px": int(blob.get("min_region_px", 0)),
        "meta": blob.get("meta", {}),
        "path": path_s,
    }
    return net, info
