"""benchmarks/bench_heldout.py: the plan of a leave-one-family-out study, the reuse of its
training runs and evaluations, its tables, and (slow) a tiny study run twice."""

import importlib.util
import json
import os
import sys
from pathlib import Path

import pytest

from safeland.config import ConfigError, EnvConfig
from safeland.sim.scenes import family_names

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_heldout.py"
_spec = importlib.util.spec_from_file_location("bench_heldout", _PATH)
bench = importlib.util.module_from_spec(_spec)
sys.modules["bench_heldout"] = bench  # dataclasses look their module up
_spec.loader.exec_module(bench)


def _args(tmp_path, *argv):
    return bench.parse_args([*argv, "--out", str(tmp_path)])


def test_leave_each_out_plans_one_job_per_family_and_seed(tmp_path):
    args = _args(tmp_path, "--leave-each-out", "--families", "meadow", "urban", "coast",
                 "--seeds", "0", "1")  # fmt: skip
    jobs = bench.plan_jobs(args)
    assert [(j.left_out, j.seed) for j in jobs] == [
        ("meadow", 0), ("meadow", 1), ("urban", 0), ("urban", 1), ("coast", 0), ("coast", 1)
    ]  # fmt: skip
    assert jobs[0].scenes == "urban:0-79,coast:0-79" and jobs[0].name == "leave-out-meadow"
    assert jobs[4].scenes == "meadow:0-79,urban:0-79"
    one = bench.plan_jobs(_args(tmp_path, "--leave-out", "urban", "--families", "meadow",
                                "urban", "coast", "--seeds", "0", "1"))  # fmt: skip
    assert one == jobs[2:4]


def test_families_default_to_every_family_when_leaving_out(tmp_path):
    assert _args(tmp_path, "--leave-each-out").families == family_names()
    assert _args(tmp_path).families == list(bench.FAMILIES)
    (job,) = bench.plan_jobs(_args(tmp_path))
    assert (job.name, job.scenes, job.seed, job.left_out) == (
        "trained",
        bench.TRAIN_SCENES,
        0,
        None,
    )


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--leave-out", "forest"], "--leave-out must be one of --families"),
        (["--leave-out", "urban", "--families", "meadow", "coast"], "--leave-out must be one"),
        (["--leave-each-out", "--families", "meadow"], ">= 2 --families"),
        (["--leave-each-out", "--families", "meadow", "forest"], "--families must be distinct"),
        (["--leave-each-out", "--train-seeds", "9-3"], "first <= last"),
        (["--leave-out", "urban", "--models", "a.zip"], "takes no --leave-out"),
    ],
)
def test_bad_plans_fail_clearly(tmp_path, argv, match):
    with pytest.raises(ConfigError, match=match):
        bench.plan_jobs(_args(tmp_path, *argv))


def test_evaluations_are_held_out_and_laid_out_per_job(tmp_path):
    args = _args(tmp_path, "--leave-out", "coast", "--families", "meadow", "coast")
    (job,) = bench.plan_jobs(args)
    evals = bench.plan_evaluations(job, args, EnvConfig())
    assert [(e.family, e.scene) for e in evals] == [
        ("meadow", "meadow:1000-1049"), ("coast", "coast:1000-1049")
    ]  # fmt: skip
    job_dir = tmp_path / "fast-finetune" / "leave-out-coast"
    assert evals[0].out == job_dir / "eval-seed0" / "meadow"
    assert evals[0].agent == str(job_dir / "seed0-ft" / "model.zip")
    big = bench.Job("leave-out-coast", "meadow:0-299", 0, left_out="coast")
    assert bench.train_job(big, args, EnvConfig()).config.scene.cache_size == 300  # all kept
    assert bench.train_job(job, args, EnvConfig()).config.scene.cache_size == 256  # default
    overlap = _args(tmp_path, "--leave-out", "coast", "--families", "meadow", "coast",
                    "--train-seeds", "0-1000")  # fmt: skip
    with pytest.raises(ConfigError, match="disjoint"):
        bench.plan_evaluations(bench.plan_jobs(overlap)[0], overlap, EnvConfig())


def _fake_run(out: Path, scenes: str, *files: str) -> None:
    out.mkdir(parents=True)
    record = {"env_config": EnvConfig().replace(scene__name=scenes).to_dict()}
    (out / "run.json").write_text(json.dumps(record))
    for name in files:
        (out / name).write_text("x")


