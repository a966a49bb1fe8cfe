"""Scenes from files: round trip through Pillow, label images, and clear errors."""

import json

import numpy as np
import pytest
from PIL import Image

from safeland.config import MAX_TEXT_FILE_BYTES, CameraConfig, ConfigError, SceneConfig
from safeland.sim.camera import render
from safeland.sim.scene import Scene
from safeland.sim.scenes import family_scene
from safeland.sim.scenes.make import make_scene

SMALL = SceneConfig(texels_per_metre=5.0)


@pytest.fixture()
def ortho(tmp_path):
    """An urban scene written as orthophoto + safe mask PNGs (lossless)."""
    scene = family_scene("urban", 4, SMALL)
    Image.fromarray(scene.texture).save(tmp_path / "ortho.png")
    Image.fromarray(scene.safe.astype(np.uint8) * 255).save(tmp_path / "mask.png")
    return scene, tmp_path


def _poses():
    rng = np.random.default_rng(0)
    pos = np.c_[rng.uniform(-15, 15, (16, 2)), rng.uniform(0.5, 25, 16)]
    return pos, rng.uniform(0, 2 * np.pi, 16)


def test_file_scene_round_trip_renders_identically(ortho):
    scene, d = ortho
    cfg = SceneConfig(
        name="file", image=str(d / "ortho.png"), safe_mask=str(d / "mask.png"), metres=(40, 40),
        fence=None,
    )  # fmt: skip
    loaded = make_scene(cfg)
    assert np.array_equal(loaded.texture, scene.texture)
    assert np.array_equal(loaded.safe, scene.safe)
    assert loaded.extent == scene.extent
    pos, yaw = _poses()
    cam = CameraConfig()
    a_img, a_safe = render(loaded, pos, yaw, cam)
    b_img, b_safe = render(scene, pos, yaw, cam)
    assert np.array_equal(a_img, b_img) and np.array_equal(a_safe, b_safe)


def test_scene_file_with_relative_paths(ortho, tmp_path):
    scene, d = ortho
    (d / "scene.json").write_text(
        json.dumps({"image": "ortho.png", "safe_mask": "mask.png", "metres": 40})
    )
    loaded = make_scene(SceneConfig(name=str(d / "scene.json")))
    assert np.array_equal(loaded.safe, scene.safe)
    assert loaded.extent == (-20.0, 20.0, -20.0, 20.0)


@pytest.mark.parametrize("outside", ["../ortho.png", "sub/../../ortho.png", "ABSOLUTE"])
def test_scene_file_paths_stay_in_its_folder(ortho, outside):
    _, d = ortho
    (d / "site").mkdir()
    image = str(d / "ortho.png") if outside == "ABSOLUTE" else outside
    (d / "site" / "scene.json").write_text(
        json.dumps({"image": image, "safe_mask": "mask.png", "metres": 40})
    )
    with pytest.raises(ConfigError, match=r"scene\.json.*'image'.*inside the scene file's folder"):
        make_scene(SceneConfig(name=str(d / "site" / "scene.json")))
    (d / "site" / "scene.json").write_text(  # an absolute path inside the folder is fine
        json.dumps({"image": str(d / "site" / "o.png"), "safe_mask": "o.png", "metres": 40})
    )
    with pytest.raises(ConfigError, match=r"o\.png.*does not exist"):
        make_scene(SceneConfig(name=str(d / "site" / "scene.json")))


def test_label_image_with_class_mapping_yaml(tmp_path):
    labels = np.zeros((20, 30), np.uint8)
    labels[:, 10:20] = 1  # grass
    labels[5:8, :] = 7  # car
    Image.fromarray(np.full((20, 30, 3), 90, np.uint8)).save(tmp_path / "o.jpg")
    Image.fromarray(labels).save(tmp_path / "l.png")
    (tmp_path / "classes.yaml").write_text(
        "paved: {id: 0, safe: false}\ngrass: {id: 1, safe: true}\ncar: {id: 7, safe: false}\n"
    )
    (tmp_path / "s.yaml").write_text(
        "image: o.jpg\nlabels: l.png\nclasses: classes.yaml\nmetres: [15, 10]\nwalls: 5\n"
    )
    sc = make_scene(SceneConfig(name=str(tmp_path / "s.yaml")))
    assert sc.extent == (-7.5, 7.5, -5.0, 5.0)
    assert np.array_equal(sc.safe, labels == 1)
    assert sc.safe.sum() == 10 * 17


