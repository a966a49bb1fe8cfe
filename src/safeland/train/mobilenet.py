"""MobileNetV2 in plain torch, with the parameter names of torchvision's ``mobilenet_v2``.

The thesis's observation "HeightFeatures" (``interaction.py``) is the altitude followed by
the flattened output of torchvision's MobileNetV2 ``features`` with frozen ImageNet weights,
each 320 x 240 frame resized to 256 (shorter side), centre-cropped to 224 and normalised with
the ImageNet mean and standard deviation. torchvision does not install beside the torch this
project pins, so the network is written out here (Sandler et al. 2018, torchvision's layout:
``features.0`` the stem, ``features.1``-``features.17`` the inverted residual blocks,
``features.18`` the 1 x 1 convolution to 1280 channels, ``classifier.1`` the linear layer)
and loads the state dict file of torchvision's ImageNet weights, which the user supplies
(``--mobilenet-weights PATH``; nothing is downloaded).
"""

from __future__ import annotations

from pathlib import Path

import torch
from torch import nn

from safeland.agents.detector import file_sha256
from safeland.config import bound_torch_file

__all__ = [
    "IMAGENET_WEIGHTS_FILE",
    "IMAGENET_WEIGHTS_URL",
    "IMAGENET_SHA256_PREFIX",
    "MobileNetWeightsError",
    "MobileNetV2",
    "load_mobilenet_v2",
    "preprocess",
    "FEATURES_SHAPE",
    "MAX_UNPINNED_BYTES",
]

IMAGENET_WEIGHTS_FILE = "mobilenet_v2-b0353104.pth"
"""torchvision's ``MobileNet_V2_Weights.IMAGENET1K_V1``, what ``pretrained=True`` loaded in
the thesis's code."""
IMAGENET_WEIGHTS_URL = f"https://download.pytorch.org/models/{IMAGENET_WEIGHTS_FILE}"
IMAGENET_SHA256_PREFIX = "b0353104"
"""The file's SHA-256 begins with these hex digits (the ones in its name): the check
torchvision's own download (``torch.hub``, ``check_hash=True``) makes."""
MAX_UNPINNED_BYTES = 64 * 2**20
"""Largest weights file read, packed and as it unpacks, when no hash pins it
(``sha256_prefix=None``): torchvision's ImageNet file is 13.6 MB."""
FEATURES_SHAPE = (1280, 7, 7)
"""Output of ``features`` for a 224 x 224 crop: 62,720 values flattened."""

# (expansion t, output channels c, repeats n, first stride s) of each stage (paper table 2).
_STAGES = ((1, 16, 1, 1), (6, 24, 2, 2), (6, 32, 3, 2), (6, 64, 4, 2), (6, 96, 3, 1),
           (6, 160, 3, 2), (6, 320, 1, 1))  # fmt: skip
_MEAN = (0.485, 0.456, 0.406)
_STD = (0.229, 0.224, 0.225)


class MobileNetWeightsError(ValueError):
    """A MobileNetV2 weights file cannot be used; the message names the file and why."""


def _conv_bn_relu6(c_in: int, c_out: int, kernel: int, stride: int = 1, groups: int = 1):
    """torchvision's ``Conv2dNormActivation``: indices 0 (conv), 1 (batch norm), 2 (ReLU6)."""
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, kernel, stride, (kernel - 1) // 2, groups=groups, bias=False),
        nn.BatchNorm2d(c_out),
        nn.ReLU6(inplace=True),
    )


class _InvertedResidual(nn.Module):
    """Expand (1 x 1, unless t = 1), depthwise 3 x 3, project (1 x 1, linear) as ``conv``;
    the input is added back when the stride is 1 and the channels match."""

    def __init__(self, c_in: int, c_out: int, stride: int, expand: int):
        super().__init__()
        hidden = c_in * expand
        layers: list[nn.Module] = []
        if expand != 1:
            layers.append(_conv_bn_relu6(c_in, hidden, 1))
        layers += [
            _conv_bn_relu6(hidden, hidden, 3, stride, groups=hidden),
            nn.Conv2d(hidden, c_out, 1, bias=False),
            nn.BatchNorm2d(c_out),
        ]
        self.conv = nn.Sequential(*layers)
        self.use_res_connect = stride == 1 and c_in == c_out

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.conv(x) if self.use_res_connect else self.conv(x)