def test_run_state_and_refusal_of_other_scenes(tmp_path):
    s = "meadow:0-1,urban:0-1"
    assert bench.run_state(tmp_path / "a", s) == "new"
    _fake_run(tmp_path / "b", s)
    _fake_run(tmp_path / "c", s, "checkpoint.zip")
    _fake_run(tmp_path / "d", "meadow:0-1,urban:0", "checkpoint.zip", "model.zip")
    assert bench.run_state(tmp_path / "b", s) == "unstarted"
    assert bench.run_state(tmp_path / "c", "meadow:0,meadow:1,urban:0-1") == "interrupted"
    with pytest.raises(ConfigError, match="trained on 'meadow:0-1,urban:0'"):
        bench.run_state(tmp_path / "d", s)
    assert bench.run_state(tmp_path / "d", "meadow:0-1,urban:0") == "done"


def test_train_run_reuses_resumes_or_starts(tmp_path, monkeypatch):
    import safeland.train.run

    calls = []
    monkeypatch.setattr(safeland.train.run, "train", lambda *a, **k: calls.append((a, k)))
    s = "meadow:0-1"
    job = bench.TrainJob(s, 3, tmp_path, EnvConfig().replace(scene__name=s), progress=False)
    _fake_run(tmp_path / "done", s, "model.zip")
    _fake_run(tmp_path / "cut", s, "checkpoint.zip")
    _fake_run(tmp_path / "early", s)
    for name in ("done", "cut", "early", "new"):
        bench.train_run("PRESET", tmp_path / name, job, 1234, init_from="m.zip")
    assert [c[0][1].name for c in calls] == ["cut", "early", "new"]
    assert calls[0][1] == {"resume": True, "progress": False}
    fresh = {"seed": 3, "total_steps": 1234, "config": job.config, "progress": False,
             "init_from": "m.zip"}  # fmt: skip
    assert calls[1][1] == calls[2][1] == fresh
    assert not (tmp_path / "early").exists()  # moved aside, then started again
    assert len(list(tmp_path.glob("early.unstarted-*"))) == 1


def test_recorded_evaluations_are_reused_only_when_they_match(tmp_path):
    args = _args(tmp_path, "--episodes", "7")
    ev = bench.Evaluation("just-land", "urban", "urban:1000-1049", tmp_path / "ev")
    assert bench.reuse_summary(ev, args) is None
    ev.out.mkdir()
    summary = {
        "agent": "just-land",
        "scene": "urban:1000-1049",
        "episodes": 7,
        "seed": 0,
        "successes": 3,
    }
    (ev.out / "summary.json").write_text(json.dumps(summary))
    assert bench.reuse_summary(ev, args) == summary
    with pytest.raises(ConfigError, match="choose another --out"):
        bench.reuse_summary(ev, _args(tmp_path, "--episodes", "8"))
    sampled = bench.Evaluation("just-land", "urban", "urban:1000-1049", ev.out,
                               deterministic=False)  # fmt: skip
    with pytest.raises(ConfigError, match="deterministic"):
        bench.reuse_summary(sampled, args)  # recorded greedy (no "deterministic": greedy)
    # A model's evaluation counts only while the model is older than it.
    model = tmp_path / "model.zip"
    ev_model = bench.Evaluation(str(model), "urban", "urban:1000-1049", ev.out)
    assert bench.reuse_summary(ev_model, args) is None  # no model (yet)
    model.write_text("x")
    os.utime(model, (1, 1))
    assert bench.reuse_summary(ev_model, args) == summary
    os.utime(model, None)
    os.utime(ev.out / "summary.json", (1, 1))
    assert bench.reuse_summary(ev_model, args) is None  # trained again since
    # So does an explicit-learned agent's, against its segmenter file.
    seg = tmp_path / "seg.pt"
    ev_seg = bench.Evaluation(f"explicit-learned:{seg}", "urban", "urban:1000-1049", ev.out)
    assert bench.reuse_summary(ev_seg, args) is None  # no segmenter (yet)
    seg.write_text("x")
    os.utime(seg, (0, 0))
    assert bench.reuse_summary(ev_seg, args) is None  # recorded before levels: at 0.5
    from safeland.agents.explicit_learned import SAFE_LEVEL

    summary["safe_level"] = SAFE_LEVEL  # the planner's level now
    (ev.out / "summary.json").write_text(json.dumps(summary))
    os.utime(ev.out / "summary.json", (1, 1))
    assert bench.reuse_summary(ev_seg, args) == summary
    os.utime(seg, None)
    assert bench.reuse_summary(ev_seg, args) is None  # trained again since


