"""Sweep files: the grid of trials they give, every field checked, the sweep directory, one
trial's work without Ray and the summary table."""

import json

import pytest

from safeland.config import ConfigError
from safeland.evaluation.stats import wilson_interval
from safeland.train.sweep import (
    MAX_SWEEP_FILE_BYTES,
    MAX_TRIALS,
    SweepDir,
    markdown_summary,
    parse_sweep,
    read_sweep_file,
    summary_rows,
    write_table,
)

TINY_HP = {"num_envs": 4, "n_steps": 16, "batch_size": 32, "n_epochs": 1,
           "cnn_channels": [4, 8, 8], "image_features": 16, "pi_layers": [16],
           "vf_layers": [16], "checkpoint_every": 64}  # fmt: skip


def _doc(**sections):
    doc = {"train": {"preset": "fast", "total_steps": 128, "hp": dict(TINY_HP)}}
    doc.update(sections)
    return doc


def test_the_grid_has_one_trial_per_combination_seed_last():
    sweep = parse_sweep(_doc(axes={"seed": [0, 1], "reward": ["fast", "early-termination"],
                                   "hp": {"ent_coef": [0.0, "1e-2"]}}))  # fmt: skip
    assert len(sweep.trials) == 8
    assert sweep.axes == ("reward", "hp.ent_coef", "seed")
    first = sweep.trials[0]
    assert first.name == "reward-fast_ent_coef-0.0_seed-0"
    assert first.arm == "reward=fast, hp.ent_coef=0.0"
    assert [t.seed for t in sweep.trials[:2]] == [0, 1]
    assert {t.arm for t in sweep.trials[:2]} == {first.arm}
    assert sweep.trials[3].preset.ent_coef == pytest.approx(0.01)  # "1e-2" parsed as --hp does
    assert all(t.preset.torch_threads == 1 == t.preset.numba_threads for t in sweep.trials)
    assert all(t.total_steps == 128 and t.preset.n_steps == 16 for t in sweep.trials)


def test_a_seed_count_scene_sets_and_left_out_families():
    sweep = parse_sweep(_doc(
        train={"scenes": "meadow:0-9,urban:0-9,glacier:0-9", "hp": {}},
        axes={"seed": 2, "leave_out": ["urban", "glacier"]},
        evaluate={"scenes": "meadow:1000-1001,urban:1000-1001,glacier:1000-1001",
                  "held_out": True, "episodes": 6},
    ))  # fmt: skip
    assert [t.seed for t in sweep.trials] == [0, 1, 0, 1]
    assert sweep.trials[0].scenes == "meadow:0-9,glacier:0-9"
    assert sweep.trials[2].scenes == "meadow:0-9,urban:0-9"
    assert sweep.trials[2].left_out == "glacier"
    assert sweep.trials[0].evaluation.episodes == 6
    assert sweep.trials[0].eval_scenes.startswith("meadow:1000")


def test_defaults_one_trial_on_checkerboard_evaluated_there():
    sweep = parse_sweep({"train": {"preset": "fast"}})
    (trial,) = sweep.trials
    assert trial.name == "trial" and trial.arm == "base"
    assert trial.scenes == trial.eval_scenes == "checkerboard"
    assert trial.reward == "fast" and trial.total_steps == 400_000 and trial.seed == 0
    assert sweep.resources.threads == 1 and sweep.resources.max_failures == 3


