"""Property-based tests (hypothesis): any config value is accepted into a valid config or
refused with a ConfigError, never another error; any action sequence in a valid config
steps without NaN in observations or rewards and inside the spaces. (No subnormal floats are
drawn: training switches torch's flush-to-zero on for the whole process.)"""

from __future__ import annotations

import dataclasses
import functools
import json
import math

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from safeland.config import ConfigError, EnvConfig, field_types  # noqa: E402
from safeland.envs.vector import LandingVectorEnv  # noqa: E402
from safeland.sim.motion import NUM_ACTIONS  # noqa: E402

FIELDS = [
    (section.name, f.name)
    for section in dataclasses.fields(EnvConfig)
    for f in dataclasses.fields(field_types(EnvConfig)[section.name])
]
FLOAT = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=False)
ANY_VALUE = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**12), 10**12),
    FLOAT,
    st.text(max_size=6),
    st.lists(st.one_of(FLOAT, st.integers(-5, 5), st.text(max_size=2)), max_size=3),  # fmt: skip
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)


@settings(max_examples=50, deadline=None, database=None)
@given(st.lists(st.tuples(st.sampled_from(FIELDS), ANY_VALUE), min_size=1, max_size=3))
def test_any_config_value_is_accepted_valid_or_refused_with_a_config_error(changes):
    data: dict = {}
    for (section, name), value in changes:
        data.setdefault(section, {})[name] = value
    try:
        cfg = EnvConfig.from_dict(data)
    except ConfigError as exc:
        assert "\n" not in str(exc)
        return
    doc = cfg.to_dict()
    json.dumps(doc, allow_nan=False)  # strict JSON: no NaN or infinity got in
    assert EnvConfig.from_dict(json.loads(json.dumps(doc))) == cfg
    for section in dataclasses.fields(cfg):
        sub = getattr(cfg, section.name)
        for f in dataclasses.fields(sub):
            value = getattr(sub, f.name)
            hint = field_types(type(sub))[f.name]
            if hint is float:
                assert isinstance(value, float) and math.isfinite(value)
            if hint is bool:
                assert isinstance(value, bool)


VALID_CONFIG = st.fixed_dictionaries(
    {
        "camera__width": st.integers(8, 40),
        "camera__height": st.integers(8, 40),
        "camera__fov_deg": st.floats(20.0, 160.0, allow_subnormal=False),
        "motion__step": st.floats(0.05, 3.0, allow_subnormal=False),
        "motion__action_frame": st.sampled_from(["body", "world"]),
        "task__early_termination": st.booleans(),
        "task__max_steps": st.integers(1, 60),
        "reward__c_fov": st.floats(-1e3, 1e3, allow_subnormal=False),
        "reward__c_height": st.floats(-1e3, 1e3, allow_subnormal=False),
        "reward__c_step": st.floats(-1e3, 1e3, allow_subnormal=False),
        "randomize__noise": st.floats(0.0, 128.0, allow_subnormal=False),
        "randomize__exposure": st.floats(0.0, 4.0, allow_subnormal=False),
        "randomize__blur": st.floats(0.0, 3.0, allow_subnormal=False),
    }
)


@settings(
    max_examples=25, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    VALID_CONFIG,
    st.integers(1, 3),
    st.lists(st.integers(0, NUM_ACTIONS - 1), min_size=1, max_size=40),
    st.integers(0, 2**31),
)
def test_any_action_sequence_stays_finite_and_inside_the_spaces(changes, n, actions, seed):
    env = LandingVectorEnv(n, config=EnvConfig().replace(**changes))
    try:
        obs, _ = env.reset(seed=seed)
        assert env.observation_space.contains(obs)
        for a in actions:
            batch = np.full(n, a, dtype=np.int64)
            obs, reward, terminated, truncated, _ = env.step(batch)
            assert env.observation_space.contains(obs)
            assert np.all(np.isfinite(obs["altitude"])) and np.all(np.isfinite(reward))
            assert reward.shape == (n,) and terminated.dtype == bool and truncated.dtype == bool
    finally:
        env.close()


def _outside(a: float) -> bool:
    return not (0 <= a < NUM_ACTIONS and a == int(a))


@settings(max_examples=25, deadline=None, database=None)
@given(st.one_of(st.integers().filter(_outside), FLOAT.filter(_outside)))
def test_an_action_outside_the_space_is_refused(action):
    env = _one_env()
    with pytest.raises(ValueError, match="action must"):
        env.step(action)


@functools.cache
def _one_env():
    from safeland.envs.landing import LandingEnv

    env = LandingEnv()
    env.reset(seed=0)
    return env
