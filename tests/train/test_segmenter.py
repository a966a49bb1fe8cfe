import json
import pickle

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from safeland.config import CameraConfig, ConfigError, MotionConfig  # noqa: E402
from safeland.sim.camera import render  # noqa: E402
from safeland.sim.scenes.checkerboard import checkerboard_scene  # noqa: E402
from safeland.train.segmenter import (  # noqa: E402
    SafeGroundNet,
    SegmenterArch,
    SegmenterFileError,
    SegmenterTraining,
    cell_targets,
    evaluate_segmenter,
    load_segmenter,
    sample_views,
    save_segmenter,
    train_segmenter,
)

SMALL = SegmenterArch(stem=4, width=8, dilations=(1, 2))


def test_cell_targets_are_block_means():
    safe = np.zeros((1, 8, 8), dtype=np.float32)
    safe[0, :4, :4] = 1.0
    safe[0, 4:, 4:6] = 1.0
    t = cell_targets(safe)
    np.testing.assert_allclose(t[0], [[1.0, 0.0], [0.0, 0.5]])


def test_cell_targets_refuse_sizes_not_divisible_by_four():
    with pytest.raises(ValueError, match="multiples of 4"):
        cell_targets(np.zeros((1, 6, 8), dtype=np.float32))


def test_sample_views_targets_match_the_rendered_mask():
    scene = checkerboard_scene()
    cam, motion = CameraConfig(), MotionConfig()
    rng = np.random.default_rng(0)
    image, z, target = sample_views([scene], 16, rng, cam, motion, low_share=0.5)
    assert image.shape == (16, 3, 64, 64) and image.dtype == np.uint8
    assert target.shape == (16, 16, 16)
    assert (z >= 0.6 - 1e-6).all() and (z <= motion.z_range[1]).all()
    assert (z < motion.z_range[0]).any()  # some low views
    # The same poses drawn again give the same views, and targets are the mask's cell means.
    rng = np.random.default_rng(0)
    rng.integers(0, 1, 16)
    from safeland.train.segmenter import sample_poses

    pos, yaw = sample_poses(rng, 16, motion, 0.6, 0.5)
    im, sf = render(scene, pos, yaw, cam)
    np.testing.assert_array_equal(im, image)
    np.testing.assert_allclose(cell_targets(sf), target)


def test_network_shape_and_mode_independence():
    net = SafeGroundNet(SMALL)
    x = torch.rand(3, 3, 64, 64)
    z = torch.tensor([[1.0], [10.0], [25.0]])
    out = net(x, z)
    assert out.shape == (3, 16, 16)
    net.train()
    a = net(x, z)
    net.eval()
    torch.testing.assert_close(a, net(x, z))  # no normalisation layers


def test_relative_inputs_ignore_exposure_and_wide_shade_but_not_colour():
    from safeland.agents.detector import relative_inputs

    g = torch.Generator().manual_seed(0)
    image = 0.3 + 0.6 * torch.rand(1, 3, 64, 64, generator=g)
    shaded = image.clone()
    shaded[:, :, :, :40] *= 0.3  # a shadow wider than the window over the left part
    a, b = relative_inputs(image, 9), relative_inputs(shaded, 9)
    assert a.shape == (1, 4, 64, 64)
    # inside the shadow, more than half a window from its edge, the luminance channel hardly
    # changes and the chromaticity a little (the offset that keeps black finite), where the
    # raw pixels lose 70 % of their light
    inside = (slice(None), slice(None), slice(None), slice(None, 34))
    assert (a - b)[:, 3][inside[1:]].abs().max() < 0.05
    assert (a - b)[inside].abs().mean() < 0.2 * (image - shaded)[inside].abs().mean()
    assert (a - b)[:, 3, :, 36:38].abs().max() > 0.2  # the shadow's edge shows
    grey = torch.full((1, 3, 8, 8), 0.5)
    red = grey.clone()
    red[:, 0] = 0.9
    assert relative_inputs(grey, 3)[:, :3].abs().max() < 1e-6
    assert relative_inputs(red, 3)[:, 0].min() > 0.4


