"""The learned landing-site detector's network and its file format.

:class:`SafeGroundNet` predicts, from a camera image and the altitude, the safe fraction of
each 4 x 4-pixel cell of the view; :mod:`safeland.train.segmenter` trains it on rendered views
and their ground-truth masks. A segmenter file is a ``torch.save`` of plain tensors, numbers
and strings (format :data:`SEGMENTER_FORMAT`), read back with ``torch.load(weights_only=True)``:
loading one never runs code, and its architecture fields are checked and bounded before
anything is built.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from safeland.config import ConfigError, bound_torch_file

try:
    import torch
    import torch.nn.functional as F
    from torch import nn
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("the learned detector needs torch: pip install 'safeland[sb3]'") from exc

__all__ = [
    "CELL",
    "INPUTS",
    "SEGMENTER_FORMAT",
    "SafeGroundNet",
    "SegmenterArch",
    "SegmenterFileError",
    "camera_note",
    "file_sha256",
    "load_segmenter",
    "relative_inputs",
    "save_segmenter",
]

SEGMENTER_FORMAT = "safeland-segmenter/1"
"""The ``format`` entry of a segmenter file."""

CELL = 4
"""Pixels per side of one predicted cell: the mask is predicted at 1/4 of the resolution."""


class SegmenterFileError(ValueError):
    """A segmenter file that cannot be read; the message names the file and the entry."""


@dataclass(frozen=True)
class SegmenterArch:
    """Shape of :class:`SafeGroundNet`: every field is stored in the file and bounded."""

    stem: int = 16
    """Channels of the first (stride-2) convolution."""
    width: int = 32
    """Channels of the trunk at 1/4 resolution."""
    dilations: tuple[int, ...] = (1, 2, 4, 8)
    """Dilation of each residual 3 x 3 layer of the trunk: 1, 2, 4, 8 give a receptive field
    of 31 cells, the whole 16 x 16-cell view, so a cell is judged in its context (a road and a
    roof may share a colour, not a neighbourhood)."""
    ceiling: float = 25.0
    """Altitude in metres that maps to 1 in the altitude input channel."""
    inputs: str = "rgb"
    """What the network sees of the image: ``"rgb"``, the colours as rendered; or
    ``"relative"``, each pixel's chromaticity (its channels against their mean) and its log
    luminance less the mean log luminance of the ``window`` x ``window`` pixels around it
    (:func:`relative_inputs`), so that neither the exposure nor shade wider than the window
    changes what the network sees, only its edges do."""
    window: int = 9
    """Side in pixels (odd) of the neighbourhood ``inputs="relative"`` compares each pixel's
    luminance with."""

    def __post_init__(self) -> None:
        for name, hi in (("stem", 256), ("width", 256)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= hi:
                raise ConfigError(
                    f"SegmenterArch.{name} must be an integer in [1, {hi}], got {value!r}"
                )
        d = self.dilations
        if not (
            isinstance(d, tuple)
            and 1 <= len(d) <= 16
            and all(isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 32 for v in d)
        ):
            raise ConfigError(
                f"SegmenterArch.dilations must be 1 to 16 integers in [1, 32], got {d!r}"
            )
        c = self.ceiling
        if not (isinstance(c, (int, float)) and math.isfinite(c) and c > 0):
            raise ConfigError(f"SegmenterArch.ceiling must be a finite number > 0, got {c!r}")
        if self.inputs not in INPUTS:
            raise ConfigError(
                f"SegmenterArch.inputs must be one of {list(INPUTS)}, got {self.inputs!r}"
            )
        w = self.window
        if isinstance(w, bool) or not isinstance(w, int) or not (1 <= w <= 63 and w % 2 == 1):
            raise ConfigError(f"SegmenterArch.window must be an odd integer in [1, 63], got {w!r}")

    @property
    def image_channels(self) -> int:
        """Channels the image gives the network: 3 for ``rgb``, 4 for ``relative``."""
        return INPUTS[self.inputs]


INPUTS = {"rgb": 3, "relative": 4}
"""The values of :attr:`SegmenterArch.inputs` and the image channels each gives."""


def relative_inputs(image: torch.Tensor, window: int) -> torch.Tensor:
    """Shade-invariant inputs of images in [0, 1] ``(B, 3, H, W)`` -> ``(B, 4, H, W)``:
    chromaticity, each channel less the pixel's mean channel over that mean (0 for grey,
    the same under any exposure), and log luminance less its mean over the ``window`` x ``window``
    pixels around (edges replicated), which a shadow or an exposure wider than the window
    leaves unchanged."""
    lum = image.mean(dim=1, keepdim=True)
    dark = 1.0 / 64.0  # the offset that keeps black finite
    chroma = (image - lum) / (lum + dark)
    log_lum = torch.log(lum + dark)
    r = window // 2
    local = F.avg_pool2d(F.pad(log_lum, (r, r, r, r), mode="replicate"), window, stride=1)
    return torch.cat([chroma, log_lum - local], dim=1)


class _Residual(nn.Module):
    def __init__(self, width: int, dilation: int):
        super().__init__()
        self.conv = nn.Conv2d(width, width, 3, padding=dilation, dilation=dilation)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + torch.relu(self.conv(x))


class SafeGroundNet(nn.Module):
    """Image in [0, 1] ``(B, 3, H, W)`` and altitude in metres ``(B, 1)`` -> logits
    ``(B, H/4, W/4)`` of each 4 x 4-pixel cell being safe ground.

    The altitude enters as a fourth input channel (altitude / ceiling): the
    safety criterion has a fixed size on the ground (a 1 m touchdown footprint), so the same
    pixels mean different things at 2 m and at 20 m. No normalisation layers: the network
    behaves the same in train and eval mode, so a frozen copy inside a policy never drifts.
    """

    def __init__(self, arch: SegmenterArch | None = None):
        super().__init__()
        self.arch = arch or SegmenterArch()
        a = self.arch
        self.stem = nn.Sequential(
            nn.Conv2d(a.image_channels + 1, a.stem, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.Conv2d(a.stem, a.width, 3, stride=2, padding=1),
            nn.ReLU(),
        )
        self.trunk = nn.Sequential(*[_Residual(a.width, d) for d in a.dilations])
        self.head = nn.Conv2d(a.width, 1, 1)
        self.register_buffer("inv_ceiling", torch.tensor(1.0 / float(a.ceiling)))

    def forward(self, image: torch.Tensor, altitude: torch.Tensor) -> torch.Tensor:
        b, _, h, w = image.shape
        z = (altitude.reshape(b, 1, 1, 1) * self.inv_ceiling).expand(b, 1, h, w)
        if self.arch.inputs == "relative":
            image = relative_inputs(image, self.arch.window)
        x = self.stem(torch.cat([image, z.to(image.dtype)], dim=1))
        return self.head(self.trunk(x))[:, 0]

    @torch.no_grad()
    def predict_safe(self, image_uint8: np.ndarray, altitude: np.ndarray) -> np.ndarray:
        """Predicted safe probability per cell ``(N, H/4, W/4)`` float32 for uint8 images
        ``(N, 3, H, W)`` and altitudes ``(N,)`` or ``(N, 1)`` in metres."""
        image = torch.as_tensor(np.ascontiguousarray(image_uint8), dtype=torch.float32) / 255.0
        z = torch.as_tensor(np.asarray(altitude, dtype=np.float32).reshape(-1, 1))
        return torch.sigmoid(self(image, z)).numpy()


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes, read in chunks."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def save_segmenter(net: SafeGroundNet, path: str | Path, meta: dict[str, Any]) -> Path:
    """Write ``net`` and ``meta`` (JSON-like: numbers, strings, lists, dicts) to ``path``
    atomically (a temporary sibling renamed in one step)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {
        "format": SEGMENTER_FORMAT,
        "arch": {**asdict(net.arch), "dilations": list(net.arch.dilations)},
        "state_dict": {k: v.detach().clone() for k, v in net.state_dict().items()},
        "meta": meta,
    }
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    torch.save(doc, tmp)
    os.replace(tmp, path)
    return path


