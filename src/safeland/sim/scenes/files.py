"""Scenes from files: an orthophoto with a safe mask or with semantic labels.

A file scene is an orthophoto (PNG, JPEG or TIFF, read with Pillow; row 0 the northern edge)
covering ``metres = (width, height)`` of ground centred on the origin, plus either

* ``safe_mask``: an image of the same size, light (grey >= 128) where safe, dark elsewhere; or
* ``labels`` and ``classes``: a label image of the same size holding class ids (a grey or
  palette image: its integer values; an RGB image: its colours) and a JSON or YAML file
  mapping every class id present to safe or unsafe, in one of two forms::

      {"0": false, "1": true, "2": false}
      {"grass": {"id": 1, "safe": true}, "car": {"id": [0, 0, 142], "safe": false}}

  (an id may be an integer, an ``[r, g, b]`` list or a ``"#rrggbb"`` string).

A scene file (``*.json``, ``*.yaml``, ``*.yml``) holds the same fields, with paths relative
to the scene file's folder and inside it (no ``..`` out of it, no absolute path elsewhere;
a symbolic link in the folder is followed)::

    image: ortho.tif
    labels: labels.png
    classes: classes.yaml
    metres: [120, 80]
    walls: [[-20, 20], [-15, 15]]

``walls`` (optional, scene files only) is the scene's own flight area in metres,
``[[x_min, x_max], [y_min, y_max]]`` or a half-width ``h`` for +-h on both axes: the walls the
MAV collides with, its reset area and the fence. Without it the scene flies inside the motion
config's x and y ranges (the thesis's +-15 m).

Like a procedural family's, the photo is fenced off at its walls by default
(:func:`~safeland.sim.scenes.fence_off`; at +-``SceneConfig.fence`` for a scene without walls
of its own): ground beyond them is drawn dimmed behind a fence line and is unsafe.
``SceneConfig.fence = None`` keeps the photo and its mask as they are.

Any problem (an unreadable file, sizes that differ, a class without a mapping, no metres)
raises :class:`~safeland.config.ConfigError` naming the file.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from typing import Any

import numpy as np

from safeland.config import (
    ConfigError,
    SceneConfig,
    read_user_document,
)
from safeland.sim.scene import Scene, check_walls

__all__ = ["load_file_scene", "read_scene_file", "read_classes", "DESCRIPTOR_SUFFIXES"]

DESCRIPTOR_SUFFIXES = (".json", ".yaml", ".yml")
"""File name endings of scene files."""

_FIELDS = ("image", "safe_mask", "labels", "classes", "metres")
_KEYS = (*_FIELDS, "walls")
"""Keys of a scene file: the file-scene fields of SceneConfig, and the scene's walls."""


def _pillow():
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - depends on the installation
        raise ImportError(
            "scenes from image files need Pillow: pip install 'safeland[scenes]'"
        ) from None
    return Image


IMAGE_FORMATS = ("PNG", "JPEG", "TIFF")
"""The Pillow formats a file scene's images are decoded as, whatever their names say: other
decoders are not run on them (Pillow's EPS reader, for one, runs Ghostscript)."""


def _read_image(path: str, what: str, max_pixels: int):
    """The image at ``path`` (one of :data:`IMAGE_FORMATS`), refused before decoding when its
    header announces more than ``max_pixels`` pixels (:attr:`SceneConfig.max_image_pixels`)."""
    Image = _pillow()
    if not os.path.isfile(path):
        raise ConfigError(f"{what} file {path!r} does not exist")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # checked below
            with Image.open(path, formats=IMAGE_FORMATS) as im:  # reads the header only
                width, height = im.size
                if width * height > max_pixels:
                    raise ConfigError(
                        f"{what} file {path!r} is {width} x {height} pixels, more than "
                        f"SceneConfig.max_image_pixels = {max_pixels}"
                    )
                im.load()
                return im.copy()
    except ConfigError:
        raise
    except Image.DecompressionBombError as exc:
        raise ConfigError(
            f"{what} file {path!r}: {exc} (and more than SceneConfig.max_image_pixels = "
            f"{max_pixels})"
        ) from None
    except Exception as exc:  # Pillow raises several types for bad files
        raise ConfigError(
            f"{what} file {path!r} is not a readable image ({', '.join(IMAGE_FORMATS[:-1])} "
            f"or {IMAGE_FORMATS[-1]}): {exc}"
        ) from None


