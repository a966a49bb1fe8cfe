import io
import json
import zipfile

import numpy as np
import pytest

from safeland.cli import main
from safeland.config import ConfigError, SceneConfig
from safeland.sim.scenes.make import SceneCollection, make_scene
from safeland.sim.scenes.store import (
    SceneStore,
    active_scene_store,
    stored_generator,
    use_scene_store,
)

SMALL = SceneConfig(texels_per_metre=5.0)
NAMES = "meadow:3,glacier:4,checkerboard"


def _same(a, b):
    assert a.name == b.name and a.extent == b.extent and a.walls == b.walls
    assert np.array_equal(a.texture, b.texture) and np.array_equal(a.safe, b.safe)
    assert np.array_equal(a.mip.data, b.mip.data)
    assert (a.elevation is None) == (b.elevation is None)
    if a.elevation is not None:
        assert np.array_equal(a.elevation, b.elevation)


def test_a_stored_scene_reads_back_as_generated(tmp_path):
    store = SceneStore(tmp_path / "store")
    made = SceneCollection(NAMES, SMALL, store=store).materialise()
    assert store.writes == 2 and store.reads == 0  # the checkerboard is not stored
    assert len(list((tmp_path / "store").glob("*.npz"))) == 2
    read = SceneCollection(NAMES, SMALL, store=store).materialise()
    assert store.writes == 2 and store.reads == 2
    for a, b, name in zip(made, read, NAMES.split(","), strict=True):
        _same(a, b)
        _same(a, make_scene(SMALL, name))


def test_the_key_follows_what_decides_the_scene(tmp_path):
    store = SceneStore(tmp_path)
    base = store.path("meadow:3", SMALL)
    assert store.path("meadow:3", SceneConfig(texels_per_metre=5.0, cache_size=7)) == base
    assert store.path("meadow:3", SceneConfig(texels_per_metre=5.0, max_slope_deg=20)) != base
    assert store.path("meadow:3", SceneConfig(texels_per_metre=5.0, fence=None)) != base
    assert store.path("meadow:4", SMALL) != base
    steep = SceneConfig(texels_per_metre=5.0, max_slope_deg=20)
    a = SceneCollection("meadow:3", SMALL, store=store)[0]
    b = SceneCollection("meadow:3", steep, store=store)[0]
    assert store.writes == 2 and not np.array_equal(a.safe, b.safe)


def _write_members(path, arrays):
    """An .npz written member by member, as a hostile or damaged file could be."""
    with zipfile.ZipFile(path, "w") as zf:
        for name, arr in arrays.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, arr, allow_pickle=True)
            zf.writestr(name + ".npy", buf.getvalue())


