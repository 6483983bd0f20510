"""Reading and validating TOML input (scenarios and model files).

Every value read from a file goes through a :class:`Table`, which knows the file it came from and
the key path that leads to it, so an error can say exactly where the bad value is and what was
expected.  A table remembers which keys were read; :meth:`Table.finish` refuses the keys nobody
asked for (a typo such as ``speed_kph`` must not be silently ignored).

Example
-------
>>> t = Table({"spans_m": [32.0, 32.0]}, source="bridge.toml", path="bridge.beam")
>>> t.floats("spans_m", positive=True)
[32.0, 32.0]
>>> t.finish()
"""

from __future__ import annotations

import copy
import difflib
import math
import sys
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from vbi3d import schema as _schema
from vbi3d.schema import REQUIRED, Computed

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = ["InputError", "InputWarning", "Table", "load_toml", "read_text", "check_finite",
           "check_name", "did_you_mean", "warn", "finite_float", "positive_float", "positive_int",
           "REQUIRED", "FROM_SCHEMA"]


class InputError(ValueError):
    """Invalid user input: names the file, the key and what was expected."""

    def __init__(self, source: str, path: str, message: str):
        self.source = source
        self.path = path
        where = f"{source}: " if source else ""
        key = f"[{path}] " if path else ""
        super().__init__(f"{where}{key}{message}")


class InputWarning(UserWarning):
    """Input that is valid but absurd (damping >= 1, a very coarse time step...): it says why."""


def warn(source: str, path: str, message: str) -> None:
    """Warn about a valid but suspicious value, located like an :class:`InputError`."""
    warnings.warn(InputWarning(str(InputError(source, path, message))), stacklevel=3)


def did_you_mean(word: str, known: Iterable[str]) -> str:
    """``' (did you mean "speed_kmh"?)'`` for the closest known key, or ``""``."""
    close = _closest(word, list(known))
    return f' (did you mean "{close[0]}"?)' if close else ""


def _closest(word: str, candidates: list[str]) -> list[str]:
    """The likeliest misspelling of ``word`` among ``candidates`` (or the other way round):
    the same letters in another case or order first (``E_pa``, ``E_aP`` for ``E_Pa``, not
    ``G_Pa``), then the closest by difflib."""
    for same in (lambda k: k.lower() == word.lower(),
                 lambda k: sorted(k.lower()) == sorted(word.lower())):
        hits = [k for k in candidates if same(k)]
        if hits:
            return hits[:1]
    return difflib.get_close_matches(word, candidates, n=1, cutoff=0.6)


def check_finite(source: str, path: str, name: str, values) -> None:
    """Refuse NaN or infinity in an array read from a file, naming the first bad item."""
    import numpy as np

    arr = np.asarray(values)
    if arr.dtype.kind not in "fc" or arr.size == 0:
        return
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = np.unravel_index(int(np.flatnonzero(bad)[0]), arr.shape)
        at = ", ".join(map(str, idx))
        raise InputError(source, path, f"{name}[{at}] is {float(arr[idx])!r}: expected finite "
                                       f"numbers ({int(bad.sum())} of {arr.size} are not)")


_UNSAFE = set('/\\:*?"<>|')


def check_name(source: str, path: str, key: str, name: str, what: str = "name") -> str:
    """A name that becomes part of a file or HDF5 path: non-empty, no separators or controls."""
    if not isinstance(name, str) or not name.strip():
        raise InputError(source, path, f'key "{key}": the {what} is empty')
    bad = sorted({c for c in name if c in _UNSAFE or ord(c) < 32})
    if bad or name in (".", ".."):
        shown = "".join(bad) or name
        raise InputError(source, path, f'key "{key}": {what} {name!r} is not path-safe '
                                       f"({shown!r}): use letters, digits, '-', '_' and '.'")
    return name


def finite_float(text: str) -> float:
    """An argparse type: a finite number (``inf`` and ``nan`` refused in one line)."""
    import argparse

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """An argparse type: a finite number > 0."""
    import argparse

    value = finite_float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1."""
    import argparse

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return value


def read_text(path: str | Path, what: str = "file") -> str:
    """The text of a UTF-8 file (a BOM is dropped); anything else is an :class:`InputError`."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError(str(path), "", f"{what} not found") from None
    except IsADirectoryError:
        raise InputError(str(path), "", f"is a directory, expected a {what}") from None
    except OSError as exc:
        raise InputError(str(path), "", f"cannot read the {what}: {exc.strerror}") from None
    return _decode(raw, str(path))


