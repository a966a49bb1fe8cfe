"""A learned landing-site detector: a network that segments safe ground in camera views.

The simulator knows the safe mask of every view; the thesis's agent could not use it
(thesis 1.1: the landing site is never given), but training may, as long as what is deployed
sees images and altitude only. :class:`SafeGroundNet` is trained by supervised learning on
views rendered from training scenes at random poses, with domain randomisation, to predict
the safe fraction of each 4 x 4-pixel cell of the view. It then serves two agents:

- ``explicit-learned`` (:class:`safeland.agents.explicit_learned.ExplicitLearnedAgent`): the
  explicit-lsd planner (Forster et al., thesis 1.2) on the predicted mask instead of the
  ground truth: the fair form of the thesis's "explicit" alternative (same inputs as a
  learned policy);
- a frozen image encoder for PPO (:class:`safeland.train.extractors.SegmenterFeatures`), so
  that reinforcement learning only learns where to fly on top of a detector that was
  learned from dense supervision.

The network and its file format live in :mod:`safeland.agents.detector` (agents load it);
this module samples views and trains it.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch  # noqa: E402 - importing the detector above already named the missing extra
from torch import nn

from safeland.agents.detector import (
    CELL,
    SEGMENTER_FORMAT,
    SafeGroundNet,
    SegmenterArch,
    SegmenterFileError,
    file_sha256,
    load_segmenter,
    save_segmenter,
)
from safeland.config import CameraConfig, ConfigError, MotionConfig, RandomizationConfig

__all__ = [
    "SEGMENTER_FORMAT",
    "SegmenterArch",
    "SegmenterTraining",
    "SafeGroundNet",
    "sample_views",
    "sample_poses",
    "cell_targets",
    "train_segmenter",
    "evaluate_segmenter",
    "save_segmenter",
    "load_segmenter",
    "SegmenterFileError",
    "file_sha256",
    "CELL",
]


@dataclass(frozen=True)
class SegmenterTraining:
    """How :func:`train_segmenter` trains: defaults measured on the 2-core machine (README)."""

    steps: int = 3000
    """Gradient steps; each sees a fresh batch of rendered views."""
    batch_size: int = 128
    learning_rate: float = 2e-3
    """Adam's learning rate at step 0, decaying linearly to 5 % of it at the last step."""
    low_share: float = 0.3
    """Share of views drawn at low altitude (log-uniform between the touchdown height and the
    bottom of the reset range), where the last corrections before touchdown are made."""
    augment: RandomizationConfig = RandomizationConfig(
        exposure=0.7, colour=0.2, noise=6.0, blur=1.2
    )
    """Per-view domain randomisation (exposure, colour gains, blur, noise), stronger than any
    evaluation setting, so the detector does not key on one palette."""
    shadows: float = 0.0
    """Share of views given a cast shadow before the randomisation
    (:func:`~safeland.sim.randomization.cast_shadows`): soft blobs that darken the ground
    without changing its safety, so that shade alone does not read as unsafe."""
    shadow_light: tuple[float, float] = (0.15, 0.45)
    """Range of the share of the light a cast shadow keeps (of red and green; blue keeps
    more), drawn per view: in clear weather shade is lit by the sky alone, a fraction of
    full sun."""
    grain: float = 0.0
    """Largest amplitude of a fine texture of light given to every view before the
    randomisation (:func:`~safeland.sim.randomization.add_grain`: each pixel's light times
    ``exp(a f)``, ``a`` drawn per view in ``[0, grain]``); 0 draws nothing. Real ground at
    a few centimetres per pixel is grainier than the families' safe ground, whose texture
    is smooth beside their rubble, rocks and crops."""
    threads: int = 1
    """torch threads while training (the renderer runs on one numba thread: its idle OpenMP
    workers spin and starve torch's; measured on the shared 2-core machine, one torch thread
    stepped 3.5x faster than two)."""
    prefetch: bool = True
    """Render and randomise the next batch on a second thread while torch trains on this
    one (the renderer's kernels release the GIL). The batches, and so the network, are the
    same either way: one generator draws them in the same order."""

    def __post_init__(self) -> None:
        for name in ("steps", "batch_size", "threads"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(
                    f"SegmenterTraining.{name} must be an integer >= 1, got {value!r}"
                )
        if self.batch_size > 4096:
            raise ConfigError(
                f"SegmenterTraining.batch_size must be <= 4096, got {self.batch_size!r}"
            )
        if not (math.isfinite(self.learning_rate) and self.learning_rate > 0):
            raise ConfigError(
                f"SegmenterTraining.learning_rate must be a finite number > 0, "
                f"got {self.learning_rate!r}"
            )
        if not isinstance(self.prefetch, bool):
            raise ConfigError(
                f"SegmenterTraining.prefetch must be true or false, got {self.prefetch!r}"
            )
        g = self.grain
        if isinstance(g, bool) or not isinstance(g, (int, float)) or not (0.0 <= g <= 1.0):
            raise ConfigError(f"SegmenterTraining.grain must be in [0, 1], got {g!r}")
        for name in ("low_share", "shadows"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not (0.0 <= value <= 1.0)
            ):
                raise ConfigError(f"SegmenterTraining.{name} must be in [0, 1], got {value!r}")
        light = self.shadow_light
        if not (
            isinstance(light, tuple)
            and len(light) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in light)
            and 0.0 < light[0] <= light[1] <= 1.0
        ):
            raise ConfigError(
                f"SegmenterTraining.shadow_light must be two numbers 0 < low <= high <= 1, "
                f"got {light!r}"
            )