def _ev(family, k, n=50):
    ev = bench.Evaluation("m", family, f"{family}:1000-1049", Path("x"))
    ev.summary = {"successes": k, "episodes": n}
    return ev


def test_pooled_columns_and_leave_out_summary():
    evals = [_ev("meadow", 45), _ev("urban", 40), _ev("glacier", 30)]
    assert bench.pooled(evals, {"meadow", "urban"}) == ((85, 100), (30, 50))
    table = bench.model_table([("m", {"meadow", "urban"}, evals), ("just-land", None, evals)])
    row, base = table.splitlines()[2:]
    assert "30 [0.46, 0.72] (left out)" in row and "85/100 = 85% [77%, 91%]" in row
    assert row.endswith("30/50 = 60% [46%, 72%] |") and base.endswith("| - | - |")
    rows = [("meadow", (40, 50), (140, 150)), ("urban", (30, 50), (147, 150)),
            ("urban", (40, 50), (138, 150))]  # fmt: skip
    s = bench.leave_out_summary(rows)
    assert s["mean_left_out"] == pytest.approx((0.8 + 0.7) / 2)
    assert (s["min_left_out"], s["min_family"]) == (pytest.approx(0.7), "urban")
    assert s["mean_trained_held_out"] == pytest.approx((140 + 147 + 138) / 450)
    text = bench.leave_out_table([(f, 0, left, held) for f, left, held in rows])
    assert "| **mean over left-out families** | | **75%** | **94%** |" in text
    assert "| minimum over left-out families | | 70% (urban) | |" in text


def _assert_rerun_redoes_nothing(monkeypatch, capsys, argv, first, trainer) -> None:
    """A second run of the study prints ``first`` again without calling ``trainer``
    ``(module, name)`` or the evaluation runner."""
    import safeland.evaluation

    def refuse(*a, **k):
        raise AssertionError("a finished training or evaluation was redone")

    monkeypatch.setattr(*trainer, refuse)
    monkeypatch.setattr(safeland.evaluation, "evaluate", refuse)
    assert bench.main(argv) == 0
    assert capsys.readouterr().out == first


@pytest.mark.slow
def test_tiny_leave_each_out_study_runs_then_reuses_everything(tmp_path, monkeypatch, capsys):
    tiny = bench.fast_finetune("tiny", 512, 256, num_envs=4, batch_size=128, torch_threads=1,
                               numba_threads=1, checkpoint_every=256)  # fmt: skip
    monkeypatch.setitem(bench.RECIPES, "tiny", tiny)
    argv = ["--leave-each-out", "--recipe", "tiny", "--families", "meadow", "coast",
            "--train-seeds", "0-1", "--eval-scenes", "1000-1000", "--episodes", "2",
            "--env", "scene__texels_per_metre=4", "--no-progress",
            "--out", str(tmp_path)]  # fmt: skip
    assert bench.main(argv) == 0
    first = capsys.readouterr().out
    for left, other in (("meadow", "coast"), ("coast", "meadow")):
        job = tmp_path / "tiny" / f"leave-out-{left}"
        record = json.loads((job / "seed0-ft" / "run.json").read_text())
        assert record["env_config"]["scene"]["name"] == f"{other}:0-1"
        assert record["finished"]["num_timesteps"] >= 256
        for family in ("meadow", "coast"):
            assert (job / "eval-seed0" / family / "summary.json").is_file()
    assert (tmp_path / "baselines" / "explicit-lsd" / "coast" / "summary.json").is_file()
    assert "| meadow | 0 |" in first and "mean over left-out families" in first

    import safeland.train.run

    _assert_rerun_redoes_nothing(monkeypatch, capsys, argv, first, (safeland.train.run, "train"))


def test_given_models_get_one_directory_each(tmp_path):
    args = _args(tmp_path, "--models", "runs/a/model.zip", "runs/b/model.zip")
    a, b = bench.plan_jobs(args)
    assert a.name != b.name and a.name.endswith("runs_a_model") and a.seed is None
    assert (a.model, a.scenes) == ("runs/a/model.zip", bench.TRAIN_SCENES)
    (ev, *_) = bench.plan_evaluations(a, args, EnvConfig())
    assert ev.agent == "runs/a/model.zip" and ev.out == tmp_path / "models" / a.name / "meadow"


