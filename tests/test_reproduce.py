import json

import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("matplotlib")

from safeland.reproduce import THESIS_REWARDS, reproduce  # noqa: E402


@pytest.mark.slow
def test_reproduce_tiny_budget_writes_report(tmp_path):
    report = reproduce(tmp_path, budget=40, seeds=1, episodes=4, incentive_starts=4, progress=False)
    text = report.read_text()
    for reward in THESIS_REWARDS:
        assert f"| {reward} |" in text
        record = json.loads((tmp_path / "runs" / f"{reward}-seed0" / "run.json").read_text())
        assert record["finished"]["num_timesteps"] == 40
        assert record["encoder"] == "cnn" or record["encoder"] == "mobilenet-v2"
    assert "## The thesis's findings" in text and "| fast | explicit-lsd |" in text
    assert (tmp_path / "evaluation" / "figures" / "success.png").is_file()
    assert (tmp_path / "evaluation" / "early-termination-seed0" / "figures").is_dir()
