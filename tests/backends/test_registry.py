"""Backends by name, through LandingEnv's one switch."""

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
    with pytest.raises(ConfigError, match="unknown unrealcv backend option.*'prot'.*'port'"):
        create("unrealcv", EnvConfig(), 1, prot=9000)


def test_settings_file_switches_the_backend(tmp_path):
    with LoopbackUnrealCV(lifetime=20) as srv:
        path = tmp_path / "local.yaml"
        path.write_text(f"backend: unrealcv\nport: {srv.port}\ntimeout: 2\nstepscale: 20\n")
        env = LandingEnv(backend="unrealcv", backend_kwargs={"settings": str(path)})
        obs, info = env.reset(seed=0)
        assert obs["image"].shape == (3, 64, 64) and srv.connections == 1
        env.close()
        path.write_text(f"backend: unrealcv\nport: {srv.port}\nstepscale: 50\n")
        with pytest.raises(ConfigError, match=r"sets \['motion.step'\]"):
            LandingEnv(backend="unrealcv", backend_kwargs={"settings": str(path)})
        with pytest.raises(ConfigError, match="for backend 'unrealcv', not 'airsim'"):
            LandingEnv(backend="airsim", backend_kwargs={"settings": str(path)})
