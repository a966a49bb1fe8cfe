import csv
import json

import numpy as np
import pytest

from safeland.agents import RandomDownAgent
from safeland.config import MAX_RECORD_BYTES, EnvConfig, EvaluationConfig
from safeland.evaluation import evaluate, read_result, read_summary, write_result
from safeland.evaluation.results import RESULT_FILES, markdown_table, prepare_output_dir
from safeland.evaluation.runner import EPISODE_FIELDS, STEP_FIELDS


@pytest.fixture(scope="module")
def result():
    cfg = EnvConfig().replace(task__max_steps=30, reward="fov-height-100-300")
    return evaluate(RandomDownAgent(), cfg, EvaluationConfig(episodes=6, seed=2), progress=False)


def test_files_round_trip_exactly(result, tmp_path):
    out = write_result(result, tmp_path / "run")
    assert sorted(p.name for p in out.iterdir()) == sorted(RESULT_FILES)
    back = read_result(out)
    assert back.agent == result.agent and back.config == result.config
    assert back.evaluation == result.evaluation
    for f in STEP_FIELDS:
        assert back.steps[f].tobytes() == result.steps[f].tobytes()
    for f in EPISODE_FIELDS:
        np.testing.assert_array_equal(back.episodes[f], result.episodes[f])
    assert back.summary() == json.loads((out / "summary.json").read_text()) == read_summary(out)


def test_csv_and_markdown(result, tmp_path):
    out = write_result(result, tmp_path / "run")
    rows = list(csv.DictReader(open(out / "episodes.csv")))
    assert len(rows) == 6 and list(rows[0]) == list(EPISODE_FIELDS)
    assert [r["outcome"] for r in rows] == result.episodes["outcome"].tolist()
    assert [float(r["return"]) for r in rows] == result.episodes["return"].tolist()
    s = result.summary()
    md = (out / "summary.md").read_text().splitlines()
    assert md[0].startswith("| agent | episodes | successes | success rate | 95 % CI")
    lo, hi = s["ci95"]
    assert md[2] == markdown_table([s]).splitlines()[2]
    assert f"| random-down | 6 | {s['successes']} | {s['success_rate']:.2f} | " \
           f"[{lo:.2f}, {hi:.2f}] |" in md[2]  # fmt: skip


def test_existing_directory_is_never_overwritten_silently(result, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    with pytest.raises(FileExistsError, match=f"{out}.*--overwrite"):
        write_result(result, out)
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    with pytest.raises(FileExistsError, match="notes.txt"):
        write_result(result, out, overwrite=True)  # not a file safeland wrote
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    (out / "notes.txt").unlink()
    write_result(result, out)
    (out / "figures").mkdir()
    (out / "figures" / "success.png").write_bytes(b"old figure")
    write_result(result, out, overwrite=True)  # the folder is emptied: no stale figures
    assert sorted(p.name for p in out.iterdir()) == sorted(RESULT_FILES)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left
    prepare_output_dir(tmp_path / "empty")  # missing is fine
    (tmp_path / "file").write_text("x")
    with pytest.raises(FileExistsError, match="not a directory"):
        prepare_output_dir(tmp_path / "file")


def test_reading_a_non_result_directory_names_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="summary.json.*not an evaluation directory"):
        read_result(tmp_path)


@pytest.mark.parametrize("name", ["summary.json", "config.json"])
def test_a_result_file_over_the_size_limit_is_refused_naming_it(result, tmp_path, name):
    out = write_result(result, tmp_path / "run")
    with open(out / name, "r+b") as fh:  # grown sparse: no disk space
        fh.truncate(MAX_RECORD_BYTES + 1)
    with pytest.raises(ValueError, match=rf"^result file '.*{name}' must be at most "
                       rf"{MAX_RECORD_BYTES} bytes, got {MAX_RECORD_BYTES + 1}$"):  # fmt: skip
        read_result(out)