def read_scene_file(path: str) -> dict[str, Any]:
    """The keys of a scene file, paths resolved against its folder, ``walls`` checked."""
    data = read_user_document(path, "scene", "safeland[scenes]")
    if not isinstance(data, dict):
        raise ConfigError(f"scene file {path!r} must hold a mapping of {list(_KEYS)}")
    unknown = sorted(set(data) - set(_KEYS))
    if unknown:
        raise ConfigError(
            f"scene file {path!r} has unknown key(s) {unknown}; keys are {list(_KEYS)}"
        )
    base = os.path.dirname(os.path.abspath(path))
    out = dict(data)
    for key in ("image", "safe_mask", "labels", "classes"):
        if out.get(key) is not None:
            full = os.path.normpath(os.path.join(base, str(out[key])))
            if not isinstance(out[key], str) or os.path.commonpath([base, full]) != base:
                raise ConfigError(
                    f"scene file {path!r}: {key!r} must be a path inside the scene file's "
                    f"folder {base!r}, got {out[key]!r}"
                )
            out[key] = full
    if out.get("metres") is not None:
        m = out["metres"]
        if isinstance(m, (int, float)) and not isinstance(m, bool):
            out["metres"] = (float(m), float(m))
        elif isinstance(m, list):
            out["metres"] = tuple(m)  # anything else: SceneConfig names it as it is
    if out.get("walls") is not None:
        out["walls"] = check_walls(out["walls"], f"scene file {path!r}: walls")
    return out


def _class_key(value: Any, path: str, name: str) -> int | tuple[int, int, int]:
    if isinstance(value, bool):
        raise ConfigError(f"classes file {path!r}: id of class {name!r} must not be a bool")
    if isinstance(value, int):
        return value
    if isinstance(value, str):
        s = value.strip()
        if s.startswith("#") and len(s) == 7:
            return tuple(int(s[i : i + 2], 16) for i in (1, 3, 5))  # type: ignore[return-value]
        try:
            return int(s)
        except ValueError:
            pass
    if isinstance(value, (list, tuple)) and len(value) == 3:
        return tuple(int(v) for v in value)  # type: ignore[return-value]
    raise ConfigError(
        f"classes file {path!r}: id of class {name!r} must be an integer, [r, g, b] or "
        f"'#rrggbb', got {value!r}"
    )


def read_classes(path: str) -> dict[int | tuple[int, int, int], bool]:
    """Class id -> safe from a classes file (either form of the module docstring)."""
    data = read_user_document(path, "classes", "safeland[scenes]")
    if not isinstance(data, dict) or not data:
        raise ConfigError(f"classes file {path!r} must map class ids to safe (true/false)")
    out: dict[int | tuple[int, int, int], bool] = {}
    for name, value in data.items():
        if isinstance(value, dict):
            if "id" not in value or "safe" not in value:
                raise ConfigError(
                    f"classes file {path!r}: class {name!r} needs 'id' and 'safe', got {value}"
                )
            key, safe = _class_key(value["id"], path, str(name)), value["safe"]
        else:
            key, safe = _class_key(name, path, str(name)), value
        if not isinstance(safe, bool):
            raise ConfigError(
                f"classes file {path!r}: 'safe' of class {name!r} must be true or false, "
                f"got {safe!r}"
            )
        out[key] = safe
    return out


def _safe_from_labels(labels_img, classes_path: str, labels_path: str) -> np.ndarray:
    mapping = read_classes(classes_path)
    rgb_keys = {k for k in mapping if isinstance(k, tuple)}
    if rgb_keys and len(rgb_keys) != len(mapping):
        raise ConfigError(f"classes file {classes_path!r} mixes integer and colour ids")
    # Ids in 4 bytes a pixel at most (not int64 copies): max_image_pixels bounds these arrays.
    if rgb_keys:
        arr = np.asarray(labels_img.convert("RGB"))
        ids = arr[..., 0].astype(np.uint32) << 16
        ids |= arr[..., 1].astype(np.uint32) << 8
        ids |= arr[..., 2]
        del arr
        table = {(r << 16) | (g << 8) | b: s for (r, g, b), s in mapping.items()}  # type: ignore[misc]
    else:
        if labels_img.mode in ("RGB", "RGBA"):
            raise ConfigError(
                f"labels file {labels_path!r} is a colour image; give its classes as "
                f"[r, g, b] or '#rrggbb' ids in {classes_path!r}"
            )
        ids = np.asarray(labels_img)
        if ids.dtype.kind not in "ui":  # a bilevel or float image
            ids = ids.astype(np.int64)
        table = dict(mapping)  # type: ignore[arg-type]
    values = np.unique(ids)
    unknown = [int(v) for v in values if int(v) not in table]
    if unknown:
        shown = [f"#{v:06x}" if rgb_keys else str(v) for v in unknown[:8]] + (
            ["..."] if len(unknown) > 8 else []
        )
        raise ConfigError(
            f"labels file {labels_path!r} holds class id(s) {', '.join(shown)} that "
            f"classes file {classes_path!r} does not map to safe or unsafe"
        )
    return np.isin(ids, [v for v in values if table[int(v)]])


def load_file_scene(config: SceneConfig) -> Scene:
    """The scene of a ``file`` :class:`SceneConfig`, or of the scene file ``config.name``."""
    if not config.name.lower().endswith(DESCRIPTOR_SUFFIXES):
        return _load(config, os.path.basename(config.image or "file"))
    fields = read_scene_file(config.name)
    walls = fields.pop("walls", None)
    try:
        return _load(dataclasses.replace(config, **fields), config.name, walls)
    except ConfigError as exc:
        raise ConfigError(f"scene file {config.name!r}: {exc}") from None


