import math

import numpy as np
import pytest

from safeland.config import CameraConfig
from safeland.sim.camera import (
    beyond_walls,
    footprint_width,
    landable_fraction,
    pixel_world_coordinates,
    render,
)
from safeland.sim.scene import Scene


def _square_scene(side: float, half_extent: float = 40.0, tpm: float = 20.0) -> Scene:
    """A safe white square of ``side`` metres centred on the origin, unsafe black around."""
    n = int(2 * half_extent * tpm)
    c = -half_extent + (np.arange(n) + 0.5) / tpm
    inside = (np.abs(c)[None, :] < side / 2) & (np.abs(c)[:, None] < side / 2)
    tex = np.zeros((n, n, 3), np.uint8)
    tex[inside] = 255
    return Scene(tex, inside, (-half_extent, half_extent, -half_extent, half_extent))


def _quadrant_scene() -> Scene:
    """NE red, NW green, SW blue, SE white; a yellow 1 m marker centred at world (3, 0)."""
    n, half = 800, 20.0
    c = -half + (np.arange(n) + 0.5) * (2 * half / n)
    x, y = np.meshgrid(c, c[::-1])  # row 0 is north
    tex = np.zeros((n, n, 3), np.uint8)
    tex[(x > 0) & (y > 0)] = (255, 0, 0)
    tex[(x < 0) & (y > 0)] = (0, 255, 0)
    tex[(x < 0) & (y < 0)] = (0, 0, 255)
    tex[(x > 0) & (y < 0)] = (255, 255, 255)
    marker = (np.abs(x - 3) < 0.5) & (np.abs(y) < 0.5)
    tex[marker] = (255, 255, 0)
    return Scene(tex, marker, (-half, half, -half, half))


@pytest.mark.parametrize("fov", [60.0, 90.0, 120.0])
@pytest.mark.parametrize("z", [3.0, 5.0, 8.0, 12.0])
def test_footprint_width_is_2z_tan_half_fov(fov, z):
    """The rendered view of a 10 m safe square gives l = min(1, (10 / (2 z tan(fov/2))))^2."""
    cam = CameraConfig(fov_deg=fov, width=64, height=64)
    width = 2 * z * math.tan(math.radians(fov) / 2)
    assert footprint_width(z, fov) == pytest.approx(width)
    scene = _square_scene(10.0)
    _, safe = render(scene, np.array([[0.0, 0.0, z]]), np.array([0.0]), cam)
    expected = min(1.0, 10.0 / width) ** 2
    assert landable_fraction(safe)[0] == pytest.approx(expected, abs=0.02)


def test_pixel_grid_spans_the_footprint():
    cam = CameraConfig(fov_deg=90, width=64, height=48)
    x, y = pixel_world_coordinates(np.array([[1.0, 2.0, 5.0]]), np.array([0.0]), cam)
    pixel = 10.0 / 64
    assert x[0, 0, -1] - x[0, 0, 0] + pixel == pytest.approx(10.0)  # 2 z tan(45 deg)
    assert y[0, 0, 0] - y[0, -1, 0] + pixel == pytest.approx(10.0 * 48 / 64)
    assert x[0].mean() == pytest.approx(1.0) and y[0].mean() == pytest.approx(2.0)


def _centroid(mask: np.ndarray) -> tuple[float, float]:
    rows, cols = np.nonzero(mask)
    return rows.mean() + 0.5, cols.mean() + 0.5


@pytest.mark.parametrize(
    ("yaw_deg", "top_right", "top_left", "marker_rc"),
    [
        # yaw 0: image right = east, image up = north; marker 3 m east at 6.4 px/m.
        (0, (255, 0, 0), (0, 255, 0), (32.0, 32 + 3 * 6.4)),
        # yaw 90: image right = north, image up = west; east is image down.
        (90, (0, 255, 0), (0, 0, 255), (32 + 3 * 6.4, 32.0)),
        # yaw 180: image right = west, image up = south; east is image left.
        (180, (0, 0, 255), (255, 255, 255), (32.0, 32 - 3 * 6.4)),
        # yaw 270: image right = south, image up = east; east is image up.
        (270, (255, 255, 255), (255, 0, 0), (32 - 3 * 6.4, 32.0)),
    ],
)
def test_known_pattern_under_yaw(yaw_deg, top_right, top_left, marker_rc):
    cam = CameraConfig()
    image, safe = render(
        _quadrant_scene(), np.array([[0.0, 0.0, 5.0]]), np.array([math.radians(yaw_deg)]), cam
    )
    img = np.transpose(image[0], (1, 2, 0))
    assert tuple(img[2, 61]) == top_right
    assert tuple(img[2, 2]) == top_left
    r, c = _centroid(safe[0] > 0.5)
    assert r == pytest.approx(marker_rc[0], abs=0.6)
    assert c == pytest.approx(marker_rc[1], abs=0.6)
    assert (safe[0] > 0.5).sum() == pytest.approx(6.4**2, rel=0.15)  # a 1 m square


def test_high_altitude_pixels_show_the_area_average():
    """A 10 cm checker seen from 25 m (78 cm pixels): every pixel is its mean, no aliasing."""
    n, half = 1600, 40.0
    idx = np.arange(n) // 2  # 2 texels of 5 cm per 10 cm cell
    board = (idx[None, :] + idx[:, None]) % 2 == 0
    tex = np.where(board[..., None], np.uint8(200), np.uint8(0)).astype(np.uint8)
    tex = np.repeat(tex, 3, axis=2)
    scene = Scene(tex, board, (-half, half, -half, half))
    rng = np.random.default_rng(0)
    pos = np.c_[rng.uniform(-5, 5, (8, 2)), np.full(8, 25.0)]
    image, safe = render(scene, pos, rng.uniform(0, 2 * np.pi, 8), CameraConfig())
    assert np.abs(image.astype(float) - 100.0).max() <= 6.0
    assert np.abs(safe - 0.5).max() <= 0.03