MAX_SEGMENTER_BYTES = 64 * 1024 * 1024
"""Largest segmenter file read (the default network is about 0.2 MB)."""


def load_segmenter(path: str | Path) -> tuple[SafeGroundNet, dict[str, Any]]:
    """Read a segmenter file written by :func:`save_segmenter`: ``(network in eval mode,
    meta)``. Never unpickles (``weights_only=True``); raises :class:`SegmenterFileError`
    naming the file and the entry for anything else."""
    path = Path(path)
    where = f"segmenter file {str(path)!r}"
    if not path.is_file():
        raise SegmenterFileError(f"{where} does not exist")
    bound_torch_file(path, where, MAX_SEGMENTER_BYTES, SegmenterFileError,
                     "is not a safeland segmenter")  # fmt: skip
    try:
        doc = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unreadable file gets the same one line
        raise SegmenterFileError(
            f"{where} is not a safeland segmenter ({type(exc).__name__})"
        ) from None
    if not isinstance(doc, dict) or doc.get("format") != SEGMENTER_FORMAT:
        got = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise SegmenterFileError(f"{where}: 'format' must be {SEGMENTER_FORMAT!r}, got {got!r}")
    raw = doc.get("arch")
    if not isinstance(raw, dict):
        raise SegmenterFileError(f"{where}: 'arch' must be a mapping")
    try:
        fields = dict(raw)
        if isinstance(fields.get("dilations"), list):
            fields["dilations"] = tuple(fields["dilations"])
        arch = SegmenterArch(**fields)
    except (TypeError, ConfigError) as exc:
        raise SegmenterFileError(f"{where}: 'arch': {exc}") from None
    net = SafeGroundNet(arch)
    state = doc.get("state_dict")
    if not isinstance(state, dict):
        raise SegmenterFileError(f"{where}: 'state_dict' must be a mapping of tensors")
    try:
        net.load_state_dict(state, strict=True)
    except (RuntimeError, TypeError) as exc:
        first = str(exc).strip().splitlines()[0]
        raise SegmenterFileError(f"{where}: 'state_dict' does not fit 'arch': {first}") from None
    meta = doc.get("meta") if isinstance(doc.get("meta"), dict) else {}
    return net.eval(), meta


def camera_note(meta: dict[str, Any], camera: Any) -> str | None:
    """A note when the camera a segmenter was trained with (its meta's ``camera``: width,
    height, field of view and relief; files without ``relief`` drew a flat floor) differs
    from ``camera`` (a :class:`~safeland.config.CameraConfig`), naming each difference; None
    when they agree or the file does not say."""
    trained = meta.get("camera")
    if not isinstance(trained, dict):
        return None
    here = {"width": camera.width, "height": camera.height, "fov_deg": camera.fov_deg,
            "relief": camera.relief}  # fmt: skip
    then = {"relief": False, **trained}
    diff = [f"{k} {then[k]!r} there, {v!r} here" for k, v in here.items()
            if k in then and then[k] != v]  # fmt: skip
    if not diff:
        return None
    return "the detector was trained with another camera (" + "; ".join(diff) + ")"