@pytest.mark.parametrize(
    ("name", "run", "described"),
    [("segmenter-dagger", "seed3-dagger", "DAgger 16 rounds from explicit-lsd"),
     ("segmenter-copy", "seed3-dagger", "DAgger 16 rounds from explicit-learned"),
     ("segmenter-copy-symmetric", "seed3-dagger", "explicit-learned in eight orientations"),
     ("segmenter-ppo", "seed3-ppo", "PPO `fast-segmenter` 1.5 M"),
     ("segmenter-copy-ppo", "seed3-ppo", "from explicit-learned + PPO 0.3 M")],
)  # fmt: skip
def test_segmenter_policy_recipes_layout(tmp_path, name, run, described):
    recipe = bench.RECIPES[name]
    job = bench.TrainJob("meadow:0-1", 3, tmp_path, EnvConfig())
    assert recipe.model(job) == tmp_path / run / "model.zip"
    assert recipe.companions(job) == {
        "explicit-learned": f"explicit-learned:{tmp_path / 'seed3-segmenter.pt'}"
    }
    assert described in recipe.description


def _tiny_meadow_study(out):
    """Arguments of a study of the recipe ``tiny`` on two meadow scenes, two episodes."""
    return ["--recipe", "tiny", "--families", "meadow", "--train-scenes", "meadow:0-1",
            "--eval-scenes", "1000-1000", "--episodes", "2", "--env",
            "scene__texels_per_metre=4", "--no-progress", "--no-baselines",
            "--out", str(out)]  # fmt: skip


@pytest.mark.slow
def test_tiny_segmenter_ppo_study_trains_detector_then_policy(tmp_path, monkeypatch, capsys):
    pytest.importorskip("torch")
    tiny = bench.segmenter_ppo("tiny", segmenter_steps=2, steps=256, num_envs=4,
                               batch_size=128, torch_threads=1, numba_threads=1,
                               checkpoint_every=256, select_every=0)  # fmt: skip
    monkeypatch.setitem(bench.RECIPES, "tiny", tiny)
    argv = _tiny_meadow_study(tmp_path)
    assert bench.main(argv) == 0
    first = capsys.readouterr().out
    job = tmp_path / "tiny" / "trained"
    record = json.loads((job / "seed0-ppo" / "run.json").read_text())
    assert record["encoder"] == "segmenter"
    assert record["segmenter"] == str(job / "seed0-segmenter.pt")
    assert (job / "eval-seed0" / "meadow" / "summary.json").is_file()
    companion = json.loads(
        (job / "eval-seed0-explicit-learned" / "meadow" / "summary.json").read_text()
    )
    assert companion["agent"] == "explicit-learned" and companion["episodes"] == 2
    assert "explicit-learned |" in first

    import safeland.train.run

    _assert_rerun_redoes_nothing(monkeypatch, capsys, argv, first, (safeland.train.run, "train"))


def test_the_copy_recipe_selects_on_other_seeds_of_the_trained_families():
    validation = bench.validation_scenes("meadow:0-79,urban:0-79")
    assert validation == "meadow:2000-2049,urban:2000-2049"
    with pytest.raises(ConfigError, match="procedural families"):
        bench.validation_scenes("checkerboard")
    recipe = bench.RECIPES["segmenter-copy-ppo"]
    job = bench.TrainJob("meadow:0-1", 3, Path("/j"), EnvConfig())
    assert recipe.run_dirs(job) == [Path("/j/seed3-dagger"), Path("/j/seed3-ppo")]


@pytest.mark.slow
def test_tiny_symmetric_copy_study_fits_its_states_in_eight_orientations(
    tmp_path, monkeypatch, capsys
):
    pytest.importorskip("torch")
    tiny = bench.segmenter_dagger("tiny", segmenter_steps=2, iterations=1, epochs=1.0,
                                  teacher="explicit-learned", symmetry=True)  # fmt: skip
    monkeypatch.setitem(bench.RECIPES, "tiny", tiny)
    assert bench.main(_tiny_meadow_study(tmp_path)) == 0
    copy = json.loads((tmp_path / "tiny" / "trained" / "seed0-dagger" / "run.json").read_text())
    assert copy["teacher"] == "explicit-learned" and copy["finished"]
    assert copy["schedule"]["symmetry"] is True


