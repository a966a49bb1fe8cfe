"""Domain randomisation of camera images: exposure, colour shift, blur and sensor noise, then
a tone curve, saturation and contrast (:func:`tone_images`), and cast shadows for training a
detector (:func:`cast_shadows`).

:func:`sample_episode_randomization` draws one episode's exposure, colour gains, blur and
noise key from that env's generator; :func:`randomize_images` applies them to a batch of
rendered frames. The noise of a frame is a fixed function of the episode's key and the frame's
step count (a counter-based generator), so the batched env and ``N`` single envs agree bit for
bit without drawing from a generator every step.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from safeland.config import RandomizationConfig

__all__ = [
    "sample_episode_randomization",
    "sample_episode_tone",
    "tone_factors",
    "tone_images",
    "randomize_images",
    "gaussian_kernel",
    "counter_normals",
    "cast_shadows",
    "add_grain",
]


def sample_episode_randomization(
    rng: np.random.Generator, config: RandomizationConfig
) -> tuple[np.ndarray, float, np.uint64]:
    """One episode's channel gains ``(3,)`` (exposure x colour shift), blur sigma in pixels and
    noise key. Always draws the same five numbers from ``rng``, whatever is switched on."""
    e, c0, c1, c2, b = rng.uniform(-1.0, 1.0, 5)
    key = rng.integers(0, 2**63, dtype=np.int64)
    exposure = 2.0 ** (config.exposure * e)
    gain = exposure * (1.0 + config.colour * np.array([c0, c1, c2]))
    sigma = config.blur * (b + 1.0) / 2.0
    return gain.astype(np.float32), float(sigma), np.uint64(key)


def tone_factors(u: np.ndarray, config: RandomizationConfig) -> np.ndarray:
    """Tone draws ``u`` ``(K, 3)``, uniform in [-1, 1], as each frame's ``(gamma exponent,
    saturation factor, contrast factor)`` ``(K, 3)`` float64: ``2**(gamma u0)``,
    ``1 + saturation u1``, ``1 + contrast u2``."""
    u = np.asarray(u, dtype=np.float64).reshape(-1, 3)
    scale = np.array([config.saturation, config.contrast])
    return np.column_stack([2.0 ** (config.gamma * u[:, 0]), 1.0 + scale * u[:, 1:]])


def sample_episode_tone(rng: np.random.Generator, config: RandomizationConfig) -> np.ndarray:
    """One episode's :func:`tone_factors` ``(3,)``; draws three numbers from ``rng``, and only
    when ``config.tone_enabled`` (so that a config without them keeps its episodes)."""
    if not config.tone_enabled:
        return np.ones(3)
    return tone_factors(rng.uniform(-1.0, 1.0, 3), config)[0]


def tone_images(image: np.ndarray, tone: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``image`` ``(K, 3, H, W)`` uint8 through each frame's tone ``(K, 3)``
    (:func:`tone_factors`): scaled to 0..1 and raised to the power ``tone[:, 0]``, each
    pixel's departure from its grey (its channels' mean) scaled by ``tone[:, 1]``, the
    frame's departure from its mean by ``tone[:, 2]``; rounded and clipped to 0..255.
    ``out`` may be ``image`` itself."""
    k = image.shape[0]
    tone = np.asarray(tone, dtype=np.float64).reshape(k, 3)
    x = image.astype(np.float32) / 255.0
    x = x ** tone[:, 0].reshape(k, 1, 1, 1)
    grey = x.mean(axis=1, keepdims=True)
    x = grey + tone[:, 1].reshape(k, 1, 1, 1) * (x - grey)
    mean = x.mean(axis=(1, 2, 3), keepdims=True)
    x = mean + tone[:, 2].reshape(k, 1, 1, 1) * (x - mean)
    if out is None:
        out = np.empty_like(image)
    out[:] = np.clip(np.rint(x * 255.0), 0, 255).astype(np.uint8)
    return out


def gaussian_kernel(sigma: float) -> np.ndarray:
    """Normalised 1-D Gaussian taps of standard deviation ``sigma`` px, radius ceil(3 sigma);
    ``[1.0]`` for sigma below 0.1 px."""
    if sigma < 0.1:
        return np.ones(1, dtype=np.float32)
    r = int(math.ceil(3.0 * sigma))
    x = np.arange(-r, r + 1, dtype=np.float64)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    return (k / k.sum()).astype(np.float32)