def _decode(raw: bytes, source: str) -> str:
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise InputError(source, "", f"line {line}: byte 0x{raw[exc.start]:02x} is not UTF-8 "
                                     "text (save the file as UTF-8)") from None




class _FromSchema:
    def __repr__(self) -> str:
        return "FROM_SCHEMA"


FROM_SCHEMA: Any = _FromSchema()
"""A getter's default for a default or bound not given by the reader: the schema's
(:mod:`vbi3d.schema`), else none (a required key, no bound)."""

_NO_BOUND = {"positive": False, "nonnegative": False, "minimum": None, "maximum": None,
             "choices": None, "length": None}


_PARSED: dict = {}  # (path, mtime, size) -> parsed TOML: model files are read once per car


def load_toml(path: str | Path) -> dict:
    """Read a TOML file; a syntax error becomes an :class:`InputError` naming the file.  The
    parsed file is kept while the file is unchanged (a copy is returned: callers may edit it)."""
    path = Path(path)
    if path.is_dir():
        raise InputError(str(path), "", "is a directory, expected a TOML file")
    if not path.is_file():
        raise InputError(str(path), "", "file not found")
    st = path.stat()
    key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    if key not in _PARSED:
        text = read_text(path, "TOML file")
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InputError(str(path), "", f"not valid TOML: {exc}") from None
        if len(_PARSED) >= 64:
            _PARSED.clear()
        _PARSED[key] = data
    return copy.deepcopy(_PARSED[key])


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int | float):
        return "number"
    if isinstance(value, str):
        return "string"
    if isinstance(value, list):
        return "array"
    if isinstance(value, dict):
        return "table"
    return type(value).__name__