@pytest.mark.slow
def test_tiny_copy_study_distils_then_fine_tunes(tmp_path, monkeypatch, capsys):
    pytest.importorskip("torch")
    tiny = bench.segmenter_copy_ppo("tiny", segmenter_steps=2, iterations=2, epochs=1.0,
                                    steps=256, num_envs=4, batch_size=128, torch_threads=1,
                                    numba_threads=1, checkpoint_every=256, select_every=128,
                                    select_episodes=2, critic_warmup=128)  # fmt: skip
    monkeypatch.setitem(bench.RECIPES, "tiny", tiny)
    argv = _tiny_meadow_study(tmp_path)
    assert bench.main(argv) == 0
    job = tmp_path / "tiny" / "trained"
    copy = json.loads((job / "seed0-dagger" / "run.json").read_text())
    assert copy["teacher"] == "explicit-learned" and copy["finished"]
    tuned = json.loads((job / "seed0-ppo" / "run.json").read_text())
    assert tuned["init_from"]["path"] == str(job / "seed0-dagger" / "model.zip")
    assert tuned["selection"]["scenes"] == "meadow:2000-2049"
    assert tuned["preset"]["critic_warmup"] == 128
    assert (job / "eval-seed0" / "meadow" / "summary.json").is_file()
    first = capsys.readouterr().out
    assert "the policy against its planner on the same episodes (paired)" in first
    assert "| trained seed 0 | explicit-learned | " in first
    # Sampled actions: the policy is flown again into its own folder, the planner is not.
    planner = job / "eval-seed0-explicit-learned" / "meadow" / "summary.json"
    stamp = planner.stat().st_mtime_ns
    assert bench.main([*argv, "--stochastic"]) == 0
    sampled = json.loads((job / "eval-seed0-sampled" / "meadow" / "summary.json").read_text())
    assert sampled["deterministic"] is False and sampled["episodes"] == 2
    assert planner.stat().st_mtime_ns == stamp
    assert not (job / "eval-seed0-sampled-explicit-learned").exists()
    # Bounded patience: the policy again into its own folder, the planner as always.
    assert bench.main([*argv, "--patience", "5"]) == 0
    bounded = json.loads((job / "eval-seed0-patience5" / "meadow" / "summary.json").read_text())
    assert bounded["patience"] == 5 and bounded["deterministic"] is True
    assert planner.stat().st_mtime_ns == stamp


def test_explicit_learned_recipe_trains_no_policy_and_evaluates_its_segmenter(tmp_path):
    recipe = bench.RECIPES["explicit-learned"]
    job = bench.TrainJob("meadow:0-1", 3, tmp_path, EnvConfig())
    assert recipe.run_dirs(job) == [] and recipe.companions is None
    assert recipe.model(job) == tmp_path / "seed3-segmenter.pt"
    assert recipe.agent(job) == f"explicit-learned:{tmp_path / 'seed3-segmenter.pt'}"
    args = _args(tmp_path, "--leave-out", "urban", "--recipe", "explicit-learned",
                 "--families", "meadow", "urban")  # fmt: skip
    (plan,) = bench.plan_jobs(args)
    evals = bench.plan_evaluations(plan, args, EnvConfig())
    seg = tmp_path / "explicit-learned" / "leave-out-urban" / "seed0-segmenter.pt"
    assert {e.agent for e in evals} == {f"explicit-learned:{seg}"}


def test_a_segmenter_of_other_scenes_is_refused_not_reused(tmp_path):
    pytest.importorskip("torch")
    from safeland.agents.detector import SafeGroundNet, SegmenterArch, save_segmenter

    path = tmp_path / "seed0-segmenter.pt"
    save_segmenter(SafeGroundNet(SegmenterArch(stem=4, width=8, dilations=(1,))), path,
                   {"train_scenes": "urban:0-1"})  # fmt: skip
    job = bench.TrainJob("urban:0-1", 0, tmp_path, EnvConfig())
    bench.train_segmenter_file(path, job, steps=1)  # reused: nothing trained
    with pytest.raises(ConfigError, match="trained on 'urban:0-1', not on 'meadow:0-1'"):
        bench.train_segmenter_file(path, bench.TrainJob("meadow:0-1", 0, tmp_path, EnvConfig()),
                                   steps=1)  # fmt: skip
    save_segmenter(SafeGroundNet(SegmenterArch(stem=4, width=8, dilations=(1,))), path, {})
    with pytest.raises(ConfigError, match="records no training scenes"):
        bench.train_segmenter_file(path, job, steps=1)


