"""Read a Stable-Baselines3 model ``.zip`` without running any code it carries.

An SB3 zip holds ``data`` (JSON: the algorithm's settings), ``policy.pth``,
``policy.optimizer.pth`` and ``pytorch_variables.pth`` (tensors), and two text files. SB3's
own loader unpickles every ``data`` entry marked ``:serialized:`` (the policy class, its
keyword arguments, the spaces, the schedules, buffers): a pickle can run any code, so a model
file from someone else would be a program. Here the file is read once into memory and hashed,
its ``data`` JSON is parsed, and every ``:serialized:`` entry is rebuilt from the readable
fields SB3 writes beside the pickle (a space's shape and dtype, a schedule's numbers, the
names of the extractor and activation classes, checked against an allow-list), then handed to
SB3's ``load(..., custom_objects=...)``, which then takes the rebuilt value instead of
deserialising the entry. The tensors are loaded by torch with ``weights_only=True`` (a
restricted unpickler that builds tensors and plain containers only). An entry that cannot be
rebuilt so refuses the file with one line naming the file and the entry.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import re
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from safeland.config import (
    MAX_MODEL_BYTES,
    CameraConfig,
    check_unpacked_size,
    load_json,
    open_zip,
)

__all__ = [
    "ModelFile",
    "ModelFileError",
    "read_model_file",
    "load_model",
    "algorithm_of",
]

_MEMBERS = ("data", "policy.pth")
"""Members every SB3 model zip has."""


class ModelFileError(ValueError):
    """A model file cannot be loaded safely; the message names the file and the entry."""


@dataclass(frozen=True)
class ModelFile:
    """The bytes of a model zip, read once, their SHA-256 and the parsed ``data`` JSON."""

    path: Path
    raw: bytes
    sha256: str
    data: dict[str, Any]

    def fail(self, entry: str, why: str) -> ModelFileError:
        """The error refusing this file because of ``entry``."""
        return ModelFileError(f"model file {str(self.path)!r}: entry {entry!r} {why}")


def read_model_file(path: str | Path, max_bytes: int = MAX_MODEL_BYTES) -> ModelFile:
    """Read ``path`` into memory (at most ``max_bytes``), hash it and parse its ``data``."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"model file {str(path)!r} does not exist")
    size = path.stat().st_size
    if size > max_bytes:
        raise ModelFileError(f"model file {str(path)!r} is {size} bytes, over {max_bytes}")
    raw = path.read_bytes()
    try:
        with open_zip(io.BytesIO(raw), f"model file {str(path)!r}", ModelFileError) as zf:
            infos = {i.filename: i for i in zf.infolist()}
            missing = [m for m in _MEMBERS if m not in infos]
            if missing:
                raise ModelFileError(
                    f"model file {str(path)!r} is not a Stable-Baselines3 model zip "
                    f"(missing {missing})"
                )
            where = f"model file {str(path)!r}"
            unpacked = check_unpacked_size(zf, where, max_bytes, ModelFileError)
            bad = zf.testzip()
            if bad is not None:
                raise ModelFileError(f"model file {str(path)!r} is corrupted (member {bad!r})")
            for name in (n for n in infos if n.endswith(".pth")):  # torch zips, loaded by SB3
                where = f"model file {str(path)!r}: entry {name!r}"
                try:
                    with open_zip(io.BytesIO(zf.read(name)), where, ModelFileError) as inner:
                        unpacked = check_unpacked_size(
                            inner, where, max_bytes, ModelFileError, unpacked
                        )
                except zipfile.BadZipFile:
                    raise ModelFileError(f"{where} is not a torch zip file") from None
            text = zf.read("data").decode("utf-8")
    except (zipfile.BadZipFile, EOFError, OSError, UnicodeDecodeError) as exc:
        raise ModelFileError(
            f"model file {str(path)!r} is not a readable zip: {type(exc).__name__}: {exc}"
        ) from None
    try:
        data = load_json(text)
    except json.JSONDecodeError as exc:
        raise ModelFileError(f"model file {str(path)!r}: entry 'data' is not JSON: {exc}") from None
    if not isinstance(data, dict):
        raise ModelFileError(f"model file {str(path)!r}: entry 'data' is not a JSON object")
    return ModelFile(path, raw, hashlib.sha256(raw).hexdigest(), data)


def algorithm_of(model: ModelFile) -> str:
    """The SB3 algorithm that wrote ``model``, from the settings its ``data`` holds."""
    data = model.data
    if "clip_range" in data:
        return "PPO"
    if "target_entropy" in data:
        return "SAC"
    if "target_update_interval" in data:
        return "DQN"
    if "n_steps" in data:
        return "A2C"
    raise model.fail(
        "data", "holds no PPO, SAC, A2C or DQN settings (clip_range, target_entropy, ...)"
    )