@numba.njit(cache=True, inline="always")
def _splitmix64(x):
    x = x + np.uint64(0x9E3779B97F4A7C15)
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


@numba.njit(cache=True)
def _counter_normals_kernel(key, counter, out):
    inv32 = 1.0 / 4294967296.0
    two_pi = 2.0 * math.pi
    k, d = out.shape
    for j in range(k):
        seed = _splitmix64(key[j] ^ (np.uint64(counter[j]) * np.uint64(0xD1B54A32D192ED03)))
        for c in range(d):
            bits = _splitmix64(seed ^ (np.uint64(c + 1) * np.uint64(0x9E3779B97F4A7C15)))
            u1 = (np.float64(bits >> np.uint64(32)) + 0.5) * inv32
            u2 = (np.float64(bits & np.uint64(0xFFFFFFFF)) + 0.5) * inv32
            out[j, c] = math.sqrt(-2.0 * math.log(u1)) * math.cos(two_pi * u2)


def counter_normals(key: np.ndarray, counter: np.ndarray, count: int) -> np.ndarray:
    """Standard normals ``(K, count)`` that depend only on ``key[j]`` and ``counter[j]``
    (a counter-based generator: splitmix64 and Box-Muller, as the image noise draws), so that
    a batch and its rows drawn one by one agree bit for bit."""
    key = np.ascontiguousarray(key, dtype=np.uint64).reshape(-1)
    counter = np.ascontiguousarray(counter, dtype=np.int64).reshape(-1)
    out = np.empty((key.size, int(count)), dtype=np.float64)
    _counter_normals_kernel(key, counter, out)
    return out


@numba.njit(cache=True, parallel=True, nogil=True)
def _randomize_kernel(image, gain, taps, radius, noise_std, key, frame, out):
    k, channels, h, w = image.shape
    two_pi = 2.0 * math.pi
    inv32 = 1.0 / 4294967296.0
    for job in numba.prange(k * channels):
        j = job // channels
        c = job - j * channels
        r = radius[j]
        plane = image[j, c].astype(np.float32)
        if r > 0:
            tmp = np.empty((h, w), dtype=np.float32)
            for y in range(h):
                for x in range(w):
                    acc = np.float32(0.0)
                    for t in range(-r, r + 1):
                        xx = min(max(x + t, 0), w - 1)
                        acc += taps[j, t + r] * plane[y, xx]
                    tmp[y, x] = acc
            for y in range(h):
                for x in range(w):
                    acc = np.float32(0.0)
                    for t in range(-r, r + 1):
                        yy = min(max(y + t, 0), h - 1)
                        acc += taps[j, t + r] * tmp[yy, x]
                    plane[y, x] = acc
        g = gain[j, c]
        seed = _splitmix64(key[j] ^ (np.uint64(frame[j]) * np.uint64(0xD1B54A32D192ED03)))
        for y in range(h):
            for x in range(w):
                v = plane[y, x] * g
                if noise_std > 0.0:
                    pix = np.uint64((c * h + y) * w + x)
                    bits = _splitmix64(seed ^ (pix * np.uint64(0x9E3779B97F4A7C15)))
                    u1 = (np.float64(bits >> np.uint64(32)) + 0.5) * inv32
                    u2 = (np.float64(bits & np.uint64(0xFFFFFFFF)) + 0.5) * inv32
                    v += noise_std * math.sqrt(-2.0 * math.log(u1)) * math.cos(two_pi * u2)
                out[j, c, y, x] = np.uint8(min(max(v + 0.5, 0.0), 255.0))


