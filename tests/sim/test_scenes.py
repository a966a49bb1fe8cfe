"""Procedural scene families: determinism, safe-fraction bands, ambiguity of colour."""

import numpy as np
import pytest

from safeland.config import ConfigError, SceneConfig
from safeland.sim.scenes import (
    FAMILIES,
    coast,
    family_names,
    family_scene,
    farmland,
    flyable_safe_fraction,
    safe_overlay,
)
from safeland.sim.scenes.canvas import (
    Canvas,
    box_filter,
    footprint_unsafe,
    roughness,
    slope_degrees,
)
from safeland.sim.scenes.checkerboard import checkerboard_scene
from safeland.sim.scenes.make import make_scene

SMALL = SceneConfig(texels_per_metre=10.0)
"""Half the default resolution, to keep the default test run fast."""


def test_at_least_four_families():
    assert len(family_names()) >= 4
    assert {"meadow", "urban", "glacier", "construction"} <= set(family_names())
    assert {"farmland", "coast"} <= set(family_names())


@pytest.mark.parametrize("family", list(FAMILIES))
def test_same_name_and_seed_same_scene_bit_for_bit(family):
    a = make_scene(SceneConfig(name=f"{family}:7"))
    b = family_scene(family, 7)
    assert a.name == b.name == f"{family}:7"
    assert np.array_equal(a.texture, b.texture)
    assert np.array_equal(a.safe, b.safe)
    assert np.array_equal(a.mip.data, b.mip.data)
    assert a.extent == b.extent == (-20.0, 20.0, -20.0, 20.0)
    assert a.texture.shape == (800, 800, 3)
    c = family_scene(family, 8)
    assert not np.array_equal(a.texture, c.texture)


def test_families_do_not_share_random_streams():
    # Same seed, different families: generators start from different keys.
    a, b = family_scene("meadow", 3, SMALL), family_scene("glacier", 3, SMALL)
    assert not np.array_equal(a.safe, b.safe)


@pytest.mark.parametrize("family", list(FAMILIES))
def test_safe_fraction_in_documented_band(family):
    lo, hi = FAMILIES[family].safe_band
    fractions = [flyable_safe_fraction(family_scene(family, s)) for s in (0, 1, 2)]
    assert all(lo <= f <= hi for f in fractions), (family, fractions, (lo, hi))


@pytest.mark.slow
@pytest.mark.parametrize("family", list(FAMILIES))
def test_safe_fraction_band_over_thirty_seeds(family):
    lo, hi = FAMILIES[family].safe_band
    fractions = np.array([flyable_safe_fraction(family_scene(family, s)) for s in range(30)])
    assert fractions.min() >= lo and fractions.max() <= hi


def _flyable(sc, half=15.0):
    x0, x1, y0, y1 = sc.extent
    h, w = sc.safe.shape
    xs = x0 + (np.arange(w) + 0.5) * (x1 - x0) / w
    ys = y1 - (np.arange(h) + 0.5) * (y1 - y0) / h
    return (np.abs(ys)[:, None] <= half) & (np.abs(xs)[None, :] <= half)