# --- rebuilding the :serialized: entries -------------------------------------------------

_MAX_ELEMENTS = 3 * CameraConfig().max_pixels
"""Most elements of one observation Box a model may declare (an image at the camera limit)."""
_BOX = re.compile(r"'(\w+)': Box\(([^,()\[\]]+), ([^,()\[\]]+), \(([\d, ]*)\), (\w+)\)")
_DTYPES = ("uint8", "float32", "float64", "int64")
_SCHEDULE_TEXT = {
    "ConstantSchedule": re.compile(r"ConstantSchedule\(val=([^,()]+)\)"),
    "LinearSchedule": re.compile(
        r"LinearSchedule\(start=([^,()]+), end=([^,()]+), end_fraction=([^,()]+)\)"
    ),
}


def _observation_space(model: ModelFile, entry: dict) -> Any:
    """The ``Dict`` of ``Box`` spaces from its readable ``spaces`` text."""
    from gymnasium import spaces

    text = entry.get("spaces")
    if "spaces.dict.Dict" not in str(entry.get(":type:")) or not isinstance(text, str):
        raise model.fail(
            "observation_space",
            f"is a {entry.get(':type:')}, not the Dict of Box spaces safeland's env gives",
        )
    boxes = {}
    for key, low, high, shape, dtype in _BOX.findall(text):
        if dtype not in _DTYPES:
            raise model.fail("observation_space", f"has a Box of dtype {dtype!r}")
        dims = tuple(int(d) for d in shape.replace(" ", "").split(",") if d)
        if math.prod(dims) > _MAX_ELEMENTS:
            why = f"has a Box {key!r} of shape {dims}, more than {_MAX_ELEMENTS} elements"
            raise model.fail("observation_space", why + " (3 x CameraConfig.max_pixels)")
        boxes[key] = spaces.Box(float(low), float(high), dims, dtype=np.dtype(dtype))
    rebuilt = "{" + ", ".join(f"'{k}': {b}" for k, b in boxes.items()) + "}"
    if not boxes or rebuilt != text:
        raise model.fail("observation_space", f"is not a Dict of scalar-bounded Boxes: {text!r}")
    return spaces.Dict(boxes)


_MAX_ACTION_DIMS = 64
"""Most components of a continuous (``Box``) action space a model may declare."""


def _bounds(text: Any, size: int) -> np.ndarray | None:
    """The finite numbers of a Box bound's readable text ``"[-1. -1.]"``, or None."""
    if not isinstance(text, str) or not (text.startswith("[") and text.endswith("]")):
        return None
    try:
        values = np.array([float(v) for v in text[1:-1].split()])
    except ValueError:
        return None
    return values if values.size == size and np.all(np.isfinite(values)) else None


def _action_space(model: ModelFile, entry: dict) -> Any:
    """``Discrete(n)`` of the lattice task, or the continuous task's bounded ``Box`` from
    its readable shape, dtype and bounds."""
    from gymnasium import spaces

    kind = str(entry.get(":type:"))
    if "spaces.box.Box" in kind:
        shape = entry.get("_shape")
        ok_shape = (
            isinstance(shape, list) and len(shape) == 1 and isinstance(shape[0], int)
            and 1 <= shape[0] <= _MAX_ACTION_DIMS
        )  # fmt: skip
        if not ok_shape or entry.get("dtype") not in ("float32", "float64"):
            raise model.fail("action_space", f"is a Box safeland does not rebuild: {shape!r}, "
                             f"{entry.get('dtype')!r} (a 1-D float Box)")  # fmt: skip
        low, high = _bounds(entry.get("low"), shape[0]), _bounds(entry.get("high"), shape[0])
        if low is None or high is None or np.any(low >= high):
            raise model.fail("action_space", "has no readable finite bounds low < high")
        dtype = np.dtype(entry["dtype"])
        return spaces.Box(low.astype(dtype), high.astype(dtype), (shape[0],), dtype=dtype)
    if "spaces.discrete.Discrete" not in kind:
        raise model.fail("action_space", f"is a {entry.get(':type:')}, not Discrete or Box")
    try:
        return spaces.Discrete(int(entry["n"]), start=int(entry.get("start", 0)))
    except (KeyError, TypeError, ValueError):
        raise model.fail("action_space", "has no readable size n") from None