def test_a_continuous_result_round_trips_with_its_velocities(tmp_path):
    from safeland.agents import FlareLandAgent
    from safeland.evaluation.runner import VELOCITY_FIELDS

    cfg = EnvConfig().replace(motion__action_space="continuous", wind="breeze",
                              reward="continuous")  # fmt: skip
    res = evaluate(FlareLandAgent(), cfg, EvaluationConfig(episodes=4, num_envs=2),
                   progress=False)  # fmt: skip
    assert res.steps["action"].shape == (len(res.steps["z"]), 4)
    out = write_result(res, tmp_path / "run")
    back = read_result(out)
    for f in STEP_FIELDS + VELOCITY_FIELDS:
        assert back.steps[f].tobytes() == res.steps[f].tobytes()
    summary = read_summary(out)
    speeds = summary["touchdown_speed"]
    down = [-res.trajectory(k)["vz"][-1] for k in range(4)]
    assert speeds["touchdowns"] == 4 and speeds["vertical_median"] == pytest.approx(
        float(np.median(down))
    )
    assert "| crash |" in markdown_table([summary]) and "| crash |" not in markdown_table(
        [res.summary() | {"outcomes": {k: v for k, v in summary["outcomes"].items()
                                       if k != "crash"}}]
    )  # fmt: skip


def test_a_segmenters_evaluation_is_reused_only_for_that_file(tmp_path):
    import os
    import shutil
    from importlib.resources import files

    from safeland.agents import make_agent
    from safeland.agents.detector import file_sha256
    from safeland.evaluation.results import recorded_summary

    seg = tmp_path / "seg.pt"
    shutil.copy(files("safeland") / "data" / "segmenter-scenes-64.pt", seg)
    spec, cfg = f"explicit-learned:{seg}", EnvConfig().replace(task__max_steps=20)
    ev = EvaluationConfig(episodes=1)
    out = write_result(evaluate(make_agent(spec, cfg), cfg, ev, progress=False), tmp_path / "e")
    assert read_summary(out)["model_sha256"] == file_sha256(seg)
    again = (out, spec, "checkerboard", 1, 0, True)
    assert recorded_summary(*again) is not None
    with open(seg, "ab") as fh:  # another file under the same name, older than the record
        fh.write(b"\0")
    os.utime(seg, (0, 0))
    assert recorded_summary(*again) is None


def test_a_planners_evaluation_records_its_safe_level_and_is_reused_only_at_it(tmp_path):
    import json
    import shutil
    from importlib.resources import files

    from safeland.agents import make_agent, planned_safe_level
    from safeland.agents.explicit_learned import SAFE_LEVEL
    from safeland.evaluation.results import LEVEL_BEFORE_RECORDED, recorded_summary

    seg = tmp_path / "seg.pt"
    shutil.copy(files("safeland") / "data" / "segmenter-scenes-64.pt", seg)
    spec, cfg = f"explicit-learned:{seg}", EnvConfig().replace(task__max_steps=20)
    assert planned_safe_level(spec) == SAFE_LEVEL
    assert planned_safe_level("explicit-lsd") == 0.5 and planned_safe_level("just-land") is None
    ev = EvaluationConfig(episodes=1)
    out = write_result(evaluate(make_agent(spec, cfg), cfg, ev, progress=False), tmp_path / "e")
    assert read_summary(out)["safe_level"] == SAFE_LEVEL
    again = (out, spec, "checkerboard", 1, 0, True, None, None)
    assert recorded_summary(*again, SAFE_LEVEL) is not None
    assert recorded_summary(*again, 0.5) is None  # flown at another level: fly it again
    summary = json.loads((out / "summary.json").read_text())
    del summary["safe_level"]  # a record from before the level was recorded: flown at 0.5
    (out / "summary.json").write_text(json.dumps(summary))
    assert recorded_summary(*again, LEVEL_BEFORE_RECORDED) is not None
    assert recorded_summary(*again, SAFE_LEVEL) is None
    just = write_result(evaluate(make_agent("just-land"), cfg, ev, progress=False), tmp_path / "j")
    assert read_summary(just)["safe_level"] is None
    assert read_result(out).safe_level is None  # the key removed above reads as none recorded
    for bad in ("0.7", 2.0, True):
        summary["safe_level"] = bad
        (out / "summary.json").write_text(json.dumps(summary))
        with pytest.raises(ValueError, match=r"summary.json.*safe_level must be null or a number"):
            read_result(out)
