import pytest

torch = pytest.importorskip("torch")

from safeland.agents.detector import file_sha256  # noqa: E402
from safeland.config import EnvConfig  # noqa: E402
from safeland.envs.landing import observation_space  # noqa: E402
from safeland.train.extractors import MobileNetV2Features  # noqa: E402
from safeland.train.mobilenet import (  # noqa: E402
    IMAGENET_SHA256_PREFIX,
    IMAGENET_WEIGHTS_URL,
    MobileNetV2,
    MobileNetWeightsError,
    load_mobilenet_v2,
    preprocess,
)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A state dict saved from the same architecture, batch-norm statistics not the defaults."""
    torch.manual_seed(0)
    net = MobileNetV2()
    for m in net.modules():
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.uniform_(-0.1, 0.1)
            m.running_var.uniform_(0.5, 1.5)
    path = tmp_path_factory.mktemp("w") / "mobilenet.pth"
    torch.save(net.state_dict(), path)
    return net.eval(), path


def test_architecture_has_torchvision_names_and_sizes():
    state = MobileNetV2().state_dict()
    # torchvision's mobilenet_v2 (width 1.0, 1000 classes) has 3,504,872 parameters.
    assert sum(p.numel() for p in MobileNetV2().parameters()) == 3_504_872
    expected = {
        "features.0.0.weight": (32, 3, 3, 3),
        "features.0.1.running_var": (32,),
        "features.1.conv.0.0.weight": (32, 1, 3, 3),
        "features.1.conv.1.weight": (16, 32, 1, 1),
        "features.1.conv.2.weight": (16,),
        "features.2.conv.0.0.weight": (96, 16, 1, 1),
        "features.2.conv.1.0.weight": (96, 1, 3, 3),
        "features.2.conv.3.bias": (24,),
        "features.17.conv.2.weight": (320, 960, 1, 1),
        "features.18.0.weight": (1280, 320, 1, 1),
        "classifier.1.weight": (1000, 1280),
    }
    for key, shape in expected.items():
        assert tuple(state[key].shape) == shape, key


def test_saved_state_dict_loads_and_gives_identical_features(saved):
    net, path = saved
    loaded = load_mobilenet_v2(path, sha256_prefix=None)
    x = preprocess(torch.rand(3, 3, 240, 320))
    with torch.no_grad():
        assert torch.equal(loaded.features(x), net.features(x))
        assert net.features(x).shape == (3, 1280, 7, 7)


def test_extractor_features_are_batched_and_match_the_network(saved):
    net, path = saved
    space = observation_space(EnvConfig().replace(camera__width=320, camera__height=240))
    ex = MobileNetV2Features(space, str(path), altitude_input="centimetres", sha256_prefix=None)
    ex.train()  # the frozen network stays in eval mode
    assert ex.features_dim == 1 + 62_720
    images = torch.rand(2, 3, 240, 320)
    obs = {"image": images, "altitude": torch.tensor([[5.0], [12.0]])}
    out = ex(obs)
    with torch.no_grad():
        single = net.features(preprocess(images[1:])).flatten(1)
    assert out.shape == (2, 62_721)
    assert torch.allclose(out[1:, 1:], single, atol=1e-5)
    assert out[:, 0].tolist() == [500.0, 1200.0]
    assert not any(p.requires_grad for p in ex.parameters())


def test_preprocess_resizes_the_shorter_side_to_256_and_crops_224():
    grey = torch.full((1, 3, 240, 320), 0.5)
    x = preprocess(grey)
    assert x.shape == (1, 3, 224, 224)
    mean = torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1)
    std = torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1)
    assert torch.allclose(x, (0.5 - mean) / std, atol=1e-6)
    # a vertical stripe at the frame's centre stays at the crop's centre
    frame = torch.zeros(1, 3, 240, 320)
    frame[..., 150:170] = 1.0
    col = preprocess(frame)[0, 0, 112]
    assert col[112] > col[10] and col[112] > col[213]


def test_wrong_files_get_clear_errors(saved, tmp_path):
    _, path = saved
    with pytest.raises(MobileNetWeightsError, match="does not exist.*download.pytorch.org"):
        load_mobilenet_v2(tmp_path / "missing.pth")
    text = tmp_path / "text.pth"
    text.write_text("not weights")
    with pytest.raises(MobileNetWeightsError, match="not a torch state dict"):
        load_mobilenet_v2(text, sha256_prefix=None)
    other = tmp_path / "other.pth"
    torch.save(torch.nn.Linear(3, 2).state_dict(), other)
    with pytest.raises(MobileNetWeightsError, match="not a state dict of torchvision's mobilenet"):
        load_mobilenet_v2(other, sha256_prefix=None)
    # the default check: torchvision's ImageNet file only
    assert not file_sha256(path).startswith(IMAGENET_SHA256_PREFIX)
    with pytest.raises(MobileNetWeightsError, match=IMAGENET_SHA256_PREFIX) as err:
        load_mobilenet_v2(path)
    assert IMAGENET_WEIGHTS_URL in str(err.value) and file_sha256(path) in str(err.value)


def test_frozen_features_are_computed_once_per_frame(saved):
    net, path = saved
    space = observation_space(EnvConfig().replace(camera__width=320, camera__height=240))
    ex = MobileNetV2Features(space, str(path), sha256_prefix=None)
    frames = torch.rand(6, 3, 240, 320)
    calls = []
    real = ex.features.forward
    ex.features.forward = lambda x: calls.append(len(x)) or real(x)
    rollout = torch.cat([ex.image_features(frames[i : i + 1]) for i in range(6)])
    minibatch = ex.image_features(frames[[4, 1, 3]])  # an update epoch's minibatch
    assert calls == [1] * 6  # the minibatch came from the memo
    torch.testing.assert_close(minibatch, rollout[[4, 1, 3]])
    with torch.no_grad():
        direct = net.features(preprocess(frames)).flatten(1)
    torch.testing.assert_close(rollout, direct, atol=1e-5, rtol=1e-4)


def test_the_memo_holds_at_most_its_bytes():
    from safeland.train.extractors import FrozenMemo

    memo = FrozenMemo(max_bytes=3 * 10 * 4)  # three outputs of 10 float32
    x = torch.rand(5, 7)

    def compute(idx):
        return x[idx].sum(1, keepdim=True).expand(-1, 10).clone()

    out = memo((x,), compute)
    assert len(memo) <= 3 and memo._bytes <= memo.max_bytes
    torch.testing.assert_close(out, compute(torch.arange(5)))
    torch.testing.assert_close(memo((x[:2],), compute), compute(torch.arange(2)))
    assert len(memo) <= 3


def test_an_unpinned_file_is_bounded_before_torch_reads_it(tmp_path, torch_bomb, monkeypatch):
    import safeland.train.mobilenet as mobilenet

    # torch allocates what a deflated record declares: 80 MB of zeros pack into 80 kB.
    bomb = torch_bomb(tmp_path / "bomb.pth", {"w": torch.zeros(1000)}, 20_000_000)
    assert bomb.stat().st_size < 1_000_000 < mobilenet.MAX_UNPINNED_BYTES < 80_000_000
    with pytest.raises(MobileNetWeightsError, match=r"bomb\.pth.*unpacks to \d+ bytes, over"):
        load_mobilenet_v2(bomb, sha256_prefix=None)
    # torch's legacy (non-zip) format declares storage sizes it allocates before reading them:
    # read only when its hash pins it
    legacy = tmp_path / "legacy.pth"
    torch.save({"w": torch.zeros(3)}, legacy, _use_new_zipfile_serialization=False)
    with pytest.raises(MobileNetWeightsError, match=r"legacy\.pth.*zip format"):
        load_mobilenet_v2(legacy, sha256_prefix=None)
    monkeypatch.setattr(mobilenet, "MAX_UNPINNED_BYTES", 1000)
    small = tmp_path / "small.pth"
    torch.save({"w": torch.zeros(1000)}, small)
    with pytest.raises(MobileNetWeightsError, match=r"small\.pth.*larger than 1000 bytes"):
        load_mobilenet_v2(small, sha256_prefix=None)
