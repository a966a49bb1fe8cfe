import json
import warnings

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from safeland.cli import main  # noqa: E402
from safeland.config import ConfigError  # noqa: E402
from safeland.train.distill import DistillConfig, _Reservoir, distill  # noqa: E402
from safeland.train.presets import train_preset  # noqa: E402

TINY = train_preset("fast").replace(
    num_envs=4, batch_size=32, cnn_channels=(4, 8, 8), image_features=16, pi_layers=(16,),
    vf_layers=(16,),
    torch_threads=1,
)  # fmt: skip
SCHEDULE = DistillConfig(iterations=3, steps_per_iteration=8, capacity=64, batch_size=16)


def _tiny_segmenter(path):
    """A fresh detector of the smallest architecture, saved to ``path``."""
    from safeland.train.segmenter import SafeGroundNet, SegmenterArch, save_segmenter

    return save_segmenter(SafeGroundNet(SegmenterArch(stem=4, width=8, dilations=(1,))), path, {})


def test_reservoir_keeps_a_uniform_sample_once_full():
    rng = np.random.default_rng(0)
    r = _Reservoir(100, {"action": ((), np.int64)}, rng)
    for start in range(0, 10_000, 50):
        r.add({"action": np.arange(start, start + 50)})
    assert r.size == 100 and r.seen == 10_000
    kept = r.arrays["action"]
    assert len(set(kept.tolist())) == 100
    assert 3_000 < kept.mean() < 7_000  # not just the first or the last states


def test_schedule_is_validated():
    with pytest.raises(ConfigError, match="DistillConfig.iterations"):
        DistillConfig(iterations=0)
    with pytest.raises(ConfigError, match="DistillConfig.beta_decay"):
        DistillConfig(beta_decay=float("nan"))


def test_distill_writes_a_loadable_run(tmp_path):
    out = tmp_path / "run"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the student's shape env no longer trips SB3's advice
        result = distill(TINY.replace(batch_size=128), out, schedule=SCHEDULE, progress=False)
    record = json.loads((out / "run.json").read_text())
    assert record["method"] == "dagger" and record["teacher"] == "explicit-lsd"
    assert [r["beta"] for r in record["rounds"]] == [1.0, 0.5, 0.25]
    assert result.states == 3 * 8 * 4 and record["finished"]["states"] == 96
    with pytest.raises(FileExistsError, match="not empty"):
        distill(TINY, out, schedule=SCHEDULE, progress=False)
    ev = tmp_path / "ev"
    assert (
        main(["evaluate", "--agent", str(out / "model.zip"), "--episodes", "2", "--out", str(ev)])
        == 0
    )


def test_distill_cli_with_a_segmenter_student(tmp_path, capsys):
    torch = pytest.importorskip("torch")
    seg = _tiny_segmenter(tmp_path / "s.pt")
    out = tmp_path / "run"
    argv = [
        "distill", "--out", str(out), "--segmenter", str(seg), "--iterations", "2",
        "--steps-per-iteration", "4", "--hp", "num_envs=4", "--hp", "batch_size=32",
        "--hp", "torch_threads=1",
        "--no-progress",
    ]  # fmt: skip
    assert main(argv) == 0
    record = json.loads((out / "run.json").read_text())
    assert record["encoder"] == "segmenter" and len(record["segmenter_sha256"]) == 64
    from stable_baselines3 import PPO

    model = PPO.load(out / "model.zip")
    assert "detector.head.weight" in dict(model.policy.features_extractor.named_parameters())
    assert torch.is_tensor(model.policy.features_extractor.detector.head.weight)


