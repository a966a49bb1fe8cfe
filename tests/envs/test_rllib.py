"""A second framework trains on the env: RLlib's PPO runs a few iterations of
``safeland/Checkerboard-v0`` (its dict observation flattened by RLlib's own connector)."""

import math

import pytest

pytest.importorskip("ray.rllib")


@pytest.mark.slow
def test_rllib_ppo_trains_on_the_checkerboard_env():
    import ray
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.connectors.env_to_module import FlattenObservations

    import safeland  # noqa: F401  (registers safeland/Checkerboard-v0)
    from safeland.train.ray_tune import start_ray

    start_ray(num_cpus=1)
    try:
        config = (
            PPOConfig()
            .environment("safeland/Checkerboard-v0")
            .env_runners(
                num_env_runners=0,
                env_to_module_connector=lambda env, spaces=None, device=None: FlattenObservations(),
            )
            .training(train_batch_size_per_learner=256, minibatch_size=64, num_epochs=1)
            .rl_module(model_config={"fcnet_hiddens": [32]})
            .debugging(seed=0)
        )
        algo = config.build_algo()
        try:
            results = [algo.train() for _ in range(3)]
        finally:
            algo.stop()
    finally:
        ray.shutdown()
    sampled = [r["env_runners"]["num_env_steps_sampled_lifetime"] for r in results]
    assert sampled == [256, 512, 768]
    learner = results[-1]["learners"]["default_policy"]
    assert learner["num_module_steps_trained_lifetime"] >= 768
    assert all(math.isfinite(learner[k]) for k in ("policy_loss", "vf_loss", "entropy"))
    assert 0 < learner["entropy"] <= math.log(27) + 1e-6  # a distribution over the 27 moves
