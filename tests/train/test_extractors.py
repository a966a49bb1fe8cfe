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
    reason = mobilenet_unavailable_reason(tmp_path / "w.pth")
    assert reason is not None
    try:
        import torchvision  # noqa: F401

        assert "does not exist" in reason
    except ImportError:
        assert "torchvision" in reason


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
