"""Scene sets: parsing, the held-out check, the lazy collection."""

import pytest

from safeland.config import ConfigError, SceneConfig
from safeland.sim.scenes.make import SceneCollection, make_scenes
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


def test_collection_is_lazy_and_caches():
    col = make_scenes(SceneConfig(name="urban:0-3", texels_per_metre=4.0, cache_size=2))
    assert isinstance(col, SceneCollection) and len(col) == 4
    assert len(col._cache) == 0
    a = col[1]
    assert col[1] is a and a.name == "urban:1"
    col[2], col[3]
    assert list(col._cache) == [2, 3]  # least recently used dropped
    assert col.index("urban:3") == 3
    with pytest.raises(ConfigError, match="not in this env's scene set"):
        col.index("urban:9")
    with pytest.raises(IndexError):
        col[4]