def _allowed_classes() -> dict[str, type]:
    """Classes a policy's keyword arguments may name, by SB3's ``str(cls)`` spelling."""
    import torch
    from stable_baselines3.common import torch_layers

    from safeland.train.extractors import MobileNetV2Features, SegmenterFeatures, SmallCNN

    nn, optim = torch.nn, torch.optim
    classes = [SmallCNN, MobileNetV2Features, SegmenterFeatures, torch_layers.CombinedExtractor,
               torch_layers.NatureCNN, torch_layers.FlattenExtractor, nn.Tanh, nn.ReLU,
               nn.LeakyReLU, nn.ELU, nn.GELU, optim.Adam, optim.AdamW, optim.RMSprop,
               optim.SGD]  # fmt: skip
    return {str(c): c for c in classes}


_CLASS_KWARGS = ("features_extractor_class", "activation_fn", "optimizer_class")
_OPTIONAL_CLASS_KWARGS = ("vf_activation_fn",)
"""Class arguments of safeland's ``LandingPolicy`` that may also be None."""


def _policy_kwargs(model: ModelFile, entry: dict) -> dict[str, Any]:
    """The policy's keyword arguments: JSON values as they are, classes by allow-listed name."""
    allowed = _allowed_classes()
    out: dict[str, Any] = {}
    for key, value in entry.items():
        if key.startswith(":"):
            continue
        if key in _OPTIONAL_CLASS_KWARGS and value is None:
            out[key] = None
        elif key in _CLASS_KWARGS + _OPTIONAL_CLASS_KWARGS:
            if value not in allowed:
                raise model.fail(f"policy_kwargs.{key}", f"names {value!r}, not one of "
                                 f"{sorted(allowed)}")  # fmt: skip
            out[key] = allowed[value]
        elif isinstance(value, str) and value.startswith("<"):
            raise model.fail(f"policy_kwargs.{key}", f"holds an object ({value!r})")
        else:
            _check_sizes(model, f"policy_kwargs.{key}", value)
            out[key] = value
    return out


_MAX_WIDTH = 4096
"""Largest integer (layer width, channel count) and longest list a policy's keyword
arguments may hold: the network is built before its weights are compared with the file's,
so a file must not be able to ask for one of unbounded size."""


def _check_sizes(model: ModelFile, label: str, value: Any) -> None:
    if isinstance(value, bool) or value is None or isinstance(value, (str, float)):
        return
    if isinstance(value, int):
        if not 0 <= value <= _MAX_WIDTH:
            raise model.fail(label, f"is {value}, outside [0, {_MAX_WIDTH}]")
        return
    items = value.items() if isinstance(value, dict) else enumerate(value)
    if len(value) > 16:
        raise model.fail(label, f"holds {len(value)} items, more than 16")
    for k, v in items:
        _check_sizes(model, f"{label}.{k}", v)


def _schedule(model: ModelFile, key: str, entry: dict, for_training: bool) -> Any:
    """A learning-rate, clip-range or exploration schedule from its readable numbers."""
    from stable_baselines3.common import utils

    kind = str(entry.get(":type:"))
    try:
        if kind.endswith(".LinearSchedule'>"):
            return utils.LinearSchedule(
                float(entry["start"]), float(entry["end"]), float(entry["end_fraction"])
            )
        if kind.endswith(".ConstantSchedule'>"):
            return utils.ConstantSchedule(float(entry["val"]))
        if kind.endswith(".FloatSchedule'>"):
            text = str(entry.get("value_schedule"))
            for name, pattern in _SCHEDULE_TEXT.items():
                match = pattern.fullmatch(text)
                if match:
                    inner = getattr(utils, name)(*(float(v) for v in match.groups()))
                    return utils.FloatSchedule(inner)
    except (KeyError, TypeError, ValueError, AttributeError):
        pass
    if not for_training:
        return 0.0  # prediction never reads a schedule
    raise model.fail(key, f"is a schedule ({kind}) whose numbers cannot be read")


_NOT_FOR_PREDICTION = (
    "_last_obs", "_last_episode_starts", "_last_original_obs", "ep_info_buffer",
    "ep_success_buffer", "rollout_buffer_class", "replay_buffer_class", "action_noise",
)  # fmt: skip
"""Entries SB3 rebuilds itself when they are None (buffers, the last observation)."""
_PREDICTION_SIZES = {"n_envs": 1, "n_steps": 2, "batch_size": 2, "buffer_size": 1}
"""Sizes of the training buffers SB3 allocates when it builds a model, replaced when the
model is only to predict (a file cannot make it allocate a buffer of its choosing; a
training load takes them from the run's preset instead). ``n_steps`` only for on-policy
algorithms (PPO, A2C)."""
_SCHEDULES = ("learning_rate", "lr_schedule", "clip_range", "clip_range_vf",
              "exploration_schedule")  # fmt: skip