@pytest.mark.parametrize("colour", [False, True])
def test_label_images_are_mapped_in_a_few_bytes_a_pixel(tmp_path, colour):
    # SceneConfig.max_image_pixels (50 megapixels) bounds loading to about 3 GB of arrays: the
    # mapping from class ids to safe must not hold int64 copies of the label image.
    import tracemalloc

    from safeland.sim.scenes.files import _safe_from_labels

    ids = np.random.default_rng(0).integers(0, 3, (500, 1000)).astype(np.uint8)
    if colour:
        palette = np.array([(0, 0, 0), (0, 128, 0), (128, 64, 128)], np.uint8)
        labels = Image.fromarray(palette[ids])
        mapping = {str(i): {"id": c.tolist(), "safe": i == 1} for i, c in enumerate(palette)}
    else:
        labels = Image.fromarray(ids)
        mapping = {"0": False, "1": True, "2": False}
    (tmp_path / "c.json").write_text(json.dumps(mapping))
    tracemalloc.start()
    try:
        safe = _safe_from_labels(labels, str(tmp_path / "c.json"), "l.png")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert np.array_equal(safe, ids == 1)
    assert peak <= 16 * ids.size, f"{peak / ids.size:.1f} bytes a pixel"


def test_colour_label_image_with_hex_ids(tmp_path):
    lab = np.zeros((8, 8, 3), np.uint8)
    lab[:, :4] = (0, 128, 0)
    lab[:, 4:] = (128, 64, 128)
    Image.fromarray(lab).save(tmp_path / "l.png")
    Image.fromarray(np.zeros((8, 8, 3), np.uint8)).save(tmp_path / "o.tif")
    (tmp_path / "c.json").write_text(
        json.dumps(
            {
                "grass": {"id": "#008000", "safe": True},
                "road": {"id": [128, 64, 128], "safe": False},
            }
        )  # fmt: skip
    )
    cfg = SceneConfig(
        name="file", image=str(tmp_path / "o.tif"), labels=str(tmp_path / "l.png"),
        classes=str(tmp_path / "c.json"), metres=(4, 4), fence=None,
    )  # fmt: skip
    sc = make_scene(cfg)
    assert sc.safe[:, :4].all() and not sc.safe[:, 4:].any()


def _cfg(d, **kw):
    base = dict(name="file", image=str(d / "ortho.png"), safe_mask=str(d / "mask.png"),
                metres=(40, 40))  # fmt: skip
    base.update(kw)
    return SceneConfig(**base)


def test_size_mismatch_names_both_files(ortho):
    _, d = ortho
    Image.fromarray(np.zeros((10, 12), np.uint8)).save(d / "small.png")
    with pytest.raises(ConfigError, match=r"small\.png.*12 x 10.*ortho\.png"):
        make_scene(_cfg(d, safe_mask=str(d / "small.png")))


def test_unknown_classes_named(tmp_path):
    Image.fromarray(np.array([[0, 1], [2, 9]], np.uint8)).save(tmp_path / "l.png")
    Image.fromarray(np.zeros((2, 2, 3), np.uint8)).save(tmp_path / "o.png")
    (tmp_path / "c.json").write_text(json.dumps({"0": True, "1": False}))
    cfg = SceneConfig(
        name="file", image=str(tmp_path / "o.png"), labels=str(tmp_path / "l.png"),
        classes=str(tmp_path / "c.json"), metres=(2, 2),
    )  # fmt: skip
    with pytest.raises(ConfigError, match=r"l\.png.*2, 9.*c\.json"):
        make_scene(cfg)


def test_unreadable_and_missing_files_named(ortho):
    _, d = ortho
    (d / "broken.png").write_bytes(b"not an image at all")
    with pytest.raises(ConfigError, match=r"broken\.png.*not a readable image"):
        make_scene(_cfg(d, image=str(d / "broken.png")))
    with pytest.raises(ConfigError, match=r"nope\.png.*does not exist"):
        make_scene(_cfg(d, safe_mask=str(d / "nope.png")))
    (d / "bad.json").write_text("{not json")
    with pytest.raises(ConfigError, match=r"bad\.json.*is not valid JSON"):
        make_scene(SceneConfig(name=str(d / "bad.json")))


