"""Engine images to observations: PNG decoding, crop and resize, colour masks."""

import numpy as np
import pytest

from safeland.backends.images import (
    ImageDecodeError,
    area_resize,
    center_crop_to_aspect,
    color_mask,
    decode_png,
    fit_to_camera,
    parse_unreal_color,
)
from safeland.backends.loopback.unrealcv_server import dithered_mask, encode_png


def test_png_round_trip_and_rgba():
    rgb = np.random.default_rng(0).integers(0, 256, (5, 7, 3), dtype=np.uint8)
    assert np.array_equal(decode_png(encode_png(rgb)), rgb)
    assert np.array_equal(decode_png(encode_png(rgb, alpha=True)), rgb)


@pytest.mark.parametrize("cut", [0.5, 0.9, 0.999])
def test_truncated_png_is_an_image_decode_error(cut):
    data = encode_png(np.random.default_rng(0).integers(0, 256, (32, 32, 3), dtype=np.uint8))
    with pytest.raises(ImageDecodeError, match="truncated PNG"):
        decode_png(data[: int(len(data) * cut)])
    corrupt = data[:100] + bytes(200) + data[300:]
    with pytest.raises(ImageDecodeError, match="truncated or corrupt PNG"):
        decode_png(corrupt)


def test_non_png_is_an_image_decode_error():
    with pytest.raises(ImageDecodeError, match="expected PNG bytes"):
        decode_png(b"error Camera not found")
    with pytest.raises(ImageDecodeError, match="expected PNG bytes"):
        decode_png("ok")


def test_center_crop_and_area_resize():
    img = np.arange(4 * 6, dtype=np.float32).reshape(4, 6)
    assert center_crop_to_aspect(img, 1, 1).shape == (4, 4)
    assert np.array_equal(center_crop_to_aspect(img, 1, 1), img[:, 1:5])
    assert center_crop_to_aspect(img.T, 1, 1).shape == (4, 4)
    out = area_resize(img[:, :4], 2, 2)
    assert out.tolist() == [[3.5, 5.5], [15.5, 17.5]]  # exact 2 x 2 block means
    # 320 x 240 (the thesis's window) to 64 x 64: crop to 240 x 240, then box filter.
    assert fit_to_camera(np.ones((240, 320)), 64, 64).shape == (64, 64)
    np.testing.assert_allclose(fit_to_camera(np.ones((240, 320, 3)), 64, 64), 1.0, atol=1e-6)


def test_color_mask_uses_a_per_channel_tolerance():
    rgb = np.array([[[0, 200, 0], [3, 197, 2], [4, 200, 0], [200, 0, 0]]], dtype=np.uint8)
    assert color_mask(rgb, [(0, 200, 0)], 3).tolist() == [[True, True, False, False]]
    assert color_mask(rgb, [(0, 200, 0), (200, 0, 0)], 0).tolist() == [[True, False, False, True]]


def test_parse_unreal_color():
    assert parse_unreal_color("(R=12,G=200,B=34,A=255)") == (12, 200, 34)
    with pytest.raises(ValueError, match="expected an object colour"):
        parse_unreal_color("error Can not find object")


def test_dithered_mask_block_means_track_the_safe_fraction():
    safe = np.random.default_rng(1).uniform(0, 1, (8, 8)).astype(np.float32)
    safe[0, :3] = (0.0, 1.0, 0.5)
    mask = dithered_mask(safe, 4)
    assert mask.shape == (32, 32)
    means = area_resize(mask.astype(np.float32), 8, 8)
    assert np.abs(means - safe).max() <= 1 / 16 + 1e-6  # one pixel of a 4 x 4 block
    assert abs(means.mean() - safe.mean()) <= 0.5 / (16 * 64) + 1e-7  # residual carried on
    assert means[0, 0] == 0.0 and means[0, 1] == 1.0 and means[0, 2] == 0.5


def test_a_png_announcing_more_pixels_than_expected_is_refused_before_decoding():
    import io

    from PIL import Image

    from safeland.backends.images import ImageDecodeError, decode_png

    buf = io.BytesIO()
    Image.new("RGB", (300, 200), (1, 2, 3)).save(buf, format="PNG")
    assert decode_png(buf.getvalue(), max_pixels=60_000).shape == (200, 300, 3)
    with pytest.raises(ImageDecodeError, match="300 x 200 pixels, more than the 59999"):
        decode_png(buf.getvalue(), max_pixels=59_999)