@pytest.mark.parametrize(
    "damage", ["garbage", "object", "huge", "many-entries", "other-name", "truncated"]
)
def test_an_unusable_file_is_generated_again_never_unpickled(tmp_path, damage, monkeypatch):
    store = SceneStore(tmp_path)
    good = SceneCollection("meadow:3", SMALL, store=store)[0]
    path = store.path("meadow:3", SMALL)
    arrays = {
        "texture": good.texture,
        "safe": good.safe,
        "extent": np.asarray(good.extent),
        "name": np.frombuffer(b"meadow:3", np.uint8),
    }
    if damage == "garbage":
        path.write_bytes(b"not a zip file")
    elif damage == "object":  # a pickled object array: reading it would run code
        called = []
        monkeypatch.setattr("pickle.loads", lambda *a, **k: called.append(a))
        _write_members(path, {**arrays, "elevation": np.array([object()], dtype=object)})
    elif damage == "huge":  # a header declaring 10^12 texels: refused before any allocation
        buf = io.BytesIO()
        header = {"descr": "|u1", "fortran_order": False, "shape": (10**6, 10**6, 3)}
        np.lib.format.write_array_header_1_0(buf, header)
        with zipfile.ZipFile(path, "w") as zf:
            zf.writestr("texture.npy", buf.getvalue())
    elif damage == "many-entries":  # zipfile would build a record of each: refused before
        from safeland.config import MAX_ZIP_ENTRIES

        with zipfile.ZipFile(path, "w") as zf:
            for i in range(MAX_ZIP_ENTRIES + 1):
                zf.writestr(f"{i}.npy", b"")
        opened = []
        monkeypatch.setattr(zipfile.ZipFile, "_RealGetContents", lambda self: opened.append(1))
    elif damage == "other-name":
        _write_members(path, {**arrays, "name": np.frombuffer(b"meadow:4", np.uint8)})
    else:
        raw = path.read_bytes()
        path.write_bytes(raw[: len(raw) // 2])
    with pytest.warns(UserWarning, match="cannot be used.*generating meadow:3 again"):
        again = SceneCollection("meadow:3", SMALL, store=store)[0]
    _same(again, good)
    assert store.reads == 0 and store.writes == 2
    if damage == "object":
        assert called == []
    if damage == "many-entries":
        assert opened == []  # never parsed
        monkeypatch.undo()
        assert stored_generator(path) is not None  # the good file written in its place
    _same(SceneCollection("meadow:3", SMALL, store=store)[0], good)  # replaced by a good file
    assert store.reads == 1


def test_materialise_with_threads_gives_the_same_scenes_in_order(tmp_path):
    one = SceneCollection("urban:1,coast:2,meadow:3", SMALL).materialise(workers=1)
    store = SceneStore(tmp_path)
    two = SceneCollection("urban:1,coast:2,meadow:3", SMALL, store=store).materialise(workers=2)
    assert store.writes == 3
    for a, b in zip(one, two, strict=True):
        _same(a, b)
    with pytest.raises(ConfigError, match="workers must be an integer >= 1"):
        SceneCollection("urban:1", SMALL).materialise(workers=0)


def test_use_scene_store_makes_it_the_default(tmp_path):
    assert active_scene_store() is None
    with use_scene_store(tmp_path / "a") as store:
        assert SceneCollection("meadow:3", SMALL).store is store
        with use_scene_store(None) as same:
            assert same is store
    assert active_scene_store() is None and SceneCollection("meadow:3", SMALL).store is None
    (tmp_path / "file").write_text("x")
    with pytest.raises(ConfigError, match="exists and is not a folder"):
        SceneStore(tmp_path / "file")


def test_cli_scene_store_keeps_the_scenes_for_the_next_command(tmp_path, capsys):
    store = tmp_path / "scenes"
    argv = ["evaluate", "--agent", "just-land", "--episodes", "2", "--scene", "meadow:3",
            "--scene-store", str(store), "--no-progress"]  # fmt: skip
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    (stored,) = store.glob("*.npz")
    before = stored.stat().st_mtime_ns
    assert main([*argv, "--out", str(tmp_path / "b")]) == 0
    assert stored.stat().st_mtime_ns == before  # read, not written again
    a = json.loads((tmp_path / "a" / "summary.json").read_text())
    b = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert a["successes"] == b["successes"] and a["outcomes"] == b["outcomes"]
    capsys.readouterr()


def test_prune_removes_only_what_no_run_of_this_code_reads(tmp_path, monkeypatch):
    import os
    import time

    from safeland.sim.scenes import store as store_module

    store = SceneStore(tmp_path)
    SceneCollection("meadow:3,glacier:4", SMALL, store=store).materialise()
    current = sorted(tmp_path.glob("*.npz"))
    # A scene of another generator (an older safeland), one written before files recorded
    # theirs, a damaged one, a killed writer's temporary file and a fresh one being written.
    monkeypatch.setattr(store_module, "generator_version", lambda: "0" * 64)
    other = store.put(make_scene(SMALL, "urban:5"), SMALL)
    monkeypatch.undo()
    old = tmp_path / ("a" * 64 + ".npz")
    _write_members(old, {"texture": np.zeros((2, 2, 3), np.uint8)})
    damaged = tmp_path / ("b" * 64 + ".npz")
    damaged.write_bytes(b"not a zip")
    killed, writing = tmp_path / ".tmp-x1y2z3.npz", tmp_path / ".tmp-abc_9.npz"
    killed.write_bytes(b"partial")
    writing.write_bytes(b"partial")
    hours_ago = time.time() - 2 * store_module.TEMPORARY_AGE_S
    os.utime(killed, (hours_ago, hours_ago))
    # Files of the user's own in the folder: never the store's to remove.
    mine = [tmp_path / "notes.npz", tmp_path / "results.json", tmp_path / ("c" * 63 + ".npz")]
    for path in mine:
        path.write_bytes(b"mine")
    # A link named like a stored scene, to a file elsewhere: neither it nor its target goes.
    elsewhere = tmp_path.parent / f"{tmp_path.name}-elsewhere.npz"
    elsewhere.write_bytes(b"not the store's")
    link = tmp_path / ("e" * 64 + ".npz")
    link.symlink_to(elsewhere)
    mine.append(link)
    stale_bytes = other.stat().st_size + old.stat().st_size + damaged.stat().st_size
    survey = store.survey()
    assert (survey.current, survey.stale, survey.temporary) == (2, 3, 1)
    assert survey.stale_bytes == stale_bytes and survey.temporary_bytes == len(b"partial")
    assert survey.current_bytes == sum(p.stat().st_size for p in current)
    removed = store.prune()
    assert (removed.current, removed.stale, removed.temporary) == (0, 3, 1)
    assert removed.stale_bytes == stale_bytes
    left = {p.name for p in tmp_path.iterdir()}
    assert left == {p.name for p in [*current, writing, *mine]}
    assert elsewhere.read_bytes() == b"not the store's"
    assert store.survey().stale == 0
    # What is left still reads back without generating anything.
    again = SceneStore(tmp_path)
    SceneCollection("meadow:3,glacier:4", SMALL, store=again).materialise()
    assert again.reads == 2 and again.writes == 0


def test_cli_surveys_and_prunes_a_store(tmp_path, capsys):
    store = SceneStore(tmp_path / "scenes")
    SceneCollection("meadow:3", SMALL, store=store).materialise()
    (tmp_path / "scenes" / ("d" * 64 + ".npz")).write_bytes(b"stale")
    assert main(["scenes", "--store", str(tmp_path / "scenes")]) == 0
    out = capsys.readouterr().out
    assert "1 scenes of this generator" in out and "1 of another" in out
    assert len(list((tmp_path / "scenes").glob("*.npz"))) == 2  # a survey removes nothing
    assert main(["scenes", "--store", str(tmp_path / "scenes"), "--prune"]) == 0
    assert "removed 1 scenes of another generator and 0 temporary files" in capsys.readouterr().out
    assert len(list((tmp_path / "scenes").glob("*.npz"))) == 1
    assert main(["scenes", "--prune"]) == 2
    assert "--prune needs --store DIR" in capsys.readouterr().err
    assert main(["scenes", "--store", str(tmp_path / "nowhere")]) == 2
    assert "is not a folder" in capsys.readouterr().err and not (tmp_path / "nowhere").exists()