class Table:
    """A TOML table with its origin, read through typed getters.

    Parameters
    ----------
    data : dict
        The parsed table.
    source : str
        File name (or a label such as ``"<dict>"``) used in error messages.
    path : str
        Dotted key path of this table inside the file, e.g. ``"bridge.beam"``.
    """

    observer: Any = None
    """A callable ``observer(table, key, getter, default, bounds)`` told of every table made
    (``key`` None) and every key read, with the default and bounds in force (tests record what
    the readers read through it)."""

    def __init__(self, data: dict | None, source: str = "<input>", path: str = "",
                 schema: str | None = None):
        if data is not None and not isinstance(data, dict):
            raise InputError(source, path, f"expected a table, got {_type_name(data)}")
        self.data = dict(data or {})
        self.source = source
        self.path = path
        self._used: set[str] = set()
        if schema is not None and ":" not in schema:  # a file kind: the path says the table
            schema = _schema.resolve(schema, path) or f"{schema}:?{path}"
        self.schema = schema
        """Schema path of this table (``"scenario:bridge.beam"``), or None (no schema)."""
        if Table.observer is not None:
            Table.observer(self, None, "table", None, {})

    def with_schema(self, schema: str) -> Table:
        """This table, read against schema path ``schema`` unless it has one already (a
        reader's entry point called with a plain Table); returns the table itself."""
        if self.schema is None:
            self.schema = schema
        return self

    # -- plumbing ----------------------------------------------------------------------------
    def error(self, key: str | None, message: str) -> InputError:
        """An :class:`InputError` located at ``key`` of this table."""
        if key is None:
            return InputError(self.source, self.path, message)
        return InputError(self.source, self.path, f'key "{key}": {message}')

    def __contains__(self, key: str) -> bool:
        return key in self.data

    def keys(self) -> Iterable[str]:
        return self.data.keys()

    def _spec(self):
        return None if self.schema is None else _schema.spec(self.schema)

    def _resolve(self, key: str, getter: str, default: Any, bounds: dict) -> Any:
        """The default and bounds in force: the reader's, else the schema's (a default the
        schema says is computed, or a bound the reader works out, must come from the reader)."""
        spec = self._spec()
        k = spec.key(key) if spec is not None else None
        if default is FROM_SCHEMA:
            default = REQUIRED if k is None or isinstance(k.default, Computed) else k.default
            if isinstance(default, list | dict):
                default = type(default)(default)
        for name, value in bounds.items():
            if value is FROM_SCHEMA:
                bounds[name] = (getattr(k, name) if k is not None and name not in k.context
                                else _NO_BOUND[name])
        if Table.observer is not None:
            Table.observer(self, key, getter, default, dict(bounds))
        return default

    def _raw(self, key: str, default: Any) -> Any:
        self._used.add(key)
        if key not in self.data:
            if default is REQUIRED:
                # a misspelt key is the likely cause: name it rather than the missing one
                unread = [k for k in self.data if k not in self._used]
                close = _closest(key, unread)
                if close:
                    raise self.error(close[0], f'unknown key (did you mean "{key}"?)')
                raise self.error(key, "is required but missing")
            return default
        return self.data[key]

    def finish(self, known: Iterable[str] = ()) -> None:
        """Raise if the table holds keys that no getter asked for, or that the schema does not
        list for this table (:mod:`vbi3d.schema`).

        ``known`` adds keys that are valid here but were not read on this path (the keys of
        another ``kind``), so the "did you mean" hint can offer them too; the schema's keys are
        offered as well."""
        spec = self._spec()
        unknown = set(self.data) - self._used
        valid = set(known)
        if spec is not None and not spec.open:
            unknown |= set(self.data) - spec.names
            valid |= spec.names
        if unknown:
            word = sorted(unknown)[0]
            hint = did_you_mean(word, sorted((self._used | valid) - unknown))
            listed = ", ".join(sorted(self._used | set(known)))
            raise self.error(word, f"unknown key{hint} (keys read here: {listed or 'none'})")

    def check_keys(self, known: Iterable[str]) -> None:
        """Refuse at once a key that is not in ``known`` (for tables whose later reading
        depends on which keys are present, so a misspelt key is named, not the key it hides)."""
        known = list(known)
        for key in self.data:
            if key not in known:
                raise self.error(key, f"unknown key{did_you_mean(key, known)} (keys here: "
                                      f"{', '.join(known)})")

    def warn(self, key: str | None, message: str) -> None:
        """A :class:`InputWarning` located at ``key`` of this table."""
        warnings.warn(InputWarning(str(self.error(key, message))), stacklevel=3)

    # -- scalars -----------------------------------------------------------------------------
    # A default or bound left out is the schema's (FROM_SCHEMA); every number must be finite.
    def float(
        self,
        key: str,
        default: Any = FROM_SCHEMA,
        *,
        positive: bool = FROM_SCHEMA,
        nonnegative: bool = FROM_SCHEMA,
        minimum: float | None = FROM_SCHEMA,
        maximum: float | None = FROM_SCHEMA,
    ) -> float:
        b = {"positive": positive, "nonnegative": nonnegative, "minimum": minimum,
             "maximum": maximum}
        default = self._resolve(key, "float", default, b)
        value = self._raw(key, default)
        if value is None or (value is default and default is not REQUIRED):
            return value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(key, f"expected a number, got {_type_name(value)} {value!r}")
        value = self._to_float(key, value)
        self._check_range(key, value, b["positive"], b["nonnegative"], b["minimum"],
                          b["maximum"])
        return value

    def int(
        self,
        key: str,
        default: Any = FROM_SCHEMA,
        *,
        positive: bool = FROM_SCHEMA,
        minimum: int | None = FROM_SCHEMA,
        maximum: int | None = FROM_SCHEMA,
    ) -> int:
        b = {"positive": positive, "minimum": minimum, "maximum": maximum}
        default = self._resolve(key, "int", default, b)
        value = self._raw(key, default)
        if value is None or (value is default and default is not REQUIRED):
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"expected an integer, got {_type_name(value)} {value!r}")
        self._check_range(key, value, b["positive"], False, b["minimum"], b["maximum"])
        return int(value)

    def bool(self, key: str, default: Any = FROM_SCHEMA) -> bool:
        default = self._resolve(key, "bool", default, {})
        value = self._raw(key, default)
        if value is default and default is not REQUIRED:
            return value
        if not isinstance(value, bool):
            raise self.error(key, f"expected true or false, got {value!r}")
        return value

    def str(self, key: str, default: Any = FROM_SCHEMA, *,
            choices: Sequence[str] | None = FROM_SCHEMA) -> str:
        b = {"choices": choices}
        default = self._resolve(key, "str", default, b)
        choices = b["choices"]
        value = self._raw(key, default)
        if value is None or (value is default and default is not REQUIRED):
            return value
        if not isinstance(value, str):
            raise self.error(key, f"expected a string, got {_type_name(value)} {value!r}")
        if choices is not None and value not in choices:
            raise self.error(key, f"{value!r} is not one of {', '.join(map(repr, choices))}")
        return value

    def path_(self, key: str, default: Any = FROM_SCHEMA) -> Path:
        """A file path, relative to the directory of the file this table came from."""
        value = self.str(key, default)
        if value is None or not isinstance(value, str):
            return value
        p = Path(value)
        if not p.is_absolute() and self.source and Path(self.source).exists():
            p = Path(self.source).resolve().parent / p
        return p

    # -- arrays ------------------------------------------------------------------------------
    def floats(
        self,
        key: str,
        default: Any = FROM_SCHEMA,
        *,
        positive: bool = FROM_SCHEMA,
        nonnegative: bool = FROM_SCHEMA,
        length: int | None = FROM_SCHEMA,
        nonempty: bool = True,
    ) -> list[float]:
        b = {"positive": positive, "nonnegative": nonnegative, "length": length}
        default = self._resolve(key, "floats", default, b)
        value = self._raw(key, default)
        if value is None or (value is default and default is not REQUIRED):
            return value
        if isinstance(value, int | float) and not isinstance(value, bool):
            value = [value]
        if not isinstance(value, list):
            raise self.error(key, f"expected an array of numbers, got {_type_name(value)}")
        out = []
        for i, v in enumerate(value):
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise self.error(key, f"item {i}: expected a number, got {_type_name(v)} {v!r}")
            v = self._to_float(f"{key}[{i}]", v)
            self._check_range(f"{key}[{i}]", v, b["positive"], b["nonnegative"], None, None)
            out.append(v)
        if nonempty and not out:
            raise self.error(key, "expected at least one value")
        if b["length"] is not None and len(out) != b["length"]:
            raise self.error(key, f"expected {b['length']} values, got {len(out)}")
        return out

    def strs(self, key: str, default: Any = FROM_SCHEMA) -> list[str]:
        default = self._resolve(key, "strs", default, {})
        value = self._raw(key, default)
        if value is default and default is not REQUIRED:
            return value
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.error(key, "expected an array of strings")
        return list(value)

    # -- nested tables -----------------------------------------------------------------------
    def table(self, key: str, default: Any = REQUIRED) -> Table:
        """Sub-table ``key``; with a default of ``{}`` a missing table reads as empty."""
        self._resolve(key, "table", default, {})
        value = self._raw(key, default)
        if value is None:
            return None
        child = f"{self.path}.{key}" if self.path else key
        if not isinstance(value, dict):
            raise self.error(key, f"expected a table, got {_type_name(value)}")
        return Table(value, self.source, child, schema=self._child(key, False))

    def tables(self, key: str, default: Any = REQUIRED) -> list[Table]:
        """Array of tables ``[[key]]``; items are labelled ``key #1``, ``key #2``..."""
        self._resolve(key, "tables", default, {})
        value = self._raw(key, default)
        if value is None:
            return []
        if isinstance(value, dict):
            value = [value]
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(key, "expected an array of tables")
        base = f"{self.path}.{key}" if self.path else key
        schema = self._child(key, True)
        return [Table(v, self.source, f"{base} #{i + 1}", schema=schema)
                for i, v in enumerate(value)]

    def _child(self, key: str, array: bool) -> str | None:
        if self.schema is None:
            return None
        return _schema.child(self.schema, key, array) or f"{self.schema}.?{key}"

    def any(self, key: str, default: Any = REQUIRED) -> Any:
        """The raw value (for values whose type depends on their content)."""
        self._resolve(key, "any", default, {})
        return self._raw(key, default)

    # -- helpers -----------------------------------------------------------------------------
    def _to_float(self, key, value) -> float:
        try:
            return float(value)
        except OverflowError:
            raise self.error(key, f"the integer {str(value)[:20]}... is beyond the range of "
                                  "a floating-point number") from None

    def _check_range(self, key, value, positive, nonnegative, minimum, maximum):
        if isinstance(value, int) and abs(value) > 2**53:
            raise self.error(key, f"the integer {str(value)[:20]}{'...' * (len(str(value)) > 20)}"
                                  " is beyond the range this key allows (at most 2**53)")
        if not math.isfinite(value):
            raise self.error(key, f"expected a finite number, got {value!r}")
        if positive and not value > 0:
            raise self.error(key, f"must be positive, got {value!r}")
        if nonnegative and value < 0:
            raise self.error(key, f"must be zero or positive, got {value!r}")
        if minimum is not None and value < minimum:
            raise self.error(key, f"must be >= {minimum}, got {value!r}")
        if maximum is not None and value > maximum:
            raise self.error(key, f"must be <= {maximum}, got {value!r}")
