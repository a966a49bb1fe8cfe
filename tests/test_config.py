import pytest

from safeland.config import (
    MAX_TEXT_FILE_BYTES,
    MAX_ZIP_DIRECTORY_BYTES,
    MAX_ZIP_ENTRIES,
    REWARD_PRESETS,
    CameraConfig,
    ConfigError,
    EnvConfig,
    MotionConfig,
    SceneConfig,
    TaskConfig,
    check_zip_entries,
    load_json,
    load_yaml,
    read_user_text,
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


def test_documents_refuse_aliases_and_nesting_past_the_recursion_limit():
    import json

    import yaml

    assert load_yaml("a: [1, {b: x}]\n") == {"a": [1, {"b": "x"}]}
    assert load_json('{"a": [1]}') == {"a": [1]}
    with pytest.raises(yaml.YAMLError, match=r"alias \*p"):
        load_yaml("a: &p [x, x]\nb: [*p, *p]\n")
    with pytest.raises(yaml.YAMLError, match="nested too deeply"):
        load_yaml("[" * 100_000 + "]" * 100_000)
    for text in ("[" * 100_000 + "]" * 100_000, b"[" * 100_000):
        with pytest.raises(json.JSONDecodeError, match="nested too deeply"):
            load_json(text)


def test_a_user_text_file_over_its_limit_is_refused_before_it_is_read(tmp_path):
    path = tmp_path / "big.json"
    path.write_text('{"a": 1}')
    assert read_user_text(path, 8, "scene file") == '{"a": 1}'
    with pytest.raises(ConfigError, match=r"^scene file '.*big\.json' must be at most 7 bytes, "
                       r"got 8$"):  # fmt: skip
        read_user_text(path, 7, "scene file")
    with open(path, "wb") as fh:  # a sparse file: no gigabytes written
        fh.truncate(4 << 30)
    with pytest.raises(KeyError, match=rf"big\.json' must be at most {MAX_TEXT_FILE_BYTES} "):
        read_user_text(path, MAX_TEXT_FILE_BYTES, "scene file", KeyError)


def _eocd(entries: int, directory: int, comment: bytes = b"") -> bytes:
    """An end-of-central-directory record (APPNOTE 4.3.16) declaring ``entries``."""
    import struct

    return struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, entries, entries, directory, 0,
                       len(comment)) + comment  # fmt: skip


def _zip64_end(entries: int, directory: int) -> bytes:
    """A ZIP64 end record, its locator and the plain record that defers to them."""
    import struct

    record = struct.pack("<4sQ2H2L4Q", b"PK\x06\x06", 44, 45, 45, 0, 0, entries, entries,
                         directory, 0)  # fmt: skip
    locator = struct.pack("<4sLQL", b"PK\x06\x07", 0, 0, 1)
    return record + locator + _eocd(0xFFFF, 0xFFFFFFFF)


def test_zip_entry_count_is_read_from_the_end_records_before_zipfile_parses_them():
    import io
    import zipfile

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for i in range(3):
            zf.writestr(f"m{i}", b"x")
    assert check_zip_entries(io.BytesIO(buf.getvalue()), "f") == 3
    too_many = MAX_ZIP_ENTRIES + 1
    cases = [
        (_eocd(too_many, 0), rf"^f declares {too_many} zip entries, over {MAX_ZIP_ENTRIES}$"),
        (_eocd(too_many, 0, b"a comment"), "declares"),
        (_zip64_end(13_000_000, 0), r"declares 13000000 zip entries, over"),
        (_eocd(1, MAX_ZIP_DIRECTORY_BYTES + 1), rf"directory of {MAX_ZIP_DIRECTORY_BYTES + 1} "
         rf"bytes, over {MAX_ZIP_DIRECTORY_BYTES}"),
    ]  # fmt: skip
    for raw, match in cases:
        with pytest.raises(ConfigError, match=match):
            check_zip_entries(io.BytesIO(raw), "f")
    with pytest.raises(zipfile.BadZipFile, match="^f has no end-of-central-directory record$"):
        check_zip_entries(io.BytesIO(b"not a zip"), "f")


