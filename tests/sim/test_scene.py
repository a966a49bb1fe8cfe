import numpy as np
import pytest

from safeland.config import ConfigError, SceneConfig
from safeland.sim.scene import Scene
from safeland.sim.scenes.checkerboard import (
    OUTSIDE_GREY,
    SAFE_GREEN,
    UNSAFE_RED,
    checkerboard_scene,
)
from safeland.sim.scenes.make import make_scene


def test_checkerboard_cells_and_colours():
    scene = checkerboard_scene()
    # 6 x 6 cells of 5 m over [-15, 15]^2, grey unsafe margin of 5 m around.
    assert scene.extent == (-20.0, 20.0, -20.0, 20.0)
    centres = np.arange(6) * 5.0 - 12.5
    xs, ys = np.meshgrid(centres, centres)
    safe = scene.safe_at(xs, ys)
    assert safe.sum() == 18
    np.testing.assert_array_equal(safe, (np.indices((6, 6)).sum(0) % 2) == 0)
    assert scene.safe_at(-12.5, -12.5)  # lower-left cell safe by default
    assert not scene.safe_at(17.0, 0.0) and not scene.safe_at(0.0, -19.0)
    r, c = scene.world_to_texel(np.array([-12.5, -7.5, 17.0]), np.array([-12.5, -12.5, 0.0]))
    colours = scene.texture[r.astype(int), c.astype(int)]
    assert [tuple(v) for v in colours] == [SAFE_GREEN, UNSAFE_RED, OUTSIDE_GREY]
    # Colour decides safety on the checkerboard: green exactly where safe.
    assert np.array_equal(np.all(scene.texture == SAFE_GREEN, axis=2), scene.safe)


def test_checkerboard_is_configurable():
    scene = checkerboard_scene(SceneConfig(cells=4, cell_size=2.0, margin=1.0, safe_first=False))
    assert scene.extent == (-5.0, 5.0, -5.0, 5.0)
    assert not scene.safe_at(-3.0, -3.0) and scene.safe_at(-1.0, -3.0)


def test_mip_levels_are_area_averages():
    scene = checkerboard_scene()
    mip = scene.mip
    assert mip.level(0).shape == (800, 800, 4)
    np.testing.assert_array_equal(mip.level(0)[..., :3], scene.texture)
    lv1 = mip.level(1).astype(float)
    expect = scene.texture[:4, :4].reshape(2, 2, 2, 2, 3).mean(axis=(1, 3))
    np.testing.assert_allclose(lv1[:2, :2, :3], expect, atol=0.5)
    # 800 = 2^5 * 25: the first five levels need no padding and keep the safe mean.
    assert mip.level(5).shape == (25, 25, 4)
    assert mip.level(5)[..., 3].mean() == pytest.approx(255 * scene.safe.mean(), abs=0.5)
    # Odd sizes pad by repeating the (unsafe grey) edge, as the renderer sees beyond it.
    assert mip.level(6).shape == (13, 13, 4)
    assert mip.level(mip.levels - 1).shape == (1, 1, 4)


def _mip_reference(texture, safe):
    """The pyramid as NumPy builds it (float32 2 x 2 means of the unrounded level above,
    odd sizes padded with their edge, each level stored rounded with its edge repeated)."""
    level = np.concatenate([texture.astype(np.float32), safe.astype(np.float32)[..., None] * 255.0],
                           axis=2)  # fmt: skip
    levels = [level]
    while level.shape[0] > 1 or level.shape[1] > 1:
        if level.shape[0] % 2:
            level = np.concatenate([level, level[-1:]], axis=0)
        if level.shape[1] % 2:
            level = np.concatenate([level, level[:, -1:]], axis=1)
        level = 0.25 * (
            level[0::2, 0::2] + level[1::2, 0::2] + level[0::2, 1::2] + level[1::2, 1::2]
        )
        levels.append(level)
    packed = [
        np.pad(
            np.clip(np.rint(lv), 0, 255).astype(np.uint8), ((0, 1), (0, 1), (0, 0)), mode="edge"
        ).view("<u4")[..., 0]
        for lv in levels
    ]
    return np.concatenate([q.ravel() for q in packed]).astype(np.uint32)


@pytest.mark.parametrize("shape", [(800, 800), (37, 5), (1, 9), (6, 1), (1, 1), (255, 513)])
def test_the_mip_pyramid_is_numpys_bit_for_bit(shape):
    rng = np.random.default_rng(sum(shape))
    texture = rng.integers(0, 256, (*shape, 3), dtype=np.uint8)
    safe = rng.random(shape) < 0.4
    mip = Scene(texture, safe, (0.0, 1.0, 0.0, 1.0)).mip
    np.testing.assert_array_equal(mip.data, _mip_reference(texture, safe))
    assert mip.level(mip.levels - 1).shape == (1, 1, 4)
    assert mip.level(0).shape == (*shape, 4)
    if mip.levels > 1:
        assert mip.level(1).shape == ((shape[0] + 1) // 2, (shape[1] + 1) // 2, 4)


def test_a_family_scenes_pyramid_is_numpys_bit_for_bit():
    scene = make_scene(name="glacier:3")
    np.testing.assert_array_equal(scene.mip.data, _mip_reference(scene.texture, scene.safe))


def test_mask_texture_size_mismatch_names_field():
    tex = np.zeros((10, 12, 3), np.uint8)
    with pytest.raises(ConfigError, match=r"Scene.safe must have the texture's size \(10, 12\)"):
        Scene(tex, np.zeros((10, 10), bool), (0, 1, 0, 1))
    with pytest.raises(ConfigError, match="Scene.texture must be an"):
        Scene(np.zeros((10, 12), np.uint8), np.zeros((10, 12), bool), (0, 1, 0, 1))
    with pytest.raises(ConfigError, match="Scene.safe must be a bool array"):
        Scene(tex, np.zeros((10, 12), np.uint8), (0, 1, 0, 1))
    with pytest.raises(ConfigError, match="Scene.extent"):
        Scene(tex, np.zeros((10, 12), bool), (1, 0, 0, 1))


def test_unknown_scene_name():
    with pytest.raises(ConfigError, match="SceneConfig.name must be one of"):
        make_scene(SceneConfig(name="moon"))
