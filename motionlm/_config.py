"""Typed configuration: the library's frozen dataclasses as OmegaConf structured configs.

One checker serves the Hydra apps and the Python API alike.

- The apps register the dataclasses as Hydra structured configs (``motionlm.pipeline.schema``),
  so a value of the wrong type or an unknown key fails when Hydra composes the config.
- The Python API builds the same dataclasses from plain mappings with :func:`build`.

Both merge into the dataclass's :func:`schema` and then build the real, frozen dataclass, which
runs its ``__post_init__`` and so its range checks (:func:`to_real`).

OmegaConf makes frozen dataclasses and tuples read-only nodes, into which Hydra cannot merge
overrides. So the schema of a dataclass is its *twin* (:func:`twin`): a mutable dataclass made
from it, with the same names, field types and defaults. Nested dataclasses become their twins,
tuples become lists and ``Mapping`` becomes ``dict``. :func:`to_real` turns twins back into the
real classes, checks tuple lengths and makes the tuples.

Booleans take what OmegaConf takes (``true/false/yes/no/on/off``); anything else is refused.
"""

from __future__ import annotations

import collections.abc
import dataclasses
import typing
from typing import Any, Mapping, TypeVar

from omegaconf import MISSING, DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from motionlm.errors import ConfigError

T = TypeVar("T")

_TWINS: dict[type, type] = {}
_REAL = "__motionlm_real__"


def _twin_type(tp: Any) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        return twin(tp)
    if origin is tuple:
        elem = args[0] if args else Any
        if args and not (len(args) == 2 and args[1] is Ellipsis) and any(a != elem for a in args):
            elem = Any
        return list[_twin_type(elem)]  # type: ignore[misc]
    if origin in (dict, collections.abc.Mapping):
        return dict[args[0], _twin_type(args[1])] if args else dict  # type: ignore[misc]
    if origin is list:
        return list[_twin_type(args[0])] if args else list  # type: ignore[misc]
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", typing.Union)):
        inner = [_twin_type(a) for a in args]
        return typing.Optional[inner[0]] if len(inner) == 2 and type(None) in args else typing.Union[tuple(inner)]
    return tp


