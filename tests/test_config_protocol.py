"""The ``thesis`` protocol does what the thesis's code did in its chapter-5 runs, row by row
(nanaimi/LSD_RL at the commits of datasets 14-18); ``project`` keeps the project's rules."""

import math

import numpy as np
import pytest

from safeland.config import PROTOCOLS, ConfigError, EnvConfig, EvaluationConfig, protocol
from safeland.envs import LandingEnv
from safeland.evaluation.runner import evaluate
from safeland.sim.motion import STATIONARY_ACTION, action_index, apply_move, sample_reset_pose

THESIS = PROTOCOLS["thesis"]
PROJECT = PROTOCOLS["project"]


class _Fixed:
    """An agent that always takes ``action`` and records the ``deterministic`` flags."""

    def __init__(self, action):
        self.action, self.flags = action, []

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        self.flags.append(deterministic)
        n = np.asarray(observation["altitude"]).shape[0]
        return np.full(n, self.action, dtype=np.int64), state


def test_unknown_protocol_names_the_allowed_ones():
    with pytest.raises(ConfigError, match=r"--protocol must be one of \['project', 'thesis'\]"):
        protocol("thesis2")


def test_project_protocol_keeps_the_project_rules():
    cfg = PROJECT.env_config("early-termination")
    base = EnvConfig().replace(reward="early-termination", task__early_termination=True)
    assert cfg == base
    assert PROJECT.train_preset == "thesis" and PROJECT.test_actions[0] == "greedy"
    assert not PROJECT.test_early_termination


def test_test_actions_are_sampled_first():
    """lander.py tests with ``dist.sample()``: the runner passes deterministic=False."""
    assert THESIS.test_actions == ("sampled", "greedy")
    agent = _Fixed(action_index(0, 0, -1))
    ev = EvaluationConfig(episodes=2, num_envs=2, deterministic=False)
    evaluate(agent, THESIS.env_config("fov-height-100-300"), ev, progress=False)
    assert agent.flags and not any(agent.flags)


@pytest.mark.parametrize(
    ("reward", "outcome", "steps"),
    [("early-termination", "early-stop", 3), ("fov-height-step", "early-stop", 3),
     ("fov-height-100-300", "timeout", 200), ("fov-height-100-100", "timeout", 200)],
)  # fmt: skip
def test_early_termination_at_test_where_the_thesis_trained_with_it(reward, outcome, steps):
    """The test reused the training env: the third trigger ends the episode there, with no
    penalty (the -500 was commented out); elsewhere the 200-step limit ends it, no penalty."""
    ev = EvaluationConfig(episodes=2, num_envs=2, early_termination=THESIS.test_early_termination)
    res = evaluate(_Fixed(STATIONARY_ACTION), THESIS.env_config(reward), ev, progress=False)
    assert list(res.episodes["outcome"]) == [outcome, outcome]
    assert list(res.episodes["steps"]) == [steps, steps]
    assert np.all(res.steps["reward_landed"] == 0.0)


def test_project_protocol_turns_early_termination_off_at_test():
    ev = EvaluationConfig(episodes=1, num_envs=1, early_termination=False)
    res = evaluate(_Fixed(STATIONARY_ACTION), PROJECT.env_config("early-termination"), ev,
                   progress=False)  # fmt: skip
    assert res.episodes["outcome"][0] == "timeout" and res.episodes["steps"][0] == 300
    assert res.steps["reward_landed"][-1] == -500.0


def test_time_limit_truncates_at_200_steps_without_penalty():
    env = LandingEnv(config=THESIS.env_config("fov-height-100-300"))
    env.reset(seed=3)
    for t in range(200):
        _, _, terminated, truncated, info = env.step(STATIONARY_ACTION)
        assert not terminated
        assert truncated == (t == 199)
    assert info["outcome"] == "timeout" and info["reward_landed"] == 0.0


def test_moves_are_in_the_world_frame():
    env = LandingEnv(config=THESIS.env_config("fov-height-100-300"))
    env.reset(options={"pose": (0.0, 0.0, 10.0, math.radians(90))})
    _, _, _, _, info = env.step(action_index(1, 0, 0))
    np.testing.assert_allclose(info["position"], [0.2, 0.0, 10.0], atol=1e-12)