def test_yaml_aliases_in_scene_and_classes_files_are_refused(ortho):
    _, d = ortho
    (d / "scene.yaml").write_text("image: &p ortho.png\nsafe_mask: *p\nmetres: 40\n")
    with pytest.raises(ConfigError, match=r"scene\.yaml.*is not valid YAML.*alias \*p"):
        make_scene(SceneConfig(name=str(d / "scene.yaml")))
    (d / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ConfigError, match=r"deep\.json.*is not valid JSON.*nested too deeply"):
        make_scene(SceneConfig(name=str(d / "deep.json")))


def _sparse(path, size):
    """A file of ``size`` zero bytes that takes no disk space (``truncate``)."""
    with open(path, "wb") as fh:
        fh.truncate(size)
    return path


def test_scene_and_classes_files_over_the_size_limit_are_refused(ortho):
    _, d = ortho
    big = MAX_TEXT_FILE_BYTES + 1
    limit = rf"must be at most {MAX_TEXT_FILE_BYTES} bytes, got {big}"
    _sparse(d / "scene.yaml", big)
    with pytest.raises(ConfigError, match=rf"^scene file '.*scene\.yaml' {limit}$"):
        make_scene(SceneConfig(name=str(d / "scene.yaml")))
    Image.fromarray(np.zeros((2, 2), np.uint8)).save(d / "l.png")
    cfg = SceneConfig(name="file", image=str(d / "l.png"), labels=str(d / "l.png"),
                      classes=str(_sparse(d / "c.json", big)), metres=(2, 2))  # fmt: skip
    with pytest.raises(ConfigError, match=rf"^classes file '.*c\.json' {limit}$"):
        make_scene(cfg)


def test_only_png_jpeg_and_tiff_are_decoded(ortho, monkeypatch):
    # An EPS file is decoded by running Ghostscript, a PostScript interpreter: a scene image
    # named .png but holding PostScript must be refused before any decoder runs it.
    from PIL import EpsImagePlugin

    _, d = ortho
    ran = []
    monkeypatch.setattr(EpsImagePlugin, "Ghostscript", lambda *a, **k: ran.append(a))
    (d / "photo.png").write_text("%!PS-Adobe-3.0 EPSF-3.0\n%%BoundingBox: 0 0 8 8\nshowpage\n")
    with pytest.raises(
        ConfigError, match=r"photo\.png.*not a readable image \(PNG, JPEG or TIFF\)"
    ):
        make_scene(_cfg(d, image=str(d / "photo.png")))
    assert not ran


def test_missing_metres_named(ortho):
    _, d = ortho
    with pytest.raises(ConfigError, match=r"ortho\.png.*metres"):
        make_scene(_cfg(d, metres=None))
    (d / "s.json").write_text(json.dumps({"image": "ortho.png", "safe_mask": "mask.png"}))
    with pytest.raises(ConfigError, match=r"s\.json.*ortho\.png.*metres"):
        make_scene(SceneConfig(name=str(d / "s.json")))


def test_mask_and_labels_are_exclusive(ortho):
    _, d = ortho
    with pytest.raises(ConfigError, match="exactly one"):
        make_scene(_cfg(d, labels=str(d / "mask.png")))
    with pytest.raises(ConfigError, match="metres"):
        SceneConfig(metres=(0, 3))


def test_loaded_scene_is_a_scene(ortho):
    _, d = ortho
    assert isinstance(make_scene(_cfg(d)), Scene)


def _photo(path):
    d = path.parent
    texture = np.asarray(Image.open(d / "ortho.png").convert("RGB"))
    return texture, np.asarray(Image.open(d / "mask.png")) >= 128