def test_relative_inputs_network_round_trips_and_bad_fields_are_named(tmp_path):
    arch = SegmenterArch(stem=4, width=8, dilations=(1, 2), inputs="relative", window=5)
    net = SafeGroundNet(arch)
    assert net.stem[0].in_channels == 5 and SafeGroundNet(SMALL).stem[0].in_channels == 4
    loaded, _ = load_segmenter(save_segmenter(net, tmp_path / "rel.pt", {}))
    assert loaded.arch == arch
    image = np.random.default_rng(2).integers(0, 256, (2, 3, 64, 64), dtype=np.uint8)
    np.testing.assert_array_equal(
        net.predict_safe(image, np.array([2.0, 9.0])),
        loaded.predict_safe(image, np.array([2.0, 9.0])),
    )
    for bad, message in (
        ({"inputs": "hsv"}, r"inputs must be one of \['rgb', 'relative'\], got 'hsv'"),
        ({"window": 4}, "window must be an odd integer in"),
        ({"window": 65}, "window must be an odd integer in"),
        ({"window": True}, "window must be an odd integer in"),
    ):
        with pytest.raises(ConfigError, match=message):
            SegmenterArch(**bad)


def test_training_learns_the_checkerboard():
    scene = checkerboard_scene()
    tiny = SegmenterTraining(steps=60, batch_size=32, learning_rate=1e-2, threads=1)
    before = evaluate_segmenter(SafeGroundNet(SMALL), [scene], views=256)
    net, record = train_segmenter([scene], arch=SMALL, training=tiny, progress=False)
    after = evaluate_segmenter(net, [scene], views=256)
    assert record["views"] == 60 * 32
    assert after["cell_accuracy"] > 0.85 > before["cell_accuracy"] - 0.1
    assert after["cell_mae"] < before["cell_mae"]


def test_prefetching_views_on_a_thread_trains_the_same_network():
    from safeland.sim.scenes import family_scene

    scenes = [family_scene("meadow", 0), checkerboard_scene()]
    nets = []
    for prefetch in (False, True):
        tiny = SegmenterTraining(steps=5, batch_size=8, threads=1, prefetch=prefetch)
        nets.append(train_segmenter(scenes, arch=SMALL, training=tiny, progress=False)[0])
    serial, ahead = (n.state_dict() for n in nets)
    assert all(torch.equal(serial[k], ahead[k]) for k in serial)
    with pytest.raises(ConfigError, match="prefetch must be true or false"):
        SegmenterTraining(prefetch="yes")


def test_save_load_round_trip(tmp_path):
    net = SafeGroundNet(SMALL)
    path = save_segmenter(net, tmp_path / "seg.pt", {"train_scenes": "checkerboard"})
    loaded, meta = load_segmenter(path)
    assert loaded.arch == SMALL and meta == {"train_scenes": "checkerboard"}
    image = np.random.default_rng(1).integers(0, 256, (2, 3, 64, 64), dtype=np.uint8)
    np.testing.assert_array_equal(
        net.predict_safe(image, np.array([3.0, 12.0])),
        loaded.predict_safe(image, np.array([3.0, 12.0])),
    )
    assert not list(tmp_path.glob(".seg.pt.tmp*"))  # written atomically


class _Payload:
    def __reduce__(self):
        return (open, ("/tmp/safeland-segmenter-payload-ran", "w"))


def test_load_never_unpickles(tmp_path):
    marker = "/tmp/safeland-segmenter-payload-ran"
    import os

    if os.path.exists(marker):
        os.remove(marker)
    evil = tmp_path / "evil.pt"
    torch.save({"format": "safeland-segmenter/1", "x": _Payload()}, evil)
    with pytest.raises(SegmenterFileError, match="evil.pt"):
        load_segmenter(evil)
    assert not os.path.exists(marker)
    raw = tmp_path / "raw.pt"
    raw.write_bytes(pickle.dumps(_Payload()))
    with pytest.raises(SegmenterFileError, match="not a safeland segmenter"):
        load_segmenter(raw)
    assert not os.path.exists(marker)