def test_no_ceiling():
    motion = THESIS.env_config("fov-height-100-300").motion
    assert motion.ceiling is None and math.isinf(motion.top)
    env = LandingEnv(config=THESIS.env_config("fov-height-100-300"))
    env.reset(options={"pose": (0.0, 0.0, 24.9, 0.0)})
    for _ in range(10):
        _, _, terminated, _, info = env.step(action_index(0, 0, 1))
        assert not terminated
    assert info["position"][2] == pytest.approx(26.9)
    assert env.observation_space["altitude"].high[0] == np.inf


def test_a_collision_is_a_move_ending_more_than_10_cm_from_its_target():
    motion = THESIS.env_config("fov-height-100-300").motion
    start = np.array([[14.95, 0.0, 10.0], [14.85, 0.0, 10.0]])
    end, collided = apply_move(start, np.array([[0.2, 0.0, 0.0]] * 2), motion)
    # 15 cm past the wall: a collision; 5 cm past it: stopped at the wall, no collision
    assert collided.tolist() == [True, False]
    np.testing.assert_allclose(end[:, 0], [15.0, 15.0])
    _, project_collided = apply_move(start, np.array([[0.2, 0.0, 0.0]] * 2), EnvConfig().motion)
    assert project_collided.tolist() == [True, True]


def test_a_move_stops_where_it_first_meets_a_wall():
    # interaction.py move_3d sends moveto, UnrealCV's swept SetActorLocation: a blocked move
    # stops short of its target on its straight path, it does not slide along the wall.
    motion = THESIS.env_config("fov-height-100-300").motion
    assert motion.wall_contact == "stop" and EnvConfig().motion.wall_contact == "slide"
    env = LandingEnv(config=THESIS.env_config("fov-height-100-300"))
    env.reset(options={"pose": (14.88, 0.0, 10.0, 0.0)})
    _, _, terminated, _, info = env.step(action_index(1, 1, -1))
    np.testing.assert_allclose(info["position"], [15.0, 0.12, 9.88], atol=1e-9)
    assert terminated and info["outcome"] == "collision"  # 14 cm short of the target


def test_a_move_that_collides_and_touches_down_is_a_touchdown():
    # unrealcv_landing_base.py _step: the touchdown decides the outcome; a collision adds its
    # -500 and ends the episode only "and not info['Success']".
    assert THESIS.env_config("early-termination").task.touchdown_over_collision
    for proto, outcome, landed in (
        (THESIS, "unsafe-landing", -1000.0),
        (PROJECT, "collision", -500.0),
    ):
        env = LandingEnv(config=proto.env_config("fov-height-100-300"))
        env.reset(options={"pose": (14.9, 0.0, 0.65, 0.0)})
        _, _, terminated, _, info = env.step(action_index(1, 0, -1))
        assert terminated and info["outcome"] == outcome
        assert info["reward_landed"] == landed


def test_start_poses_whose_probe_move_collides_are_redrawn():
    motion = THESIS.env_config("fov-height-100-300").motion
    assert motion.reset_probe == (0.4, 0.4, -0.2)
    plain = EnvConfig().motion
    redrawn = 0
    for seed in range(400):
        pos, _ = sample_reset_pose(np.random.default_rng(seed), motion)
        _, hit = apply_move(pos[None], np.array([[0.4, 0.4, -0.2]]), motion)
        assert not hit[0]
        first, _ = sample_reset_pose(np.random.default_rng(seed), plain)
        if not np.allclose(first, pos):
            redrawn += 1
            _, first_hit = apply_move(first[None], np.array([[0.4, 0.4, -0.2]]), motion)
            assert first_hit[0] and max(first[0], first[1]) > 14.6  # probe > 10 cm into a wall
    assert redrawn > 0


def test_altitude_observation_is_metres_the_network_gets_centimetres():
    from safeland.train.presets import train_preset

    assert train_preset(THESIS.train_preset).altitude_input == "centimetres"
    assert THESIS.mobilenet_camera == (320, 240)


def test_actor_activation_of_the_100_100_run_is_relu():
    assert THESIS.activation_for("fov-height-100-100", "leaky-relu") == "relu"
    assert THESIS.activation_for("early-termination", "leaky-relu") == "leaky-relu"
    assert PROJECT.activation_for("fov-height-100-100", "leaky-relu") == "leaky-relu"
