"""Scene sets: parsing, the held-out check, the lazy collection."""

import numpy as np
import pytest

from safeland.config import ConfigError, SceneConfig
from safeland.sim.scenes.make import SceneCollection, make_scenes, scene_cache_note
from safeland.sim.scenes.spec import check_disjoint, parse_scene_set


def test_parse_ranges_singletons_and_builtins():
    s = parse_scene_set("urban:0-2, meadow:5,checkerboard,urban:1")
    assert s.names == ("urban:0", "urban:1", "urban:2", "meadow:5", "checkerboard")
    assert s.families == {"urban": [0, 1, 2], "meadow": [5], "checkerboard": []}
    assert len(parse_scene_set("glacier:0-99")) == 100


@pytest.mark.parametrize(
    "bad, match",
    [
        ("forest:0-9", "FAMILY one of"),
        ("urban:9-3", "first <= last"),
        ("urban:a-b", "seeds must be an integer"),
        ("urban:0-3,,meadow:1", "empty entry"),
        ("", "non-empty"),
    ],
)
def test_bad_specs_fail_clearly(bad, match):
    with pytest.raises(ConfigError, match=match):
        parse_scene_set(bad)


def test_disjoint_sets_pass_and_left_out_family_is_allowed():
    check_disjoint("urban:0-99,meadow:0-99", "urban:1000-1049,glacier:0-49")


def test_overlap_raises_naming_the_shared_scenes():
    with pytest.raises(ConfigError, match=r"2 of 10 evaluation scenes \(urban:98, urban:99\)"):
        check_disjoint("urban:0-99,meadow:0-99", "urban:98-107")


def test_scene_files_compare_by_path(tmp_path):
    with pytest.raises(ConfigError, match="disjoint"):
        check_disjoint(f"{tmp_path}/a.yaml", f"{tmp_path}/../{tmp_path.name}/a.yaml")


def test_collection_is_lazy_and_caches(monkeypatch):
    from safeland.sim.scenes import make

    made = []
    generate = make.family_scene
    monkeypatch.setattr(make, "family_scene", lambda *a: made.append(a[:2]) or generate(*a))
    col = make_scenes(SceneConfig(name="urban:0-3", texels_per_metre=4.0, cache_size=2))
    assert isinstance(col, SceneCollection) and len(col) == 4 and made == []
    a = col[1]
    assert col[1] is a and a.name == "urban:1" and made == [("urban", 1)]
    three = (col[2], col[3])[1]
    assert col[3] is three and len(made) == 3  # 2 and 3 cached, 1 dropped (least recent)
    again = col[1]
    assert again is not a and made[-1] == ("urban", 1)
    np.testing.assert_array_equal(again.texture, a.texture)
    assert col.index("urban:3") == 3
    with pytest.raises(ConfigError, match="not in this env's scene set"):
        col.index("urban:9")
    with pytest.raises(IndexError):
        col[4]


def test_one_parser_names_every_kind_of_scene():
    from safeland.sim.scenes.spec import parse_scene_name

    got = {n: parse_scene_name(n) for n in ("urban:17", "checkerboard", "file", "a/./s.yaml")}
    assert (got["urban:17"].kind, got["urban:17"].family, got["urban:17"].seed) == (
        "family", "urban", 17)  # fmt: skip
    assert got["checkerboard"].kind == "checkerboard" and got["file"].kind == "file"
    assert (got["a/./s.yaml"].kind, got["a/./s.yaml"].name) == ("scene-file", "a/s.yaml")
    with pytest.raises(ConfigError, match="names a set of 3 scenes; use make_scenes"):
        parse_scene_name("urban:0-2")
    with pytest.raises(ConfigError, match="names a set of 2 scenes"):
        parse_scene_name("urban:1,meadow:2")
    with pytest.raises(ConfigError, match="FAMILY one of"):
        parse_scene_name("forest:1")


def test_a_cache_smaller_than_the_scene_set_is_noted():
    note = scene_cache_note(SceneConfig(name="urban:0-9,meadow:0-9", cache_size=8))
    assert "names 20 scenes" in note and "--env scene__cache_size=20" in note
    assert "--scene-store" in note
    assert scene_cache_note(SceneConfig(name="urban:0-9,meadow:0-9", cache_size=20)) is None
    assert scene_cache_note(SceneConfig()) is None  # the checkerboard: one scene
