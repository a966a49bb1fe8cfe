"""Bad input to every command and file format: exit code 2, one line on stderr naming the
field or the file, no traceback, and nothing written anywhere (the refusal comes first).

Each case builds its inputs under ``tmp_path / "in"`` and names ``tmp_path / "out"`` as the
output; the CLI runs in-process (``safeland.cli.main``)."""

from __future__ import annotations

import io
import json
import os
import struct
import zipfile
import zlib
from pathlib import Path

import pytest

from safeland.cli import main
from safeland.config import MAX_RECORD_BYTES as RECORD_LIMIT
from safeland.config import MAX_TEXT_FILE_BYTES as TEXT_LIMIT

SHIPPED = Path(__file__).resolve().parents[1] / "src/safeland/data/fast-checkerboard-64.zip"
QUICK = ["--episodes", "1", "--num-envs", "1", "--no-progress"]


def huge_png(path: Path, width: int, height: int) -> Path:
    """A single-colour greyscale PNG of ``width`` x ``height`` pixels that compresses to a few
    hundred kilobytes (the decompression-bomb shape), written row by row."""

    def chunk(kind: bytes, body: bytes) -> bytes:
        return (
            struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
        )

    z = zlib.compressobj(9)
    row = b"\x00" * (width + 1)
    data = b"".join(z.compress(row) for _ in range(height)) + z.flush()
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", data)
                     + chunk(b"IEND", b""))  # fmt: skip
    return path


def rezip(src: Path, dst: Path, data_change=None, drop: str | None = None, data_text=None):
    """A copy of model zip ``src`` with its ``data`` JSON changed (a dict update or raw text)
    or a member dropped."""
    with zipfile.ZipFile(src) as zin:
        members = {n: zin.read(n) for n in zin.namelist() if n != drop}
    if data_change is not None:
        data = json.loads(members["data"])
        data.update(data_change)
        members["data"] = json.dumps(data).encode()
    if data_text is not None:
        members["data"] = data_text.encode()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zout:
        for name, blob in members.items():
            zout.writestr(name, blob)
    dst.write_bytes(buf.getvalue())
    return dst


def _write(base: Path, name: str, content) -> str:
    path = base / name
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content if isinstance(content, str) else json.dumps(content))
    return str(path)


def _sparse(base: Path, name: str, size: int) -> str:
    """A file of ``size`` zero bytes that takes no disk space (``truncate``)."""
    path = base / name
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as fh:
        fh.truncate(size)
    return str(path)


def evaluate(*extra):
    return lambda i, o: ["evaluate", "--agent", "just-land", *QUICK, "--out", o, *extra]


def config_file(content):
    return lambda i, o: ["evaluate", "--agent", "just-land", *QUICK, "--out", o,
                         "--config", _write(i, "cfg.json", content)]  # fmt: skip


def agent(build):
    return lambda i, o: ["evaluate", "--agent", build(i), *QUICK, "--out", o]


def train(*extra):
    return lambda i, o: ["train", "--out", o, "--total-steps", "64", "--no-progress", *extra]


def run_dir(record_change=None, text=None):
    """``train --resume`` on a run folder whose ``run.json`` is a good record changed."""

    def build(i, o):
        from safeland.train.presets import train_preset

        record = {"preset": train_preset("fast").to_dict(), "reward": "fast", "seed": 0,
                  "total_steps": 64, "env_config": {}, "encoder": "cnn",
                  "segments": []}  # fmt: skip
        record.update(record_change or {})
        _write(i, "run/run.json", text if text is not None else record)
        return ["train", "--resume", "--no-progress", "--out", str(i / "run")]

    return build


def settings(content, suffix=".yaml", *extra):
    return lambda i, o: ["check-backend", _write(i, f"s{suffix}", content), *extra]


def _plot_dir(change):
    def build(i, o):
        d = i / "res"
        main(["evaluate", "--agent", "just-land", *QUICK, "--out", str(d)])
        change(d)
        return ["plot", str(d), "--no-video"]

    return build


