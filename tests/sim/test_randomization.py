"""Domain randomisation of camera images."""

import numpy as np
import pytest

from safeland.config import ConfigError, EnvConfig, RandomizationConfig
from safeland.sim.randomization import (
    gaussian_kernel,
    randomize_images,
    sample_episode_randomization,
    sample_episode_tone,
    tone_factors,
    tone_images,
)


def _flat(k=2, value=100):
    return np.full((k, 3, 16, 16), value, np.uint8)


def test_identity_when_all_off():
    img = np.random.default_rng(0).integers(0, 256, (3, 3, 8, 8), dtype=np.uint8)
    out = randomize_images(img, np.ones((3, 3)), np.zeros(3), 0.0, np.zeros(3, np.uint64),
                           np.zeros(3))  # fmt: skip
    assert np.array_equal(out, img)


def test_gain_scales_channels_and_clips():
    out = randomize_images(_flat(1), np.array([[2.0, 0.5, 3.0]]), np.zeros(1), 0.0,
                           np.zeros(1, np.uint64), np.zeros(1))  # fmt: skip
    assert (out[0, 0] == 200).all() and (out[0, 1] == 50).all() and (out[0, 2] == 255).all()


def test_noise_statistics_and_determinism():
    img = _flat(2)
    key = np.array([1, 2], np.uint64)
    a = randomize_images(img, np.ones((2, 3)), np.zeros(2), 8.0, key, np.array([0, 0]))
    b = randomize_images(img, np.ones((2, 3)), np.zeros(2), 8.0, key, np.array([0, 0]))
    c = randomize_images(img, np.ones((2, 3)), np.zeros(2), 8.0, key, np.array([1, 1]))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)  # a new frame gets new noise
    assert not np.array_equal(a[0], a[1])  # another episode key, other noise
    d = a.astype(float) - 100
    assert abs(d.mean()) < 0.5 and abs(d.std() - 8.0) < 0.5


def test_blur_preserves_mean_and_smooths_an_edge():
    img = _flat(1, 0)
    img[..., 8:] = 200
    out = randomize_images(img, np.ones((1, 3)), np.array([2.0]), 0.0, np.zeros(1, np.uint64),
                           np.zeros(1))  # fmt: skip
    row = out[0, 0, 5].astype(int)
    assert row[0] == 0 and row[-1] == 200 and 0 < row[7] < 100 < row[8] < 200
    assert abs(out.mean() - img.mean()) < 1.0
    k = gaussian_kernel(2.0)
    assert len(k) == 13 and abs(k.sum() - 1) < 1e-6


def test_episode_draws_follow_config_ranges():
    cfg = RandomizationConfig(exposure=1.0, colour=0.2, blur=2.0)
    rng = np.random.default_rng(0)
    draws = [sample_episode_randomization(rng, cfg) for _ in range(500)]
    gains = np.array([g for g, _, _ in draws])
    sigmas = np.array([s for _, s, _ in draws])
    assert gains.min() >= 0.5 * 0.8 - 1e-6 and gains.max() <= 2.0 * 1.2 + 1e-6
    assert sigmas.min() >= 0 and sigmas.max() <= 2.0 and sigmas.mean() == pytest.approx(1, 0.1)


def test_tone_curve_saturation_and_contrast():
    img = np.random.default_rng(0).integers(0, 256, (2, 3, 8, 8), dtype=np.uint8)
    assert np.array_equal(tone_images(img, np.ones((2, 3))), img)  # all factors 1
    grey = np.full((1, 3, 4, 4), 64, np.uint8)
    assert (tone_images(grey, [[0.5, 1.0, 1.0]]) == 128).all()  # (64/255)**0.5 * 255
    colour = np.zeros((1, 3, 4, 4), np.uint8)
    colour[0, 0] = 200
    flat = tone_images(colour, [[1.0, 0.0, 1.0]])  # no saturation: each pixel its grey
    assert (flat == 67).all()
    edge = np.zeros((1, 3, 4, 4), np.uint8)
    edge[..., 2:] = 200
    low = tone_images(edge, [[1.0, 1.0, 0.5]]).astype(int)
    assert low[..., :2].max() == 50 and low[..., 2:].min() == 150  # halfway to the mean
    cfg = RandomizationConfig(gamma=0.5, saturation=0.4, contrast=0.2)
    f = tone_factors(np.array([[1.0, -1.0, 0.5]]), cfg)[0]
    assert f.tolist() == pytest.approx([2**0.5, 0.6, 1.1])
    draws = np.array([sample_episode_tone(np.random.default_rng(s), cfg) for s in range(300)])
    assert draws[:, 0].min() >= 2**-0.5 and draws[:, 0].max() <= 2**0.5
    assert draws[:, 1].min() >= 0.6 and draws[:, 2].max() <= 1.2
    rng = np.random.default_rng(1)
    assert sample_episode_tone(rng, RandomizationConfig(noise=2.0)).tolist() == [1, 1, 1]
    assert rng.uniform() == np.random.default_rng(1).uniform()  # nothing drawn when off
    assert cfg.enabled and cfg.tone_enabled and not RandomizationConfig(blur=1).tone_enabled
    with pytest.raises(ConfigError, match="RandomizationConfig.gamma"):
        RandomizationConfig(gamma=3.0)


def test_config_off_by_default_and_validated():
    assert not EnvConfig().randomize.enabled
    assert EnvConfig().replace(randomize__noise=3.0).randomize.enabled
    with pytest.raises(ConfigError, match="RandomizationConfig.blur"):
        RandomizationConfig(blur=-1)
    cfg = EnvConfig().replace(randomize__exposure=0.5)
    assert EnvConfig.from_dict(cfg.to_dict()) == cfg


def test_cast_shadows_darken_soft_blobs_bluish_and_only_the_chosen_frames():
    from safeland.sim.randomization import cast_shadows

    image = np.full((40, 3, 64, 64), 200, np.uint8)
    shade = cast_shadows(image, np.random.default_rng(0), share=0.5)
    hit = shade.reshape(40, -1).max(axis=1) > 0
    assert 10 < hit.sum() < 30  # about half the frames
    assert (image[~hit] == 200).all()  # the others untouched
    covered = (shade[hit] > 0.5).reshape(hit.sum(), -1).mean(axis=1)
    assert covered.min() > 0.1 and covered.max() < 0.7  # coverage drawn in [0.2, 0.6]
    soft = (shade[hit] > 0.05) & (shade[hit] < 0.95)
    assert soft.any()  # soft edges, not a hard cut
    full = shade > 0.99
    r, g, b = (image[:, c][full] for c in range(3))
    assert (r == g).all() and (b > r).all() and r.max() <= 91  # keeps 15-45 %, blue more
    nothing = np.full((4, 3, 8, 8), 9, np.uint8)
    assert not cast_shadows(nothing, np.random.default_rng(0), share=0.0).any()
    assert (nothing == 9).all()