def test_a_trial_round_trips_through_its_record():
    sweep = parse_sweep(_doc(axes={"reward": ["fast", "early-termination"]},
                             train={"env": {"randomize__noise": 4}, "hp": TINY_HP}))  # fmt: skip
    from safeland.train.sweep import Sweep

    again = Sweep.from_dict(json.loads(json.dumps(sweep.to_dict())))
    assert again == sweep
    bounded = parse_sweep(_doc(evaluate={"patience": 60}))
    bounded_again = Sweep.from_dict(json.loads(json.dumps(bounded.to_dict())))
    assert bounded_again == bounded and bounded_again.trials[0].evaluation.patience == 60
    assert again.trials[0].config.randomize.noise == 4.0


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ({"trian": {}}, "trian must be a field of the sweep file, one of ['name', 'train'"),
        ({"train": {"preset": "slow"}}, "train.preset must be one of ['fast'"),
        ({"train": {"rewrd": "fast"}}, "train.rewrd must be a field of train"),
        ({"train": {"reward": "best"}}, "train.reward must be one of ["),
        ({"train": {"seed": -1}}, "the training seed (--seed) must be an integer in [0,"),
        ({"train": {"total_steps": 0}}, "train.total_steps must be an integer >= 1"),
        ({"train": {"scenes": "moon:1"}}, "moon"),
        ({"train": {"hp": {"lr": 1}}}, "train.hp: TrainPreset has no field 'lr'"),
        ({"train": {"hp": {"n_epochs": "many"}}}, "train.hp n_epochs must be an integer"),
        (
            {"train": {"hp": {"torch_threads": 4}}},
            "train.hp.torch_threads must be left to resources.threads",
        ),
        ({"train": {"env": {"scene__cache_size": 0}}}, "SceneConfig.cache_size"),
        ({"train": {"env": {"scene__colour": 1}}}, "SceneConfig has no field 'colour'"),
        ({"axes": {"seed": []}}, "axes.seed must be a list of 1 to 64 values"),
        ({"axes": {"seed": 0}}, "axes.seed must be a count in [1, 64]"),
        ({"axes": {"reward": "fast"}}, "axes.reward must be a list of 1 to 64 values"),
        ({"axes": {"reward": ["fast", "fast"]}}, "axes.reward must be a list of distinct"),
        ({"axes": {"reward": ["fast", "best"]}}, "(trial reward=best)"),
        ({"axes": {"colour": [1]}}, "axes.colour must be a field of axes"),
        ({"axes": {"hp": {"ent_coef": [{"a": 1}]}}}, "axes.hp.ent_coef[0] must be a string"),
        ({"axes": {"hp": {"gamma": [0.9, 2.0]}}}, "TrainPreset.gamma must be in (0, 1]"),
        (
            {"axes": {"leave_out": ["urban"]}},
            "leave_out must be a family of the scene set 'checkerboard'",
        ),
        (
            {
                "axes": {
                    "seed": 64,
                    "reward": ["fast", "early-termination"],
                    "hp": {"n_epochs": [1, 2, 3, 4, 5]},
                }
            },
            f"a grid of at most {MAX_TRIALS} trials",
        ),
        ({"evaluate": {"episodes": 0}}, "evaluate.episodes must be an integer >= 1"),
        ({"evaluate": {"held_out": "yes"}}, "evaluate.held_out must be true or false"),
        ({"evaluate": {"held_out": True}}, "evaluation scenes must be disjoint"),
        ({"evaluate": {"rounds": 3}}, "evaluate.rounds must be a field of evaluate"),
        ({"evaluate": {"patience": -1}}, "evaluate.patience must be an integer >= 0"),
        ({"resources": {"threads": 0}}, "resources.threads must be an integer in [1, 256]"),
        ({"resources": {"max_failures": -1}}, "resources.max_failures must be an integer"),
        ({"name": "a b"}, "name must be 1 to 64 letters"),
        ([1, 2], "the sweep file must be a mapping"),
    ],
)
def test_bad_sweep_files_name_the_field_and_what_it_allows(doc, message):
    with pytest.raises(ConfigError) as info:
        parse_sweep(doc)
    assert message in str(info.value)


def test_trial_names_must_differ():
    with pytest.raises(ConfigError, match="each trial its own directory name"):
        parse_sweep({"axes": {"scenes": ["meadow:0-1", "meadow:0-1 "]}})


def test_sweep_files_are_bounded_yaml(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("#" * (MAX_SWEEP_FILE_BYTES + 1))
    with pytest.raises(ConfigError, match=f"at most {MAX_SWEEP_FILE_BYTES} bytes"):
        read_sweep_file(path)
    path.write_text("train: [unclosed")
    with pytest.raises(ConfigError, match="is not YAML"):
        read_sweep_file(path)
    path.write_text("train:\n  preset: fast\n  reward: best\n")
    with pytest.raises(ConfigError, match=r"sweep file '.*big.yaml': train.reward"):
        read_sweep_file(path)
    path.write_text("train: !!python/object:os.system {}\n")
    with pytest.raises(ConfigError, match="is not YAML"):  # safe_load builds no objects
        read_sweep_file(path)
    path.write_text("a: &a [x, x, x]\nb: &b [*a, *a, *a]\ntrain: {preset: *b}\n")
    with pytest.raises(ConfigError, match=r"is not YAML.*alias \*a"):  # no alias expands
        read_sweep_file(path)
    path.write_text("[" * 30_000 + "]" * 30_000)
    with pytest.raises(ConfigError, match="is not YAML.*nested too deeply"):
        read_sweep_file(path)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        read_sweep_file(tmp_path / "missing.yaml")
    path.write_text("train: {preset: fast}\n")
    assert read_sweep_file(path).name == "big"


def test_a_sweep_directory_is_new_or_resumed_with_the_same_trials(tmp_path):
    pytest.importorskip("stable_baselines3")  # atomic writes
    sweep = parse_sweep(_doc(axes={"seed": 2}))
    where = SweepDir(tmp_path / "s")
    where.prepare(sweep, resume=False)
    assert where.read() == sweep
    with pytest.raises(FileExistsError, match="pass --resume"):
        where.prepare(sweep, resume=False)
    where.prepare(sweep, resume=True)
    with pytest.raises(ValueError, match="other trials"):
        where.prepare(parse_sweep(_doc(axes={"seed": 3})), resume=True)
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "x").write_text("")
    with pytest.raises(FileExistsError, match="holds no sweep"):
        SweepDir(tmp_path / "busy").prepare(sweep, resume=False)
    with pytest.raises(FileNotFoundError, match="is not a sweep directory"):
        SweepDir(tmp_path / "busy").read()


