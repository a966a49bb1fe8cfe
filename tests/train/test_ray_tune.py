"""Sweeps on a local Ray: a trial killed mid-run resumes from its checkpoint; a sweep whose
driver stopped continues with Tuner.restore and recomputes nothing finished."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("ray.tune")

from safeland.train.sweep import SweepDir, run_sweep  # noqa: E402

TINY_HP = (
    "{num_envs: 4, n_steps: 16, batch_size: 32, n_epochs: 1, cnn_channels: [4, 8, 8], "
    "image_features: 16, pi_layers: [16], vf_layers: [16], checkpoint_every: 512}"
)


def _spec(tmp_path, steps: int, max_failures: int = 2):
    path = tmp_path / "sweep.yaml"
    path.write_text(
        f"name: kill-test\n"
        f"train:\n  preset: fast\n  total_steps: {steps}\n  hp: {TINY_HP}\n"
        f"axes:\n  seed: 2\n  reward: [fast, early-termination]\n"
        f"evaluate:\n  episodes: 4\n  num_envs: 4\n"
        f"resources:\n  threads: 1\n  max_failures: {max_failures}\n"
    )
    return path


def _kill_after_first_checkpoint(result_json, killed: dict) -> None:
    """Kill the trial's worker process once it has reported its first checkpoint."""
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        if result_json.is_file():
            for line in result_json.read_text().splitlines():
                row = json.loads(line)
                if row.get("num_timesteps", 0) >= 512 and not row.get("finished"):
                    killed.update(pid=row["pid"], steps=row["num_timesteps"])
                    os.kill(row["pid"], signal.SIGKILL)
                    return
        time.sleep(0.05)


@pytest.mark.slow
def test_a_killed_trial_resumes_from_its_checkpoint_and_the_sweep_finishes(tmp_path):
    out = tmp_path / "sweep"
    victim = "reward-fast_seed-1"
    killed: dict = {}
    killer = threading.Thread(
        target=_kill_after_first_checkpoint,
        args=(out / "tune" / victim / "result.json", killed),
        daemon=True,
    )
    killer.start()
    outcome = run_sweep(_spec(tmp_path, 8192), out, num_cpus=2, verbose=0)
    killer.join(timeout=1)
    assert killed, "the trial was never seen at its first checkpoint"
    assert outcome.failed == {} and len(outcome.results) == 4
    where = SweepDir(out)
    for trial in where.read().trials:
        run_dir = where.run_dir(trial)
        assert (run_dir / "model.zip").is_file()
        assert (where.eval_dir(trial) / "summary.json").is_file()
        record = json.loads((run_dir / "run.json").read_text())
        assert record["finished"]["num_timesteps"] == 8192
        starts = [s["start_steps"] for s in record["segments"]]
        if trial.name == victim:
            # killed after a checkpoint of >= 512 steps: the retry continued from one
            assert len(starts) == 2 and starts[0] == 0 and starts[1] >= 512
            assert record["segments"][1]["resumed"] is True
        else:
            assert starts == [0]
    table = (out / "table.md").read_text()
    assert "| reward=fast | 2/2 | " in table and "| reward=early-termination | 2/2 | " in table
    rows = json.loads((out / "table.json").read_text())
    assert [r["episodes"] for r in rows] == [8, 8]


def _reported(out) -> dict[str, list[dict]]:
    """Each trial's rows of Tune's ``result.json`` so far."""
    rows = {}
    for path in (out / "tune").glob("*/result.json"):
        rows[path.parent.name] = [json.loads(x) for x in path.read_text().splitlines() if x]
    return rows


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def _proc(pid: str, name: str) -> bytes:
    try:
        return (Path("/proc") / pid / name).read_bytes()
    except OSError:
        return b""


def _children(parent: int, command: str) -> set[str]:
    """Process ids of ``parent``'s children running ``command``."""
    found = set()
    for entry in Path("/proc").iterdir():
        stat = _proc(entry.name, "stat").decode(errors="replace")
        if entry.name.isdigit() and stat:
            fields = stat.rpartition(")")[2].split()
            if fields[1] == str(parent) and f"({command})" in stat:
                found.add(entry.name)
    return found


def _workers_of(raylets: set[str]) -> set[int]:
    """Ray worker processes of the raylets ``raylets`` (their ``RAY_RAYLET_PID``)."""
    marks = {f"RAY_RAYLET_PID={r}".encode() for r in raylets}
    return {int(e.name) for e in Path("/proc").iterdir() if e.name.isdigit()
            and marks & set(_proc(e.name, "environ").split(b"\0"))}  # fmt: skip


