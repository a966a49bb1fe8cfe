"""Real orthophoto scenes with safe masks, cut from the sample tiles DeepForest ships.

    pip download deepforest==2.1.0 --no-deps -d /tmp/df && unzip -q /tmp/df/*.whl -d /tmp/df
    python benchmarks/make_real_scenes.py --data /tmp/df/deepforest/data \\
        --out benchmarks/real_scenes

DeepForest (MIT licence) ships NEON airborne RGB orthophotos (public domain) at 10 cm ground
sampling with every tree crown boxed by hand, in Pascal VOC ``.xml`` files. A crown is no
place to land; the rest of these tiles is meadow, forest floor, sand or road, with the
trees' shadows on it (flat ground, safe). So a tile's safe mask is everything outside the
boxes. Fallen logs and shrubs are not boxed and count as safe: the masks are a lower bound
of what is unsafe.

Each tile is cut into 60 m x 60 m scenes (600 x 600 px; the 40 m OSBS tile stays whole),
the size of a thesis flight area with margin around the +-15 m walls. A scene is kept when
less than 90 % of the ground inside the walls is safe, so that where the MAV lands decides
the outcome (the rule is fixed before any agent flies them). Written per scene: ``NAME.jpg``
(JPEG quality 90), ``NAME-safe.png`` and ``NAME.json`` (``metres``), loadable as
``--scene benchmarks/real_scenes/NAME.json``. The scenes the project ships are this
script's output on DeepForest 2.1.0.
"""

from __future__ import annotations

import argparse
import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

TILES = (
    ("2019_YELL_2_528000_4978000_image_crop2", "yell-a", 600),
    ("2019_YELL_2_541000_4977000_image_crop", "yell-b", 600),
    ("OSBS_029", "osbs", 400),
)
"""(DeepForest sample, scene name prefix, scene size in pixels at 10 px/m)."""
WALLS_PX = 150
"""Half-width of the thesis's flight area (+-15 m) in pixels."""
MAX_SAFE_INSIDE = 0.9
MAX_XML_BYTES = 2_000_000


def crown_boxes(path: Path) -> list[tuple[int, int, int, int]]:
    """``(xmin, ymin, xmax, ymax)`` pixel boxes of a Pascal VOC annotation file."""
    if path.stat().st_size > MAX_XML_BYTES:
        raise SystemExit(f"{path}: larger than {MAX_XML_BYTES} bytes, not an annotation file")
    boxes = []
    for obj in ET.parse(path).getroot().iter("object"):
        box = obj.find("bndbox")
        boxes.append(tuple(int(float(box.find(k).text)) for k in ("xmin", "ymin", "xmax", "ymax")))
    return boxes


def safe_mask(shape: tuple[int, int], boxes) -> np.ndarray:
    """True outside every box (inclusive pixel bounds)."""
    safe = np.ones(shape, dtype=bool)
    for x0, y0, x1, y1 in boxes:
        safe[max(y0, 0) : y1 + 1, max(x0, 0) : x1 + 1] = False
    return safe


def main() -> None:
    from PIL import Image

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="DeepForest's deepforest/data folder")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for sample, prefix, n in TILES:
        image = np.asarray(Image.open(args.data / f"{sample}.png").convert("RGB"))
        safe = safe_mask(image.shape[:2], crown_boxes(args.data / f"{sample}.xml"))
        for r in range(image.shape[0] // n):
            for c in range(image.shape[1] // n):
                rows, cols = slice(r * n, (r + 1) * n), slice(c * n, (c + 1) * n)
                tile, mask = image[rows, cols], safe[rows, cols]
                mid = n // 2
                inside = mask[mid - WALLS_PX : mid + WALLS_PX, mid - WALLS_PX : mid + WALLS_PX]
                name = f"{prefix}-{r}{c}"
                kept = inside.mean() < MAX_SAFE_INSIDE
                print(f"{name}: {inside.mean():.0%} of the flight area safe, "
                      f"{'kept' if kept else 'left out'}")  # fmt: skip
                if not kept:
                    continue
                Image.fromarray(tile).save(args.out / f"{name}.jpg", quality=90)
                Image.fromarray(mask.astype(np.uint8) * 255).save(args.out / f"{name}-safe.png")
                descriptor = {"image": f"{name}.jpg", "safe_mask": f"{name}-safe.png",
                              "metres": [n / 10, n / 10]}  # fmt: skip
                (args.out / f"{name}.json").write_text(json.dumps(descriptor) + "\n")


if __name__ == "__main__":
    main()
