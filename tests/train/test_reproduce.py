import dataclasses
import json

import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("matplotlib")

from safeland.config import ConfigError  # noqa: E402
from safeland.train.mobilenet import MobileNetWeightsError  # noqa: E402
from safeland.train.report import encoder_statement  # noqa: E402
from safeland.train.reproduce import THESIS_REWARDS, plan_study, reproduce  # noqa: E402


def test_thesis_study_plan(tmp_path):
    study = plan_study(tmp_path, protocol="thesis")
    main, long = study.arms
    assert (main.budget, main.seeds, main.num_envs) == (15_000, 3, 1)
    assert (long.budget, long.seeds, long.num_envs) == (150_000, 1, 8)
    for reward in THESIS_REWARDS:
        a = study.preset_for(reward, main).to_dict()
        b = study.preset_for(reward, long).to_dict()
        assert {k for k in a if a[k] != b[k]} == {"num_envs"}  # the longer arm's only change
    assert study.preset.name == "thesis-code" and not study.preset.thesis_quirks
    assert study.evaluation("sampled").deterministic is False
    assert study.evaluation("greedy").deterministic is True
    assert study.evaluation("sampled").early_termination is True
    assert plan_study(tmp_path, protocol="thesis", thesis_quirks=True).preset.thesis_quirks
    assert len(plan_study(tmp_path, protocol="thesis", long_factor=0).arms) == 1


def test_without_weights_the_report_opens_with_the_cnn_statement(tmp_path):
    study = plan_study(tmp_path, protocol="thesis")
    assert study.encoder == "cnn"
    text = encoder_statement(study)
    assert "trainable CNN" in text and "not the thesis's method" in text
    assert study.env_config("early-termination").camera.width == 64
    mobilenet = dataclasses.replace(study, encoder="mobilenet-v2")
    cam = mobilenet.env_config("early-termination").camera
    assert (cam.width, cam.height) == (320, 240)
    assert "trainable CNN" not in encoder_statement(mobilenet)


def test_bad_arguments_fail_before_any_work(tmp_path):
    with pytest.raises(ConfigError, match="--protocol"):
        plan_study(tmp_path / "a", protocol="nope")
    with pytest.raises(ValueError, match="--seeds"):
        plan_study(tmp_path / "a", seeds=0)
    with pytest.raises(ValueError, match="--long-envs"):
        plan_study(tmp_path / "a", long_envs=0)
    bad = tmp_path / "w.pth"
    bad.write_bytes(b"not a weights file")
    with pytest.raises(MobileNetWeightsError, match="SHA-256"):
        plan_study(tmp_path / "a", mobilenet_weights=str(bad))
    assert not (tmp_path / "a").exists()


@pytest.mark.slow
def test_reproduce_tiny_budget_writes_report(tmp_path):
    report = reproduce(
        tmp_path, protocol="thesis", budget=40, seeds=1, long_factor=2, long_envs=2,
        episodes=4, incentive_starts=4, progress=False,
    )  # fmt: skip
    text = report.read_text()
    assert text.splitlines()[2].startswith("**Encoder: a trainable CNN")
    for reward in THESIS_REWARDS:
        assert f"| {reward} |" in text
        for run, steps in ((f"{reward}-seed0", 40), (f"{reward}-x2-seed0", 80)):
            record = json.loads((tmp_path / "runs" / run / "run.json").read_text())
            assert record["finished"]["num_timesteps"] == steps
            assert record["encoder"] == "cnn"
        for mode in ("sampled", "greedy"):
            assert (tmp_path / "evaluation" / f"{reward}-seed0-{mode}" / "summary.json").is_file()
    assert "## The thesis's findings, at 95 %" in text and "| fast | explicit-lsd |" in text
    assert "top action's share of steps" in text
    assert (
        text.count("**agrees**") + text.count("**disagrees**") + text.count("**undecided**")
        == 4 * 2 * 2
    )  # four findings, two modes, two arms
    assert (tmp_path / "evaluation" / "figures" / "success.png").is_file()


def test_top_action_share_measures_a_collapsed_policy():
    import numpy as np

    from safeland.train.reproduce import top_action_share

    assert top_action_share(np.array([3, 3, 3, 3])) == 1.0
    assert top_action_share(np.array([1, 2, 2, 5])) == 0.5


def test_ray_and_jobs_do_not_mix(tmp_path):
    with pytest.raises(ValueError, match="with --ray, Ray places the runs"):
        plan_study(tmp_path, ray="local", jobs=2)