def test_segmenter_training_settings_reach_the_job_and_bad_ones_fail_clearly(tmp_path, capsys):
    args = _args(tmp_path, "--recipe", "explicit-learned", "--segmenter-train",
                 "augment__gamma=0.5", "--segmenter-train", "low_share=0.4")  # fmt: skip
    (job,) = bench.plan_jobs(args)
    training = bench.train_job(job, args, EnvConfig()).segmenter_training
    assert (training.augment.gamma, training.low_share, training.augment.noise) == (0.5, 0.4, 6.0)
    assert _args(tmp_path, "--recipe", "explicit-learned").segmenter_training is None
    for argv, message in (
        (["--recipe", "explicit-learned", "--segmenter-train", "steps=5"],
         "'steps=5': steps is set by the recipe"),
        (["--recipe", "explicit-learned", "--segmenter-train", "augment__gama=1"],
         "RandomizationConfig has no field 'gama'"),
        (["--recipe", "explicit-learned", "--segmenter-train", "augment__gamma=5"],
         "RandomizationConfig.gamma must be in [0, 2.0]"),
        (["--segmenter-train", "augment__gamma=0.5"],
         "recipe 'fast-finetune' trains no detector; one of ['explicit-learned'"),
    ):  # fmt: skip
        with pytest.raises(SystemExit):
            _args(tmp_path, *argv)
        assert message in capsys.readouterr().err


def test_a_segmenter_trained_otherwise_is_refused_not_reused(tmp_path):
    pytest.importorskip("torch")
    import dataclasses

    from safeland.agents.detector import SafeGroundNet, SegmenterArch, save_segmenter
    from safeland.train.segmenter import SegmenterTraining

    net = SafeGroundNet(SegmenterArch(stem=4, width=8, dilations=(1,)))
    path = tmp_path / "seed0-segmenter.pt"
    save_segmenter(net, path, {"train_scenes": "urban:0-1"})  # an older file: the defaults
    plain = bench.TrainJob("urban:0-1", 0, tmp_path, EnvConfig())
    bench.train_segmenter_file(path, plain, steps=1)  # reused: nothing trained
    default = SegmenterTraining()
    toned = dataclasses.replace(
        default, low_share=0.4, augment=dataclasses.replace(default.augment, gamma=0.5)
    )
    job = dataclasses.replace(plain, segmenter_training=toned)
    with pytest.raises(ConfigError, match=r"trained otherwise \(low_share = 0.3, not 0.4; "
                       r"augment__gamma = 0.0, not 0.5\)"):  # fmt: skip
        bench.train_segmenter_file(path, job, steps=1)
    record = {
        "train_scenes": "urban:0-1",
        "augment": dataclasses.asdict(toned.augment),
        "training": {**dataclasses.asdict(toned), "steps": 1, "threads": 2, "prefetch": False},
    }
    save_segmenter(net, path, record)  # threads and prefetch do not change what it learns
    bench.train_segmenter_file(path, job, steps=1)
    with pytest.raises(ConfigError, match="augment__gamma = 0.5, not 0.0"):
        bench.train_segmenter_file(path, plain, steps=1)


def _tiny_explicit_learned_study(tmp_path, monkeypatch, *extra: str) -> list[str]:
    """The argv of a tiny leave-coast-out study of a 2-step ``explicit-learned`` recipe."""
    monkeypatch.setitem(bench.RECIPES, "tiny", bench.explicit_learned("tiny", segmenter_steps=2))
    return ["--leave-out", "coast", "--recipe", "tiny", "--families", "meadow", "coast",
            "--train-seeds", "0-1", "--eval-scenes", "1000-1000", "--episodes", "2",
            "--env", "scene__texels_per_metre=4", "--no-progress", "--no-baselines",
            *extra, "--out", str(tmp_path)]  # fmt: skip