def _colour_lookup_accuracy(scenes, levels=32):
    """Accuracy over the flyable area of the best colour -> safe lookup table (fitted on the
    scenes themselves)."""
    keys, safe = [], []
    for sc in scenes:
        t = (sc.texture // levels).astype(np.int64)
        inside = _flyable(sc)
        keys.append(((t[..., 0] * 256 + t[..., 1]) * 256 + t[..., 2])[inside])
        safe.append(sc.safe[inside])
    k, s = np.concatenate(keys), np.concatenate(safe)
    n = np.bincount(k, minlength=256**3)
    ns = np.bincount(k, weights=s, minlength=256**3)
    return np.maximum(ns, n - ns).sum() / n.sum()


def test_checkerboard_colour_decides_safety():
    assert _colour_lookup_accuracy([checkerboard_scene()]) == 1.0


@pytest.mark.parametrize("family", list(FAMILIES))
def test_colour_alone_does_not_decide_safety(family):
    # Even a lookup table fitted on the very scenes it is scored on misclassifies a good
    # share of the ground: the same colours are safe in one place and unsafe in another.
    acc = _colour_lookup_accuracy([family_scene(family, s, SMALL) for s in (0, 1)])
    assert acc < 0.93, acc


def test_elevation_carried_and_flat_urban():
    meadow = family_scene("meadow", 0, SMALL)
    assert meadow.elevation is not None and meadow.elevation.shape == meadow.safe.shape
    assert family_scene("urban", 0, SMALL).elevation is None


def test_resolution_and_size_follow_config():
    sc = family_scene("urban", 1, SceneConfig(texels_per_metre=5.0, size=30.0))
    assert sc.texture.shape == (150, 150, 3)
    assert sc.extent == (-15.0, 15.0, -15.0, 15.0)


def test_bad_family_or_seed_fails_clearly():
    with pytest.raises(ConfigError, match="meadow"):
        make_scene(SceneConfig(name="forest:3"))
    with pytest.raises(ConfigError, match="seed"):
        family_scene("urban", -1)
    with pytest.raises(ConfigError, match="make_scenes"):
        make_scene(SceneConfig(name="urban:0-3"))


def test_checkerboard_default_unchanged():
    a, b = make_scene(), checkerboard_scene()
    assert a.name == "checkerboard"
    assert np.array_equal(a.texture, b.texture) and np.array_equal(a.safe, b.safe)
    assert a.elevation is None


def test_safe_overlay_tints_by_mask():
    sc = family_scene("construction", 0, SMALL)
    over = safe_overlay(sc, alpha=1.0)
    assert np.all(over[sc.safe] == (40, 200, 60))
    assert np.all(over[~sc.safe] == (230, 30, 30))


def test_elevation_criterion_numbers():
    canvas = Canvas(size=10.0, texels_per_metre=20.0)
    xs, ys = canvas.coords()
    # A plane rising 1 m per 2 m along x: slope atan(0.5) = 26.57 degrees, roughness 0.
    plane = np.broadcast_to(0.5 * xs, (canvas.n, canvas.n)).astype(np.float32)
    assert np.allclose(slope_degrees(plane, canvas)[5:-5, 5:-5], 26.565, atol=0.01)
    assert roughness(plane, canvas, 1.0)[20:-20, 20:-20].max() < 1e-3
    assert footprint_unsafe(plane, canvas, 1.0, 30.0, 0.05)[20:-20, 20:-20].sum() == 0
    assert footprint_unsafe(plane, canvas, 1.0, 20.0, 0.05)[20:-20, 20:-20].all()
    # A checker of +-0.1 m bumps on 0.5 m cells: flat on average, std 0.1 m within 1 m.
    bumps = 0.1 * np.sign(np.sin(xs * np.pi / 0.5) * np.sin(ys * np.pi / 0.5))
    r = roughness(bumps.astype(np.float32), canvas, 1.0)[20:-20, 20:-20]
    assert np.allclose(np.median(r), 0.1, atol=0.01)


def test_ground_beyond_the_walls_is_fenced_off():
    sc = family_scene("meadow", 2, SMALL)
    x = -20 + (np.arange(400) + 0.5) * 0.1
    outside = (np.abs(x)[:, None] > 15) | (np.abs(x)[None, :] > 15)
    assert not sc.safe[outside].any()
    assert sc.safe[~outside].mean() == flyable_safe_fraction(sc) > 0.3
    open_ = family_scene("meadow", 2, SceneConfig(texels_per_metre=10.0, fence=None))
    assert open_.safe[outside].mean() > 0.3
    assert np.array_equal(open_.safe[100:300, 100:300], sc.safe[100:300, 100:300])


@pytest.mark.parametrize("period", farmland.FURROW_PERIOD)
def test_ploughed_furrows_unsafe_by_roughness_alone(period):
    # The gentlest furrows a scene draws exceed the 5 cm roughness limit at either spacing,
    # so ploughed soil is unsafe though it has the flat seedbed's colours.
    canvas = Canvas(size=10.0, texels_per_metre=20.0)
    u = np.broadcast_to(canvas.coords()[0], (canvas.n, canvas.n))
    low = farmland.furrows(u, farmland.FURROW_AMPLITUDE[0], period)
    assert np.allclose(low.std(), farmland.FURROW_AMPLITUDE[0] / np.sqrt(2), rtol=0.05)
    inner = (slice(20, -20), slice(20, -20))
    assert footprint_unsafe(low, canvas, 1.0, 15.0, 0.05)[inner].all()
    assert not footprint_unsafe(0 * low, canvas, 1.0, 15.0, 0.05)[inner].any()


def test_beach_safe_by_slope_and_dune_front_not():
    canvas = Canvas(size=20.0, texels_per_metre=20.0)
    s = np.broadcast_to(canvas.coords()[0] + 10.0, (canvas.n, canvas.n))  # 0-20 m landward
    shore = coast.Shore(swash=2.0, wet=5.0, toe=12.0)
    # The gentlest dune front drawn: 1.5 m over 6 m (steepest slope 1.5 * 1.5 / 6 = 20.6 deg).
    height = coast.beach_height(s, shore, dune=1.5, ramp=6.0)
    assert np.isclose(height[0, 200], coast.BEACH_SLOPE * 10.0, atol=0.01)
    unsafe = footprint_unsafe(height, canvas, 1.0, 15.0, 0.05)
    cols = s[0]
    assert not unsafe[20:-20, (cols > 0.5) & (cols < shore.toe)].any()
    front = unsafe[20:-20, (cols > shore.toe) & (cols < shore.toe + 6.0)]
    assert front.any(axis=1).all() and not front.all()


def test_coast_sea_unsafe():
    # Seed 0 at low resolution: every blue texel of the flyable area (sea, surf) is unsafe.
    sc = family_scene("coast", 0, SMALL)
    tex = sc.texture.astype(int)
    sea = (tex[..., 2] > tex[..., 0] + 30) & _flyable(sc)
    assert sea.mean() > 0.05 and not sc.safe[sea].any()


def test_canvas_index_finds_the_texel_of_a_point():
    canvas = Canvas(size=40.0, texels_per_metre=10.0)
    assert canvas.index(-20.0, 20.0) == (0, 0)
    assert canvas.index(0.05, 0.05) == (199, 200)
    assert canvas.index(19.99, -19.99) == canvas.index(50.0, -50.0) == (399, 399)


@pytest.mark.parametrize("shape, radius", [((9, 13), 2), ((4, 3), 5), ((30, 30), 1)])
def test_box_filter_is_the_mean_over_the_edge_padded_square(shape, radius):
    rng = np.random.default_rng(3)
    a = rng.standard_normal(shape) * 50.0
    padded = np.pad(a, radius, mode="edge")
    k = 2 * radius + 1
    want = np.array(
        [[padded[i : i + k, j : j + k].mean() for j in range(shape[1])] for i in range(shape[0])]
    )
    got = box_filter(a, radius)
    assert got.dtype == np.float64
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-10)
    as32 = box_filter(a.astype(np.float32), radius)
    assert as32.dtype == np.float32
    np.testing.assert_allclose(as32, want, rtol=0, atol=1e-4)
    mask = box_filter(a > 0, radius)
    np.testing.assert_allclose(mask, box_filter((a > 0).astype(np.float64), radius), atol=1e-7)
