import numpy as np
import pytest

from safeland.agents import (
    AGENTS,
    JustLandAgent,
    RandomAgent,
    RandomDownAgent,
    agent_model_file,
    make_agent,
)
from safeland.sim.motion import LATTICE


def _obs(n):
    return {"image": np.zeros((n, 3, 64, 64), np.uint8), "altitude": np.full((n, 1), 10.0)}


def _draws(agent, n=4000):
    agent.seed(range(n))
    actions, state = agent.predict(_obs(n))
    assert actions.shape == (n,) and actions.dtype == np.int64 and state is None
    return actions


def test_random_uses_all_27_actions_uniformly():
    a = _draws(RandomAgent(), 27 * 400)
    counts = np.bincount(a, minlength=27)
    assert counts.size == 27 and counts.min() > 300 and counts.max() < 500  # mean 400


def test_random_down_is_the_18_non_climbing_actions_uniformly():
    a = _draws(RandomDownAgent(), 18 * 400)
    used = np.unique(a)
    assert used.size == 18
    assert set(LATTICE[used, 2]) == {-1, 0}
    assert set(used) == {i for i in range(27) if LATTICE[i, 2] in (-1, 0)}
    counts = np.bincount(a, minlength=27)[used]
    assert counts.min() > 300 and counts.max() < 500


def test_just_land_always_descends_straight():
    a = _draws(JustLandAgent(), 50)
    assert np.all(a == 12) and tuple(LATTICE[12]) == (0, 0, -1)


def test_single_observation_gives_a_scalar_action():
    action, _ = JustLandAgent().predict({"image": np.zeros((3, 64, 64)), "altitude": [5.0]})
    assert action.shape == () and int(action) == 12


def test_per_slot_seeds_make_draws_independent_of_batch_size():
    agent = RandomAgent()
    agent.seed([10, 11, 12])
    big = np.stack([agent.predict(_obs(3))[0] for _ in range(5)])
    agent.seed([11])
    small = np.stack([agent.predict(_obs(1))[0] for _ in range(5)])
    np.testing.assert_array_equal(big[:, 1], small[:, 0])
    with pytest.raises(ValueError, match="seeded for 1 slots"):
        agent.predict(_obs(2))


def test_make_agent_names_and_errors():
    assert set(AGENTS) == {"random", "random-down", "just-land", "explicit-lsd"}
    for name in AGENTS:
        assert make_agent(name).name == name
    with pytest.raises(ValueError, match="agent must be one of .*'just-land'.*got 'fly'"):
        make_agent("fly")
    with pytest.raises(FileNotFoundError, match="missing.zip"):
        make_agent("missing.zip")


def test_agent_model_file_names_the_file_an_agent_spec_loads():
    from pathlib import Path

    assert agent_model_file("explicit-lsd") is None and agent_model_file("just-land") is None
    assert agent_model_file("runs/a/model.zip") == Path("runs/a/model.zip")
    assert agent_model_file("explicit-learned:runs/seg.pt") == Path("runs/seg.pt")
