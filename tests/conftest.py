"""Helpers shared across the test folders."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from safeland.backends.base import Backend
from safeland.backends.builtin import BuiltinBackend
from safeland.config import EnvConfig
from safeland.sim.scenes.make import make_scenes


class EngineDouble(Backend):
    """An engine stand-in: the builtin simulator behind only the interface's abstract
    methods, so every scene query takes the interface's default (one scene, no names, no
    :class:`~safeland.sim.scene.Scene`)."""

    name = "engine-double"

    def __init__(self, config: EnvConfig, num_envs: int):
        self._sim = BuiltinBackend(make_scenes(config.scene), config.camera, config.motion,
                                   num_envs)  # fmt: skip
        self.num_envs, self.camera = num_envs, config.camera

    def set_poses(self, index, position, yaw):
        self._sim.set_poses(index, position, yaw)

    def move(self, delta):
        return self._sim.move(delta)

    def poses(self):
        return self._sim.poses()

    def render(self, index=None):
        return self._sim.render(index)


class ConstantDetector:
    """A landing-site detector that calls every cell safe with probability ``p``."""

    def __init__(self, p: float):
        self.p = p

    def predict_safe(self, image, altitude):
        n, _, h, w = image.shape
        return np.full((n, h // 4, w // 4), self.p, np.float32)


@pytest.fixture
def constant_detector() -> type[ConstantDetector]:
    return ConstantDetector


@pytest.fixture
def engine_double() -> type[EngineDouble]:
    """The :class:`EngineDouble` class: ``engine_double(config, num_envs)``."""
    return EngineDouble


PAST_THE_WALLS_METRES = 60.0
"""Side of :func:`write_past_the_walls_scene`'s ground, metres."""


def write_past_the_walls_scene(
    folder: Path, texels_per_metre: float = 10.0, walls: list | float | None = None
) -> Path:
    """A 60 m x 60 m file scene whose safe ground continues past the thesis's +-15 m walls.

    Grass (safe) covers everything beyond ``|x|, |y| > 15`` m; inside lies asphalt (unsafe)
    with four 4 m x 4 m grass patches centred at (+-8, +-8) m, the only reachable safe
    ground. Grass and asphalt carry texel noise, so the photo looks alike on both sides of
    the walls. Writes ``ortho.png``, ``mask.png`` and ``scene.json`` (``walls`` added when
    given) into ``folder``; returns the descriptor's path.
    """
    from PIL import Image

    n = int(round(PAST_THE_WALLS_METRES * texels_per_metre))
    centres = (np.arange(n) + 0.5) / texels_per_metre - PAST_THE_WALLS_METRES / 2.0
    xs, ys = centres[None, :], centres[::-1][:, None]
    safe = np.maximum(np.abs(xs), np.abs(ys)) > 15.0
    for cx in (-8.0, 8.0):
        for cy in (-8.0, 8.0):
            safe |= (np.abs(xs - cx) <= 2.0) & (np.abs(ys - cy) <= 2.0)
    noise = np.random.default_rng(0).normal(0.0, 12.0, (n, n, 1))
    rgb = np.where(safe[..., None], (70.0, 140.0, 55.0), (95.0, 95.0, 100.0)) + noise
    folder.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.clip(np.rint(rgb), 0, 255).astype(np.uint8)).save(folder / "ortho.png")
    Image.fromarray(safe.astype(np.uint8) * 255).save(folder / "mask.png")
    descriptor = {"image": "ortho.png", "safe_mask": "mask.png", "metres": [60, 60]}
    if walls is not None:
        descriptor["walls"] = walls
    path = folder / "scene.json"
    path.write_text(json.dumps(descriptor))
    return path


@pytest.fixture()
def past_the_walls_scene(tmp_path) -> Path:
    """The descriptor of :func:`write_past_the_walls_scene` at 5 texels per metre."""
    return write_past_the_walls_scene(tmp_path / "past-the-walls", texels_per_metre=5.0)


@pytest.fixture()
def past_the_walls_writer():
    """:func:`write_past_the_walls_scene` itself, for scenes with walls of their own."""
    return write_past_the_walls_scene


def write_torch_bomb(path: Path, doc: dict, elements: int) -> Path:
    """``torch.save(doc)`` to ``path`` with its one 1000-element float tensor grown to
    ``elements`` zeros and every record deflated: ``4 * elements`` bytes of tensor that pack
    into about a thousandth of that (a decompression bomb torch inflates as it loads)."""
    import io
    import struct
    import zipfile

    import torch

    buf = io.BytesIO()
    torch.save(doc, buf)
    with zipfile.ZipFile(buf) as zin:
        members = {i.filename: zin.read(i) for i in zin.infolist()}
    pkl = next(k for k in members if k.endswith("data.pkl"))
    assert members[pkl].count(b"M\xe8\x03") == 2  # the tensor's size and its storage's
    members[pkl] = members[pkl].replace(b"M\xe8\x03", b"J" + struct.pack("<i", elements))
    members[pkl.replace("data.pkl", "data/0")] = bytes(4 * elements)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as zout:
        for name, blob in members.items():
            zout.writestr(name, blob)
    return path


@pytest.fixture()
def torch_bomb():
    """:func:`write_torch_bomb` itself."""
    return write_torch_bomb
