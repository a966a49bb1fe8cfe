import numpy as np
import pytest

from safeland.agents import ExplicitLSDAgent
from safeland.agents.explicit_lsd import landing_target
from safeland.config import EnvConfig
from safeland.envs import LandingEnv
from safeland.sim.motion import LATTICE


def _act(mask, z):
    mask = np.asarray(mask, np.float32)[None]
    obs = {"image": np.zeros((1, 3) + mask.shape[1:], np.uint8), "altitude": [[z]],
           "safe_mask": mask}  # fmt: skip
    a, _ = ExplicitLSDAgent().predict(obs)
    return tuple(LATTICE[a[0]])


def test_target_is_the_safe_point_farthest_from_unsafe_ground():
    safe = np.zeros((1, 21, 21), bool)
    safe[0, 2:19, 10:21] = True  # right half safe, centre of its inscribed area: col 15
    row, col = landing_target(safe, tie_pixels=0.0)
    assert row[0] == 10 and col[0] == 15  # 6 px from the unsafe column 9 and the border
    row, col = landing_target(safe)  # within one pixel of the best, nearest the centre
    assert row[0] == 10 and col[0] == 14
    assert landing_target(np.zeros((2, 8, 8), bool))[0].tolist() == [-1, -1]


def test_moves_toward_safe_ground_and_descends_over_it():
    right = np.zeros((64, 64))
    right[:, 40:] = 1.0  # safe ground in the right of the image, i.e. body +x
    assert _act(right, 10.0) == (1, 0, 0)  # far off: move, hold altitude
    top = np.zeros((64, 64))
    top[:30, 20:44] = 1.0  # safe ground up in the image, i.e. body +y, near the centre
    assert _act(top, 10.0) == (0, 1, -1)  # target in the central half: move and descend
    assert _act(np.ones((64, 64)), 3.0) == (0, 0, -1)  # all safe: straight down


def test_climbs_when_nothing_safe_is_in_view_but_not_through_the_ceiling():
    assert _act(np.zeros((64, 64)), 10.0) == (0, 0, 1)
    assert _act(np.zeros((64, 64)), 24.9) == (0, 0, 0)


def test_needs_the_safe_mask():
    agent = ExplicitLSDAgent.from_config(EnvConfig())
    assert agent.needs_safe_mask
    with pytest.raises(ValueError, match="observe_safe_mask=True"):
        agent.predict({"image": np.zeros((1, 3, 64, 64)), "altitude": [[3.0]]})


def test_lands_safely_from_a_start_over_unsafe_ground():
    env = LandingEnv(observe_safe_mask=True)
    obs, info = env.reset(options={"pose": (-7.5, -12.5, 8.0, 0.3)})  # centre of a red cell
    assert info["landable_fraction"] < 0.5
    agent = ExplicitLSDAgent.from_config(env.config)
    done = False
    while not done:
        action, _ = agent.predict(obs)
        obs, _, terminated, truncated, info = env.step(int(action))
        done = terminated or truncated
    assert info["outcome"] == "success" and info["landable_fraction"] > 0.99