def cell_targets(safe: np.ndarray) -> np.ndarray:
    """Safe fraction of each 4 x 4-pixel cell, ``(N, H, W)`` -> ``(N, H/4, W/4)`` float32:
    the segmenter's target (the mean of the area-averaged pixel mask, so cells on an edge
    get the share of safe ground they hold)."""
    n, h, w = safe.shape
    if h % CELL or w % CELL:
        raise ConfigError(f"camera height and width must be multiples of {CELL}, got {h} x {w}")
    blocks = safe.reshape(n, h // CELL, CELL, w // CELL, CELL)
    return blocks.mean(axis=(2, 4), dtype=np.float32)


def sample_poses(
    rng: np.random.Generator, n: int, motion: MotionConfig, touchdown: float, low_share: float
) -> tuple[np.ndarray, np.ndarray]:
    """Poses a MAV flies at: x, y in the walls, z from the reset range or (``low_share`` of
    them) log-uniform between the touchdown height and the reset range's bottom."""
    pos = np.empty((n, 3))
    pos[:, 0] = rng.uniform(*motion.x_range, n)
    pos[:, 1] = rng.uniform(*motion.y_range, n)
    high = rng.uniform(*motion.z_range, n)
    lo, hi = math.log(touchdown), math.log(motion.z_range[0])
    low = np.exp(rng.uniform(lo, hi, n))
    pos[:, 2] = np.where(rng.random(n) < low_share, low, high)
    yaw = rng.uniform(0.0, 2.0 * math.pi, n)
    return pos, yaw


def sample_views(
    scenes: Any,
    n: int,
    rng: np.random.Generator,
    camera: CameraConfig,
    motion: MotionConfig,
    touchdown: float = 0.6,
    low_share: float = 0.3,
    augment: RandomizationConfig | None = None,
    shadows: float = 0.0,
    shadow_light: tuple[float, float] = (0.15, 0.45),
    grain: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` rendered views of ``scenes`` (a sequence of :class:`~safeland.sim.scene.Scene`)
    at random poses: ``image`` ``(n, 3, H, W)`` uint8 (``shadows`` of them shaded, keeping
    ``shadow_light`` of the light, all given a grain of amplitude up to ``grain``, then all
    randomised by ``augment``),
    ``altitude`` ``(n,)`` float32 and the per-cell safe fraction ``(n, H/4, W/4)``."""
    from safeland.sim.camera import render
    from safeland.sim.randomization import (
        add_grain,
        cast_shadows,
        randomize_images,
        sample_episode_randomization,
        tone_factors,
        tone_images,
    )

    pick = rng.integers(0, len(scenes), n)
    pos, yaw = sample_poses(rng, n, motion, touchdown, low_share)
    image = np.empty((n, 3, camera.height, camera.width), dtype=np.uint8)
    safe = np.empty((n, camera.height, camera.width), dtype=np.float32)
    for k in np.unique(pick):
        rows = np.flatnonzero(pick == k)
        im, sf = render(scenes[int(k)], pos, yaw, camera, index=rows)
        image[rows] = im
        safe[rows] = sf
    if shadows > 0.0:
        cast_shadows(image, rng, shadows, light=shadow_light)
    if grain > 0.0:
        add_grain(image, rng, grain)
    if augment is not None and augment.enabled:
        draws = [sample_episode_randomization(rng, augment) for _ in range(n)]
        gain = np.stack([d[0] for d in draws])
        sigma = np.array([d[1] for d in draws], dtype=np.float64)
        key = np.array([d[2] for d in draws], dtype=np.uint64)
        randomize_images(image, gain, sigma, augment.noise, key, np.zeros(n, np.int64), out=image)
        if augment.tone_enabled:
            tone_images(image, tone_factors(rng.uniform(-1.0, 1.0, (n, 3)), augment), out=image)
    return image, pos[:, 2].astype(np.float32), cell_targets(safe)


def _progress(step: int, total: int, loss: float, t0: float) -> None:
    if not sys.stderr.isatty() and step % max(total // 20, 1) and step != total:
        return
    rate = step / max(time.perf_counter() - t0, 1e-9)
    eta = (total - step) / max(rate, 1e-9)
    end = "\n" if step == total or not sys.stderr.isatty() else "\r"
    print(
        f"train-segmenter {step}/{total} steps  loss {loss:.4f}  {rate:.1f} steps/s  "
        f"eta {eta:.0f} s",
        end=end,
        file=sys.stderr,
        flush=True,
    )


def _batches(draw: Any, steps: int, prefetch: bool) -> Any:
    """``steps`` results of ``draw()``, in order; with ``prefetch`` the next one is drawn on a
    worker thread while the caller uses this one."""
    if not prefetch:
        for _ in range(steps):
            yield draw()
        return
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(1, thread_name_prefix="segmenter-views") as pool:
        ahead = pool.submit(draw)
        for step in range(steps):
            batch = ahead.result()
            if step + 1 < steps:
                ahead = pool.submit(draw)
            yield batch


def train_segmenter(
    scenes: Any,
    camera: CameraConfig | None = None,
    motion: MotionConfig | None = None,
    arch: SegmenterArch | None = None,
    training: SegmenterTraining | None = None,
    seed: int = 0,
    progress: bool = True,
) -> tuple[SafeGroundNet, dict[str, Any]]:
    """Train a :class:`SafeGroundNet` on fresh views of ``scenes`` every step; returns the
    network and a record of the run (steps, wall time, final loss)."""
    camera = camera or CameraConfig()
    motion = motion or MotionConfig()
    training = training or SegmenterTraining()
    arch = arch or SegmenterArch(ceiling=float(motion.ceiling))
    torch.manual_seed(seed)
    torch.set_num_threads(training.threads)
    torch.set_flush_denormal(True)
    import numba

    numba.set_num_threads(1)
    rng = np.random.default_rng((int(seed), 7))
    net = SafeGroundNet(arch)
    opt = torch.optim.Adam(net.parameters(), lr=training.learning_rate)
    sched = torch.optim.lr_scheduler.LambdaLR(
        opt, lambda s: 1.0 - 0.95 * s / max(training.steps - 1, 1)
    )
    loss_fn = nn.BCEWithLogitsLoss()
    t0 = time.perf_counter()
    smooth = float("nan")

    def draw() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        numba.set_num_threads(1)  # numba's thread count is per calling thread
        return sample_views(
            scenes, training.batch_size, rng, camera, motion,
            low_share=training.low_share, augment=training.augment, shadows=training.shadows,
            shadow_light=training.shadow_light, grain=training.grain,
        )  # fmt: skip

    for step, (image, z, target) in enumerate(_batches(draw, training.steps, training.prefetch), 1):
        logits = net(torch.from_numpy(image).float() / 255.0, torch.from_numpy(z))
        loss = loss_fn(logits, torch.from_numpy(target))
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched.step()
        value = float(loss.detach())
        smooth = value if math.isnan(smooth) else 0.98 * smooth + 0.02 * value
        if progress:
            _progress(step, training.steps, smooth, t0)
    wall = time.perf_counter() - t0
    record = {
        "steps": training.steps,
        "batch_size": training.batch_size,
        "views": training.steps * training.batch_size,
        "wall_s": round(wall, 1),
        "final_loss": round(smooth, 5),
        "training": {k: v for k, v in asdict(training).items() if k != "augment"},
        "augment": asdict(training.augment),
        "seed": int(seed),
    }
    return net, record


def evaluate_segmenter(
    net: SafeGroundNet,
    scenes: Any,
    views: int = 2048,
    seed: int = 1,
    camera: CameraConfig | None = None,
    motion: MotionConfig | None = None,
    low_share: float = 0.3,
) -> dict[str, float]:
    """Cell accuracy (prediction >= 0.5 vs target >= 0.5), mean absolute error of the cell
    fractions, and the error of the view's landable fraction l, on fresh un-augmented views."""
    camera = camera or CameraConfig()
    motion = motion or MotionConfig()
    rng = np.random.default_rng((int(seed), 11))
    correct = abs_err = l_err = 0.0
    cells = 0
    done = 0
    while done < views:
        n = min(512, views - done)
        image, z, target = sample_views(scenes, n, rng, camera, motion, low_share=low_share)
        p = net.predict_safe(image, z)
        correct += float(((p >= 0.5) == (target >= 0.5)).sum())
        abs_err += float(np.abs(p - target).sum())
        l_err += float(np.abs(p.mean(axis=(1, 2)) - target.mean(axis=(1, 2))).sum())
        cells += target.size
        done += n
    return {
        "views": views,
        "cell_accuracy": correct / cells,
        "cell_mae": abs_err / cells,
        "landable_fraction_mae": l_err / views,
    }
