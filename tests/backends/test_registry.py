"""Backends by name, through LandingEnv's one switch."""

import os
from pathlib import Path

import pytest

from safeland.backends.loopback import LoopbackUnrealCV
from safeland.backends.registry import BACKENDS, create
from safeland.config import ConfigError, EnvConfig
from safeland.envs.landing import LandingEnv


def test_unknown_backend_lists_the_names():
    with pytest.raises(ConfigError, match=r"\['builtin', 'unrealcv', 'airsim'\], got 'unreal'"):
        LandingEnv(backend="unreal")
    assert BACKENDS == ("builtin", "unrealcv", "airsim")


def test_unknown_option_lists_the_options():
    with pytest.raises(ConfigError, match="UnrealCVOptions has no field 'prot'.*'port'"):
        create("unrealcv", EnvConfig(), 1, prot=9000)


def test_settings_file_switches_the_backend(tmp_path):
    with LoopbackUnrealCV(lifetime=20) as srv:
        path = tmp_path / "local.yaml"
        path.write_text(f"backend: unrealcv\nport: {srv.port}\ntimeout: 10\nstepscale: 20\n")
        env = LandingEnv(backend="unrealcv", backend_kwargs={"settings": str(path)})
        obs, info = env.reset(seed=0)
        assert obs["image"].shape == (3, 64, 64) and srv.connections == 1
        env.close()
        path.write_text(f"backend: unrealcv\nport: {srv.port}\nstepscale: 50\n")
        with pytest.raises(ConfigError, match=r"sets \['motion.step'\]"):
            LandingEnv(backend="unrealcv", backend_kwargs={"settings": str(path)})
        with pytest.raises(ConfigError, match="for backend 'unrealcv', not 'airsim'"):
            LandingEnv(backend="airsim", backend_kwargs={"settings": str(path)})


def test_missing_clients_name_the_extra(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "unrealcv", None)
    with pytest.raises(ImportError, match=r"pip install 'safeland\[unrealcv\]'"):
        LandingEnv(backend="unrealcv")
    monkeypatch.setitem(sys.modules, "cosysairsim", None)
    monkeypatch.setitem(sys.modules, "airsim", None)
    with pytest.raises(ImportError, match=r"pip install 'safeland\[airsim\]'"):
        LandingEnv(backend="airsim")


def test_import_safeland_loads_no_engine_client():
    import subprocess
    import sys

    code = (
        "import sys, safeland, safeland.envs; "
        "print(sorted(m for m in ('unrealcv', 'cosysairsim', 'msgpack', 'PIL', 'cv2') "
        "if m in sys.modules))"
    )
    src = str(Path(__file__).resolve().parents[2] / "src")
    env = {**os.environ, "PYTHONPATH": src}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.strip() == "[]"
