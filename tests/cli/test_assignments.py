import pytest

from safeland.cli._assignments import parse_env_overrides, parse_hp_overrides
from safeland.config import ConfigError, EnvConfig
from safeland.train.presets import train_preset


def test_parse_env_overrides_converts_to_the_field_types():
    got = parse_env_overrides(
        ["scene__cache_size=512", "randomize__noise=4", "motion__x_range=-10,10",
         "scene__safe_first=false", "scene__image=ortho.png", "camera__fov_deg=60"]
    )  # fmt: skip
    assert got == {
        "scene__cache_size": 512,
        "randomize__noise": 4.0,
        "motion__x_range": (-10.0, 10.0),
        "scene__safe_first": False,
        "scene__image": "ortho.png",
        "camera__fov_deg": 60.0,
    }
    cfg = EnvConfig().replace(**{k: v for k, v in got.items() if k != "scene__image"})
    assert cfg.scene.cache_size == 512 and cfg.motion.x_range == (-10.0, 10.0)
    # A field that may be None takes none; one that may not refuses it.
    assert parse_env_overrides(["scene__fence=none", "scene__metres=None"]) == {
        "scene__fence": None, "scene__metres": None,
    }  # fmt: skip
    with pytest.raises(ConfigError, match="camera__fov_deg must be a number"):
        parse_env_overrides(["camera__fov_deg=none"])


@pytest.mark.parametrize(
    "item,match",
    [
        ("scene__cache_size", "SECTION__FIELD=VALUE"),
        ("cache_size=3", "SECTION__FIELD=VALUE"),
        ("world__size=3", "section must be one of .*scene"),
        ("scene__cach=3", "SceneConfig has no field 'cach'.*cache_size"),
        ("randomize__noise=loud", "randomize__noise must be a number"),
        ("motion__x_range=a,b", "x_range must be a comma-separated list of numbers"),
        ("scene__safe_first=yes", "safe_first must be true or false"),
    ],
)
def test_parse_env_overrides_rejects_bad_items(item, match):
    with pytest.raises(ConfigError, match=match):
        parse_env_overrides([item])


def test_parse_hp_overrides_converts_to_the_field_types():
    got = parse_hp_overrides(
        ["lr_schedule=linear", "ent_coef=0.005", "n_steps=128", "cnn_channels=32,64,64",
         "share_features_extractor=false", "total_steps=1_000_000"]
    )  # fmt: skip
    assert got == {
        "lr_schedule": "linear",
        "ent_coef": 0.005,
        "n_steps": 128,
        "cnn_channels": (32, 64, 64),
        "share_features_extractor": False,
        "total_steps": 1_000_000,
    }
    p = train_preset("fast").replace(**got)
    assert p.lr_schedule == "linear" and p.cnn_channels == (32, 64, 64)


@pytest.mark.parametrize(
    "item,match",
    [
        ("ent_coef", "FIELD=VALUE"),
        ("learning_rat=1e-3", "no field 'learning_rat'.*learning_rate"),
        ("name=x", "no field 'name'"),
        ("n_steps=1.5", "n_steps must be an integer"),
        ("cnn_channels=a,b", "cnn_channels must be a comma-separated list"),
        ("share_features_extractor=yes", "share_features_extractor must be true or false"),
    ],
)
def test_parse_hp_overrides_rejects_bad_items(item, match):
    with pytest.raises(ConfigError, match=match):
        parse_hp_overrides([item])


def test_env_wind_names_a_wind_preset_and_fields_refine_it():
    from safeland.config import EnvConfig

    changes = parse_env_overrides(
        ["motion__action_space=continuous", "wind=breeze", "wind__gust_std=0.2"]
    )
    cfg = EnvConfig().replace(**changes)
    assert cfg.wind.name == "breeze" and cfg.wind.max_steady_speed == 3.0
    assert cfg.wind.gust_std == 0.2
    with pytest.raises(ConfigError, match=r"--env wind must name a wind preset.*'breeze'"):
        parse_env_overrides(["wind=gale"])