@pytest.mark.slow
def test_resume_after_the_driver_was_killed_keeps_finished_trials(tmp_path):
    import safeland

    spec, out = _spec(tmp_path, 8192), tmp_path / "sweep"
    env = dict(os.environ, PYTHONPATH=str(Path(safeland.__file__).parents[1]))
    driver = subprocess.Popen(
        [sys.executable, "-c", "import sys; from safeland.cli import main; sys.exit(main())",
         "sweep", str(spec), "--out", str(out), "--cpus", "2"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and driver.poll() is None:
        rows = _reported(out)
        steps = {n: max((x.get("num_timesteps", 0) for x in r), default=0) for n, r in rows.items()}
        finished = any(x.get("finished") for r in rows.values() for x in r)
        if finished and any(512 <= n < 8192 for n in steps.values()):
            break  # one trial finished, another past its first checkpoint
        time.sleep(0.05)
    # The driver, the local Ray it started and that Ray's workers (which would otherwise go on
    # for up to a minute and might finish a run): a machine that lost its power.
    raylets = _children(driver.pid, "raylet")
    os.killpg(driver.pid, signal.SIGKILL)
    assert raylets
    for pid in _workers_of(raylets):  # each its own process group
        os.kill(pid, signal.SIGKILL)
    driver.wait()
    where = SweepDir(out)
    trials = {t.name: t for t in where.read().trials}
    runs = {n: where.run_dir(t) for n, t in trials.items()}
    done = {n for n, r in runs.items() if (r / "model.zip").is_file()}
    interrupted = {n for n, r in runs.items() if n not in done and (r / "checkpoint.zip").is_file()}
    assert done and interrupted, "the sweep was not caught between a finished and a running run"
    models = {n: (runs[n] / "model.zip").stat().st_mtime_ns for n in done}
    outcome = run_sweep(spec, out, num_cpus=2, resume=True, verbose=0)
    assert outcome.failed == {} and set(outcome.results) == set(trials)
    for name, run_dir in runs.items():
        record = json.loads((run_dir / "run.json").read_text())
        assert record["finished"]["num_timesteps"] == 8192
        starts = [s["start_steps"] for s in record["segments"]]
        if name in done:  # never recomputed
            assert starts == [0]
            assert (run_dir / "model.zip").stat().st_mtime_ns == models[name]
        if name in interrupted:  # continued from its checkpoint
            assert len(starts) == 2 and starts[1] >= 512
    assert "2/2" in (out / "table.md").read_text()


@pytest.mark.slow
def test_reproduce_trains_its_runs_as_ray_trials(tmp_path):
    from safeland.train.findings import THESIS_REWARDS
    from safeland.train.reproduce import reproduce

    report = reproduce(
        tmp_path, protocol="thesis", budget=40, seeds=1, long_factor=0, episodes=4,
        incentive_starts=4, progress=False, ray="local",
    )  # fmt: skip
    assert "| early-termination |" in report.read_text()
    for reward in THESIS_REWARDS:
        record = json.loads((tmp_path / "runs" / f"{reward}-seed0" / "run.json").read_text())
        assert record["finished"]["num_timesteps"] == 40
    (experiment,) = (tmp_path / "tune" / "main").iterdir()
    assert {p.name for p in experiment.iterdir() if p.is_dir()} == {
        f"{r}-seed0" for r in THESIS_REWARDS
    }


def test_a_trial_runs_in_the_drivers_scene_store(tmp_path, monkeypatch):
    from safeland.sim.scenes.store import active_scene_store, use_scene_store
    from safeland.train.ray_tune import run_job, trial_scene_store

    class Job:
        name, out = "job", tmp_path / "run"

        def run(self, progress=True, *, on_checkpoint):
            on_checkpoint(1)
            store = active_scene_store()
            return {"store": None if store is None else store.root, "progress": progress}

    monkeypatch.chdir(tmp_path)
    assert trial_scene_store() is None
    with use_scene_store("scenes"):  # relative to the driver's folder
        folder = trial_scene_store()
    assert folder == str(tmp_path / "scenes")  # absolute: Tune runs trials elsewhere
    seen = []
    assert run_job(Job(), folder, seen.append) == {"store": Path(folder), "progress": False}
    assert run_job(Job(), None, seen.append)["store"] is None and seen == [1, 1]
    assert active_scene_store() is None  # nothing left active after the trial


@pytest.mark.slow
def test_a_sweeps_trials_share_its_scene_store(tmp_path):
    from safeland.cli import main

    spec = tmp_path / "sweep.yaml"
    spec.write_text(
        f"name: store-test\n"
        f"train:\n  preset: fast\n  scenes: meadow:0-1\n  total_steps: 64\n  hp: {TINY_HP}\n"
        f"axes:\n  seed: 2\n"
        f"evaluate:\n  episodes: 2\n  num_envs: 2\n"
        f"resources:\n  threads: 1\n"
    )
    store = tmp_path / "scenes"
    argv = ["sweep", str(spec), "--out", str(tmp_path / "sweep"), "--cpus", "2"]
    assert main([*argv, "--scene-store", str(store)]) == 0
    # Both trials trained and were evaluated on the same two scenes: two files, whichever
    # trial wrote them (without the store passed to the trials, none).
    assert len(list(store.glob("*.npz"))) == 2
    assert "2/2" in (tmp_path / "sweep" / "table.md").read_text()
