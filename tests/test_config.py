import pytest

from safeland.config import (
    REWARD_PRESETS,
    CameraConfig,
    ConfigError,
    EnvConfig,
    MotionConfig,
    TaskConfig,
    require,
    reward_preset,
)


def test_defaults_are_the_thesis_code_values():
    cfg = EnvConfig()
    assert cfg.motion.step == 0.2
    assert cfg.motion.x_range == (-15.0, 15.0) and cfg.motion.y_range == (-15.0, 15.0)
    assert cfg.motion.z_range == (5.0, 25.0)
    assert cfg.task.touchdown_height == 0.6
    assert cfg.task.success_threshold == 0.8
    assert cfg.task.max_steps == 300
    assert cfg.task.trigger_limit == 3
    assert cfg.camera.fov_deg == 90.0
    assert (cfg.camera.width, cfg.camera.height) == (64, 64)
    assert cfg.reward.height_scale == 30.0
    assert cfg.motion.action_frame == "body"


@pytest.mark.parametrize(
    ("name", "c_fov", "c_height", "c_step", "early"),
    [
        ("fov-height-100-100", 100, 100, 0, False),
        ("fov-height-100-300", 100, 300, 0, False),
        ("fov-height-step", 100, 300, 10, True),
        ("early-termination", 100, 300, 0, True),
    ],
)
def test_reward_presets_match_spec_table(name, c_fov, c_height, c_step, early):
    r = reward_preset(name)
    assert (r.c_fov, r.c_height, r.c_step, r.train_with_early_termination) == (
        c_fov,
        c_height,
        c_step,
        early,
    )
    assert r.landed_reward == 500 and r.collision_penalty == 500


@pytest.mark.parametrize("name", sorted(REWARD_PRESETS))
def test_every_reward_preset_is_chosen_by_name_and_survives_the_result_files(name):
    cfg = EnvConfig().replace(reward=name)
    assert cfg.reward == REWARD_PRESETS[name] and cfg.reward.name == name
    assert EnvConfig.from_dict(cfg.to_dict()).reward == cfg.reward


def test_negative_step_names_field():
    with pytest.raises(ConfigError, match=r"MotionConfig\.step must be > 0"):
        MotionConfig(step=-0.2)


@pytest.mark.parametrize("fov", [0.0, 180.0, -10.0, 200.0])
def test_fov_outside_open_interval(fov):
    with pytest.raises(ConfigError, match=r"CameraConfig\.fov_deg .*\(0, 180\)"):
        CameraConfig(fov_deg=fov)


def test_unknown_preset_lists_allowed():
    with pytest.raises(ConfigError, match="early-termination") as err:
        reward_preset("nope")
    assert "'nope'" in str(err.value)


def test_unknown_action_frame():
    with pytest.raises(ConfigError, match=r"action_frame must be one of \('body', 'world'\)"):
        MotionConfig(action_frame="camera")


def test_bad_task_values():
    with pytest.raises(ConfigError, match="TaskConfig.success_threshold"):
        TaskConfig(success_threshold=1.5)
    with pytest.raises(ConfigError, match="TaskConfig.max_steps"):
        TaskConfig(max_steps=0)


def test_replace_nested_and_reward_by_name():
    cfg = EnvConfig().replace(camera__width=32, reward="fov-height-100-100")
    assert cfg.camera.width == 32 and cfg.camera.height == 64
    assert cfg.reward.c_height == 100
    with pytest.raises(ConfigError, match="CameraConfig has no field 'widht'"):
        EnvConfig().replace(camera__widht=3)
    with pytest.raises(ConfigError, match="section must be one of"):
        EnvConfig().replace(cam__width=3)


def test_dict_round_trip():
    cfg = EnvConfig().replace(motion__action_frame="world", task__max_steps=50)
    assert EnvConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ConfigError, match="fields are"):
        EnvConfig.from_dict({"camera": {"fov": 3}})


def test_require_names_the_field_what_is_allowed_and_the_value():
    require(True, "X.y", "> 0", -1)
    with pytest.raises(ConfigError, match=r"^X\.y must be > 0 metres, got -1\.5$"):
        require(False, "X.y", "> 0 metres", -1.5)
    with pytest.raises(ConfigError, match=r"^X\.name must be one of \['a'\], got 'b'$"):
        require(False, "X.name", "one of ['a']", "b")


def test_parse_env_overrides_converts_to_the_field_types():
    from safeland.config import parse_env_overrides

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
    with pytest.raises(ConfigError, match="camera__fov_deg must be float"):
        parse_env_overrides(["camera__fov_deg=none"])


@pytest.mark.parametrize(
    "item,match",
    [
        ("scene__cache_size", "SECTION__FIELD=VALUE"),
        ("cache_size=3", "SECTION__FIELD=VALUE"),
        ("world__size=3", "section must be one of .*scene"),
        ("scene__cach=3", "SceneConfig has no field 'cach'.*cache_size"),
        ("randomize__noise=loud", "randomize__noise must be float"),
        ("motion__x_range=a,b", "x_range must be a comma-separated list of numbers"),
        ("scene__safe_first=yes", "safe_first must be bool"),
    ],
)
def test_parse_env_overrides_rejects_bad_items(item, match):
    from safeland.config import parse_env_overrides

    with pytest.raises(ConfigError, match=match):
        parse_env_overrides([item])
