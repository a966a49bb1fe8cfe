import numpy as np
import pytest

from safeland.sim.distance import distance_to_unsafe


def test_matches_scipy_on_random_masks():
    ndimage = pytest.importorskip("scipy.ndimage")
    rng = np.random.default_rng(0)
    masks = rng.random((6, 37, 29)) > 0.25
    got = distance_to_unsafe(masks, spacing=0.05)
    want = np.stack([ndimage.distance_transform_edt(m) for m in masks]) * 0.05
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_hand_values_and_border():
    safe = np.ones((5, 7), dtype=bool)
    safe[2, 0] = False
    d = distance_to_unsafe(safe)
    assert d[2, 0] == 0.0 and d[2, 3] == 3.0 and d[0, 6] == pytest.approx(np.hypot(2, 6))
    assert np.all(np.isinf(distance_to_unsafe(np.ones((4, 4), bool))))
    ring = distance_to_unsafe(np.ones((5, 5), bool), border_unsafe=True)
    assert ring[0, 0] == 1.0 and ring[2, 2] == 3.0 and ring[1, 2] == 2.0


def test_rejects_bad_shape():
    with pytest.raises(ValueError, match="safe must be an"):
        distance_to_unsafe(np.ones(5, dtype=bool))