@pytest.mark.slow
def test_tiny_explicit_learned_study_runs_then_reuses_everything(tmp_path, monkeypatch, capsys):
    pytest.importorskip("torch")
    argv = _tiny_explicit_learned_study(tmp_path, monkeypatch)
    assert bench.main(argv) == 0
    first = capsys.readouterr().out
    job = tmp_path / "tiny" / "leave-out-coast"
    assert (job / "seed0-segmenter.pt").is_file()
    for family in ("meadow", "coast"):
        summary = json.loads((job / "eval-seed0" / family / "summary.json").read_text())
        assert summary["agent"].startswith("explicit-learned") and summary["episodes"] == 2
    assert "| coast | 0 |" in first and "seed0-segmenter.pt 2 steps in" in first

    import safeland.train.segmenter

    trainer = (safeland.train.segmenter, "train_segmenter")
    _assert_rerun_redoes_nothing(monkeypatch, capsys, argv, first, trainer)


@pytest.mark.slow
def test_tiny_study_trains_its_detector_with_the_given_settings(tmp_path, monkeypatch, capsys):
    pytest.importorskip("torch")
    from safeland.agents.detector import load_segmenter

    argv = _tiny_explicit_learned_study(tmp_path, monkeypatch, "--segmenter-train",
                                        "low_share=0.4", "--segmenter-train",
                                        "augment__gamma=0.5")  # fmt: skip
    assert bench.main(argv) == 0
    assert "its detector with --segmenter-train low_share=0.4 augment__gamma=0.5" in (
        capsys.readouterr().out
    )
    meta = load_segmenter(tmp_path / "tiny" / "leave-out-coast" / "seed0-segmenter.pt")[1]
    assert (meta["augment"]["gamma"], meta["training"]["low_share"], meta["steps"]) == (0.5, 0.4, 2)
    with pytest.raises(ConfigError, match="augment__gamma = 0.5, not 0.0"):
        bench.main(_tiny_explicit_learned_study(tmp_path, monkeypatch, "--segmenter-train",
                                                "low_share=0.4"))  # fmt: skip


@pytest.mark.slow
def test_tiny_study_trains_its_models_as_ray_trials(tmp_path, monkeypatch, capsys):
    pytest.importorskip("ray.tune")
    tiny = bench.fast_finetune("tiny", 256, 128, num_envs=4, batch_size=128, torch_threads=1,
                               numba_threads=1, checkpoint_every=128)  # fmt: skip
    monkeypatch.setitem(bench.RECIPES, "tiny", tiny)
    argv = ["--recipe", "tiny", "--families", "meadow", "--train-scenes", "meadow:0-1",
            "--seeds", "0", "1", "--eval-scenes", "1000-1000", "--episodes", "2",
            "--env", "scene__texels_per_metre=4", "--no-progress", "--no-baselines",
            "--ray", "--out", str(tmp_path)]  # fmt: skip
    assert bench.main(argv) == 0
    assert "| trained seed 1 |" in capsys.readouterr().out
    (experiment,) = (tmp_path / "tune").iterdir()
    assert {p.name for p in experiment.iterdir() if p.is_dir()} == {
        "trained-seed0", "trained-seed1"
    }  # fmt: skip
    for run in ("seed0-ft", "seed1-ft"):
        record = json.loads((tmp_path / "tiny" / "trained" / run / "run.json").read_text())
        assert record["finished"]["num_timesteps"] >= 128


def test_a_finished_copy_is_reused_only_at_the_level_its_teacher_plans_at(tmp_path):
    from safeland.agents.explicit_learned import SAFE_LEVEL

    job = bench.TrainJob("urban:0-1", 0, tmp_path, EnvConfig(), progress=False)
    run = tmp_path / "copy"
    run.mkdir()
    record = {"finished": {"states": 1}}  # a copy from before levels were recorded: at 0.5
    (run / "run.json").write_text(json.dumps(record))
    bench.distill_run(None, run, job, tmp_path / "s.pt", None, "explicit-lsd")  # 0.5 still
    with pytest.raises(ConfigError, match="at the safe level 0.5, which now plans at 0.7"):
        bench.distill_run(None, run, job, tmp_path / "s.pt", None, "explicit-learned")
    record["teacher_safe_level"] = SAFE_LEVEL
    (run / "run.json").write_text(json.dumps(record))
    bench.distill_run(None, run, job, tmp_path / "s.pt", None, "explicit-learned")  # reused
    assert json.loads((run / "run.json").read_text()) == record