@pytest.mark.parametrize(
    "doc, match",
    [
        ({"format": "other"}, "'format' must be"),
        ({"format": "safeland-segmenter/1", "arch": 5}, "'arch' must be a mapping"),
        (
            {"format": "safeland-segmenter/1", "arch": {"width": 100000}},
            "width must be an integer in",
        ),
        (
            {"format": "safeland-segmenter/1", "arch": {"dilations": [1, 0]}},
            "dilations must be",
        ),
        ({"format": "safeland-segmenter/1", "arch": {"colour": 1}}, "'arch'"),
        ({"format": "safeland-segmenter/1", "arch": {}, "state_dict": 3}, "'state_dict'"),
        (
            {"format": "safeland-segmenter/1", "arch": {}, "state_dict": {"w": torch.zeros(1)}},
            "does not fit 'arch'",
        ),
    ],
)
def test_load_refuses_bad_files_with_one_line(tmp_path, doc, match):
    path = tmp_path / "bad.pt"
    torch.save(doc, path)
    with pytest.raises(SegmenterFileError, match=match) as info:
        load_segmenter(path)
    assert "\n" not in str(info.value) and "bad.pt" in str(info.value)


def test_load_refuses_a_decompression_bomb_before_inflating_it(tmp_path, torch_bomb):
    # torch reads deflated records and allocates the size a record declares: 80 MB of zeros
    # pack into 80 kB, and a file can declare far more.
    from safeland.agents.detector import MAX_SEGMENTER_BYTES

    doc = {"format": "safeland-segmenter/1", "arch": {}, "state_dict": {"w": torch.zeros(1000)}}
    path = torch_bomb(tmp_path / "bomb.pt", doc, 20_000_000)
    assert path.stat().st_size < 1_000_000 < MAX_SEGMENTER_BYTES < 80_000_000
    with pytest.raises(SegmenterFileError, match=r"bomb\.pt.*unpacks to \d+ bytes, over"):
        load_segmenter(path)


def test_load_refuses_more_zip_entries_than_the_limit_before_parsing_them(tmp_path):
    import struct

    # The end record of a ZIP64 archive declaring 13 M entries, as a 1 GiB file of empty
    # members would: torch and zipfile would build a record of each.
    record = struct.pack("<4sQ2H2L4Q", b"PK\x06\x06", 44, 45, 45, 0, 0, 13_000_000,
                         13_000_000, 0, 0)  # fmt: skip
    locator = struct.pack("<4sLQL", b"PK\x06\x07", 0, 0, 1)
    eocd = struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, 0xFFFF, 0xFFFF, 0xFFFFFFFF, 0, 0)
    path = tmp_path / "many.pt"
    path.write_bytes(record + locator + eocd)
    with pytest.raises(SegmenterFileError, match=r"many\.pt' declares 13000000 zip entries"):
        load_segmenter(path)


def test_load_refuses_a_missing_file(tmp_path):
    with pytest.raises(SegmenterFileError, match="does not exist"):
        load_segmenter(tmp_path / "none.pt")


def test_cli_trains_and_explicit_learned_evaluates(tmp_path, capsys):
    from safeland.cli import main

    seg = tmp_path / "seg.pt"
    argv = [
        "train-segmenter", "--scene", "checkerboard", "--out", str(seg), "--steps", "40",
        "--batch-size", "32", "--no-progress",
    ]  # fmt: skip
    assert main(argv) == 0
    assert main(argv) == 2  # refuses to overwrite
    assert "exists" in capsys.readouterr().err
    _, meta = load_segmenter(seg)
    assert meta["train_scenes"] == "checkerboard" and meta["steps"] == 40
    out = tmp_path / "ev"
    code = main(
        ["evaluate", "--agent", f"explicit-learned:{seg}", "--episodes", "4", "--out", str(out)]
    )
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["agent"] == "explicit-learned" and summary["episodes"] == 4


def test_cli_arch_sets_the_detector_shape_and_refuses_unknown_fields(tmp_path, capsys):
    from safeland.cli import main

    seg = tmp_path / "wide.pt"
    argv = ["train-segmenter", "--scene", "checkerboard", "--out", str(seg), "--steps", "2",
            "--batch-size", "8", "--no-progress", "--arch", "stem=8", "--arch",
            "dilations=1,2"]  # fmt: skip
    assert main(argv) == 0
    net, _ = load_segmenter(seg)
    assert net.arch.stem == 8 and net.arch.dilations == (1, 2) and net.arch.width == 32
    for bad, message in (
        ("ceiling=3", "no field 'ceiling'"),
        ("depth=3", "no field 'depth'"),
        ("stem=0", "stem must be an integer in"),
        ("inputs=hsv", "inputs must be one of ['rgb', 'relative']"),
        ("stem", "FIELD=VALUE"),
    ):
        code = main(["train-segmenter", "--scene", "checkerboard", "--out",
                     str(tmp_path / "x.pt"), "--arch", bad])  # fmt: skip
        assert code == 2 and message in capsys.readouterr().err
        assert not (tmp_path / "x.pt").exists()