def test_file_scene_is_fenced_off_at_the_walls_by_default(past_the_walls_scene):
    texture, safe = _photo(past_the_walls_scene)
    scene = make_scene(SceneConfig(name=str(past_the_walls_scene)))
    assert scene.walls is None  # the motion config's +-15 m
    assert scene.safe_at(np.array([20.0, -25.0, 0.0]), np.array([0.0, 0.0, 25.0])).tolist() == [
        False, False, False,
    ]  # fmt: skip
    assert safe[0, 0] and not scene.safe[0, 0]  # the photo's safe corner is fenced off
    assert scene.texture[0, 0].sum() < texture[0, 0].sum()  # and drawn dimmed
    # Inside the walls (clear of the fence line) the photo is unchanged.
    inner = (slice(80, 220), slice(80, 220))  # |x|, |y| < 14 m at 5 texels per metre
    assert np.array_equal(scene.texture[inner], texture[inner])
    assert np.array_equal(scene.safe[inner], safe[inner])
    assert scene.safe_at(np.array([8.0]), np.array([8.0]))[0]  # a patch inside stays safe


def test_fence_none_keeps_the_photo(past_the_walls_scene):
    texture, safe = _photo(past_the_walls_scene)
    scene = make_scene(SceneConfig(name=str(past_the_walls_scene), fence=None))
    assert np.array_equal(scene.texture, texture) and np.array_equal(scene.safe, safe)


def test_scene_file_walls_move_the_fence(tmp_path, past_the_walls_writer):
    path = past_the_walls_writer(tmp_path, 5.0, walls=[[-20, 20], [-18, 18]])
    scene = make_scene(SceneConfig(name=str(path)))
    assert scene.walls == (-20.0, 20.0, -18.0, 18.0)
    x = np.array([17.0, 19.5, 21.0, 0.0, 0.0])
    y = np.array([0.0, 0.0, 0.0, 17.5, 18.5])
    assert scene.safe_at(x, y).tolist() == [True, True, False, True, False]
    half = past_the_walls_writer(tmp_path / "h", 5.0, walls=18)
    assert make_scene(SceneConfig(name=str(half))).walls == (-18.0, 18.0, -18.0, 18.0)


@pytest.mark.parametrize("walls", [[[20, -20], [-20, 20]], [1, 2, 3], "wide", -3, True])
def test_bad_walls_name_the_field_and_the_file(tmp_path, past_the_walls_writer, walls):
    path = past_the_walls_writer(tmp_path, 1.0, walls=walls)
    with pytest.raises(ConfigError, match=r"scene\.json.*walls must be \[\[x_min, x_max\]"):
        make_scene(SceneConfig(name=str(path)))


def test_walls_past_the_photo_are_refused(tmp_path, past_the_walls_writer):
    path = past_the_walls_writer(tmp_path, 1.0, walls=40)  # the photo spans +-30 m
    with pytest.raises(ConfigError, match=r"scene\.json.*walls \[\[-40, 40\].* reaches past "
                       r"the photo's ground \[\[-30, 30\].*must lie inside it"):  # fmt: skip
        make_scene(SceneConfig(name=str(path)))


def test_a_flight_area_past_a_small_photo_warns(ortho):
    _, d = ortho
    cfg = SceneConfig(name="file", image=str(d / "ortho.png"), safe_mask=str(d / "mask.png"),
                      metres=(0.5, 0.5))  # fmt: skip
    with pytest.warns(UserWarning, match=r"flight area at SceneConfig.fence \[\[-15, 15\].*"
                      r"\[\[-0.25, 0.25\]"):  # fmt: skip
        make_scene(cfg)


def test_texels_must_be_square(ortho):
    _, d = ortho
    cfg = SceneConfig(name="file", image=str(d / "ortho.png"), safe_mask=str(d / "mask.png"),
                      metres=(40, 20), fence=None)  # fmt: skip
    with pytest.raises(ConfigError, match=r"metres = \[40, 20\] over its 200 x 200 pixels.*"
                       r"must be square, e.g. metres = \[40, 40\]"):  # fmt: skip
        make_scene(cfg)


def test_metres_that_are_no_numbers_are_named_as_written(ortho):
    _, d = ortho
    doc = {"image": "ortho.png", "safe_mask": "mask.png", "metres": "big"}
    (d / "s.json").write_text(json.dumps(doc))
    with pytest.raises(ConfigError, match="SceneConfig.metres must be .*got 'big'"):
        make_scene(SceneConfig(name=str(d / "s.json")))
