"""Configuration as data: frozen dataclasses loaded from YAML, validated on load.

Every stage of the data path has its own frozen dataclass deriving from :class:`Config`.
Defaults are the paper's values (or marked as ours). :meth:`Config.from_dict` rejects an
unknown key, a value of the wrong type, or one outside the range declared in the field's
metadata, with an error that names the key. A section whose class has a ``preset(name)``
classmethod may be given as that name (``dvs: noisy``)::

    @dataclass(frozen=True)
    class DVSConfig(Config):
        contrast_threshold_on: float = field(default=0.2, metadata=bounds(0.01, 2.0))
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import yaml

__all__ = ["Config", "ConfigError", "bounds", "choices", "load_yaml"]

C = TypeVar("C", bound="Config")


class ConfigError(ValueError):
    """A configuration key or value is invalid; the message names the key and the fix."""


def bounds(low: float | None = None, high: float | None = None) -> dict[str, Any]:
    """Field metadata: the value (or every element of a tuple) must lie in [low, high]."""
    return {"bounds": (low, high)}


def choices(*allowed: Any) -> dict[str, Any]:
    """Field metadata: the value must be one of ``allowed``."""
    return {"choices": allowed}


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping, with errors that name the file."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"config file {path} does not exist") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {path} is not valid YAML: {exc}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"config file {path} must hold a mapping, not {type(data).__name__}")
    return data


@dataclasses.dataclass(frozen=True)
class Config:
    """Base of every configuration dataclass: construction from dicts/YAML, validation."""

    def __post_init__(self) -> None:
        hints = typing.get_type_hints(type(self))
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            _check_value(f"{type(self).__name__}.{f.name}", value, hints[f.name], f.metadata)

    @classmethod
    def from_dict(cls: type[C], data: Mapping[str, Any], *, _where: str = "") -> C:
        """Build from a (nested) mapping; unknown keys and bad values raise ConfigError."""
        where = _where or cls.__name__
        if not isinstance(data, Mapping):
            raise ConfigError(f"{where} must be a mapping, not {type(data).__name__}")
        fields = {f.name: f for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - set(fields))
        if unknown:
            raise ConfigError(
                f"unknown key(s) {', '.join(map(repr, unknown))} in {where}; "
                f"allowed: {', '.join(sorted(fields))}"
            )
        hints = typing.get_type_hints(cls)
        kwargs: dict[str, Any] = {}
        for name, value in data.items():
            kwargs[name] = _coerce(f"{where}.{name}", value, hints[name])
        try:
            return cls(**kwargs)
        except ConfigError as exc:  # name the key by its path in the file, not the class
            raise ConfigError(str(exc).replace(f"{cls.__name__}.", f"{where}.", 1)) from None

    @classmethod
    def from_yaml(cls: type[C], path: str | Path) -> C:
        """Build from a YAML file (a mapping of this dataclass's keys)."""
        return cls.from_dict(load_yaml(path), _where=str(path))

    def replace(self: C, **changes: Any) -> C:
        """A copy with some fields changed (validated like the original)."""
        return dataclasses.replace(self, **changes)

    def merged(self: C, overlay: Mapping[str, Any]) -> C:
        """A copy with a nested mapping laid over this config (for YAML overlays)."""
        return type(self).from_dict(_deep_merge(self.to_dict(), overlay))

    def to_dict(self) -> dict[str, Any]:
        """A plain nested dict (YAML-serialisable: tuples become lists); a nested config by its
        own ``to_dict`` (a section may spell its keys otherwise than its fields)."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}


def _deep_merge(base: dict[str, Any], overlay: Mapping[str, Any]) -> dict[str, Any]:
    merged = dict(base)
    for key, value in overlay.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), dict):
            merged[key] = _deep_merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def _plain(value: Any) -> Any:
    if isinstance(value, Config):
        return value.to_dict()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _plain(dataclasses.asdict(value))
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _strip_optional(tp: Any) -> tuple[Any, bool]:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return tp, False


def _coerce(where: str, value: Any, tp: Any) -> Any:
    """Turn YAML values into the declared type (nested configs, tuples); no silent casts."""
    tp, optional = _strip_optional(tp)
    if value is None and optional:
        return None
    if isinstance(tp, type) and issubclass(tp, Config):
        if isinstance(value, tp):
            return value
        if isinstance(value, str) and hasattr(tp, "preset"):  # a section named by its preset
            try:
                return tp.preset(value)
            except ValueError as exc:
                raise ConfigError(f"{where}: {exc}") from None
        return tp.from_dict(value, _where=where)
    if typing.get_origin(tp) is tuple and isinstance(value, (list, tuple)):
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(f"{where}[{i}]", v, args[0]) for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"{where} needs {len(args)} values, got {len(value)}")
        pairs = enumerate(zip(value, args, strict=True))
        return tuple(_coerce(f"{where}[{i}]", v, a) for i, (v, a) in pairs)
    if tp is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def _check_value(where: str, value: Any, tp: Any, metadata: Mapping[str, Any]) -> None:
    tp, optional = _strip_optional(tp)
    if value is None:
        if not optional:
            raise ConfigError(f"{where} must not be None")
        return
    if typing.get_origin(tp) is tuple:
        if not isinstance(value, tuple):
            raise ConfigError(f"{where} must be a list of values, got {value!r}")
        args = typing.get_args(tp)
        elem_types = [args[0]] * len(value) if args[-1] is Ellipsis else list(args)
        for i, (v, t) in enumerate(zip(value, elem_types, strict=True)):
            _check_value(f"{where}[{i}]", v, t, metadata)
        return
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ConfigError(f"{where} must be finite, got {value!r}")
    elif tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} must be an integer, got {value!r}")
    elif tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} must be true or false, got {value!r}")
    elif tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} must be a string, got {value!r}")
    elif isinstance(tp, type) and not isinstance(value, tp):
        raise ConfigError(f"{where} must be a {tp.__name__}, got {value!r}")
    if "bounds" in metadata:
        low, high = metadata["bounds"]
        if (low is not None and value < low) or (high is not None and value > high):
            raise ConfigError(f"{where}={value!r} is outside [{low}, {high}]")
    if "choices" in metadata and value not in metadata["choices"]:
        allowed = ", ".join(map(str, metadata["choices"]))
        raise ConfigError(f"{where}={value!r} is not one of {allowed}")
