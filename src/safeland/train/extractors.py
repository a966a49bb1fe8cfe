"""Features extractors for Stable-Baselines3 policies: camera image plus altitude.

Each is a ``BaseFeaturesExtractor`` over the env's ``Dict(image, altitude)`` observation, so
PPO is customised through ``policy_kwargs`` only. SB3 has already divided the uint8 image by
255 when an extractor sees it; the altitude (metres) enters as a fraction of the observation
space's upper bound (the ceiling), so both inputs lie in [0, 1], or with
``altitude_input="centimetres"`` unscaled in centimetres, as the thesis's code fed it. When
the space holds ``geofence`` (``task.observe_geofence``: position in the flight area and
heading, already in [-1, 1]), its four values are appended after the altitude; when it holds
``vertical_speed`` (the continuous task's ``task.observe_vertical_speed``), that is appended
last, divided by its bound into [-1, 1].

- :class:`SmallCNN`: the project's trainable image encoder, a three-layer strided CNN; what
  the ``fast`` preset uses, and the ``thesis`` preset's fallback when MobileNetV2 is missing.
- :class:`MobileNetV2Features`: the thesis's "HeightFeatures": altitude followed by the
  flattened output of MobileNetV2 ``features`` with frozen ImageNet weights (image resized to
  256 and centre-cropped to 224), :mod:`safeland.train.mobilenet`. Needs a weights file.

This module imports torch; ``safeland.train`` imports it only when a model is built.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

try:
    import torch
    from gymnasium import spaces
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
    from torch import nn
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "safeland.train needs torch and Stable-Baselines3: pip install 'safeland[sb3]'"
    ) from exc

from safeland.train.mobilenet import (
    FEATURES_SHAPE,
    IMAGENET_SHA256_PREFIX,
    load_mobilenet_v2,
    preprocess,
)

__all__ = [
    "SmallCNN",
    "MobileNetV2Features",
    "SegmenterFeatures",
    "FrozenMemo",
    "mobilenet_unavailable_reason",
]


class _AltitudeScale(nn.Module):
    """Altitude in metres -> the network's altitude input: ``fraction`` of the ceiling (the
    altitude space's upper bound) or ``centimetres`` (thesis's ``interaction.py``)."""

    def __init__(self, ceiling: float, altitude_input: str = "fraction"):
        super().__init__()
        if altitude_input == "centimetres":
            scale = 100.0
        elif altitude_input == "fraction":
            if not math.isfinite(ceiling):
                raise ValueError(
                    "altitude_input 'fraction' needs a finite ceiling (MotionConfig.ceiling); "
                    "use altitude_input='centimetres' without one"
                )
            scale = 1.0 / float(ceiling)
        else:
            raise ValueError(
                f"altitude_input must be 'fraction' or 'centimetres', got {altitude_input!r}"
            )
        self.register_buffer("inv", torch.tensor(scale))  # name kept: saved models hold it

    def forward(self, altitude: torch.Tensor) -> torch.Tensor:
        return altitude * self.inv


def _geofence_dim(observation_space: spaces.Dict) -> int:
    """Width of the ``geofence`` entry of the observation space, 0 without one."""
    space = observation_space.spaces.get("geofence")
    return 0 if space is None else int(space.shape[0])


def _speed_scale(observation_space: spaces.Dict) -> float | None:
    """1 / the bound of the ``vertical_speed`` entry of the observation space, None without
    one."""
    space = observation_space.spaces.get("vertical_speed")
    return None if space is None else 1.0 / float(space.high[0])


def _scalars(
    altitude: _AltitudeScale,
    observations: dict[str, torch.Tensor],
    geofence: bool,
    speed_scale: float | None = None,
) -> list[torch.Tensor]:
    """The scaled altitude, then (with ``geofence``) the geofence observation, then (with a
    ``speed_scale``) the vertical speed times it."""
    out = [altitude(observations["altitude"])]
    if geofence:
        out.append(observations["geofence"])
    if speed_scale is not None:
        out.append(observations["vertical_speed"] * speed_scale)
    return out


class SmallCNN(BaseFeaturesExtractor):
    """Trainable CNN on the image, concatenated with the scaled altitude.

    Three strided convolutions (``channels``, kernel 8/4/3, strides 4/2/1 at 64 x 64 as in
    the Nature DQN encoder, narrower), ReLU, then a linear layer to ``image_features``.
    ``features_dim = image_features + 1`` (+ 4 with a ``geofence`` observation).
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        image_features: int = 128,
        channels: tuple[int, int, int] = (16, 32, 32),
        altitude_input: str = "fraction",
    ):
        image_space = observation_space["image"]
        c, h, w = image_space.shape
        speed_scale = _speed_scale(observation_space)
        extra = 1 + _geofence_dim(observation_space) + (speed_scale is not None)
        super().__init__(observation_space, features_dim=image_features + extra)
        self.geofence = "geofence" in observation_space.spaces
        self.speed_scale = speed_scale
        c1, c2, c3 = channels
        self.cnn = nn.Sequential(
            nn.Conv2d(c, c1, kernel_size=8, stride=4),
            nn.ReLU(),
            nn.Conv2d(c1, c2, kernel_size=4, stride=2),
            nn.ReLU(),
            nn.Conv2d(c2, c3, kernel_size=3, stride=1),
            nn.ReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            n_flat = self.cnn(torch.zeros(1, c, h, w)).shape[1]
        self.linear = nn.Sequential(nn.Linear(n_flat, image_features), nn.ReLU())
        ceiling = float(observation_space["altitude"].high[0])
        self.altitude = _AltitudeScale(ceiling, altitude_input)

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        image = self.linear(self.cnn(observations["image"]))
        return torch.cat(
            [image, *_scalars(self.altitude, observations, self.geofence, self.speed_scale)], dim=1
        )


def mobilenet_unavailable_reason(weights_path: str | Path | None) -> str | None:
    """Why the frozen MobileNetV2 encoder cannot run here, or None if it can: it needs the
    ImageNet weights file (nothing is downloaded at run time)."""
    from safeland.train.mobilenet import IMAGENET_WEIGHTS_URL

    if weights_path is None:
        return (
            f"no MobileNetV2 weights file given (--mobilenet-weights PATH; get "
            f"{IMAGENET_WEIGHTS_URL})"
        )
    if not Path(weights_path).is_file():
        return f"MobileNetV2 weights file {str(weights_path)!r} does not exist"
    return None


class FrozenMemo:
    """Outputs of a frozen, deterministic network, by a 16-byte digest (SHA-256's first 16
    bytes) of each sample's input bytes, holding at most ``max_bytes`` of outputs (cleared
    whole when full).

    PPO's update epochs see the rollout's observations again; for a network nothing of which
    is trained, recomputing them costs more than the rest of the update. A memoised output is
    the one computed at rollout time (at that batch's size; batched and single forwards
    agree to float rounding).
    """

    def __init__(self, max_bytes: int):
        self.max_bytes = int(max_bytes)
        self._out: dict[bytes, torch.Tensor] = {}
        self._bytes = 0

    def __len__(self) -> int:
        return len(self._out)

    def clear(self) -> None:
        self._out.clear()
        self._bytes = 0

    def __call__(
        self, inputs: tuple[torch.Tensor, ...], compute: Callable[[torch.Tensor], torch.Tensor]
    ) -> torch.Tensor:
        """Per-sample outputs for the batch ``inputs`` (CPU tensors sharing the batch axis);
        ``compute(idx)`` returns the outputs of the samples ``idx`` not memoised yet."""
        import hashlib

        arrays = [np.ascontiguousarray(t.detach().numpy()) for t in inputs]
        keys = []
        for i in range(arrays[0].shape[0]):
            # SHA-256 runs on the CPU's SHA extensions where it has them: 3x faster here than
            # blake2b over the joined bytes (16 against 51 ms for 512 frames of 64 x 64).
            digest = hashlib.sha256()
            for a in arrays:
                digest.update(a[i])
            keys.append(digest.digest()[:16])
        out: list[torch.Tensor | None] = [self._out.get(k) for k in keys]
        missing = [i for i, v in enumerate(out) if v is None]
        if missing:
            with torch.no_grad():
                new = compute(torch.as_tensor(missing))
            size = new[0].numel() * new.element_size()
            for j, i in enumerate(missing):
                out[i] = new[j]
                if self._bytes + size > self.max_bytes:
                    self.clear()
                if size <= self.max_bytes:
                    self._out[keys[i]] = new[j]
                    self._bytes += size
        return torch.stack(out)


MEMO_BYTES = 256 * 2**20
"""Default bound of a frozen encoder's :class:`FrozenMemo`: 256 MiB (about 1,000 MobileNetV2
feature maps of 62,720 floats, several of the thesis protocol's rollouts)."""


class MobileNetV2Features(BaseFeaturesExtractor):
    """The thesis's observation: [z] followed by flattened frozen MobileNetV2 features (the
    geofence, when observed, between them).

    ``weights_path`` is a state dict file of torchvision's ``mobilenet_v2`` (checked by
    :func:`~safeland.train.mobilenet.load_mobilenet_v2`, whose ``sha256_prefix`` is passed
    on). Each frame of the batch is preprocessed as the thesis's code did
    (:func:`~safeland.train.mobilenet.preprocess`) and the 1280 x 7 x 7 output flattened
    (62,720 features), the whole batch in one forward pass. Nothing of it is trained, so its
    features are memoised (:class:`FrozenMemo`, at most ``memo_bytes``): each frame goes
    through the network once, at rollout time, not again in every update epoch.
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        weights_path: str,
        altitude_input: str = "fraction",
        sha256_prefix: str | None = IMAGENET_SHA256_PREFIX,
        memo_bytes: int = MEMO_BYTES,
    ):
        net = load_mobilenet_v2(weights_path, sha256_prefix)
        speed_scale = _speed_scale(observation_space)
        extra = 1 + _geofence_dim(observation_space) + (speed_scale is not None)
        super().__init__(observation_space, features_dim=extra + math.prod(FEATURES_SHAPE))
        self.geofence = "geofence" in observation_space.spaces
        self.speed_scale = speed_scale
        self.features = net.features
        for p in self.features.parameters():
            p.requires_grad_(False)
        ceiling = float(observation_space["altitude"].high[0])
        self.altitude = _AltitudeScale(ceiling, altitude_input)
        self.memo = FrozenMemo(memo_bytes)

    def train(self, mode: bool = True) -> MobileNetV2Features:
        """Keep the frozen network in eval mode (batch norm uses its ImageNet statistics)."""
        super().train(mode)
        self.features.eval()
        return self

    def image_features(self, image: torch.Tensor) -> torch.Tensor:
        """Flattened frozen features ``(B, 62720)`` of frames ``(B, 3, H, W)`` in [0, 1]."""
        if image.device.type != "cpu":
            with torch.no_grad():
                return self.features(preprocess(image)).flatten(1)
        return self.memo((image,), lambda idx: self.features(preprocess(image[idx])).flatten(1))

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        f = self.image_features(observations["image"])
        scalars = _scalars(self.altitude, observations, self.geofence, self.speed_scale)
        return torch.cat([*scalars, f], dim=1)


class SegmenterFeatures(BaseFeaturesExtractor):
    """A frozen learned landing-site detector under a small trainable head.

    The image and altitude go through a :class:`~safeland.train.segmenter.SafeGroundNet`
    (trained beforehand by ``safeland train-segmenter`` on rendered views and their safe
    masks; frozen here), whose predicted safe probability per 4 x 4-pixel cell feeds two
    trainable convolutions and a linear layer; the scaled altitude is appended. So PPO learns
    where to fly on a detector learned from dense supervision, and the policy still sees
    images and altitude only. The head is small (16 then 32 channels, the second convolution
    of stride 2: 0.33 M multiply-adds a frame) because the detector's dilated layers already
    judge each cell in the context of the whole view; a head of three convolutions 32/32/64
    wide (the middle one dilated) made PPO's updates cost twice as much (measured: 18.9 s
    against 34.9 s per 16,384 steps). The detector's weights are part of the policy's
    parameters (saved in the model file); :meth:`load_detector` fills them from a segmenter
    file before training.

    The detector is frozen and deterministic, so its output for an image is memoised
    (:class:`FrozenMemo`, at most ``memo_size`` outputs).
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        arch: dict | None = None,
        head_channels: tuple[int, int] = (16, 32),
        image_features: int = 128,
        memo_size: int = 16384,
    ):
        from safeland.agents.detector import SafeGroundNet, SegmenterArch

        fields = dict(arch or {})
        if "dilations" in fields:
            fields["dilations"] = tuple(fields["dilations"])
        c, h, w = observation_space["image"].shape
        speed_scale = _speed_scale(observation_space)
        extra = 1 + _geofence_dim(observation_space) + (speed_scale is not None)
        super().__init__(observation_space, features_dim=image_features + extra)
        self.geofence = "geofence" in observation_space.spaces
        self.speed_scale = speed_scale
        self.detector = SafeGroundNet(SegmenterArch(**fields))
        for p in self.detector.parameters():
            p.requires_grad_(False)
        c1, c2 = head_channels
        self.head = nn.Sequential(
            nn.Conv2d(1, c1, 3, padding=1),
            nn.ReLU(),
            nn.Conv2d(c1, c2, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            n_flat = self.head(torch.zeros(1, 1, h // 4, w // 4)).shape[1]
        self.linear = nn.Sequential(nn.Linear(n_flat, image_features), nn.ReLU())
        self.altitude = _AltitudeScale(float(observation_space["altitude"].high[0]))
        self.memo = FrozenMemo(memo_size * (h // 4) * (w // 4) * 4)  # float32 outputs

    def load_detector(self, path: str | Path) -> dict:
        """Copy the weights of the segmenter file ``path`` into the frozen detector; returns
        the file's meta. Its architecture must be this extractor's."""
        from safeland.agents.detector import SegmenterFileError, load_segmenter

        net, meta = load_segmenter(path)
        if net.arch != self.detector.arch:
            raise SegmenterFileError(
                f"segmenter file {str(path)!r}: 'arch' {net.arch} differs from the policy's "
                f"{self.detector.arch}"
            )
        self.detector.load_state_dict(net.state_dict())
        self.memo.clear()
        return meta

    def safe_probability(self, image: torch.Tensor, altitude: torch.Tensor) -> torch.Tensor:
        """The detector's safe probability per cell ``(B, 1, H/4, W/4)``, memoised by a
        digest of each image's and altitude's bytes."""

        def compute(idx: torch.Tensor) -> torch.Tensor:
            return torch.sigmoid(self.detector(image[idx], altitude[idx]))

        return self.memo((image, altitude), compute)[:, None]

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        image, altitude = observations["image"], observations["altitude"]
        if image.requires_grad or image.device.type != "cpu":
            with torch.no_grad():
                p = torch.sigmoid(self.detector(image, altitude))[:, None]
        else:
            p = self.safe_probability(image, altitude)
        features = self.linear(self.head(p))
        return torch.cat(
            [features, *_scalars(self.altitude, observations, self.geofence, self.speed_scale)],
            dim=1,
        )
