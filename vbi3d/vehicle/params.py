"""Frozen parameter dataclasses <-> TOML tables, one key per field.

A template declares its parameters as a frozen dataclass whose field names are the keys of the
``[parameters]`` table of a model file (units in the key: ``_kg``, ``_m``, ``_N_m``...).
:func:`read_params` reads such a table through :class:`vbi3d.config.Table`, so a wrong type, a
negative mass or an unknown key is an :class:`~vbi3d.config.InputError` naming the file and key.

Field metadata understood here:

* ``signed=True``: the value may be negative (heights); otherwise numbers must be >= 0;
* ``positive=True``: the value must be > 0;
* ``length=n``: an array of exactly n numbers;
* ``choices=(...)``: the allowed strings.
"""

from __future__ import annotations

import dataclasses
import functools
import types
import typing
from typing import Any

from vbi3d.config import REQUIRED, Table

__all__ = ["param", "read_params", "describe_params"]


def param(default: Any = dataclasses.MISSING, *, doc: str = "", signed: bool = False,
          positive: bool = False, length: int | None = None,
          choices: tuple[str, ...] | None = None) -> Any:
    """A dataclass field with the metadata used by :func:`read_params`."""
    meta = {"doc": doc, "signed": signed, "positive": positive, "length": length,
            "choices": choices}
    if isinstance(default, list):
        return dataclasses.field(default_factory=lambda: tuple(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _base(tp: Any) -> tuple[Any, bool]:
    """(underlying type, optional?) of an annotation such as ``float | None``."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return args[0], True
    return tp, False


@functools.lru_cache(maxsize=64)
def _hints(cls: type) -> dict:
    return typing.get_type_hints(cls)  # (resolving the annotations costs more than the reading)


def read_params(cls: type, table: Table) -> Any:
    """An instance of the frozen dataclass ``cls`` from ``table`` (unknown keys refused)."""
    hints = _hints(cls)
    values = {}
    for f in dataclasses.fields(cls):
        tp, _optional = _base(hints[f.name])
        meta = f.metadata
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
            default = f.default_factory()  # type: ignore[misc]
        else:
            default = REQUIRED
        nonneg = not meta.get("signed", False)
        positive = meta.get("positive", False)
        origin = typing.get_origin(tp)
        if tp is float:
            v = table.float(f.name, default, positive=positive, nonnegative=nonneg and not positive)
        elif tp is int:
            v = table.int(f.name, default, positive=positive)
        elif tp is bool:
            v = table.bool(f.name, default)
        elif tp is str:
            choices = meta.get("choices")
            v = table.str(f.name, default, choices=choices)
        elif origin is tuple:
            v = table.floats(f.name, default, positive=positive,
                             nonnegative=nonneg and not positive, length=meta.get("length"))
            v = None if v is None else tuple(v)
        else:  # pragma: no cover - a template author's mistake
            raise TypeError(f"{cls.__name__}.{f.name}: unsupported parameter type {tp}")
        values[f.name] = v
    table.finish()
    return cls(**values)


def describe_params(cls: type) -> list[tuple[str, str, str]]:
    """(key, default, doc) for each parameter of ``cls`` (for docs and ``models show``)."""
    out = []
    for f in dataclasses.fields(cls):
        if f.default is not dataclasses.MISSING:
            default = repr(f.default)
        elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
            default = repr(f.default_factory())  # type: ignore[misc]
        else:
            default = "required"
        out.append((f.name, default, f.metadata.get("doc", "")))
    return out
