"""``FIELD=VALUE`` items of the command line (``--env``, ``--hp``) as typed field changes.

One parser for every flag that sets dataclass fields: the value is converted to the type the
field is annotated with (:func:`safeland.config.field_types`), and the dataclass then checks
its range when the change is applied. Messages name the flag.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from typing import Any

from safeland.config import ConfigError, EnvConfig, field_types

__all__ = ["value_like", "parse_assignments", "parse_env_overrides", "parse_hp_overrides"]


def _is_union(hint: Any) -> bool:
    return isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union


def value_like(hint: Any, text: str, label: str) -> Any:
    """``text`` as a value of type ``hint``, for field ``label``.

    bool: ``true``/``false``; int (``1_000`` allowed); float; tuple: comma-separated items;
    an optional field: ``none`` for None; str: the text. A value that does not parse raises
    :class:`ConfigError` naming ``label`` and the expected form.
    """
    text = text.strip()
    args = typing.get_args(hint)
    if _is_union(hint):
        if type(None) in args and text.lower() in ("none", "null"):
            return None
        arms = [a for a in args if a is not type(None)]
        for arm in arms:
            try:
                return value_like(arm, text, label)
            except ConfigError:
                continue
        kinds = [_KINDS.get(a, getattr(a, "__name__", str(a))) for a in arms]
        kinds += ["none"] if type(None) in args else []
        raise ConfigError(f"{label} must be {' or '.join(kinds)}, got {text!r}")
    if typing.get_origin(hint) is tuple:
        item = args[0] if args else float
        parts = [t for t in text.split(",") if t.strip()]
        try:
            return tuple(value_like(item, t, label) for t in parts)
        except ConfigError:
            kind = "integers" if item is int else "numbers"
            raise ConfigError(
                f"{label} must be a comma-separated list of {kind}, got {text!r}"
            ) from None
    try:
        if hint is bool:
            if text.lower() not in ("true", "false"):
                raise ValueError(text)
            return text.lower() == "true"
        if hint is int:
            return int(text.replace("_", ""))
        if hint is float:
            return float(text.replace("_", ""))
    except ValueError:
        kind = _KINDS.get(hint, getattr(hint, "__name__", str(hint)))
        raise ConfigError(f"{label} must be {kind}, got {text!r}") from None
    return text


_KINDS = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
"""How an error names the values a field of each type takes."""


def parse_assignments(
    items: list[str] | tuple[str, ...],
    base: Any,
    flag: str,
    form: str,
    exclude: tuple[str, ...] = (),
) -> dict[str, Any]:
    """``["KEY=VALUE", ...]`` -> ``{KEY: value}`` for the dataclass ``base``, the value
    converted to the type of the field KEY names (``section__field`` for a field of a nested
    dataclass). ``form`` (e.g. ``SECTION__FIELD=VALUE (e.g. scene__cache_size=512)``) is what
    a malformed item is told; fields in ``exclude`` cannot be set. Raises
    :class:`ConfigError` naming ``flag`` and the item."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        *path, name = key.split("__")
        if not sep or not name or not text.strip():
            raise ConfigError(f"{flag} takes {form}, got {item!r}")
        sections_only = all(dataclasses.is_dataclass(h) for h in field_types(type(base)).values())
        if not path and sections_only:
            raise ConfigError(f"{flag} takes {form}, got {item!r}")
        owner = base
        for part in path:
            sections = [f.name for f in dataclasses.fields(owner)]
            if part not in sections:
                raise ConfigError(f"{flag} section must be one of {sections}, got {part!r}")
            owner = getattr(owner, part)
        fields = sorted(f.name for f in dataclasses.fields(owner) if f.name not in exclude)
        if name not in fields:
            raise ConfigError(
                f"{flag}: {type(owner).__name__} has no field {name!r}; fields are {fields}"
            )
        hint = field_types(type(owner))[name]
        if dataclasses.is_dataclass(hint):
            raise ConfigError(f"{flag} takes {form}, got {item!r}")
        out[key] = value_like(hint, text, f"{flag} {key}")
    return out


def parse_env_overrides(
    items: list[str] | tuple[str, ...], base: EnvConfig | None = None
) -> dict[str, Any]:
    """``--env section__field=VALUE`` items -> keyword arguments of :meth:`EnvConfig.replace`
    (``base`` default ``EnvConfig()``), e.g. ``scene__cache_size=512``; ``wind=NAME`` names a
    wind preset (:data:`safeland.config.WIND_PRESETS`), which the env's record then names."""
    from safeland.config import wind_preset

    presets: dict[str, Any] = {}
    fields = []
    for item in items:
        key, sep, text = item.partition("=")
        if key.strip() == "wind" and sep:
            name = text.strip()
            try:
                wind_preset(name)
            except ConfigError as err:
                raise ConfigError(f"--env wind must name a wind preset: {err}") from None
            presets["wind"] = name
        else:
            fields.append(item)
    out = parse_assignments(
        fields,
        base if base is not None else EnvConfig(),
        "--env",
        "SECTION__FIELD=VALUE (e.g. scene__cache_size=512) or wind=PRESET",
    )
    return {**presets, **out}


def parse_hp_overrides(items: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """``--hp FIELD=VALUE`` items -> keyword arguments of ``TrainPreset.replace``, e.g.
    ``cnn_channels=32,64,64`` (every field but ``name``)."""
    from safeland.train.presets import TRAIN_PRESETS

    return parse_assignments(items, TRAIN_PRESETS["fast"], "--hp", "FIELD=VALUE", exclude=("name",))