def _truncate(name):
    def change(d):
        blob = (d / name).read_bytes()
        (d / name).write_bytes(blob[: len(blob) // 2])

    return change


def _pickled_npz(d):
    import numpy as np

    with np.load(d / "trajectories.npz") as data:
        arrays = dict(data)
    arrays["offsets"] = np.array([object()], dtype=object)
    with open(d / "trajectories.npz", "wb") as fh:
        np.savez(fh, **arrays)


def _bin_settings(mode):
    def build(i, o):
        path = i / "Game.sh"
        if mode != "missing":
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text("#!/bin/sh\n")
            os.chmod(path, 0o644)
        return ["check-backend", _write(i, "s.yaml", f"backend: unrealcv\nenv_bin: {path}\n")]

    return build


MANY_ENTRIES = struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, 65535, 65535, 0, 0, 0)
"""A zip end record declaring 65,535 entries (a zip of empty members, as zipfile opens it)."""

OBS_BOX = {":type:": "<class 'gymnasium.spaces.box.Box'>", ":serialized:": "gASVAAAA"}
# fmt: off
CASES = {
    # --config files (evaluate, compare)
    "config-section-number": (config_file({"camera": 5}), ["EnvConfig.camera", "cfg.json"]),
    "config-list": (config_file([1, 2, 3]), ["EnvConfig must be a mapping", "cfg.json"]),
    "config-env-null": (config_file({"env": None}), ["EnvConfig", "cfg.json"]),
    "config-float-text": (config_file({"reward": {"c_fov": "abc"}}), ["RewardConfig.c_fov"]),
    "config-int-bool": (config_file({"camera": {"width": True}}), ["CameraConfig.width"]),
    "config-bool-text": (config_file({"task": {"early_termination": "yes"}}),
                         ["TaskConfig.early_termination", "true or false"]),
    "config-nan": (config_file('{"reward": {"c_fov": NaN}}'), ["RewardConfig.c_fov", "finite"]),
    "config-inf": (config_file('{"motion": {"step": Infinity}}'), ["MotionConfig.step"]),
    "config-range-short": (config_file({"motion": {"x_range": [1]}}), ["MotionConfig.x_range"]),
    "config-range-reversed": (config_file({"motion": {"x_range": [5, -5]}}),
                              ["MotionConfig.x_range", "low < high"]),
    "config-int-float": (config_file({"scene": {"cells": 2.5}}), ["SceneConfig.cells"]),
    "config-unknown-section": (config_file({"world": {}}), ["no field 'world'", "cfg.json"]),
    "config-unknown-field": (config_file({"camera": {"fov": 3}}), ["CameraConfig", "'fov'"]),
    "config-not-json": (config_file("{"), ["cfg.json", "not JSON"]),
    "config-not-utf8": (config_file(b"\xff\xfe\x00"), ["cfg.json", "not JSON"]),
    "config-deep": (config_file("[" * 100_000), ["cfg.json", "nested too deeply"]),
    "config-too-big": (lambda i, o: evaluate("--config", _sparse(i, "cfg.json", 4 << 30))(i, o),
                       ["cfg.json", f"must be at most {TEXT_LIMIT} bytes, got {4 << 30}"]),
    "config-missing": (evaluate("--config", "/nonexistent/cfg.json"), ["cfg.json"]),
    "config-camera-huge": (config_file({"camera": {"width": 100000}}), ["max_pixels"]),
    "config-scene-name-number": (config_file({"scene": {"name": 5}}), ["SceneConfig.name"]),
    "config-tuple-text": (config_file({"scene": {"metres": "ab"}}), ["SceneConfig.metres"]),
    # --env
    "env-camera-wide": (evaluate("--env", "camera__width=100000"), ["max_pixels"]),
    "env-camera-huge": (evaluate("--env", "camera__width=100000", "--env",
                                 "camera__height=100000"), ["max_pixels"]),
    "env-nan": (evaluate("--env", "reward__c_fov=nan"), ["RewardConfig.c_fov", "finite"]),
    "env-inf": (evaluate("--env", "reward__c_fov=inf"), ["RewardConfig.c_fov"]),
    "env-bool-yes": (evaluate("--env", "task__early_termination=yes"),
                     ["task__early_termination", "true or false"]),
    "env-int-text": (evaluate("--env", "scene__cache_size=abc"), ["scene__cache_size"]),
    "env-unknown-section": (evaluate("--env", "world__x=1"), ["--env section", "'world'"]),
    "env-unknown-field": (evaluate("--env", "scene__cach=3"), ["SceneConfig", "'cach'"]),
    "env-section-only": (evaluate("--env", "camera=3"), ["SECTION__FIELD=VALUE"]),
    "env-no-equals": (evaluate("--env", "camera__width"), ["SECTION__FIELD=VALUE"]),
    "env-range-one": (evaluate("--env", "motion__x_range=1"), ["MotionConfig.x_range"]),
    "env-zero-width": (evaluate("--env", "camera__width=0"), ["CameraConfig.width"]),
    "env-optional-text": (evaluate("--env", "scene__fence=abc"), ["scene__fence"]),
    "env-negative-noise": (evaluate("--env", "randomize__noise=-1"),
                           ["RandomizationConfig.noise"]),
    "env-batch-pixels": (evaluate("--env", "camera__width=1000", "--env",
                                  "camera__height=1000", "--num-envs", "50", "--episodes", "50"),
                         ["max_batch_pixels"]),
    "env-texels": (evaluate("--env", "scene__size=100000"), ["max_image_pixels"]),
    # --scene
    "scene-set-huge": (evaluate("--scene", "urban:0-99999999"), ["max_scenes"]),
    "scene-range-reversed": (evaluate("--scene", "urban:5-2"), ["urban:5-2"]),
    "scene-unknown-family": (evaluate("--scene", "nowhere:3"), ["'nowhere:3'"]),
    "scene-bad-seed": (evaluate("--scene", "urban:abc"), ["urban:abc"]),
    "scene-empty": (evaluate("--scene", " "), ["SceneConfig.name"]),
    "scene-file-missing": (evaluate("--scene", "/nonexistent/site.json"), ["site.json"]),
    "scene-file-list": (lambda i, o: evaluate("--scene", _write(i, "site.json", [1]))(i, o),
                        ["site.json", "mapping"]),
    "scene-file-key": (lambda i, o: evaluate("--scene", _write(i, "site.json", {"x": 1}))(i, o),
                       ["site.json", "'x'"]),
    "scene-image-bomb": (
        lambda i, o: evaluate("--scene", _write(i, "site.json", {
            "image": str(huge_png(i / "big.png", 12000, 12000)), "safe_mask": "big.png",
            "metres": [100, 100]}))(i, o),
        ["big.png", "12000 x 12000", "max_image_pixels"]),
    "scene-image-not-image": (
        lambda i, o: evaluate("--scene", _write(i, "site.json", {
            "image": _write(i, "photo.png", "text"), "safe_mask": "photo.png",
            "metres": [10, 10]}))(i, o),
        ["photo.png", "not a readable image"]),
    "scene-file-too-big": (
        lambda i, o: evaluate("--scene", _sparse(i, "site.json", TEXT_LIMIT + 1))(i, o),
        ["site.json", f"must be at most {TEXT_LIMIT} bytes"]),
    "scene-file-no-image": (evaluate("--env", "scene__name=file"), ["SceneConfig.image"]),
    "train-scenes-overlap": (evaluate("--scene", "urban:3", "--train-scenes", "urban:0-9"),
                             ["disjoint"]),
    "train-scenes-garbage": (evaluate("--train-scenes", "moon:1"), ["'moon:1'"]),
    # --agent, model files
    "agent-unknown": (agent(lambda i: "hover"), ["agent must be one of", "'hover'"]),
    "agent-missing-zip": (agent(lambda i: "/nonexistent/m.zip"), ["m.zip", "does not exist"]),
    "agent-not-zip": (agent(lambda i: _write(i, "m.zip", "text")), ["m.zip", "not a readable"]),
    "agent-truncated": (agent(lambda i: _write(i, "m.zip", SHIPPED.read_bytes()[:5000])),
                        ["m.zip"]),
    "agent-many-entries": (agent(lambda i: _write(i, "m.zip", MANY_ENTRIES)),
                           ["m.zip", "declares 65535 zip entries, over 4096"]),
    "agent-segmenter-many-entries": (
        agent(lambda i: "explicit-learned:" + _write(i, "seg.pt", MANY_ENTRIES)),
        ["seg.pt", "declares 65535 zip entries, over 4096"]),
    "agent-no-data": (agent(lambda i: str(rezip(SHIPPED, i / "m.zip", drop="data"))),
                      ["m.zip", "missing ['data']"]),
    "agent-data-not-json": (agent(lambda i: str(rezip(SHIPPED, i / "m.zip", data_text="{"))),
                            ["m.zip", "entry 'data'"]),
    "agent-data-deep": (agent(lambda i: str(rezip(SHIPPED, i / "m.zip", data_text="[" * 10**5))),
                        ["m.zip", "entry 'data'", "nested too deeply"]),
    "agent-data-list": (agent(lambda i: str(rezip(SHIPPED, i / "m.zip", data_text="[]"))),
                        ["m.zip", "entry 'data'"]),
    "agent-other-env": (agent(lambda i: str(rezip(SHIPPED, i / "m.zip",
                                                  {"observation_space": OBS_BOX}))),
                        ["m.zip", "entry 'observation_space'"]),
    "agent-pickle-entry": (agent(lambda i: str(rezip(SHIPPED, i / "m.zip", {"evil": {
        ":type:": "<class 'object'>", ":serialized:": "gASVAAAA"}}))), ["m.zip", "'evil'"]),
    "agent-bad-class": (agent(lambda i: str(rezip(SHIPPED, i / "m.zip", {"policy_kwargs": {
        ":type:": "<class 'dict'>", ":serialized:": "x", "activation_fn": "<class 'os.system'>"
    }}))), ["m.zip", "policy_kwargs.activation_fn"]),
    "agent-huge-network": (agent(lambda i: str(rezip(SHIPPED, i / "m.zip", {"policy_kwargs": {
        ":type:": "<class 'dict'>", ":serialized:": "x", "net_arch": {"pi": [10**9]}}}))),
        ["m.zip", "policy_kwargs.net_arch.pi.0"]),
    "agent-plain-huge-network": (agent(lambda i: str(rezip(SHIPPED, i / "m.zip", {
        "policy_kwargs": {"net_arch": [10**9]}}))), ["m.zip", "policy_kwargs.net_arch"]),
    "agent-huge-box": (agent(lambda i: str(rezip(SHIPPED, i / "m.zip", {"observation_space": {
        ":type:": "<class 'gymnasium.spaces.dict.Dict'>", ":serialized:": "x",
        "spaces": "{'image': Box(0, 255, (3, 100000, 100000), uint8)}"}}))),
        ["m.zip", "observation_space", "(3, 100000, 100000)"]),
    "agent-nan-box": (agent(lambda i: str(rezip(SHIPPED, i / "m.zip", {"observation_space": {
        ":type:": "<class 'gymnasium.spaces.dict.Dict'>", ":serialized:": "x",
        "spaces": "{'image': Box(nan, 255, (3, 64, 64), uint8)}"}}))), ["m.zip"]),
    "agent-camera-mismatch": (lambda i, o: ["evaluate", "--agent", str(SHIPPED), *QUICK,
                                            "--out", o, "--env", "camera__width=32"],
                              ["observation 'image'"]),
    "agent-algo-unknown": (lambda i, o: ["evaluate", "--agent", str(SHIPPED), *QUICK,
                                         "--out", o, "--algo", "Nope"], ["--algo", "'Nope'"]),
    "agent-algo-wrong": (lambda i, o: ["evaluate", "--agent", str(SHIPPED), *QUICK,
                                       "--out", o, "--algo", "DQN"], ["fast-checkerboard-64.zip"]),
    "compare-agent-unknown": (lambda i, o: ["compare", "--agents", "just-land", "hover",
                                            *QUICK, "--out", o], ["'hover'"]),
    "evaluate-seed-huge": (evaluate("--seed", "10000000000000"), ["EvaluationConfig.seed"]),
    "evaluate-episodes-huge": (evaluate("--episodes", "100000000"), ["EvaluationConfig.episodes"]),
    "evaluate-max-steps": (evaluate("--env", "task__max_steps=1000000000"),
                           ["TaskConfig.max_steps"]),
    "evaluate-recorded-steps": (evaluate("--episodes", "1000000", "--env",
                                         "task__max_steps=10000"), ["MAX_RECORDED_STEPS"]),
    "env-metres-three": (evaluate("--env", "scene__metres=1,2,3"), ["SceneConfig.metres"]),
    # output folders
    "out-is-file": (lambda i, o: evaluate()(i, _write(i, "file.txt", "x")), ["not a directory"]),
    "out-not-empty": (lambda i, o: evaluate()(i, str(Path(_write(i, "o/a.txt", "x")).parent)),
                      ["not empty", "--overwrite"]),
    "out-overwrite-foreign": (
        lambda i, o: [*evaluate()(i, str(Path(_write(i, "o/notes.txt", "x")).parent)),
                      "--overwrite"], ["notes.txt"]),
    "compare-overwrite-foreign": (
        lambda i, o: ["compare", "--agents", "just-land", *QUICK, "--overwrite",
                      "--out", str(Path(_write(i, "o/model.zip", "x")).parent)], ["model.zip"]),
    "train-out-foreign": (lambda i, o: train()(i, str(Path(_write(i, "o/model.zip", "x")).parent)),
                          ["holds no safeland run"]),
    "train-out-run": (lambda i, o: train()(i, str(Path(_write(i, "o/run.json", "{}")).parent)),
                      ["already holds a run", "--resume"]),
    # train
    "train-seed-evaluation": (train("--seed", "1000000000"), ["--seed", "1_000_000_000"]),
    "train-seed-negative": (train("--seed", "-1"), ["--seed"]),
    "train-hp-nan": (train("--hp", "ent_coef=nan"), ["TrainPreset.ent_coef", "finite"]),
    "train-hp-float-int": (train("--hp", "n_steps=1.5"), ["--hp n_steps"]),
    "train-hp-unknown": (train("--hp", "nonexistent=1"), ["'nonexistent'"]),
    "train-hp-bool": (train("--hp", "share_features_extractor=yes"),
                      ["share_features_extractor"]),
    "train-hp-range": (train("--hp", "gamma=2"), ["TrainPreset.gamma"]),
    "train-hp-tuple-length": (train("--hp", "cnn_channels=1,2"), ["TrainPreset.cnn_channels"]),
    "train-hp-rollout": (train("--hp", "n_steps=1000000"), ["MAX_ROLLOUT_BYTES"]),
    "train-hp-batch": (train("--hp", "num_envs=100000", "--hp", "batch_size=64"),
                       ["num_envs"]),
    "train-preset": (train("--preset", "nope"), ["training preset", "'nope'"]),
    "train-reward": (train("--reward", "nope"), ["--reward", "'nope'"]),
    "train-total-steps": (train("--total-steps", "0"), ["--total-steps"]),
    "train-env-bool": (train("--env", "task__early_termination=maybe"),
                       ["task__early_termination"]),
    "train-scene": (train("--scene", "urban:0-99999999"), ["max_scenes"]),
    "train-init-missing": (train("--init-from", "/nonexistent/m.zip"), ["m.zip"]),
    "train-init-not-zip": (lambda i, o: train("--init-from", _write(i, "m.zip", "x"))(i, o),
                           ["m.zip"]),
    "train-resume-none": (lambda i, o: ["train", "--resume", "--out", o], ["run.json"]),
    "train-resume-not-json": (run_dir(text="{"), ["run.json", "not valid JSON"]),
    "train-resume-list": (run_dir(text="[1]"), ["run.json", "JSON object"]),
    "train-resume-deep": (run_dir(text="[" * 100_000), ["run.json", "nested too deeply"]),
    "train-resume-too-big": (
        lambda i, o: ["train", "--resume", "--no-progress", "--out",
                      str(Path(_sparse(i, "run/run.json", RECORD_LIMIT + 1)).parent)],
        ["run.json", f"must be at most {RECORD_LIMIT} bytes"]),
    "train-resume-seed": (run_dir({"seed": "abc"}), ["run.json", "seed"]),
    "train-resume-seed-big": (run_dir({"seed": 10**9}), ["run.json", "seed"]),
    "train-resume-preset": (run_dir({"preset": {"foo": 1}}), ["run.json", "'foo'"]),
    "train-resume-env": (run_dir({"env_config": {"camera": 5}}), ["run.json", "EnvConfig.camera"]),
    "train-resume-reward": (run_dir({"reward": "nope"}), ["run.json", "'nope'"]),
    "train-resume-missing-field": (run_dir({"encoder": None}), ["run.json", "encoder"]),
    "train-resume-hp": (lambda i, o: [*run_dir()(i, o), "--hp", "gamma=0.9"], ["--hp"]),
    "train-resume-init": (lambda i, o: [*run_dir()(i, o), "--init-from", "m.zip"],
                          ["--init-from"]),
    # plot
    "plot-missing": (lambda i, o: ["plot", str(i / "nothing")], ["nothing"]),
    "plot-not-results": (lambda i, o: ["plot", str(Path(_write(i, "d/x.txt", "x")).parent)],
                         ["summary.json"]),
    "plot-npz-truncated": (_plot_dir(_truncate("trajectories.npz")), ["trajectories.npz"]),
    "plot-npz-pickled": (_plot_dir(_pickled_npz), ["trajectories.npz"]),
    "plot-summary-truncated": (_plot_dir(_truncate("summary.json")), ["summary.json"]),
    "plot-summary-deep": (_plot_dir(lambda d: (d / "summary.json").write_text("[" * 10**5)),
                          ["summary.json", "nested too deeply"]),
    "plot-summary-too-big": (
        _plot_dir(lambda d: _sparse(d, "summary.json", RECORD_LIMIT + 1)),
        ["summary.json", f"must be at most {RECORD_LIMIT} bytes"]),
    "plot-comparison-shape": (
        lambda i, o: (main(["compare", "--agents", "just-land", *QUICK, "--out", str(i / "c")]),
                      _write(i, "c/comparison.json", {"agent": "x"}),
                      ["plot", str(i / "c"), "--no-video"])[-1],
        ["comparison.json", "is not a comparison"]),
    "plot-config-bad": (_plot_dir(lambda d: (d / "config.json").write_text('{"env": 5}')),
                        ["config.json", "EnvConfig"]),
    "plot-episode-range": (lambda i, o: [*_plot_dir(lambda d: None)(i, o), "--episode", "7"],
                           ["episode"]),
    # reproduce
    "reproduce-episodes": (lambda i, o: ["reproduce", "--out", o, "--episodes", "0"],
                           ["--episodes"]),
    "reproduce-seeds": (lambda i, o: ["reproduce", "--out", o, "--seeds", "0"], ["--seeds"]),
    "reproduce-budget": (lambda i, o: ["reproduce", "--out", o, "--budget", "0"], ["--budget"]),
    "reproduce-preset": (lambda i, o: ["reproduce", "--out", o, "--preset", "nope"], ["'nope'"]),
    # check-backend settings files
    "settings-missing": (lambda i, o: ["check-backend", "/nonexistent/s.yaml"], ["s.yaml"]),
    "settings-list": (settings("- 1\n- 2\n"), ["s.yaml", "mapping"]),
    "settings-stepscale": (settings("backend: unrealcv\nstepscale: abc\n"),
                           ["s.yaml", "stepscale"]),
    "settings-unknown-key": (settings("backend: unrealcv\nwarp: 9\n"), ["s.yaml", "'warp'"]),
    "settings-backend": (settings("backend: carla\n"), ["s.yaml", "'carla'"]),
    "settings-port": (settings("backend: unrealcv\nport: 70000\n"), ["s.yaml", "port"]),
    "settings-timeout-text": (settings("backend: unrealcv\ntimeout: soon\n"),
                              ["s.yaml", "UnrealCVOptions.timeout"]),
    "settings-nan": (settings('{"backend": "airsim", "velocity": NaN}', ".json"),
                     ["s.json", "AirSimOptions.velocity"]),
    "settings-reset-area": (settings("backend: unrealcv\nreset_area: [1, 2]\n"),
                            ["s.yaml", "reset_area"]),
    "settings-suffix": (settings("backend: unrealcv\n", ".txt"), ["s.txt"]),
    "settings-yaml-syntax": (settings("backend: [unrealcv\n"), ["s.yaml", "YAML"]),
    "settings-too-big": (lambda i, o: ["check-backend", _sparse(i, "s.yaml", TEXT_LIMIT + 1)],
                         ["s.yaml", f"must be at most {TEXT_LIMIT} bytes"]),
    "settings-bin-missing": (_bin_settings("missing"), ["Game.sh", "does not exist"]),
    "settings-bin-not-executable": (_bin_settings("plain"), ["Game.sh", "not executable"]),
    "check-backend-episodes": (lambda i, o: ["check-backend", "s.yaml", "--episodes", "0"],
                               ["--episodes"]),
    # scenes, and the parser itself
    "scenes-seeds": (lambda i, o: ["scenes", "--images", o, "--seeds", "a,b"], ["--seeds"]),
    "scenes-size": (lambda i, o: ["scenes", "--images", o, "--size", "3"], ["--size"]),
    "scenes-size-huge": (lambda i, o: ["scenes", "--images", o, "--size", "100000"],
                         ["--size"]),
    "scenes-seeds-many": (lambda i, o: ["scenes", "--images", o, "--seeds",
                                        ",".join(map(str, range(1000)))], ["--seeds"]),
    "unknown-command": (lambda i, o: ["fly"], ["'fly'"]),
    "evaluate-no-out": (lambda i, o: ["evaluate", "--agent", "random"], ["--out"]),
}
# fmt: on


def _snapshot(root: Path) -> dict[str, int]:
    return {str(p.relative_to(root)): p.stat().st_size for p in root.rglob("*") if p.is_file()}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, capsys):
    build, needles = CASES[case]
    inputs, out = tmp_path / "in", tmp_path / "out"
    inputs.mkdir()
    argv = build(inputs, str(out))
    capsys.readouterr()
    before = _snapshot(tmp_path)
    code = main(argv)
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, err
    assert _snapshot(tmp_path) == before  # nothing written, in --out or elsewhere
    assert not out.exists() or not any(out.iterdir())
