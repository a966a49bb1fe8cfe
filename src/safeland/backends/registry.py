"""Engine backends by name: ``LandingEnv(backend="unrealcv" | "airsim", backend_kwargs=...)``.

``backend_kwargs`` are the fields of the backend's options dataclass
(:class:`~safeland.backends.settings.UnrealCVOptions`,
:class:`~safeland.backends.settings.AirSimOptions`), an ``options`` instance, or
``settings="path/to/file.yaml"`` (a settings file; its task sizes are applied with
:meth:`~safeland.backends.settings.EngineSettings.env_config`, see :func:`load_settings`).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from safeland.backends.base import Backend
from safeland.backends.settings import BACKEND_OPTIONS, load_settings
from safeland.config import ConfigError, EnvConfig

__all__ = ["BACKENDS", "create"]

BACKENDS = ("builtin", "unrealcv", "airsim")
"""Every backend name ``LandingEnv(backend=...)`` accepts."""


def create(name: str, config: EnvConfig, num_envs: int, **kwargs: Any) -> Backend:
    """The engine backend called ``name`` for ``num_envs`` MAVs."""
    if name not in BACKEND_OPTIONS:
        raise ConfigError(f"backend must be one of {list(BACKENDS)}, got {name!r}")
    settings_path = kwargs.pop("settings", None)
    if settings_path is not None:
        settings = load_settings(settings_path)
        if settings.backend != name:
            raise ConfigError(
                f"settings file {settings.source!r} is for backend {settings.backend!r}, "
                f"not {name!r}"
            )
        if "options" in kwargs:
            raise ConfigError("give either backend_kwargs['settings'] or ['options'], not both")
        expected = settings.env_config(config)
        if expected != config:
            changed = [
                f"{section}.{f.name}"
                for section in ("scene", "camera", "motion", "task", "reward")
                for f in dataclasses.fields(getattr(config, section))
                if getattr(getattr(config, section), f.name)
                != getattr(getattr(expected, section), f.name)
            ]
            raise ConfigError(
                f"settings file {settings.source!r} sets {changed}, which the env's config does "
                f"not match: build the config with load_settings(path).env_config()"
            )
        kwargs["options"] = settings.options
    if name == "unrealcv":
        from safeland.backends import unrealcv

        return unrealcv.create(config, num_envs, **kwargs)
    from safeland.backends import airsim

    return airsim.create(config, num_envs, **kwargs)