def test_distill_copies_the_planner_on_a_learned_detector(tmp_path):
    pytest.importorskip("torch")
    seg = _tiny_segmenter(tmp_path / "s.pt")
    preset = TINY.replace(encoder="segmenter")
    out = tmp_path / "run"
    distill(preset, out, schedule=SCHEDULE, segmenter=str(seg), teacher="explicit-learned",
            progress=False)  # fmt: skip
    record = json.loads((out / "run.json").read_text())
    assert record["teacher"] == "explicit-learned" and len(record["rounds"]) == 3
    from safeland.agents.explicit_learned import SAFE_LEVEL

    assert record["teacher_safe_level"] == SAFE_LEVEL  # the planner's own default
    # The student reads the detector's output, and so does the teacher: the labels are a
    # function of what the student sees, so a round's data can be fitted.
    assert record["rounds"][-1]["loss"] < record["rounds"][0]["loss"]


def test_distill_refuses_a_teacher_it_cannot_build(tmp_path):
    with pytest.raises(ConfigError, match="--segmenter"):
        distill(TINY, tmp_path / "a", schedule=SCHEDULE, teacher="explicit-learned")
    with pytest.raises(ConfigError, match="explicit-lsd, explicit-learned"):
        distill(TINY, tmp_path / "b", schedule=SCHEDULE, teacher="oracle")
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
    for bad in (0.0, 1.5, float("nan"), True):
        with pytest.raises(ConfigError, match=r"\(--teacher-level\) must be a number in \(0, 1\]"):
            distill(TINY, tmp_path / "c", schedule=SCHEDULE, teacher_level=bad)
    assert not (tmp_path / "c").exists()


def test_distill_teacher_level_sets_the_copied_planners_level(tmp_path):
    out = tmp_path / "run"
    code = main(["distill", "--preset", "fast", "--hp", "num_envs=4", "--hp", "batch_size=32",
                 "--hp", "torch_threads=1", "--iterations", "1", "--steps-per-iteration", "4",
                 "--teacher-level", "0.25", "--out", str(out), "--no-progress"])  # fmt: skip
    assert code == 0
    assert json.loads((out / "run.json").read_text())["teacher_safe_level"] == 0.25
    from safeland.config import EnvConfig
    from safeland.train.distill import _make_teacher

    assert _make_teacher("explicit-lsd", EnvConfig(), None, None).safe_level == 0.5
    assert _make_teacher("explicit-lsd", EnvConfig(), None, 0.02).min_level == 0.02


def test_a_teacher_on_the_students_detector_serves_both_with_one_pass(tmp_path):
    pytest.importorskip("torch")
    from safeland.agents.explicit_learned import ExplicitLearnedAgent
    from safeland.config import EnvConfig
    from safeland.envs.vector import LandingVectorEnv
    from safeland.train.distill import _build_student, _Student
    from safeland.train.segmenter import SafeGroundNet, SegmenterArch, save_segmenter

    arch = SegmenterArch(stem=4, width=8, dilations=(1,))
    seg = save_segmenter(SafeGroundNet(arch), tmp_path / "s.pt", {})
    other = save_segmenter(SafeGroundNet(arch), tmp_path / "t.pt", {})  # fresh weights
    config = EnvConfig()
    model, _, _ = _build_student(TINY.replace(encoder="segmenter"), config, 0, str(seg))
    student = _Student(model.policy, (3, 64, 64))
    teacher = ExplicitLearnedAgent.from_file(seg, config)
    assert student.shares_detector(teacher)
    assert not student.shares_detector(ExplicitLearnedAgent.from_file(other, config))
    venv = LandingVectorEnv(4, config=config)
    obs, _ = venv.reset(seed=0)
    venv.close()
    p = teacher.predicted_safe(obs)
    shared, own = student.inputs(obs, p), student.inputs(obs)
    np.testing.assert_allclose(shared["probability"], own["probability"], atol=1e-3)
    assert shared["probability"].dtype == np.float16
    np.testing.assert_array_equal(teacher.act_on_prediction(obs, p), teacher.predict(obs)[0])


