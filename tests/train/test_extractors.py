import numpy as np
import pytest

torch = pytest.importorskip("torch")

from safeland.config import EnvConfig  # noqa: E402
from safeland.envs.landing import observation_space  # noqa: E402
from safeland.train.extractors import SmallCNN, mobilenet_unavailable_reason  # noqa: E402


def test_small_cnn_shapes_and_altitude_scaling():
    space = observation_space(EnvConfig())
    cnn = SmallCNN(space, image_features=32, channels=(4, 8, 8))
    assert cnn.features_dim == 33
    obs = {"image": torch.rand(2, 3, 64, 64), "altitude": torch.tensor([[12.5], [25.0]])}
    f = cnn(obs)
    assert f.shape == (2, 33)
    # the last feature is altitude / ceiling (25 m)
    np.testing.assert_allclose(f[:, -1].detach().numpy(), [0.5, 1.0])


def test_mobilenet_reason_names_what_is_missing(tmp_path):
    assert "--mobilenet-weights" in mobilenet_unavailable_reason(None)
    assert "does not exist" in mobilenet_unavailable_reason(tmp_path / "w.pth")
    (tmp_path / "w.pth").write_bytes(b"x")
    assert mobilenet_unavailable_reason(tmp_path / "w.pth") is None


def test_altitude_in_centimetres_is_unscaled_and_works_without_a_ceiling():
    space = observation_space(EnvConfig().replace(motion__ceiling=None))
    cnn = SmallCNN(space, image_features=8, channels=(4, 8, 8), altitude_input="centimetres")
    obs = {"image": torch.rand(2, 3, 64, 64), "altitude": torch.tensor([[12.5], [30.0]])}
    np.testing.assert_allclose(cnn(obs)[:, -1].detach().numpy(), [1250.0, 3000.0])
    with pytest.raises(ValueError, match="finite ceiling"):
        SmallCNN(space, image_features=8, channels=(4, 8, 8))


def test_small_cnn_takes_the_geofence_when_observed():
    space = observation_space(EnvConfig().replace(task__observe_geofence=True))
    cnn = SmallCNN(space, image_features=32, channels=(4, 8, 8))
    assert cnn.features_dim == 37
    fence = torch.tensor([[0.5, -1.0, 1.0, 0.0], [0.0, 0.25, 0.0, -1.0]])
    obs = {"image": torch.rand(2, 3, 64, 64), "altitude": torch.tensor([[12.5], [25.0]]),
           "geofence": fence}  # fmt: skip
    f = cnn(obs)
    np.testing.assert_allclose(f[:, -5].detach().numpy(), [0.5, 1.0])  # altitude / ceiling
    np.testing.assert_array_equal(f[:, -4:].detach().numpy(), fence.numpy())
