import math

import numpy as np
import pytest

from safeland.config import WIND_PRESETS, ConfigError, WindConfig, wind_preset
from safeland.sim.randomization import counter_normals
from safeland.sim.wind import gust_std, ou_decay, ou_step, sample_episode_wind


def test_ou_step_by_hand():
    g = ou_step(
        np.array([[1.0, 0.0, -1.0]]), np.array([[0.5, 1.0, 0.0]]), 0.8, np.array([2.0, 2.0, 1.0])
    )
    s = math.sqrt(1 - 0.64)
    np.testing.assert_allclose(g, [[0.8 + 2 * s * 0.5, 2 * s, -0.8]])
    assert ou_decay(0.1, 2.0) == pytest.approx(math.exp(-0.05))


def test_gusts_are_stationary_with_their_standard_deviation_and_correlation():
    wind = WIND_PRESETS["breeze"]
    std, decay = gust_std(wind), ou_decay(0.1, wind.gust_time_constant)
    n = 4000
    keys = np.arange(n, dtype=np.uint64) * np.uint64(7919) + np.uint64(1)
    g = std * counter_normals(keys, np.zeros(n, np.int64), 3)
    first = g.copy()
    for k in range(1, 21):  # 2 s = one correlation time
        g = ou_step(g, counter_normals(keys, np.full(n, k), 3), decay, std)
    np.testing.assert_allclose(g.std(axis=0), std, rtol=0.06)
    corr = np.mean(first[:, 0] * g[:, 0]) / std[0] ** 2
    assert corr == pytest.approx(math.exp(-1.0), abs=0.05)


def test_counter_normals_depend_only_on_key_and_counter():
    keys = np.array([3, 99, 3], dtype=np.uint64)
    a = counter_normals(keys, np.array([0, 5, 0]), 3)
    np.testing.assert_array_equal(a[0], a[2])
    np.testing.assert_array_equal(a[1], counter_normals(keys[1:2], np.array([5]), 3)[0])
    assert not np.array_equal(a[0], counter_normals(keys[:1], np.array([1]), 3)[0])


def test_episode_wind_is_horizontal_within_its_bound_and_draws_three_numbers():
    wind = WindConfig(max_steady_speed=3.0)
    rng = np.random.default_rng(0)
    speeds = []
    for _ in range(200):
        steady, _ = sample_episode_wind(rng, wind)
        assert steady[2] == 0.0
        speeds.append(math.hypot(steady[0], steady[1]))
    assert 0.0 <= min(speeds) and max(speeds) <= 3.0 and max(speeds) > 2.5
    a, b = np.random.default_rng(1), np.random.default_rng(1)
    sample_episode_wind(a, WindConfig())
    b.uniform(0, 1, 2), b.integers(0, 2**63, dtype=np.int64)
    assert a.random() == b.random()


def test_wind_presets_and_errors():
    assert not WindConfig().enabled and WIND_PRESETS["breeze"].enabled
    assert wind_preset("calm") == WindConfig()
    with pytest.raises(ConfigError, match="wind preset must be one of"):
        wind_preset("storm")
    with pytest.raises(ConfigError, match="WindConfig.gust_std"):
        WindConfig(gust_std=-1.0)
    with pytest.raises(ConfigError, match="WindConfig.gust_time_constant"):
        WindConfig(gust_time_constant=0.0)