@pytest.mark.parametrize("k", range(8))
def test_a_turned_view_turns_the_planners_action(k):
    from safeland.agents.explicit_lsd import ExplicitLSDAgent
    from safeland.train.distill import turn_lattice_action, turn_view

    planner = ExplicitLSDAgent(patience=None)
    maps = []
    for r in range(1, 14):  # one 3 x 3 safe block anywhere: a single farthest point
        for c in range(1, 14):
            m = np.zeros((16, 16), np.float32)
            m[r - 1 : r + 2, c - 1 : c + 2] = 1.0
            maps.append(m)
    maps = np.stack(maps)
    obs = {"altitude": np.full((len(maps), 1), 6.0, np.float32)}
    plain = planner.plan_actions(obs, len(maps), maps, 0.5)[0]
    turned = planner.plan_actions(obs, len(maps), np.ascontiguousarray(turn_view(maps, k)), 0.5)
    assert len(set(plain.tolist())) > 9  # the blocks ask for many different moves
    np.testing.assert_array_equal(turned[0], turn_lattice_action(plain, k))


def test_turning_an_action_is_a_bijection_that_keeps_the_vertical_move():
    from safeland.train.distill import SYMMETRIES, turn_lattice_action

    actions = np.arange(27)
    images = [turn_lattice_action(actions, k) for k in range(SYMMETRIES)]
    assert len({tuple(a.tolist()) for a in images}) == SYMMETRIES  # eight distinct maps
    for a in images:
        assert sorted(a.tolist()) == list(range(27))
        np.testing.assert_array_equal(a % 3, actions % 3)


def test_symmetry_is_refused_where_a_turn_does_not_turn_the_label(tmp_path):
    from safeland.config import EnvConfig

    schedule = DistillConfig(iterations=1, steps_per_iteration=4, symmetry=True)
    with pytest.raises(ConfigError, match=r"--symmetry.*'segmenter' encoder"):
        distill(TINY, tmp_path / "a", schedule=schedule, progress=False)
    world = EnvConfig().replace(motion__action_frame="world")
    with pytest.raises(ConfigError, match="action_frame 'world'"):
        distill(TINY.replace(encoder="segmenter"), tmp_path / "b", config=world,
                schedule=schedule, segmenter="unused.pt", progress=False)  # fmt: skip
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
    with pytest.raises(ConfigError, match="DistillConfig.symmetry must be True or False"):
        DistillConfig(symmetry=1)


def test_distill_cli_symmetry_fits_turned_states(tmp_path):
    pytest.importorskip("torch")
    seg = _tiny_segmenter(tmp_path / "s.pt")
    out = tmp_path / "run"
    argv = [
        "distill", "--out", str(out), "--segmenter", str(seg), "--teacher", "explicit-learned",
        "--iterations", "3", "--steps-per-iteration", "8", "--hp", "num_envs=4",
        "--hp", "batch_size=32", "--hp", "torch_threads=1", "--symmetry", "--no-progress",
    ]  # fmt: skip
    assert main(argv) == 0
    record = json.loads((out / "run.json").read_text())
    assert record["schedule"]["symmetry"] is True and len(record["rounds"]) == 3


def test_turned_rows_turn_maps_and_labels_together():
    from safeland.train.distill import _turned, turn_lattice_action, turn_view

    rng = np.random.default_rng(3)
    maps = rng.random((64, 1, 16, 16)).astype(np.float16)
    rows = {"probability": maps, "altitude": np.ones((64, 1), np.float32),
            "action": rng.integers(0, 27, 64)}  # fmt: skip
    out = _turned(rows, np.random.default_rng(7))
    k = np.random.default_rng(7).integers(0, 8, 64)  # the same draws
    assert len(set(k.tolist())) > 4
    for i in range(64):
        np.testing.assert_array_equal(out["probability"][i], turn_view(maps[i], k[i]))
        assert out["action"][i] == turn_lattice_action(rows["action"][i], k[i])
    np.testing.assert_array_equal(out["altitude"], rows["altitude"])
