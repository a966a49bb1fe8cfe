"""Engine images to safeland observations: decoding, cropping and resizing, safe masks.

Engines render at their own window resolution; the environment observes at
:class:`~safeland.config.CameraConfig` resolution. :func:`fit_to_camera` centre-crops an
engine image to the camera's aspect ratio and area-averages it down (or up) to the camera's
size, so the safe mask of an observation pixel is the fraction of engine pixels under it that
show a safe object.
"""

from __future__ import annotations

import io
import re

import numpy as np

__all__ = [
    "ImageDecodeError",
    "decode_png",
    "center_crop_to_aspect",
    "area_resize",
    "fit_to_camera",
    "color_mask",
    "parse_unreal_color",
]


_PNG_END = b"\x00\x00\x00\x00IEND\xaeB`\x82"  # the empty IEND chunk that ends every PNG


class ImageDecodeError(ValueError):
    """An engine sent bytes that are not a complete image of the expected kind."""


def decode_png(data: bytes, max_pixels: int | None = None) -> np.ndarray:
    """``(H, W, 3)`` uint8 RGB of PNG bytes (an alpha channel is dropped).

    Raises :class:`ImageDecodeError` for anything that is not a complete PNG, or whose
    header announces more than ``max_pixels`` pixels (checked before decoding: a small PNG
    can inflate to gigabytes).
    """
    if not isinstance(data, (bytes, bytearray)) or not data.startswith(b"\x89PNG\r\n\x1a\n"):
        head = data[:40] if isinstance(data, (bytes, bytearray, str)) else type(data).__name__
        raise ImageDecodeError(f"expected PNG bytes, got {head!r}")
    if not data.endswith(_PNG_END):
        raise ImageDecodeError(f"truncated PNG ({len(data)} bytes, no IEND chunk at the end)")
    from PIL import Image

    try:
        with Image.open(io.BytesIO(data)) as img:
            width, height = img.size
            if max_pixels is not None and width * height > max_pixels:
                raise ImageDecodeError(
                    f"PNG of {width} x {height} pixels, more than the {max_pixels} expected"
                )
            img.load()
            return np.asarray(img.convert("RGB"), dtype=np.uint8)
    except ImageDecodeError:
        raise
    except Exception as exc:  # PIL raises OSError, SyntaxError, ValueError, ...
        raise ImageDecodeError(f"truncated or corrupt PNG ({len(data)} bytes): {exc}") from None


def center_crop_to_aspect(image: np.ndarray, width: int, height: int) -> np.ndarray:
    """The largest centred window of ``image`` ``(H, W, ...)`` with aspect ``width:height``."""
    h, w = image.shape[:2]
    if w * height > h * width:  # too wide
        new_w = max(1, round(h * width / height))
        x0 = (w - new_w) // 2
        return image[:, x0 : x0 + new_w]
    if w * height < h * width:  # too tall
        new_h = max(1, round(w * height / width))
        y0 = (h - new_h) // 2
        return image[y0 : y0 + new_h]
    return image


def area_resize(image: np.ndarray, width: int, height: int) -> np.ndarray:
    """``image`` ``(H, W)`` or ``(H, W, C)`` area-averaged to ``(height, width[, C])`` float32.

    Integer shrink factors are exact block means; other sizes use Pillow's box filter.
    """
    img = np.asarray(image, dtype=np.float32)
    h, w = img.shape[:2]
    if (h, w) == (height, width):
        return img.copy()
    if h % height == 0 and w % width == 0:
        fy, fx = h // height, w // width
        shape = (height, fy, width, fx) + img.shape[2:]
        return img.reshape(shape).mean(axis=(1, 3), dtype=np.float64).astype(np.float32)
    from PIL import Image

    channels = [img] if img.ndim == 2 else [img[..., c] for c in range(img.shape[2])]
    out = [
        np.asarray(Image.fromarray(ch, mode="F").resize((width, height), Image.Resampling.BOX))
        for ch in channels
    ]
    return out[0] if img.ndim == 2 else np.stack(out, axis=-1)


def fit_to_camera(image: np.ndarray, width: int, height: int) -> np.ndarray:
    """Centre-crop ``image`` ``(H, W[, C])`` to ``width:height`` and area-resize it (float32).

    Cropping a wider engine window narrows the horizontal field of view: set the engine's
    window aspect ratio (and FOV) to the camera's to see exactly what the built-in camera sees.
    """
    return area_resize(center_crop_to_aspect(image, width, height), width, height)


def color_mask(rgb: np.ndarray, colors: list[tuple[int, int, int]], tolerance: int) -> np.ndarray:
    """``(H, W)`` bool: pixels within ``tolerance`` per channel of any of ``colors``.

    The thesis's code (gym-unrealcv ``get_mask``) matches the object-mask colour of the safe
    floor ``FloorGood`` within +-3 per channel.
    """
    rgb = np.asarray(rgb, dtype=np.int16)
    mask = np.zeros(rgb.shape[:2], dtype=bool)
    for color in colors:
        diff = np.abs(rgb - np.asarray(color, dtype=np.int16)[None, None, :])
        mask |= np.all(diff <= tolerance, axis=-1)
    return mask


_COLOR_RE = re.compile(r"\(\s*R\s*=\s*(\d+)\s*,\s*G\s*=\s*(\d+)\s*,\s*B\s*=\s*(\d+)")


def parse_unreal_color(reply: str) -> tuple[int, int, int]:
    """``(r, g, b)`` of an UnrealCV colour reply such as ``(R=12,G=200,B=34,A=255)``."""
    match = _COLOR_RE.search(reply) if isinstance(reply, str) else None
    if match is None:
        raise ValueError(f"expected an object colour like '(R=1,G=2,B=3,A=255)', got {reply!r}")
    return tuple(int(v) for v in match.groups())  # type: ignore[return-value]