def _load(cfg: SceneConfig, name: str, walls=None) -> Scene:
    if not cfg.image:
        raise ConfigError(
            f"a file scene needs SceneConfig.image (the orthophoto), got {cfg.image!r}"
        )
    if cfg.metres is None:
        raise ConfigError(
            f"file scene {cfg.image!r} needs its ground size: SceneConfig.metres = "
            f"(width, height) in metres"
        )
    if (cfg.safe_mask is None) == (cfg.labels is None):
        raise ConfigError(
            f"file scene {cfg.image!r} needs exactly one of SceneConfig.safe_mask or "
            f"SceneConfig.labels (+ classes), got safe_mask={cfg.safe_mask!r}, "
            f"labels={cfg.labels!r}"
        )
    photo = _read_image(cfg.image, "image", cfg.max_image_pixels)
    texture = np.asarray(photo.convert("RGB"), dtype=np.uint8)
    other_path = cfg.safe_mask or cfg.labels
    other = _read_image(
        other_path, "safe_mask" if cfg.safe_mask else "labels", cfg.max_image_pixels
    )
    if other.size != photo.size:
        raise ConfigError(
            f"{'safe_mask' if cfg.safe_mask else 'labels'} file {other_path!r} is "
            f"{other.size[0]} x {other.size[1]} pixels but image file {cfg.image!r} is "
            f"{photo.size[0]} x {photo.size[1]}; they must be the same size"
        )
    if cfg.safe_mask:
        safe = np.asarray(other.convert("L"), dtype=np.uint8) >= 128
    else:
        if not cfg.classes:
            raise ConfigError(
                f"labels file {cfg.labels!r} needs SceneConfig.classes, a JSON/YAML file "
                f"mapping its class ids to safe or unsafe"
            )
        safe = _safe_from_labels(other, cfg.classes, cfg.labels)
    w, h = cfg.metres
    check_square_texels(cfg.metres, photo.size, cfg.image)
    extent = (-w / 2.0, w / 2.0, -h / 2.0, h / 2.0)
    if walls is not None:
        problem = outside(walls, extent, "walls", cfg.image)
        if problem:
            raise ConfigError(f"{problem}; a scene's walls must lie inside it")
    elif cfg.fence is not None:
        problem = outside(check_walls(cfg.fence, "fence"), extent, "the flight area at "
                          "SceneConfig.fence", cfg.image)  # fmt: skip
        if problem:
            warnings.warn(f"{problem}: a MAV there flies over ground the photo does not show "
                          "(give the scene file its walls, or check its metres)",
                          stacklevel=3)  # fmt: skip
    if cfg.fence is not None:
        texture, safe = _fenced(texture, safe, extent, walls or check_walls(cfg.fence, "fence"))
    return Scene(texture=texture, safe=safe, extent=extent, name=name, walls=walls)


def check_square_texels(metres: tuple[float, float], pixels: tuple[int, int], image) -> None:
    """ConfigError unless ``metres`` (width, height) over ``pixels`` (width, height) gives
    square texels (within 0.1 %): the camera and the touchdown footprint measure the ground
    in one texel size."""
    (w, h), (px, py) = metres, pixels
    tx, ty = w / px, h / py
    if abs(tx - ty) > 1e-3 * max(tx, ty):
        raise ConfigError(
            f"file scene {image!r}: SceneConfig.metres = [{w:g}, {h:g}] over its {px} x {py} "
            f"pixels gives texels of {tx:.4g} x {ty:.4g} m; they must be square, e.g. metres "
            f"= [{w:g}, {w * py / px:.6g}] ({tx:.4g} m a pixel)"
        )


def outside(walls: tuple[float, float, float, float], extent, what: str, image) -> str | None:
    """What is wrong when the flight area ``walls`` reaches past the photo's ``extent`` (both
    ``(x_min, x_max, y_min, y_max)`` in metres), else None."""
    x0, x1, y0, y1 = walls
    e0, e1, f0, f1 = extent
    if x0 >= e0 and x1 <= e1 and y0 >= f0 and y1 <= f1:
        return None
    return (
        f"file scene {image!r}: {what} [[{x0:g}, {x1:g}], [{y0:g}, {y1:g}]] m reaches past "
        f"the photo's ground [[{e0:g}, {e1:g}], [{f0:g}, {f1:g}]] m (SceneConfig.metres, "
        f"centred on the origin)"
    )


def _fenced(texture: np.ndarray, safe: np.ndarray, extent, walls) -> tuple[np.ndarray, np.ndarray]:
    """The photo fenced off at ``walls`` by the families' :func:`fence_off`."""
    from safeland.sim.scenes import fence_off

    x0, x1, y0, y1 = extent
    h, w = safe.shape
    xs = (x0 + (np.arange(w) + 0.5) * (x1 - x0) / w)[None, :]
    ys = (y1 - (np.arange(h) + 0.5) * (y1 - y0) / h)[:, None]
    rgb, safe = fence_off(texture.astype(np.float32), safe, xs, ys, walls)
    return np.clip(np.rint(rgb), 0, 255).astype(np.uint8), safe