def test_cli_train_sets_training_and_augmentation_fields_and_records_them(tmp_path, capsys):
    from safeland.cli import main

    argv = ["train-segmenter", "--scene", "checkerboard", "--steps", "2", "--batch-size", "4",
            "--no-progress"]  # fmt: skip
    seg = tmp_path / "low.pt"
    extra = ["--train", "low_share=0.6", "--train", "augment__noise=2", "--train",
             "augment__blur=0.5", "--train", "shadows=0.5", "--train",
             "shadow_light=0.3,0.7", "--train", "augment__gamma=0.5"]  # fmt: skip
    assert main([*argv, *extra, "--out", str(seg)]) == 0
    meta = load_segmenter(seg)[1]
    assert meta["training"]["low_share"] == 0.6 and meta["training"]["steps"] == 2
    assert meta["training"]["shadows"] == 0.5 and tuple(meta["training"]["shadow_light"]) == (
        0.3,
        0.7,
    )
    assert meta["augment"] == {"exposure": 0.7, "colour": 0.2, "noise": 2.0, "blur": 0.5,
                               "gamma": 0.5, "saturation": 0.0, "contrast": 0.0}  # fmt: skip
    for bad, message in (
        ("steps=3", "set steps with --steps"),
        ("low_share=2", "low_share must be in [0, 1]"),
        ("shadows=-0.1", "shadows must be in [0, 1]"),
        ("shadow_light=0.5,0.2", "shadow_light must be two numbers"),
        ("augment__hue=1", "RandomizationConfig has no field 'hue'"),
        ("low_share", "FIELD=VALUE"),
    ):
        out = tmp_path / "x.pt"
        assert main([*argv, "--train", bad, "--out", str(out)]) == 2
        assert message in capsys.readouterr().err and not out.exists()


def test_cli_stores_its_scenes_and_refuses_zero_workers(tmp_path, capsys):
    from safeland.cli import main

    store = tmp_path / "scenes"
    argv = ["train-segmenter", "--scene", "meadow:0,glacier:0", "--steps", "2", "--batch-size",
            "4", "--no-progress", "--env", "scene__texels_per_metre=5", "--scene-store",
            str(store)]  # fmt: skip
    assert main([*argv, "--workers", "0", "--out", str(tmp_path / "x.pt")]) == 2
    assert "--workers must be >= 1" in capsys.readouterr().err
    assert not (tmp_path / "x.pt").exists() and not list(store.glob("*.npz"))
    assert main([*argv, "--workers", "2", "--out", str(tmp_path / "a.pt")]) == 0
    assert len(list(store.glob("*.npz"))) == 2
    assert main([*argv, "--out", str(tmp_path / "b.pt")]) == 0  # reads the stored scenes
    a, b = load_segmenter(tmp_path / "a.pt")[0], load_segmenter(tmp_path / "b.pt")[0]
    assert all(torch.equal(v, b.state_dict()[k]) for k, v in a.state_dict().items())


def _obs_space():
    from safeland.envs import LandingEnv

    return LandingEnv().observation_space


def test_segmenter_features_memo_equals_direct_and_loads_detector(tmp_path):
    from safeland.train.extractors import SegmenterFeatures

    space = _obs_space()
    arch = {"stem": 4, "width": 8, "dilations": [1, 2]}
    ext = SegmenterFeatures(space, arch=arch, image_features=8)
    seg = save_segmenter(SafeGroundNet(SMALL), tmp_path / "seg.pt", {})
    ext.load_detector(seg)
    torch.testing.assert_close(
        ext.detector.state_dict()["head.weight"], load_segmenter(seg)[0].state_dict()["head.weight"]
    )
    assert all(not p.requires_grad for p in ext.detector.parameters())
    obs = {"image": torch.rand(5, 3, 64, 64), "altitude": torch.rand(5, 1) * 20}
    memo = ext(obs)
    again = ext(obs)  # served from the memo
    direct = torch.sigmoid(ext.detector(obs["image"], obs["altitude"]))[:, None]
    torch.testing.assert_close(ext.safe_probability(obs["image"], obs["altitude"]), direct)
    torch.testing.assert_close(memo, again)
    assert memo.shape == (5, 9)
    other = save_segmenter(SafeGroundNet(SegmenterArch(stem=4, width=8)), tmp_path / "o.pt", {})
    with pytest.raises(SegmenterFileError, match="differs from the policy"):
        ext.load_detector(other)


