"""A model zip carrying a pickle payload: no command runs it (evaluate, compare, train
--init-from, train --resume), and plain SB3 loading would have."""

import base64
import contextlib
import io
import json
import pickle
import shutil
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from safeland.agents.model_file import (  # noqa: E402
    ModelFileError,
    load_model,
    read_model_file,
)
from safeland.cli import main  # noqa: E402
from safeland.cli._assignments import parse_hp_overrides  # noqa: E402
from safeland.train.presets import train_preset  # noqa: E402
from safeland.train.run import train  # noqa: E402

TINY_HP = [
    "num_envs=4", "n_steps=16", "batch_size=32", "n_epochs=1", "cnn_channels=4,8,8",
    "image_features=16", "pi_layers=16", "vf_layers=16", "checkpoint_every=64",
    "torch_threads=1",
]  # fmt: skip
TINY = train_preset("fast").replace(**parse_hp_overrides(TINY_HP))


class _Payload:
    """Unpickling this creates the file ``marker`` (``open(marker, "w")``)."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _poison(src, dst, marker, entry):
    """Copy model zip ``src`` to ``dst`` with the pickle of ``entry`` replaced by a payload
    (``entry`` new: added as an extra ``:serialized:`` entry)."""
    payload = base64.b64encode(pickle.dumps(_Payload(str(marker)))).decode()
    with zipfile.ZipFile(src) as zin:
        members = {n: zin.read(n) for n in zin.namelist()}
    data = json.loads(members["data"])
    data.setdefault(entry, {":type:": "<class 'object'>"})[":serialized:"] = payload
    members["data"] = json.dumps(data).encode()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zout:
        for name, blob in members.items():
            zout.writestr(name, blob)
    dst.write_bytes(buf.getvalue())
    return dst


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("evil") / "run"
    train(TINY, out, seed=0, total_steps=64, progress=False)
    return out


@pytest.mark.parametrize("entry", ["policy_class", "observation_space", "lr_schedule"])
def test_payload_in_a_rebuilt_entry_is_never_run(run_dir, tmp_path, entry, capsys):
    marker = tmp_path / "pwned"
    evil = _poison(run_dir / "model.zip", tmp_path / "evil.zip", marker, entry)
    import stable_baselines3

    with contextlib.suppress(Exception):
        stable_baselines3.PPO.load(evil)  # the payload is live: SB3's own loader runs it
    assert marker.exists()
    marker.unlink()
    code = main(["evaluate", "--agent", str(evil), "--episodes", "1", "--num-envs", "1",
                 "--no-progress", "--out", str(tmp_path / "ev")])  # fmt: skip
    assert code == 0 and not marker.exists()
    assert (tmp_path / "ev" / "summary.json").is_file()


def _verbs(run_dir, evil, tmp_path):
    resumed = tmp_path / "resumed"
    shutil.copytree(run_dir, resumed)
    shutil.copy(evil, resumed / "checkpoint.zip")
    common = ["--episodes", "1", "--num-envs", "1", "--no-progress"]
    return {
        "evaluate": ["evaluate", "--agent", str(evil), *common, "--out", str(tmp_path / "e")],
        "compare": ["compare", "--agents", "just-land", str(evil), *common,
                    "--out", str(tmp_path / "c")],
        "init-from": ["train", "--init-from", str(evil), "--total-steps", "64",
                      "--no-progress", "--out", str(tmp_path / "t"),
                      *(a for hp in TINY_HP for a in ("--hp", hp))],
        "resume": ["train", "--resume", "--total-steps", "128", "--no-progress",
                   "--out", str(resumed)],
    }  # fmt: skip


@pytest.mark.parametrize("verb", ["evaluate", "compare", "init-from", "resume"])
def test_payload_in_an_unknown_entry_refuses_the_file(run_dir, tmp_path, verb, capsys):
    marker = tmp_path / "pwned"
    evil = _poison(run_dir / "model.zip", tmp_path / "evil.zip", marker, "surprise")
    code = main(_verbs(run_dir, evil, tmp_path)[verb])
    err = capsys.readouterr().err
    assert code == 2 and not marker.exists()
    assert len(err.strip().splitlines()) == 1
    assert "evil.zip" in err or "checkpoint.zip" in err
    assert "'surprise'" in err and "Traceback" not in err
    assert not (tmp_path / "e").exists() and not (tmp_path / "t").exists()


def test_hash_is_of_the_bytes_loaded_and_spaces_are_rebuilt(run_dir):
    import hashlib

    model_file = read_model_file(run_dir / "model.zip")
    assert model_file.sha256 == hashlib.sha256((run_dir / "model.zip").read_bytes()).hexdigest()
    model = load_model(model_file)
    assert set(model.observation_space.spaces) == {"altitude", "image"}
    assert model.action_space.n == 27


@pytest.mark.parametrize(
    "change, entry",
    [
        ({"observation_space": {":type:": "<class 'gymnasium.spaces.box.Box'>",
                                ":serialized:": "x"}}, "observation_space"),
        ({"policy_kwargs": {":type:": "<class 'dict'>", ":serialized:": "x",
                            "activation_fn": "<class 'os.system'>"}},
         "policy_kwargs.activation_fn"),
        ({"action_space": {":type:": "<class 'gymnasium.spaces.box.Box'>",
                           ":serialized:": "x"}}, "action_space"),
    ],
)  # fmt: skip
def test_unrebuildable_entries_are_named(run_dir, tmp_path, change, entry):
    with zipfile.ZipFile(run_dir / "model.zip") as zin:
        members = {n: zin.read(n) for n in zin.namelist()}
    data = json.loads(members["data"])
    data.update(change)
    members["data"] = json.dumps(data).encode()
    path = tmp_path / "odd.zip"
    with zipfile.ZipFile(path, "w") as zout:
        for name, blob in members.items():
            zout.writestr(name, blob)
    with pytest.raises(ModelFileError, match=f"odd.zip.*entry '{entry}'"):
        load_model(read_model_file(path))


def test_a_continuous_model_is_rebuilt_and_its_payload_never_run(tmp_path):
    out = tmp_path / "run"
    preset = train_preset("fast-continuous").replace(**parse_hp_overrides(TINY_HP))
    train(preset, out, seed=0, total_steps=64, progress=False)
    marker = tmp_path / "pwned"
    evil = _poison(out / "model.zip", tmp_path / "evil.zip", marker, "action_space")
    model = load_model(read_model_file(evil))
    assert not marker.exists()
    assert model.action_space.shape == (4,) and float(model.action_space.low[0]) == -1.0
    assert "vertical_speed" in model.observation_space.spaces


SHIPPED = Path(__file__).resolve().parents[2] / "src/safeland/data/fast-checkerboard-64.zip"


def test_data_nested_past_the_recursion_limit_is_named(tmp_path):
    with zipfile.ZipFile(SHIPPED) as zin:
        members = {n: zin.read(n) for n in zin.namelist()}
    members["data"] = b"[" * 100_000
    with zipfile.ZipFile(tmp_path / "deep.zip", "w") as zout:
        for name, blob in members.items():
            zout.writestr(name, blob)
    with pytest.raises(ModelFileError, match=r"deep\.zip.*entry 'data'.*nested too deeply"):
        read_model_file(tmp_path / "deep.zip")


def test_a_decompression_bomb_inside_a_tensor_member_is_refused(tmp_path, torch_bomb):
    # Each .pth member is itself a torch zip, whose records torch inflates: the bound on the
    # model zip's own members must cover what the members inside them unpack to.
    import torch

    with zipfile.ZipFile(SHIPPED) as zin:
        members = {n: zin.read(n) for n in zin.namelist()}
    members["pytorch_variables.pth"] = torch_bomb(
        tmp_path / "vars.pth", {"x": torch.zeros(1000)}, 20_000_000
    ).read_bytes()
    with zipfile.ZipFile(tmp_path / "bomb.zip", "w") as zout:
        for name, blob in members.items():
            zout.writestr(name, blob)
    with pytest.raises(ModelFileError, match=r"bomb\.zip.*'pytorch_variables\.pth' unpacks to"):
        read_model_file(tmp_path / "bomb.zip", max_bytes=10_000_000)


def _many_members(count: int) -> bytes:
    """A zip of ``count`` empty members."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for i in range(count):
            zf.writestr(str(i), b"")
    return buf.getvalue()


@pytest.mark.parametrize("member", [None, "pytorch_variables.pth"])
def test_a_zip_of_more_entries_than_the_limit_is_refused_before_it_is_parsed(tmp_path, member):
    # zipfile builds a record of every entry of the central directory when it opens a zip: at
    # the 1 GiB size limit, empty members make 13 M records and several GB of memory.
    from safeland.config import MAX_ZIP_ENTRIES

    with zipfile.ZipFile(SHIPPED) as zin:
        members = {n: zin.read(n) for n in zin.namelist()}
    if member is None:
        members.update((f"extra/{i}", b"") for i in range(MAX_ZIP_ENTRIES))
    else:
        members[member] = _many_members(MAX_ZIP_ENTRIES + 1)
    with zipfile.ZipFile(tmp_path / "many.zip", "w") as zout:
        for name, blob in members.items():
            zout.writestr(name, blob)
    where = r"many\.zip'" + ("" if member is None else rf": entry '{member}'")
    with pytest.raises(ModelFileError, match=rf"{where} declares \d+ zip entries, over 4096$"):
        read_model_file(tmp_path / "many.zip")
