"""Strict dict -> dataclass construction, shared by every config in percept.

Unknown keys are errors naming the key and the valid ones (never silently
dropped). Fields typed as dataclasses (also ``X | None`` and ``list[X]``) are
built recursively; lists become tuples for tuple-typed fields.

>>> from percept.sim.render import DepthNoise
>>> from_dict(DepthNoise, {"sigma_m": 0.001})
DepthNoise(sigma_m=0.001, min_range_m=0.0, dropout=0.0)
>>> from_dict(DepthNoise, {"sigma": 0.001})  # doctest: +IGNORE_EXCEPTION_DETAIL
Traceback (most recent call last):
ConfigError: unknown key(s) ['sigma'] in DepthNoise; valid keys: ['dropout', 'min_range_m', 'sigma_m']
"""
from __future__ import annotations

import dataclasses
import types
import typing
from typing import Any, Mapping


class ConfigError(ValueError):
    """A configuration has an unknown key or an invalid value; the message names it."""


def _dataclass_in(hint: Any) -> type | None:
    """The dataclass in ``hint`` if it is ``X``, ``X | None`` or ``Optional[X]``."""
    if dataclasses.is_dataclass(hint):
        return hint
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        found = [a for a in typing.get_args(hint) if dataclasses.is_dataclass(a)]
        return found[0] if len(found) == 1 else None
    return None


def _convert(hint: Any, val: Any, path: str) -> Any:
    if val is None or dataclasses.is_dataclass(val):
        return val
    cls = _dataclass_in(hint)
    if cls is not None and isinstance(val, Mapping):
        return from_dict(cls, val, path)
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        origin = next((typing.get_origin(a) for a in typing.get_args(hint) if typing.get_origin(a)), None)
    if origin is tuple and isinstance(val, (list, tuple)):
        return tuple(val)
    if origin is list and isinstance(val, (list, tuple)):
        args = typing.get_args(hint)
        item = _dataclass_in(args[0]) if args else None
        return [from_dict(item, v, f"{path}[{i}]") if item and isinstance(v, Mapping) else v
                for i, v in enumerate(val)]
    if origin is dict and isinstance(val, Mapping):
        return dict(val)
    return val


def _over_default(default: Any, values: Mapping) -> Mapping:
    """A partial mapping for a field whose default is a dataclass instance: the given keys
    over that instance's values, so ``appearance: {lighting: false}`` keeps the other
    appearance defaults of *this* field (which may differ from the class defaults). Classes
    whose fields are partly derived in ``__post_init__`` opt out with
    ``__config_merge__ = False`` and are built from the given keys alone."""
    if not dataclasses.is_dataclass(default) or not getattr(type(default), "__config_merge__", True):
        return values
    base = {f.name: getattr(default, f.name) for f in dataclasses.fields(default) if f.init}
    return {**base, **values}


def check_keys(values: Mapping, valid: set | list, where: str) -> None:
    """Raise :class:`ConfigError` naming every key of ``values`` not in ``valid``."""
    unknown = sorted(set(values) - set(valid))
    if unknown:
        raise ConfigError(f"unknown key(s) {unknown} in {where}; valid keys: {sorted(valid)}")


def from_dict(cls: type, values: Mapping[str, Any] | None, where: str = "") -> Any:
    """Build dataclass ``cls`` from ``values``; unknown keys raise :class:`ConfigError`."""
    values = dict(values or {})
    names = [f.name for f in dataclasses.fields(cls)]
    where = where or cls.__name__
    check_keys(values, names, where)
    hints = typing.get_type_hints(cls)
    defaults = {f.name: f.default_factory for f in dataclasses.fields(cls) if f.default_factory is not dataclasses.MISSING}
    kwargs = {}
    for k, v in values.items():
        if k in defaults and isinstance(v, Mapping):
            v = _over_default(defaults[k](), v)
        kwargs[k] = _convert(hints.get(k), v, f"{where}.{k}")
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"invalid {where}: {exc}") from exc


def to_plain(obj: Any) -> Any:
    """Dataclasses, OmegaConf containers, mappings, tuples, numpy arrays and scalars ->
    nested dicts / lists of plain values (for writing resolved configs and JSON).

    >>> import numpy as np
    >>> to_plain({"a": (1, np.float32(2.5)), "b": np.eye(2, dtype=int)})
    {'a': [1, 2.5], 'b': [[1, 0], [0, 1]]}
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if type(obj).__module__.startswith("omegaconf"):
        from omegaconf import OmegaConf

        return to_plain(OmegaConf.to_container(obj, resolve=True))
    if isinstance(obj, Mapping):
        return {k: to_plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_plain(v) for v in obj]
    if hasattr(obj, "tolist"):
        return obj.tolist()
    return obj


_SCALARS = {int: "an integer", float: "a number", bool: "true or false", str: "a string"}


def _scalar_type(hint: Any) -> type | None:
    """``int`` for ``int`` / ``int | None`` (likewise float, bool, str); None otherwise."""
    if hint in _SCALARS:
        return hint
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        found = [a for a in typing.get_args(hint) if a in _SCALARS]
        return found[0] if len(found) == 1 else None
    return None


def drop_nulls(values: Any) -> Any:
    """Mappings with every ``None`` value removed, recursively: in a config file ``null``
    means "the dataclass default", so files can list every key without repeating defaults.

    >>> drop_nulls({"a": None, "b": {"c": None, "d": 1}, "e": [None, {"f": None}]})
    {'b': {'d': 1}, 'e': [None, {}]}
    """
    if isinstance(values, Mapping):
        return {k: drop_nulls(v) for k, v in values.items() if v is not None}
    if isinstance(values, (list, tuple)):
        return [drop_nulls(v) for v in values]
    return values


def check_types(obj: Any, where: str = "") -> None:
    """Raise :class:`ConfigError` naming the first scalar field of dataclass ``obj`` whose
    value does not have its declared type (``n="abc"`` for ``n: int``). ints pass for
    float fields; bools never pass for int or float fields.

    >>> @dataclasses.dataclass
    ... class C:
    ...     n: int = 1
    >>> check_types(C(n="abc"), "gen")  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ConfigError: gen.n must be an integer, got 'abc'
    """
    hints = typing.get_type_hints(type(obj))
    for f in dataclasses.fields(obj):
        want, val = _scalar_type(hints.get(f.name)), getattr(obj, f.name)
        if want is None or val is None:
            continue
        ok = isinstance(val, want) and not (want is not bool and isinstance(val, bool))
        if want is float and isinstance(val, int) and not isinstance(val, bool):
            ok = True
        if not ok:
            raise ConfigError(f"{where or type(obj).__name__}.{f.name} must be {_SCALARS[want]}, got {val!r}")
