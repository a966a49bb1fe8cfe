"""Settings files: the shipped examples, the mapping onto EnvConfig, and bad input."""

import json
from pathlib import Path

import pytest

from safeland.backends.settings import (
    AirSimOptions,
    UnrealCVOptions,
    backend_options,
    load_settings,
    settings_from_dict,
)
from safeland.config import MAX_TEXT_FILE_BYTES, ConfigError, EnvConfig

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def test_cpptest_example_is_the_thesis_task_in_metres():
    s = load_settings(CONFIGS / "unrealcv" / "cpptest.yaml")
    assert s.backend == "unrealcv"
    assert s.options == UnrealCVOptions(port=9000, cam_id=0, safe_objects=("FloorGood",),
                                        timeout=10.0, attempts=3, backoff=0.25)  # fmt: skip
    cfg = s.env_config()
    assert cfg.motion.x_range == (-15.0, 15.0) and cfg.motion.y_range == (-15.0, 15.0)
    assert cfg.motion.z_range == (5.0, 25.0) and cfg.motion.ceiling == 25.0
    assert cfg.motion.step == pytest.approx(0.2)
    assert cfg.task.touchdown_height == pytest.approx(0.6)
    assert (cfg.task.success_threshold, cfg.task.max_steps) == (0.8, 300)
    assert s.options.collision_tolerance == pytest.approx(0.1)
    # The thesis's sizes are the defaults: the file changes nothing of the task.
    assert cfg == EnvConfig()


def test_airsim_example():
    s = load_settings(CONFIGS / "airsim" / "multirotor.yaml")
    assert s.backend == "airsim" and isinstance(s.options, AirSimOptions)
    assert s.options.safe_meshes == ("FloorGood.*",) and s.options.camera == "bottom_center"
    assert s.env_config() == EnvConfig()


def test_json_file_relative_binary_and_overrides(tmp_path):
    path = tmp_path / "scene.json"
    path.write_text(json.dumps({
        "env_bin": "Build/Linux/scene", "port": 9001, "reset_area": [0, 1000, 0, 1000, 200, 800],
        "stepscale": 50, "maxsteps": 100, "targets": {"Safe": ["Grass", "Roof"]},
        "target_object": "Safe", "action_frame": "world",
    }))  # fmt: skip
    s = load_settings(path)
    assert s.options.env_bin == str(tmp_path / "Build/Linux/scene")
    assert s.options.safe_objects == ("Grass", "Roof")
    cfg = s.env_config()
    assert cfg.motion.x_range == (0.0, 10.0) and cfg.motion.z_range == (2.0, 8.0)
    assert cfg.motion.ceiling == 8.0 and cfg.motion.step == 0.5
    assert cfg.task.max_steps == 100 and cfg.motion.action_frame == "world"
    assert s.backend_kwargs() == {"options": s.options}


def test_a_gym_unrealcv_style_file_loads(tmp_path):
    # The keys of real_lsd's landing settings, some of them read past (see the module).
    data = {
        "env_name": "cpptest", "env_bin": "cpptest/cpptest/Binaries/Linux/cpptest", "cam_id": 0,
        "pitch": 0, "maxsteps": 100, "trigger_th": 0.6, "done_th": 40, "reward_th": 0.1,
        "reward_factor": 10, "collision_th": 50, "waypoint_th": 200,
        "target_object": "FloorGood",
        "targets": {"FloorGood": ["FloorGood"], "FloorBad": ["FloorBad"]},
        "reset_area": [-1600, 1600, -1600, 1600, 500, 4000], "test_xyz": [[0, 0, 150]],
        "discrete_actions": [[0, 0, 0, 1]], "continous_actions": {"high": [1], "low": [0]},
    }  # fmt: skip
    (tmp_path / "cpptest.json").write_text(json.dumps(data))
    s = load_settings(tmp_path / "cpptest.json")
    cfg = s.env_config()
    assert cfg.task.max_steps == 100 and cfg.task.touchdown_height == pytest.approx(0.4)
    assert cfg.motion.x_range == (-16.0, 16.0) and cfg.motion.ceiling == 40.0
    assert s.options.collision_tolerance == pytest.approx(0.5)
    assert s.options.safe_objects == ("FloorGood",)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"backend": "gazebo"}, "backend must be one of"),
        ({"prot": 9000}, "unknown settings key 'prot'"),
        ({"port": 70000}, "UnrealCVOptions.port must be a TCP port"),
        ({"timeout": 0}, "UnrealCVOptions.timeout must be > 0"),
        ({"reset_area": [0, 1, 2]}, "reset_area must be"),
        ({"success_th": 1.5}, "TaskConfig.success_threshold"),
        ({"backend": "airsim", "timeout": 0.5}, "AirSimOptions.timeout"),
        ({"backend": ["unrealcv"]}, "backend must be one of"),
        ({"targets": {"FloorGood": 5}}, r"targets\['FloorGood'\] must be a list of object"),
        ({"targets": ["FloorGood"]}, "targets must be a mapping"),
        ({"targets": {"FloorGood": ["a"]}, "target_object": ["FloorGood"]},
         "target_object must be a key of targets"),
    ],
)  # fmt: skip
def test_bad_settings_name_the_key(data, message):
    with pytest.raises(ConfigError, match=message) as err:
        settings_from_dict(data, source="my.yaml")
    assert str(err.value).startswith("my.yaml")


