import io
import json
import zipfile

import pytest

pytest.importorskip("stable_baselines3")

import torch  # noqa: E402

from safeland.train import jobs as jobs_module  # noqa: E402
from safeland.train.jobs import TrainJob, default_workers, run_jobs  # noqa: E402
from safeland.train.presets import train_preset  # noqa: E402

TINY = train_preset("fast").replace(
    num_envs=2,
    n_steps=16,
    batch_size=16,
    n_epochs=1,
    cnn_channels=(4, 8, 8),
    image_features=16,
    pi_layers=(16,),
    vf_layers=(16,),
    checkpoint_every=32,
    torch_threads=1,
    numba_threads=1,
)


def tiny_job(out, seed=0, steps=64):
    return TrainJob(out, TINY, "fast", seed, steps)


def weights(run_dir):
    with zipfile.ZipFile(run_dir / "model.zip") as z:
        return torch.load(io.BytesIO(z.read("policy.pth")), weights_only=True)


def test_runs_in_worker_processes_equal_runs_one_after_the_other(tmp_path):
    serial = run_jobs([tiny_job(tmp_path / "a" / f"s{s}", s) for s in (0, 1)], 1, False)
    parallel = run_jobs([tiny_job(tmp_path / "b" / f"s{s}", s) for s in (0, 1)], 2, False)
    for one, two in zip(serial, parallel, strict=True):
        a, b = weights(one), weights(two)
        assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(weights(serial[0])[k], weights(serial[1])[k]) for k in a)


def test_finished_runs_are_reused_and_interrupted_ones_resume(tmp_path, monkeypatch):
    job = tiny_job(tmp_path / "run", steps=64)
    run_jobs([job], 1, False)
    stamp = (job.out / "model.zip").stat().st_mtime_ns
    assert job.finished() and job.steps_done() == 64
    run_jobs([job], 1, False)
    assert (job.out / "model.zip").stat().st_mtime_ns == stamp  # not trained again

    seen = {}
    from safeland.train import run as run_module

    real = run_module.train

    def spy(*args, **kwargs):
        seen["resume"] = kwargs["resume"]
        return real(*args, **kwargs)

    monkeypatch.setattr(run_module, "train", spy)
    longer = TrainJob(job.out, TINY, "fast", 0, 128)
    (job.out / "model.zip").unlink()  # as if interrupted after its last checkpoint
    assert longer.steps_done() == json.loads((job.out / "run.json").read_text())["checkpoint_steps"]
    longer.run(progress=False)
    assert seen["resume"] is True
    assert json.loads((job.out / "run.json").read_text())["finished"]["num_timesteps"] == 128


def test_progress_reaches_the_caller_after_every_rollout(tmp_path):
    steps = []
    tiny_job(tmp_path / "run", steps=96).run(progress=False, on_progress=steps.append)
    assert steps[0] == 32 and steps[-1] == 96 and steps == sorted(steps)


def test_a_failing_run_is_named_and_the_others_are_kept(tmp_path):
    good = tiny_job(tmp_path / "good")
    bad_dir = tmp_path / "bad"
    bad_dir.mkdir()
    (bad_dir / "notes.txt").write_text("not a run")  # train refuses a non-empty folder
    with pytest.raises(RuntimeError, match="bad"):
        run_jobs([good, tiny_job(bad_dir, seed=1)], 2, False)
    assert (bad_dir / "notes.txt").read_text() == "not a run"


def test_bad_job_lists_fail_before_any_work(tmp_path):
    job = tiny_job(tmp_path / "same")
    with pytest.raises(ValueError, match="share a run directory"):
        run_jobs([job, tiny_job(tmp_path / "same", seed=1)], 1, False)
    for workers in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="workers must be an integer >= 1"):
            run_jobs([job], workers, False)
    assert not (tmp_path / "same").exists()


def test_default_workers_fit_the_cores_at_the_presets_threads(monkeypatch):
    monkeypatch.setattr(jobs_module, "available_cores", lambda: 8)
    assert default_workers(TINY) == 8
    assert default_workers(TINY.replace(torch_threads=2)) == 4
    assert default_workers(TINY.replace(torch_threads=16, numba_threads=16)) == 1


def test_a_run_stopped_before_its_first_checkpoint_starts_again(tmp_path):
    job = tiny_job(tmp_path / "run", steps=64)
    run_jobs([job], 1, False)
    for name in ("model.zip", "checkpoint.zip", "checkpoint.json"):
        (job.out / name).unlink(missing_ok=True)  # as if killed before its first checkpoint
    job.run(progress=False)
    assert job.finished()
    record = json.loads((job.out / "run.json").read_text())
    assert len(record["segments"]) == 1 and record["finished"]["num_timesteps"] == 64
    # a folder holding anything else is not cleared: train() refuses it, naming --resume
    other = tmp_path / "other"
    other.mkdir()
    (other / "run.json").write_text("{}")
    (other / "notes.txt").write_text("mine")
    with pytest.raises(FileExistsError):
        tiny_job(other).run(progress=False)
    assert (other / "notes.txt").read_text() == "mine"


def test_steps_done_does_not_read_a_run_record_over_the_size_limit(tmp_path):
    import tracemalloc

    from safeland.config import MAX_RECORD_BYTES

    job = tiny_job(tmp_path / "run")
    job.out.mkdir()
    with open(job.out / "run.json", "wb") as fh:  # sparse: no disk space
        fh.truncate(4 * MAX_RECORD_BYTES)
    tracemalloc.start()
    try:
        assert job.steps_done() == 0
        assert tracemalloc.get_traced_memory()[1] < MAX_RECORD_BYTES
    finally:
        tracemalloc.stop()