def custom_objects(model: ModelFile, algo_cls: type, for_training: bool) -> dict[str, Any]:
    """A replacement for every ``:serialized:`` entry of ``model``'s ``data``, so SB3's
    loader deserialises none; raises :class:`ModelFileError` naming an entry it cannot
    rebuild."""
    builders: dict[str, Callable[[dict], Any]] = {
        "observation_space": lambda e: _observation_space(model, e),
        "action_space": lambda e: _action_space(model, e),
        "policy_kwargs": lambda e: _policy_kwargs(model, e),
        "policy_class": lambda e: _policy_class(model, algo_cls, e),
    }
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

    # An off-policy algorithm's n_steps are n-step returns, not a buffer size: left as saved.
    sizes = {k: v for k, v in _PREDICTION_SIZES.items()
             if k != "n_steps" or issubclass(algo_cls, OnPolicyAlgorithm)}  # fmt: skip
    out: dict[str, Any] = {} if for_training else sizes
    for key, entry in model.data.items():
        if key == "policy_kwargs" and isinstance(entry, dict):
            out[key] = _policy_kwargs(model, entry)  # pickled or plain: sizes checked
            continue
        if not (isinstance(entry, dict) and ":serialized:" in entry):
            continue
        if key in builders:
            out[key] = builders[key](entry)
        elif key in _SCHEDULES:
            out[key] = _schedule(model, key, entry, for_training)
        elif key in _NOT_FOR_PREDICTION:
            out[key] = None
        elif key == "train_freq":
            # DQN's and SAC's training frequency (pickled without readable fields):
            # prediction never reads it; a training load passes the run's own as a keyword
            # (safeland's resume does), which SB3 applies over this placeholder.
            out[key] = 4 if not for_training else 1
        else:
            raise model.fail(key, "is a pickled object that safeland does not rebuild")
    return out


def _policy_class(model: ModelFile, algo_cls: type, entry: dict) -> type:
    """SB3's multi-input policy of ``algo_cls`` (safeland's observations are a Dict), or
    safeland's :class:`~safeland.train.policies.LandingPolicy` (its subclass) for a model
    trained by ``safeland train``."""
    module = str(entry.get("__module__", ""))
    if module == "safeland.train.policies":
        from safeland.train.policies import LandingPolicy

        return LandingPolicy
    if not module.startswith("stable_baselines3."):
        raise model.fail("policy_class", f"is not a Stable-Baselines3 policy ({module!r})")
    return algo_cls.policy_aliases["MultiInputPolicy"]


def load_model(
    model: ModelFile,
    algorithm: str | None = None,
    env: Any = None,
    *,
    for_training: bool = False,
    **kwargs: Any,
) -> Any:
    """The SB3 model ``model`` holds, loaded with every pickled entry replaced (see the module
    docstring) on the CPU; ``env`` and ``kwargs`` as SB3's ``load`` takes them. Raises
    :class:`ModelFileError` naming the file and what does not fit."""
    try:
        import stable_baselines3
    except ImportError as exc:
        raise ImportError(
            f"loading the model {str(model.path)!r} needs Stable-Baselines3: "
            "pip install 'safeland[sb3]'"
        ) from exc
    name = algorithm or algorithm_of(model)
    algo_cls = getattr(stable_baselines3, str(name), None)
    if not isinstance(algo_cls, type):
        raise ValueError(f"--algo must be a Stable-Baselines3 class such as PPO, A2C or DQN, "
                         f"got {name!r}")  # fmt: skip
    try:
        custom = custom_objects(model, algo_cls, for_training)
    except ModelFileError:
        raise
    except Exception as exc:  # noqa: BLE001 - e.g. a Box with NaN bounds: one line naming it
        raise ModelFileError(f"model file {str(model.path)!r}: {type(exc).__name__}: "
                             f"{' '.join(str(exc).split())[:300]}") from None  # fmt: skip
    try:
        return algo_cls.load(
            io.BytesIO(model.raw), env=env, device="cpu", custom_objects=custom, **kwargs
        )
    except Exception as exc:  # noqa: BLE001 - torch, SB3 and space errors: one line naming it
        why = " ".join(str(exc).split())[:300]
        raise ModelFileError(
            f"model file {str(model.path)!r} cannot be loaded as a {name} model for this env: "
            f"{type(exc).__name__}: {why}"
        ) from None