@pytest.mark.parametrize("cls", [UnrealCVOptions, AirSimOptions])
@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"attempts": 0}, "{}.attempts must be an integer >= 1, got 0"),
        ({"attempts": 2.0}, "{}.attempts must be an integer, got 2.0"),
        ({"backoff": -0.5}, "{}.backoff must be >= 0 seconds, got -0.5"),
        (
            {"backoff": 2.0, "backoff_max": 1.0},
            r"{}.backoff_max must be >= backoff \(2.0\), got 1.0",
        ),
    ],
)
def test_bad_retry_options_name_the_field(cls, fields, message):
    with pytest.raises(ConfigError, match="^" + message.format(cls.__name__) + "$"):
        cls(**fields)


def test_bad_files(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_settings(tmp_path / "missing.yaml")
    (tmp_path / "s.toml").write_text("x = 1")
    with pytest.raises(ConfigError, match="must end in .yaml, .yml or .json"):
        load_settings(tmp_path / "s.toml")
    (tmp_path / "s.yaml").write_text("port: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_settings(tmp_path / "s.yaml")
    with open(tmp_path / "s.json", "wb") as fh:  # sparse: no disk space
        fh.truncate(MAX_TEXT_FILE_BYTES + 1)
    limit = rf"must be at most {MAX_TEXT_FILE_BYTES} bytes, got {MAX_TEXT_FILE_BYTES + 1}$"
    with pytest.raises(ConfigError, match=rf"^settings file '.*s\.json' {limit}"):
        load_settings(tmp_path / "s.json")


def test_backend_options_replace_fields_of_the_given_or_default_options():
    base = UnrealCVOptions(port=9001, timeout=2.0)
    opts = backend_options("unrealcv", base, port=[9001, 9002], safe_objects=["A", "B"])
    assert opts == UnrealCVOptions(port=(9001, 9002), timeout=2.0, safe_objects=("A", "B"))
    assert backend_options("airsim") == AirSimOptions()
    assert backend_options("airsim", None, port=41452) == AirSimOptions(port=41452)
    with pytest.raises(ConfigError, match="AirSimOptions has no field 'backend'"):
        backend_options("airsim", None, backend="x")
    with pytest.raises(ConfigError, match="UnrealCVOptions.port must be a TCP port"):
        backend_options("unrealcv", None, port=0)


ALIASES = "backend: unrealcv\ntargets:\n  a0: &a0 [x, x, x]\n  a1: &a1 [*a0, *a0, *a0]\nport: *a1\n"
"""Nested YAML aliases: each level multiplies what the reader expands (9 levels of 9 in a few
hundred bytes stand for billions of items)."""


def test_yaml_aliases_and_deep_nesting_are_refused_naming_the_file(tmp_path):
    (tmp_path / "s.yaml").write_text(ALIASES)
    with pytest.raises(ConfigError, match=r"s\.yaml.*not valid YAML.*alias"):
        load_settings(tmp_path / "s.yaml")
    (tmp_path / "s.json").write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ConfigError, match=r"s\.json.*not valid JSON.*nested too deeply"):
        load_settings(tmp_path / "s.json")
    (tmp_path / "d.yaml").write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ConfigError, match=r"d\.yaml.*not valid YAML.*nested too deeply"):
        load_settings(tmp_path / "d.yaml")