def test_fields_are_checked_and_normalised_from_their_annotations():
    from safeland.backends.settings import UnrealCVOptions
    from safeland.config import CameraConfig, MotionConfig, RewardConfig, TaskConfig

    assert RewardConfig(c_fov=3).c_fov == 3.0 and isinstance(RewardConfig(c_fov=3).c_fov, float)
    assert MotionConfig(x_range=[-1, 1]).x_range == (-1.0, 1.0)
    assert UnrealCVOptions(port=[9000, 9001]).port == (9000, 9001)
    for bad, match in [
        (lambda: RewardConfig(c_fov=float("nan")), r"RewardConfig\.c_fov must be a finite"),
        (lambda: RewardConfig(c_fov=float("-inf")), r"RewardConfig\.c_fov"),
        (lambda: CameraConfig(width=True), r"CameraConfig\.width must be an integer, got True"),
        (lambda: TaskConfig(early_termination=1), r"early_termination must be true or false"),
        (lambda: UnrealCVOptions(port=[9000, "x"]), r"UnrealCVOptions\.port must be an integer"),
        (lambda: MotionConfig(x_range=(0, 1, 2)), r"MotionConfig\.x_range must be a list of 2"),
    ]:
        with pytest.raises(ConfigError, match=match):
            bad()


def test_replace_and_from_mapping_name_unknown_and_missing_fields():
    from safeland.config import TaskConfig, from_mapping, replace_fields
    from safeland.train.presets import TrainPreset

    assert replace_fields(TaskConfig(), {"max_steps": 5}).max_steps == 5
    with pytest.raises(ConfigError, match="TaskConfig has no field 'steps'; fields are"):
        replace_fields(TaskConfig(), {"steps": 5})
    with pytest.raises(ConfigError, match="EnvConfig.task must be a mapping of TaskConfig"):
        from_mapping(EnvConfig, {"task": [1]})
    with pytest.raises(ConfigError, match="TrainPreset lacks field"):
        from_mapping(TrainPreset, {"name": "x"})
    assert from_mapping(EnvConfig, {"task": {"max_steps": 7}}).task.max_steps == 7


def test_records_without_the_continuous_sections_load_with_their_defaults():
    from safeland.config import DynamicsConfig, WindConfig

    old = EnvConfig().to_dict()
    del old["dynamics"], old["wind"]
    for section in ("motion", "task", "reward"):
        for name in ("action_space", "max_touchdown_vertical_speed",
                     "max_touchdown_horizontal_speed", "observe_vertical_speed",
                     "c_touchdown", "c_smooth"):  # fmt: skip
            old[section].pop(name, None)
    cfg = EnvConfig.from_dict(old)
    assert cfg == EnvConfig() and not cfg.continuous
    assert cfg.dynamics == DynamicsConfig() and cfg.wind == WindConfig()
    windy = EnvConfig().replace(motion__action_space="continuous", wind="breeze")
    assert EnvConfig.from_dict(windy.to_dict()) == windy


@pytest.mark.parametrize("field", ["cell_size", "size", "texels_per_metre"])
def test_an_absurd_scene_size_is_refused_by_the_texel_limit_not_an_overflow(field):
    with pytest.raises(ConfigError, match="max_image_pixels"):
        SceneConfig(**{field: 1e200})


def test_read_user_document_parses_by_suffix_and_names_the_file(tmp_path):
    from safeland.config import MAX_TEXT_FILE_BYTES, read_user_document

    (tmp_path / "a.yaml").write_text("x: 1\n")
    (tmp_path / "a.json").write_text('{"x": 2}')
    assert read_user_document(tmp_path / "a.yaml", "thing", "safeland[scenes]") == {"x": 1}
    assert read_user_document(tmp_path / "a.json", "thing", "safeland[scenes]") == {"x": 2}
    cases = {
        "missing.json": (None, "does not exist"),
        "bad.json": (b"{x", "is not valid JSON"),
        "bad.yaml": (b"a: &p 1\nb: *p\n", "is not valid YAML.*alias"),
        "latin.json": (b'{"x": "\xe9"}', "is not UTF-8 text"),
        "big.json": (b" " * (MAX_TEXT_FILE_BYTES + 1), f"at most {MAX_TEXT_FILE_BYTES} bytes"),
    }
    for name, (data, match) in cases.items():
        if data is not None:
            (tmp_path / name).write_bytes(data)
        with pytest.raises(ConfigError, match=rf"thing file '.*{name}'.*{match}") as info:
            read_user_document(tmp_path / name, "thing", "safeland[scenes]")
        assert "\n" not in str(info.value)
