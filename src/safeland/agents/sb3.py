"""Trained Stable-Baselines3 policies as agents: load a saved ``.zip`` that never runs code.

A model may have a record beside it, ``NAME.json`` for ``NAME.zip`` (the shipped models'
provenance), naming the model's ``sha256`` and how the model is deployed: its ``deploy``
entry's ``patience`` is the bound on the steps it may go without descending that evaluation
flies it with unless told otherwise (:func:`deployed_patience`, :mod:`safeland.agents.patience`).

SB3 is imported only when a model is loaded (``pip install 'safeland[sb3]'``).
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from safeland.agents.base import batch_size
from safeland.config import MAX_TEXT_FILE_BYTES, is_patience, load_json, read_user_text

__all__ = ["SB3Agent", "deployed_patience", "load_sb3_agent", "model_record_path"]


class SB3Agent:
    """A loaded SB3 model behind the agent interface.

    ``observation_keys`` are the keys of the model's observation space: the evaluation drops
    every other key of the env's observation (e.g. the privileged ``safe_mask``).
    """

    needs_safe_mask = False
    sha256: str | None = None
    """SHA-256 of the model file the policy was loaded from (None: built in memory)."""
    needs_geofence = False

    def __init__(self, model: Any, name: str):
        self.model = model
        self.name = name
        self.observation_space = model.observation_space
        spaces = getattr(self.observation_space, "spaces", None)
        self.observation_keys = tuple(spaces) if isinstance(spaces, dict) else None
        self.needs_geofence = "geofence" in (self.observation_keys or ())
        """A policy trained with ``task.observe_geofence`` is evaluated with it."""
        self.continuous = bool(getattr(model.action_space, "shape", ()))
        """A policy of the continuous task (a Box action space) is evaluated in it."""

    def seed(self, seeds: Sequence[int]) -> None:
        """Seed SB3's random state (used only by ``deterministic=False``) from the batch."""
        self.model.set_random_seed(int(seeds[0]) % 2**32)

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        if self.observation_keys is not None:
            observation = {k: observation[k] for k in self.observation_keys}
        actions, state = self.model.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )
        n, batched = batch_size(observation)
        shape = tuple(getattr(self.model.action_space, "shape", ()) or ())
        if shape:  # a Box: the continuous task's set-points
            actions = np.asarray(actions, dtype=np.float32)
            return (actions.reshape(n, *shape) if batched else actions.reshape(shape)), state
        actions = np.asarray(actions, dtype=np.int64)
        return (actions.reshape(n) if batched else actions.reshape(())), state

    def __repr__(self) -> str:
        return f"SB3Agent(name={self.name!r}, model={type(self.model).__name__})"


def load_sb3_agent(path: str | Path, algorithm: str | None = None, device: str = "cpu") -> SB3Agent:
    """Load a model saved by ``model.save(path)`` without unpickling anything in it
    (:mod:`safeland.agents.model_file`).

    ``algorithm`` names the SB3 class (e.g. ``"PPO"``); without it the algorithm is read from
    the file's settings. Raises FileNotFoundError for a missing file and
    :class:`~safeland.agents.model_file.ModelFileError` (a ValueError) naming the file and the
    entry when it cannot be loaded. The agent's ``sha256`` is the hash of the bytes loaded.
    """
    from safeland.agents.model_file import load_model, read_model_file

    if device != "cpu":
        raise ValueError(f"device must be 'cpu', got {device!r}")
    model_file = read_model_file(path)
    agent = SB3Agent(load_model(model_file, algorithm), name=Path(path).stem)
    agent.sha256 = model_file.sha256
    return agent


def model_record_path(path: str | Path) -> Path:
    """The record of the model file ``path``: ``NAME.json`` beside ``NAME.zip``."""
    return Path(path).with_suffix(".json")


def deployed_patience(path: str | Path, sha256: str | None = None) -> int | None:
    """The patience bound the model file ``path`` is deployed with: ``deploy.patience`` of its
    record (:func:`model_record_path`), or None when it has no record or the record no
    ``deploy`` entry. The record binds to one model's bytes: a record whose ``sha256`` is not
    the model's (``sha256``, else hashed from the file), e.g. one left beside a model trained
    again, deploys nothing and warns. A record that cannot be read, or whose ``deploy`` is
    malformed, raises :class:`~safeland.agents.model_file.ModelFileError` naming the record
    and the field."""
    from safeland.agents.model_file import ModelFileError

    record = model_record_path(path)
    if Path(path).suffix != ".zip" or not record.is_file():
        return None
    try:
        doc = load_json(read_user_text(record, MAX_TEXT_FILE_BYTES, "model record",
                                       ModelFileError))  # fmt: skip
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelFileError(f"model record {str(record)!r} cannot be read: {exc}") from None
    if not isinstance(doc, dict) or "deploy" not in doc:
        return None
    deploy = doc["deploy"]
    if not isinstance(deploy, dict) or not is_patience(deploy.get("patience")):
        raise ModelFileError(
            f"model record {str(record)!r}: deploy must be an object whose patience is an "
            f"integer >= 0 (steps without descending), got {deploy!r}"
        )
    if not isinstance(doc.get("sha256"), str):
        raise ModelFileError(
            f"model record {str(record)!r}: sha256 must be the SHA-256 of the model it "
            f"deploys, got {doc.get('sha256')!r}"
        )
    if sha256 is None:
        from safeland.agents.detector import file_sha256

        sha256 = file_sha256(path)
    if doc["sha256"] != sha256:
        warnings.warn(
            f"model record {str(record)!r} describes another model (sha256 "
            f"{doc['sha256'][:12]}..., the file is {sha256[:12]}...): its deploy entry is not "
            "applied",
            stacklevel=2,
        )
        return None
    return deploy["patience"]