def _fake_trial(where, trial, successes, episodes, wall, families=None):
    run_dir, eval_dir = where.run_dir(trial), where.eval_dir(trial)
    run_dir.mkdir(parents=True)
    eval_dir.mkdir(parents=True)
    finished = {"num_timesteps": trial.total_steps, "wall_s": wall}
    (run_dir / "run.json").write_text(json.dumps({"finished": finished}))
    summary = {"agent": trial.name, "successes": successes, "episodes": episodes,
               "success_rate": successes / episodes, "families": families or {}}  # fmt: skip
    (eval_dir / "summary.json").write_text(json.dumps(summary))


def test_the_table_pools_seeds_with_wilson_intervals_and_their_spread(tmp_path):
    pytest.importorskip("stable_baselines3")  # atomic writes
    sweep = parse_sweep(_doc(axes={"reward": ["fast", "early-termination"], "seed": 3}))
    where = SweepDir(tmp_path)
    where.prepare(sweep, resume=False)
    counts = [(10, 50, 30.0), (20, 50, 40.0), (30, 50, 50.0), (5, 50, 10.0), (7, 50, 12.0)]
    for trial, (k, n, wall) in zip(sweep.trials, counts, strict=False):  # the last one unfinished
        _fake_trial(where, trial, k, n, wall)
    fast, early = summary_rows(tmp_path)
    assert (fast["arm"], fast["done"], fast["trials"]) == ("reward=fast", 3, 3)
    assert (fast["successes"], fast["episodes"]) == (60, 150)
    assert fast["ci95"] == pytest.approx(wilson_interval(60, 150))
    assert fast["seed_mean"] == pytest.approx(0.4)
    assert fast["seed_sd"] == pytest.approx(0.2)  # rates 0.2, 0.4, 0.6
    assert fast["train_wall_s"] == pytest.approx(40.0)
    assert (early["done"], early["successes"], early["episodes"]) == (2, 12, 100)
    assert early["seed_mean"] == pytest.approx(0.12)
    assert early["seed_sd"] == pytest.approx(0.02 * 2**0.5)
    md, text = write_table(tmp_path)
    lo, hi = wilson_interval(60, 150)
    assert f"| reward=fast | 3/3 | 60/150 | 0.40 [{lo:.2f}, {hi:.2f}] | 0.40 +- 0.20 |" in text
    assert "| reward=early-termination | 2/3 | 12/100 |" in text
    assert "5 of 6 trials done" in md.read_text()
    assert json.loads((tmp_path / "table.json").read_text())[0]["successes"] == 60


def test_the_table_counts_the_left_out_family(tmp_path):
    pytest.importorskip("stable_baselines3")  # atomic writes
    sweep = parse_sweep(_doc(train={"scenes": "meadow:0-3,urban:0-3", "hp": TINY_HP},
                             axes={"leave_out": ["urban"], "seed": 2},
                             evaluate={"scenes": "meadow:9,urban:9"}))  # fmt: skip
    where = SweepDir(tmp_path)
    where.prepare(sweep, resume=False)
    fam = {"urban": {"successes": 3, "episodes": 10}, "meadow": {"successes": 9, "episodes": 10}}
    for trial in sweep.trials:
        _fake_trial(where, trial, 12, 20, 1.0, families=fam)
    (row,) = summary_rows(tmp_path)
    assert row["left_out"]["successes"] == 6 and row["left_out"]["episodes"] == 20
    assert "urban: 6/20 [" in markdown_summary([row])
    empty = {"arm": "x", "trials": 2, "done": 0}
    assert "| x | 0/2 | - |" in markdown_summary([empty])


def test_one_trial_trains_evaluates_and_is_never_recomputed(tmp_path):
    pytest.importorskip("stable_baselines3")
    from safeland.train.sweep import SweepJob

    sweep = parse_sweep(_doc(evaluate={"episodes": 3, "num_envs": 3}))
    where = SweepDir(tmp_path)
    where.prepare(sweep, resume=False)
    job = SweepJob(sweep.trials[0], tmp_path)
    seen = []
    metrics = job.run(on_checkpoint=seen.append)
    assert metrics["num_timesteps"] == 128 and metrics["episodes"] == 3
    assert seen and seen[-1] == 128  # each checkpoint was announced
    model = job.out / "model.zip"
    mtime = model.stat().st_mtime_ns
    assert job.run(on_checkpoint=seen.append) == metrics and model.stat().st_mtime_ns == mtime
    record = json.loads((job.out / "run.json").read_text())
    assert record["seed"] == 0 and record["preset"]["torch_threads"] == 1
    summary = json.loads((where.eval_dir(job.trial) / "summary.json").read_text())
    assert summary["agent"] == "trial" and summary["episodes"] == 3
    (row,) = summary_rows(tmp_path)
    assert row["done"] == 1 and row["episodes"] == 3


@pytest.mark.parametrize("name", ["rewards-by-seed", "leave-one-family-out"])
def test_the_shipped_sweep_files_parse(name):
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "configs" / "sweeps" / f"{name}.yaml"
    sweep = read_sweep_file(path)
    assert sweep.name == name and len(sweep.trials) in (6, 8)