def randomize_images(
    image: np.ndarray,
    gain: np.ndarray,
    blur_sigma: np.ndarray,
    noise_std: float,
    noise_key: np.ndarray,
    frame: np.ndarray,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Randomised copies of ``image`` ``(K, 3, H, W)`` uint8.

    Each frame ``j`` is blurred by a Gaussian of ``blur_sigma[j]`` px (edges repeated),
    scaled per channel by ``gain[j]`` ``(3,)``, and given Gaussian noise of ``noise_std``
    grey levels that depends only on ``noise_key[j]`` and ``frame[j]``; then rounded and
    clipped to 0..255. ``out`` may be ``image`` itself.
    """
    image = np.ascontiguousarray(image, dtype=np.uint8)
    k = image.shape[0]
    kernels = [gaussian_kernel(float(s)) for s in np.reshape(blur_sigma, k)]
    radius = np.array([len(t) // 2 for t in kernels], dtype=np.int64)
    taps = np.zeros((k, 2 * int(radius.max(initial=0)) + 1), dtype=np.float32)
    for j, t in enumerate(kernels):
        taps[j, : len(t)] = t
    if out is None:
        out = np.empty_like(image)
    _randomize_kernel(
        image,
        np.ascontiguousarray(gain, dtype=np.float32).reshape(k, 3),
        taps,
        radius,
        float(noise_std),
        np.ascontiguousarray(noise_key, dtype=np.uint64).reshape(k),
        np.ascontiguousarray(frame, dtype=np.int64).reshape(k),
        out,
    )
    return out


SHADOW_GRID = 5
"""Control points per side of a cast shadow's smooth random field: blobs of about a fifth
of the view."""


def _bilinear_weights(size: int, points: int) -> np.ndarray:
    """``(size, points)`` weights that interpolate ``points`` evenly spaced values to
    ``size`` pixel centres."""
    at = (np.arange(size) + 0.5) / size * (points - 1)
    lo = np.minimum(np.floor(at).astype(np.int64), points - 2)
    frac = at - lo
    weights = np.zeros((size, points))
    weights[np.arange(size), lo] = 1.0 - frac
    weights[np.arange(size), lo + 1] = frac
    return weights


def cast_shadows(
    image: np.ndarray,
    rng: np.random.Generator,
    share: float,
    coverage: tuple[float, float] = (0.2, 0.6),
    light: tuple[float, float] = (0.15, 0.45),
) -> np.ndarray:
    """Darken soft-edged random blobs of ``share`` of the frames ``image`` ``(N, 3, H, W)``
    uint8, in place, as the shadows of trees, buildings and clouds fall on ground without
    changing whether it is safe.

    Each chosen frame draws a smooth random field (:data:`SHADOW_GRID` x
    :data:`SHADOW_GRID` normals, bilinear), the share of the view it shades (``coverage``)
    and the share of the light the shade keeps (``light``, of red and green; blue keeps
    30 % of the rest more: in clear weather shade is lit by the blue sky alone). Returns
    the per-pixel shade ``(N, H, W)`` (0 unshaded, 1 fully). The mask and l stay as they
    are: a training-time augmentation.
    """
    n, _, h, w = image.shape
    shade = np.zeros((n, h, w))
    rows = np.flatnonzero(rng.random(n) < share)
    if rows.size == 0:
        return shade
    k = rows.size
    field = rng.standard_normal((k, SHADOW_GRID, SHADOW_GRID))
    field = _bilinear_weights(h, SHADOW_GRID) @ field @ _bilinear_weights(w, SHADOW_GRID).T
    field /= field.std(axis=(1, 2), keepdims=True) + 1e-9
    cover = rng.uniform(*coverage, k)
    ranked = np.sort(field.reshape(k, -1), axis=1)
    edge = ranked[np.arange(k), np.rint((1.0 - cover) * (h * w - 1)).astype(np.int64)]
    shade[rows] = np.clip((field - edge[:, None, None]) / 0.3 + 0.5, 0.0, 1.0)
    kept = rng.uniform(*light, k)
    kept_rgb = np.stack([kept, kept, kept + 0.3 * (1.0 - kept)], axis=1)  # (k, 3)
    factor = 1.0 - shade[rows][:, None] * (1.0 - kept_rgb[:, :, None, None])
    image[rows] = np.clip(np.rint(image[rows] * factor), 0, 255).astype(np.uint8)
    return shade


def add_grain(image: np.ndarray, rng: np.random.Generator, amplitude: float) -> np.ndarray:
    """Give the frames ``image`` ``(N, 3, H, W)`` uint8, in place, a fine texture of light:
    each pixel's three channels times ``exp(a * f)``, ``f`` a unit-variance normal field
    averaged over 3 x 3 pixels (grains of about two pixels) and ``a`` drawn per frame in
    ``[0, amplitude]``, as a ground of grass, litter and stones looks at a few centimetres
    per pixel. The colours and the mask stay as they are: a training-time augmentation.
    Returns the log factor ``(N, H, W)``."""
    n, _, h, w = image.shape
    a = rng.uniform(0.0, amplitude, n)
    field = rng.standard_normal((n, h + 2, w + 2))
    f = sum(field[:, i : i + h, j : j + w] for i in range(3) for j in range(3)) / 3.0
    log_factor = a[:, None, None] * f
    image[:] = np.clip(np.rint(image * np.exp(log_factor)[:, None]), 0, 255).astype(np.uint8)
    return log_factor