def test_ppo_with_the_segmenter_encoder_trains_and_records_it(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    from safeland.train.presets import train_preset
    from safeland.train.run import train
    from safeland.train.segmenter import file_sha256

    seg = save_segmenter(SafeGroundNet(SMALL), tmp_path / "seg.pt", {"train_scenes": "x"})
    tiny = train_preset("fast").replace(
        num_envs=4, n_steps=16, batch_size=32, n_epochs=1, image_features=16,
        pi_layers=(16,), vf_layers=(16,), checkpoint_every=0, torch_threads=1,
        encoder="segmenter",
    )  # fmt: skip
    with pytest.raises(ValueError, match="--segmenter FILE"):
        train(tiny, tmp_path / "none", total_steps=64, progress=False)
    assert not (tmp_path / "none").exists()
    result = train(tiny, tmp_path / "run", total_steps=64, progress=False, segmenter=str(seg))
    assert result.encoder == "segmenter"
    record = json.loads((tmp_path / "run" / "run.json").read_text())
    assert record["segmenter_sha256"] == file_sha256(seg)
    assert record["segmenter_meta"] == {"train_scenes": "x"}
    from stable_baselines3 import PPO

    model = PPO.load(tmp_path / "run" / "model.zip")
    det = model.policy.features_extractor.detector.state_dict()
    torch.testing.assert_close(
        det["head.weight"], load_segmenter(seg)[0].state_dict()["head.weight"]
    )
    assert "another camera" not in capsys.readouterr().err
    from safeland.config import EnvConfig

    flat = save_segmenter(SafeGroundNet(SMALL), tmp_path / "flat.pt",
                          {"camera": {"width": 64, "height": 64, "fov_deg": 90.0}})  # fmt: skip
    train(tiny, tmp_path / "relief", config=EnvConfig().replace(camera__relief=True),
          total_steps=64, progress=False, segmenter=str(flat))  # fmt: skip
    assert "note: the detector was trained with another camera (relief" in capsys.readouterr().err


def test_explicit_learned_plans_in_the_world_frame_too(tmp_path):
    from safeland.agents.explicit_learned import ExplicitLearnedAgent
    from safeland.config import EnvConfig
    from safeland.envs import LandingEnv

    seg = save_segmenter(SafeGroundNet(SMALL), tmp_path / "seg.pt", {})
    cfg = EnvConfig().replace(motion__action_frame="world", task__observe_geofence=True)
    agent = ExplicitLearnedAgent.from_file(seg, cfg)
    assert agent.needs_geofence and not agent.needs_safe_mask
    env = LandingEnv(cfg)
    obs, _ = env.reset(seed=0)
    action, _ = agent.predict(obs)
    assert env.action_space.contains(int(action))


def test_explicit_learned_counts_a_cell_safe_from_its_safe_level(tmp_path):
    from safeland.agents.explicit_learned import SAFE_LEVEL, ExplicitLearnedAgent
    from safeland.config import EnvConfig

    seg = save_segmenter(SafeGroundNet(SMALL), tmp_path / "seg.pt", {})
    cfg = EnvConfig()

    class Rated:  # a detector that rates one off-centre patch at 0.6, the rest at 0.1
        def predict_safe(self, image, altitude):
            p = np.full((len(image), 16, 16), 0.1, dtype=np.float32)
            p[:, 6:10, 12:16] = 0.6
            return p

    obs = {"image": np.zeros((1, 3, 64, 64), np.uint8), "altitude": np.array([[10.0]])}
    moves = {}
    for level in (SAFE_LEVEL, 0.5):
        agent = ExplicitLearnedAgent(seg, camera=cfg.camera, motion=cfg.motion,
                                     safe_level=level)  # fmt: skip
        agent.net = Rated()
        dx, rest = divmod(int(agent.act(obs, 1)[0]), 9)
        moves[level] = (dx - 1, rest % 3 - 1)  # (x move, altitude move)
    assert SAFE_LEVEL > 0.6 and moves[SAFE_LEVEL] == (0, 1)  # nothing it trusts: climb
    assert moves[0.5] == (1, 0)  # the patch counts: fly right toward it


def test_segmenter_features_memo_overflow_mid_batch():
    from safeland.train.extractors import SegmenterFeatures

    ext = SegmenterFeatures(_obs_space(), arch={"stem": 4, "width": 8, "dilations": [1]},
                            image_features=8, memo_size=3)  # fmt: skip
    image, altitude = torch.rand(5, 3, 64, 64), torch.rand(5, 1) * 20
    first = ext.safe_probability(image[:2], altitude[:2])  # two cached
    both = ext.safe_probability(image, altitude)  # overflows the memo while answering
    direct = torch.sigmoid(ext.detector(image, altitude))[:, None]
    torch.testing.assert_close(both, direct)
    torch.testing.assert_close(first, direct[:2])


def test_explicit_learned_warns_when_the_detector_saw_another_camera(tmp_path):
    import warnings

    from safeland.agents.detector import camera_note
    from safeland.agents.explicit_learned import ExplicitLearnedAgent
    from safeland.config import EnvConfig

    flat = {"camera": {"width": 64, "height": 64, "fov_deg": 90.0}}  # a file before relief
    assert camera_note(flat, CameraConfig()) is None
    assert camera_note({}, CameraConfig(relief=True)) is None  # the file does not say
    note = camera_note(flat, CameraConfig(relief=True, width=32, height=32))
    assert "relief False there, True here" in note and "width 64 there, 32 here" in note
    seg = save_segmenter(SafeGroundNet(SMALL), tmp_path / "seg.pt", flat)
    with pytest.warns(UserWarning, match="explicit-learned .*seg.pt: .*relief False there"):
        ExplicitLearnedAgent.from_file(seg, EnvConfig().replace(camera__relief=True))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ExplicitLearnedAgent.from_file(seg, EnvConfig())


def test_shadowed_views_keep_their_targets_and_no_shadows_draw_nothing():
    scene = checkerboard_scene()
    cam, motion = CameraConfig(), MotionConfig()
    plain = sample_views([scene], 32, np.random.default_rng(4), cam, motion)
    again = sample_views([scene], 32, np.random.default_rng(4), cam, motion, shadows=0.0)
    for a, b in zip(plain, again, strict=True):
        assert np.array_equal(a, b)  # shadows off: the generator's draws are as before
    shaded = sample_views([scene], 32, np.random.default_rng(4), cam, motion, shadows=1.0)
    assert np.array_equal(shaded[1], plain[1]) and np.array_equal(shaded[2], plain[2])
    assert shaded[0].mean() < plain[0].mean()  # darker images, the same poses and targets


def test_grained_views_keep_their_targets_and_no_grain_draws_nothing():
    from safeland.sim.randomization import add_grain
    from safeland.sim.scenes import family_scene

    scene = family_scene("urban", 0)
    cam, motion = CameraConfig(), MotionConfig()
    rng = np.random.default_rng(5)
    plain = sample_views([scene], 32, rng, cam, motion)
    after = rng.random()
    rng = np.random.default_rng(5)
    again = sample_views([scene], 32, rng, cam, motion, grain=0.0)
    assert rng.random() == after  # grain off: the generator's draws are as before
    for a, b in zip(plain, again, strict=True):
        assert np.array_equal(a, b)
    grained = sample_views([scene], 32, np.random.default_rng(5), cam, motion, grain=0.3)
    assert np.array_equal(grained[1], plain[1]) and np.array_equal(grained[2], plain[2])

    def texture(image):  # horizontal log-luminance differences between neighbours
        lum = np.log(image.astype(np.float64).mean(axis=1) + 4.0)
        return np.abs(np.diff(lum, axis=2)).mean()

    assert texture(grained[0]) > 1.5 * texture(plain[0])
    # the light changes, not the colour: the channels keep their ratios
    image = np.full((64, 3, 16, 16), 50, np.uint8)
    image[:, 0] = 100  # far below white: no channel clips
    log_factor = add_grain(image, np.random.default_rng(0), 0.2)
    assert np.abs(log_factor).max() > 0.1 and np.abs(log_factor).max() < 1.5
    ratio = image[:, 0].astype(np.float64) / np.maximum(image[:, 1], 1)
    assert np.abs(ratio - 2.0).max() < 0.05
    for bad in (-0.1, 1.5, True, "0.2"):
        with pytest.raises(ConfigError, match="grain must be in"):
            SegmenterTraining(grain=bad)