def test_batch_equals_one_by_one_and_index_selects():
    scene = _quadrant_scene()
    rng = np.random.default_rng(1)
    pos = np.c_[rng.uniform(-10, 10, (5, 2)), rng.uniform(1, 20, 5)]
    yaw = rng.uniform(0, 2 * np.pi, 5)
    cam = CameraConfig(width=40, height=30)
    image, safe = render(scene, pos, yaw, cam)
    assert image.shape == (5, 3, 30, 40) and image.dtype == np.uint8
    for i in range(5):
        im1, s1 = render(scene, pos[i : i + 1], yaw[i : i + 1], cam)
        np.testing.assert_array_equal(im1[0], image[i])
        np.testing.assert_array_equal(s1[0], safe[i])
    sub, _ = render(scene, pos, yaw, cam, index=np.array([3, 1]))
    np.testing.assert_array_equal(sub, image[[3, 1]])


def test_beyond_walls_marks_the_pixels_past_each_frames_walls():
    cam = CameraConfig()  # 64 x 64, 90 degrees: 4 m of ground at 2 m, 1/16 m per pixel
    pos = np.array([[14.0, 0, 2], [14.0, 0, 2], [0, 0, 2], [14.0, 0, 2]])
    yaw = np.array([0.0, math.pi, 0.0, 0.0])
    walls = np.array([[-15, 15, -15, 15]] * 3 + [[-20, 20, -20, 20.0]])
    out = beyond_walls(pos, yaw, cam, walls)
    cols = np.arange(64)
    # x of column u is 14 + (u + 0.5 - 32) / 16 at yaw 0 (image right = east): u >= 48 lie
    # beyond x = 15; at yaw pi image right is west, so u <= 15 do.
    np.testing.assert_array_equal(out[0], np.broadcast_to(cols >= 48, (64, 64)))
    np.testing.assert_array_equal(out[1], np.broadcast_to(cols <= 15, (64, 64)))
    assert not out[2].any() and not out[3].any()  # far from its walls, or wider walls


def _sloped_scene(slope_deg: float, edge_x: float, along: str = "x") -> Scene:
    """Ground rising by ``tan(slope)`` per metre along world ``along``, safe where that
    coordinate is below ``edge_x``; grey texture."""
    n, half = 800, 20.0
    c = -half + (np.arange(n) + 0.5) * (2 * half / n)
    x, y = np.meshgrid(c, c[::-1])  # row 0 is north
    coord = x if along == "x" else y
    elev = (math.tan(math.radians(slope_deg)) * coord).astype(np.float32)
    tex = np.full((n, n, 3), 128, np.uint8)
    return Scene(tex, coord < edge_x, (-half, half, -half, half), elevation=elev)


def test_relief_on_flat_elevation_draws_the_flat_floor():
    base = _quadrant_scene()
    flat = Scene(base.texture, base.safe, base.extent,
                 elevation=np.zeros(base.safe.shape, np.float32))  # fmt: skip
    rng = np.random.default_rng(2)
    pos = np.c_[rng.uniform(-8, 8, (6, 2)), rng.uniform(0.7, 20, 6)]
    yaw = rng.uniform(0, 2 * np.pi, 6)
    image, safe = render(flat, pos, yaw, CameraConfig(relief=True))
    ref_image, ref_safe = render(flat, pos, yaw, CameraConfig())
    np.testing.assert_array_equal(image, ref_image)
    np.testing.assert_allclose(safe, ref_safe, atol=1e-6)
    no_elevation, _ = render(base, pos, yaw, CameraConfig(relief=True))
    np.testing.assert_array_equal(no_elevation, ref_image)


@pytest.mark.parametrize("slope_deg", [-25.0, 15.0, 25.0])
@pytest.mark.parametrize("yaw_deg", [0.0, 90.0])
def test_relief_rays_meet_a_slope_where_the_geometry_says(slope_deg, yaw_deg):
    """On ground rising g per metre along x, the ray with body offset w per metre of depth
    from a camera z above the ground below meets it at depth z / (1 + g w): the safe edge at
    x = 1 m lies in the column the plane's geometry gives, not where a flat floor puts it."""
    z, edge = 2.0, 1.0
    cam = CameraConfig(relief=True)
    yaw = math.radians(yaw_deg)
    _, safe = render(_sloped_scene(slope_deg, edge), np.array([[0.0, 0.0, z]]),
                     np.array([yaw]), cam)  # fmt: skip
    g = math.tan(math.radians(slope_deg))
    w = (np.arange(cam.width) + 0.5 - cam.width / 2) * 2 * cam.half_tan / cam.width
    hit = w * z / (1 + g * w)  # world x grows along image right (yaw 0) or down (yaw 90)
    expected = int((hit < edge).sum())
    line = safe[0, cam.height // 2] if yaw_deg == 0.0 else safe[0, :, cam.width // 2]
    assert abs(float(line.sum()) - expected) <= 1.0
    flat_edge = int((w * z < edge).sum())
    assert abs(expected - flat_edge) >= 2  # the slope moves the edge: the test tells them apart
