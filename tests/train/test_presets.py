import pytest

from safeland.config import REWARD_PRESETS, ConfigError, reward_preset
from safeland.train.presets import TRAIN_PRESETS, train_preset


def test_thesis_preset_is_appendix_a():
    p = train_preset("thesis")
    assert (p.learning_rate, p.n_steps, p.batch_size, p.n_epochs, p.total_steps) == (
        3e-4,
        20,
        5,
        4,
        15_000,
    )
    assert (p.gae_lambda, p.gamma, p.clip_range) == (0.95, 0.99, 0.2)
    assert p.pi_layers == p.vf_layers == (256, 256)
    assert p.activation == "leaky-relu" and not p.share_features_extractor
    assert p.num_envs == 1 and p.encoder == "mobilenet-v2"


def test_fast_preset_uses_fast_reward_without_early_termination():
    assert train_preset("fast").reward == "fast"
    r = reward_preset("fast")
    assert not r.train_with_early_termination
    assert set(REWARD_PRESETS) >= {"fov-height-100-100", "early-termination", "fast"}


def test_unknown_names_are_rejected_with_the_allowed_ones():
    with pytest.raises(ConfigError, match="thesis"):
        train_preset("slow")
    with pytest.raises(ConfigError, match="early-termination"):
        reward_preset("nope")
    with pytest.raises(ConfigError, match="TrainPreset.reward"):
        train_preset("fast").replace(reward="nope")


@pytest.mark.parametrize(
    "field,value",
    [("batch_size", 10_000), ("n_steps", 0), ("activation", "gelu"), ("encoder", "resnet")],
)
def test_invalid_fields_name_the_field(field, value):
    with pytest.raises(ConfigError, match=f"TrainPreset.{field}"):
        TRAIN_PRESETS["fast"].replace(**{field: value})


def test_replace_unknown_field():
    with pytest.raises(ConfigError, match="no field"):
        TRAIN_PRESETS["fast"].replace(learning_rat=1e-3)


def test_import_train_does_not_import_torch():
    import os
    import subprocess
    import sys
    from pathlib import Path

    import safeland

    src = str(Path(safeland.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": src}
    code = "import sys, safeland, safeland.train; print('torch' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.strip() == "False"


def test_lr_schedule_is_validated():
    assert train_preset("fast").lr_schedule == "constant"
    with pytest.raises(ConfigError, match="TrainPreset.lr_schedule.*linear"):
        train_preset("fast").replace(lr_schedule="cosine")