def _twin_value(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        tw = twin(type(value))
        return tw(**{f.name: _twin_value(getattr(value, f.name)) for f in dataclasses.fields(value) if f.init})
    if isinstance(value, Mapping):
        return {k: _twin_value(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_twin_value(v) for v in value]
    return value


def twin(cls: type) -> type:
    """The mutable schema twin of dataclass ``cls`` (cached; see the module docstring)."""
    if getattr(cls, _REAL, None) is not None:
        return cls
    if cls in _TWINS:
        return _TWINS[cls]
    hints = typing.get_type_hints(cls)
    fields = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        tp = _twin_type(hints[f.name])
        if f.default is not dataclasses.MISSING:
            default = _twin_value(f.default)
            if isinstance(default, (list, dict)) or dataclasses.is_dataclass(default):
                spec = dataclasses.field(default_factory=(lambda d=default: _twin_value(d)))
            else:
                spec = dataclasses.field(default=default)
        elif f.default_factory is not dataclasses.MISSING:
            spec = dataclasses.field(default_factory=(lambda fac=f.default_factory: _twin_value(fac())))
        else:
            spec = dataclasses.field(default=MISSING)
        fields.append((f.name, tp, spec))
    tw = dataclasses.make_dataclass(cls.__name__, fields, kw_only=True)
    tw.__doc__ = cls.__doc__
    setattr(tw, _REAL, cls)
    _TWINS[cls] = tw
    return tw


def _real_value(value: Any, tp: Any, where: str) -> Any:
    if getattr(type(value), _REAL, None) is not None:
        return to_real(value, where=where)
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", typing.Union)):
        if value is None:
            return None
        inner = [a for a in args if a is not type(None)]
        return _real_value(value, inner[0], where) if len(inner) == 1 else value
    if origin is tuple and isinstance(value, (list, tuple)):
        fixed = args and not (len(args) == 2 and args[1] is Ellipsis)
        if fixed and len(value) != len(args):
            raise ConfigError(f"{where}: expected {len(args)} values "
                              f"{'[low, high]' if len(args) == 2 else ''}, got {list(value)!r}".replace("  ", " "))
        elem = args[0] if args else Any
        return tuple(_real_value(v, args[i] if fixed else elem, f"{where}[{i}]") for i, v in enumerate(value))
    if origin in (dict, collections.abc.Mapping) and isinstance(value, Mapping):
        elem = args[1] if args else Any
        return {k: _real_value(v, elem, f"{where}.{k}") for k, v in value.items()}
    if origin is list and isinstance(value, (list, tuple)):
        elem = args[0] if args else Any
        return [_real_value(v, elem, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, Mapping):
        return {k: _real_value(v, Any, f"{where}.{k}") for k, v in value.items()}
    if isinstance(value, list):
        return [_real_value(v, Any, f"{where}[{i}]") for i, v in enumerate(value)]
    return value


def to_real(obj: Any, *, where: str = "") -> Any:
    """Turn twins (anywhere in ``obj``: dicts and lists are walked) into the real dataclasses,
    running their ``__post_init__`` checks; tuple fields become tuples of the declared length."""
    real = getattr(type(obj), _REAL, None)
    if real is None:
        return _real_value(obj, Any, where)
    hints = typing.get_type_hints(real)
    check_known(vars(obj), real, where)  # OmegaConf sets keys added with Hydra's '+' as attributes
    kwargs = {}
    for f in dataclasses.fields(obj):
        sub = f"{where}.{f.name}" if where else f.name
        kwargs[f.name] = _real_value(getattr(obj, f.name), hints.get(f.name, Any), sub)
    return instantiate(real, kwargs, where=where)


def check_known(keys: Any, cls: type, where: str = "") -> None:
    """ConfigError naming the first of ``keys`` that is not a field of dataclass ``cls``."""
    names = {f.name for f in dataclasses.fields(cls)}
    extra = sorted(str(k) for k in keys if k not in names)
    if extra:
        key = f"{where}.{extra[0]}" if where else extra[0]
        raise ConfigError(f"{key}: Key '{extra[0]}' not in '{cls.__name__}' (known keys: {', '.join(sorted(names))})")


def instantiate(cls: type[T], kwargs: Mapping[str, Any], *, where: str = "") -> T:
    """``cls(**kwargs)``, its checks' TypeError or ValueError turned into a ConfigError naming
    ``where`` (the dataclass's own ConfigError passes as it is)."""
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where or cls.__name__}: {exc}") from None


def schema(cls: type) -> DictConfig:
    """The structured config (OmegaConf node) of dataclass ``cls``: its twin's."""
    return OmegaConf.structured(twin(cls))


def config_error(exc: OmegaConfBaseException, where: str = "") -> ConfigError:
    """One line from an OmegaConf error: its first line and the full key (prefixed by ``where``)."""
    first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    key = getattr(exc, "full_key", None)
    if key:
        key = f"{where}.{key}" if where else str(key)
        return ConfigError(f"{key}: {first}")
    return ConfigError(f"{where}: {first}" if where else first)


def build(cls: type[T], mapping: Mapping | DictConfig | T | None = None, *, where: str = "") -> T:
    """Instantiate dataclass ``cls`` from a plain mapping (keys absent keep their defaults).

    A wrong type or an unknown key raises :class:`ConfigError` naming the key (``where`` prefixes
    it, e.g. ``"model"``); an out-of-range value raises the dataclass's own ConfigError.
    """
    if isinstance(mapping, cls):
        return mapping
    if mapping is not None and not isinstance(mapping, (Mapping, DictConfig)):
        raise ConfigError(f"{where or cls.__name__}: expected a mapping of settings, got {type(mapping).__name__} "
                          f"{mapping!r}")
    try:
        node = OmegaConf.merge(schema(cls), mapping if isinstance(mapping, DictConfig) else dict(mapping or {}))
        obj = OmegaConf.to_object(node)
    except OmegaConfBaseException as exc:
        raise config_error(exc, where) from None
    return to_real(obj, where=where)


def validate(cfg: DictConfig, where: str = "") -> Any:
    """Instantiate every structured node of a composed config and run the real dataclasses'
    checks (:func:`to_real`); raise ConfigError on the first problem. Returns the result: plain
    dicts and lists with real dataclasses where the schema had them."""
    try:
        obj = OmegaConf.to_object(cfg)
    except OmegaConfBaseException as exc:
        raise config_error(exc, where) from None
    return to_real(obj, where=where)


def to_plain(obj: Any) -> Any:
    """A dataclass (or a structure of them) as plain dicts and lists."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {str(k): to_plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_plain(v) for v in obj]
    return obj


__all__ = ["twin", "schema", "build", "to_real", "to_plain", "validate", "config_error", "check_known", "instantiate"]
