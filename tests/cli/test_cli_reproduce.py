import pytest

pytest.importorskip("stable_baselines3")

from safeland.cli import main  # noqa: E402


@pytest.mark.parametrize(
    ("args", "message"),
    [(["--protocol", "thesis2"], "--protocol must be one of ['project', 'thesis']"),
     (["--seeds", "0"], "--seeds must be an integer >= 1"),
     (["--protocol", "thesis", "--long-envs", "0"], "--long-envs must be an integer >= 1")],
)  # fmt: skip
def test_reproduce_rejects_bad_arguments_before_any_work(tmp_path, capsys, args, message):
    out = tmp_path / "study"
    assert main(["reproduce", "--out", str(out), *args]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_reproduce_rejects_a_wrong_weights_file(tmp_path, capsys):
    weights = tmp_path / "weights.pth"
    weights.write_bytes(b"0" * 64)
    out = tmp_path / "study"
    code = main(["reproduce", "--out", str(out), "--protocol", "thesis",
                 "--mobilenet-weights", str(weights)])  # fmt: skip
    assert code == 2
    err = capsys.readouterr().err
    assert "not torchvision's ImageNet weights" in err and "b0353104" in err
    assert not out.exists()