class MobileNetV2(nn.Module):
    """MobileNetV2 (width 1.0, 1000 classes) with torchvision's module names."""

    def __init__(self, num_classes: int = 1000):
        super().__init__()
        layers: list[nn.Module] = [_conv_bn_relu6(3, 32, 3, stride=2)]
        c_in = 32
        for t, c, n, s in _STAGES:
            for i in range(n):
                layers.append(_InvertedResidual(c_in, c, s if i == 0 else 1, t))
                c_in = c
        layers.append(_conv_bn_relu6(c_in, 1280, 1))
        self.features = nn.Sequential(*layers)
        self.classifier = nn.Sequential(nn.Dropout(0.2), nn.Linear(1280, num_classes))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = nn.functional.adaptive_avg_pool2d(self.features(x), 1).flatten(1)
        return self.classifier(x)


def load_mobilenet_v2(
    path: str | Path, sha256_prefix: str | None = IMAGENET_SHA256_PREFIX
) -> MobileNetV2:
    """A :class:`MobileNetV2` in eval mode holding the state dict stored at ``path``.

    The file is read with ``torch.load(weights_only=True)`` (tensors only, nothing is
    unpickled). Unless ``sha256_prefix`` is None, its SHA-256 must begin with it (by default:
    torchvision's ImageNet file). Raises :class:`MobileNetWeightsError` naming the file when
    it is missing, has another hash, is not a state dict, or does not fit the architecture.
    A file no hash pins must be in torch's zip format and within :data:`MAX_UNPINNED_BYTES`,
    packed and as its members declare they unpack (torch allocates what they declare).
    """
    path = Path(path)
    where = f"MobileNetV2 weights file {str(path)!r}"
    if not path.is_file():
        raise MobileNetWeightsError(f"{where} does not exist; get {IMAGENET_WEIGHTS_URL}")
    if sha256_prefix is not None:
        digest = file_sha256(path)
        if not digest.startswith(sha256_prefix):
            raise MobileNetWeightsError(
                f"{where} has SHA-256 {digest}, not torchvision's ImageNet weights "
                f"({IMAGENET_WEIGHTS_FILE}, SHA-256 beginning {sha256_prefix}); get "
                f"{IMAGENET_WEIGHTS_URL}"
            )
    else:
        bound_torch_file(
            path, where, MAX_UNPINNED_BYTES, MobileNetWeightsError,
            "is not a torch state dict file in torch's zip format (required when no SHA-256 "
            "pins the file)",
        )  # fmt: skip
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unreadable file gets the same clear error
        raise MobileNetWeightsError(
            f"{where} is not a torch state dict file: {type(exc).__name__}: {exc}"
        ) from exc
    if not isinstance(state, dict):
        raise MobileNetWeightsError(f"{where} holds a {type(state).__name__}, not a state dict")
    net = MobileNetV2()
    ours = net.state_dict()
    missing = sorted(set(ours) - set(state))
    unexpected = sorted(set(state) - set(ours))
    wrong = sorted(
        k for k in set(ours) & set(state)
        if not isinstance(state[k], torch.Tensor) or state[k].shape != ours[k].shape
    )  # fmt: skip
    if missing or unexpected or wrong:
        raise MobileNetWeightsError(
            f"{where} is not a state dict of torchvision's mobilenet_v2: missing "
            f"{missing[:3]}, unexpected {unexpected[:3]}, other shapes {wrong[:3]}"
        )
    net.load_state_dict(state)
    return net.eval()


def preprocess(images: torch.Tensor) -> torch.Tensor:
    """Batched ``(N, 3, H, W)`` RGB in [0, 1] -> ``(N, 3, 224, 224)`` network input: the
    shorter side resized to 256 (bilinear, antialiased, the longer side to
    ``int(256 * long / short)`` as torchvision's ``Resize(256)``), a centre crop of 224 and
    the ImageNet normalisation (the thesis's ``interaction.py`` ``preprocess``)."""
    h, w = images.shape[-2:]
    if h <= w:
        size = (256, int(256 * w / h))
    else:
        size = (int(256 * h / w), 256)
    x = nn.functional.interpolate(
        images, size=size, mode="bilinear", align_corners=False, antialias=True
    )
    top = int(round((size[0] - 224) / 2.0))
    left = int(round((size[1] - 224) / 2.0))
    x = x[:, :, top : top + 224, left : left + 224]
    mean = torch.tensor(_MEAN, dtype=x.dtype).view(1, 3, 1, 1)
    std = torch.tensor(_STD, dtype=x.dtype).view(1, 3, 1, 1)
    return (x - mean) / std
