"""One home for input validation: ``check_*`` functions and a mapping -> dataclass builder.

Every check returns the clean value or raises ``ConfigError`` (or the ``error`` class given)
whose message names where the value came from, e.g. ``lab.yaml: key 'robot.max_speed': expected a
number > 0, got -1``. ``where`` is the file (or "argument --x"); ``key`` the dotted key. Values
are shown through ``show`` so that a hostile input (a 200 MB string, a YAML alias bomb) never
makes a long message.

This module sits below every layer: it imports only ``errors``, the standard library and numpy.
"""

from __future__ import annotations

import dataclasses
import difflib
import errno
import math
import os
import reprlib
import types
import typing
from collections.abc import Iterable, Mapping
from enum import Enum
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from .errors import ConfigError, VirtualBordersError

T = TypeVar("T")
E = TypeVar("E", bound=Enum)
ErrorType = type[VirtualBordersError]

# Largest coordinate accepted anywhere (metres). A building is < 1 km; 1e6 m leaves room for UTM-
# like map origins and keeps every product of two coordinates far from float64 overflow.
MAX_COORDINATE_M = 1e6

_repr = reprlib.Repr()
_repr.maxstring = 60
_repr.maxother = 60
_repr.maxlist = 6
_repr.maxtuple = 6
_repr.maxdict = 6
_repr.maxlevel = 3


def show(value: object) -> str:
    """A short repr of ``value`` for messages (at most ~100 characters whatever its size)."""
    text = _repr.repr(value)
    return text if len(text) <= 100 else text[:97] + "..."


def _at(where: str, key: str) -> str:
    if not key:
        return where
    return f"{where}: key '{key}'" if where else f"key '{key}'"


def fail(where: str, key: str, expected: str, value: object, error: ErrorType = ConfigError) -> typing.NoReturn:
    """Raise ``error`` with the project's message shape: ``<where>: key '<key>': expected …, got …``."""
    raise error(f"{_at(where, key)}: expected {expected}, got {show(value)}")


def is_number(value: object) -> bool:
    """A real number that is not a bool (``true`` is not 1 here)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def check_number(
    value: object,
    where: str,
    key: str,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    exclusive_minimum: bool = False,
    exclusive_maximum: bool = False,
    error: ErrorType = ConfigError,
) -> float:
    """A finite number within the optional bounds, as float."""
    lo = "" if minimum is None else (f" > {minimum:g}" if exclusive_minimum else f" >= {minimum:g}")
    hi = "" if maximum is None else (f" < {maximum:g}" if exclusive_maximum else f" <= {maximum:g}")
    expected = f"a finite number{lo}{' and' if lo and hi else ''}{hi}"
    if not is_number(value):
        fail(where, key, expected, value, error)
    try:
        x = float(value)  # type: ignore[arg-type]
    except OverflowError:  # a Python int beyond float range
        fail(where, key, expected, value, error)
    if not math.isfinite(x):
        fail(where, key, expected, value, error)
    if minimum is not None and (x <= minimum if exclusive_minimum else x < minimum):
        fail(where, key, expected, value, error)
    if maximum is not None and (x >= maximum if exclusive_maximum else x > maximum):
        fail(where, key, expected, value, error)
    return x


def check_positive(value: object, where: str, key: str, error: ErrorType = ConfigError) -> float:
    """A finite number > 0."""
    return check_number(value, where, key, minimum=0.0, exclusive_minimum=True, error=error)


def check_int(
    value: object,
    where: str,
    key: str,
    *,
    minimum: int | None = None,
    maximum: int | None = None,
    error: ErrorType = ConfigError,
) -> int:
    """An integer (``true``/``false`` and ``1.0`` refused) within the optional inclusive bounds."""
    if minimum is not None and maximum is not None:
        expected = f"an integer in {minimum}..{maximum}"
    elif minimum is not None:
        expected = f"an integer >= {minimum}"
    elif maximum is not None:
        expected = f"an integer <= {maximum}"
    else:
        expected = "an integer"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        fail(where, key, expected, value, error)
    n = int(value)
    if (minimum is not None and n < minimum) or (maximum is not None and n > maximum):
        fail(where, key, expected, value, error)
    return n


def check_bool(value: object, where: str, key: str, error: ErrorType = ConfigError) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        fail(where, key, "true or false", value, error)
    return bool(value)


def check_str(value: object, where: str, key: str, *, nonempty: bool = False, error: ErrorType = ConfigError) -> str:
    if not isinstance(value, str) or (nonempty and not value.strip()):
        fail(where, key, "a non-empty string" if nonempty else "a string", value, error)
    return value


def check_one_of(value: object, choices: Iterable[str], where: str, key: str, error: ErrorType = ConfigError) -> str:
    """One of ``choices`` (exact, case-insensitive; returned as spelled in ``choices``)."""
    options = list(choices)
    if isinstance(value, str):
        for c in options:
            if value.strip().lower() == c.lower():
                return c
    fail(where, key, f"one of {', '.join(options)}", value, error)


def check_enum(cls: type[E], value: object, where: str, key: str, error: ErrorType = ConfigError) -> E:
    """A member of ``cls`` given as the member, its value or its name (case-insensitive)."""
    if isinstance(value, cls):
        return value
    if isinstance(value, str):
        v = value.strip().lower()
        for member in cls:
            if v in (str(member.value).lower(), member.name.lower()):
                return member
    fail(where, key, f"one of {', '.join(str(m.value) for m in cls)}", value, error)


def check_coordinate(value: object, where: str, key: str, error: ErrorType = ConfigError) -> float:
    """A coordinate in metres: finite and within ±MAX_COORDINATE_M."""
    return check_number(value, where, key, minimum=-MAX_COORDINATE_M, maximum=MAX_COORDINATE_M, error=error)


def check_points(
    value: object, where: str, key: str, *, min_points: int = 0, error: ErrorType = ConfigError
) -> np.ndarray:
    """A list of [x, y] points in metres (finite, within ±MAX_COORDINATE_M) as a float (N, 2) array."""
    expected = f"a list of at least {min_points} [x, y] points (m)" if min_points else "a list of [x, y] points (m)"
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) < min_points:
        fail(where, key, expected, value, error)
    out = np.empty((len(value), 2), dtype=np.float64)
    for i, p in enumerate(value):
        if not isinstance(p, (list, tuple)) or len(p) != 2:
            fail(where, f"{key}[{i}]", "a point [x, y]", p, error)
        out[i, 0] = check_coordinate(p[0], where, f"{key}[{i}][0]", error)
        out[i, 1] = check_coordinate(p[1], where, f"{key}[{i}][1]", error)
    return out


def check_mapping(
    value: object,
    where: str,
    key: str,
    known: Iterable[str] | None = None,
    required: Iterable[str] = (),
    error: ErrorType = ConfigError,
) -> dict[str, Any]:
    """A mapping with string keys; keys outside ``known`` are refused (with a did-you-mean hint and
    the known keys listed) and every key of ``required`` must be present. ``None`` is ``{}``."""
    if value is None:
        value = {}
    if not isinstance(value, Mapping):
        fail(where, key, "a mapping", value, error)
    prefix = f"{key}." if key else ""
    if known is not None:
        allowed = list(known)
        for k in value:
            if k not in allowed:
                close = difflib.get_close_matches(str(k), allowed, n=1, cutoff=0.6)
                hint = f" (did you mean '{prefix}{close[0]}'?)" if close else ""
                head = f"{where}: " if where else ""
                raise error(
                    f"{head}unknown key '{prefix}{show(k).strip(chr(39))}'{hint}; expected one of: {', '.join(allowed)}"
                )
    for k in required:
        if k not in value:
            raise error(f"{_at(where, prefix + k)}: expected a value, got no such key")
    return dict(value)


def check_readable_file(path: str | os.PathLike[str], what: str, error: ErrorType = ConfigError) -> Path:
    """``path`` as a Path if it names a regular file; else one line saying what is wrong: no such
    file, a symlink loop, a directory, permission denied."""
    p = Path(path).expanduser()
    try:
        st = os.stat(p)
    except OSError as exc:
        raise error(f"{p}: expected {what}, got {_os_reason(exc)}") from None
    import stat as _stat

    if _stat.S_ISDIR(st.st_mode):
        raise error(f"{p}: expected {what}, got a directory")
    if not _stat.S_ISREG(st.st_mode):
        raise error(f"{p}: expected {what}, got a special file (not a regular file)")
    if not os.access(p, os.R_OK):
        raise error(f"{p}: expected {what}, got a file without read permission")
    return p


def read_limited(path: Path, what: str, limit: int, error: ErrorType = ConfigError) -> bytes:
    """The bytes of a file checked by ``check_readable_file``, refusing one larger than ``limit``
    (read at most ``limit + 1`` bytes, so a growing or endless file cannot exhaust memory)."""
    try:
        with open(path, "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise error(f"{path}: expected {what}, got {_os_reason(exc)}") from None
    if len(data) > limit:
        raise error(f"{path}: expected {what} of at most {_size(limit)}, got a larger file")
    return data


def _size(n: int) -> str:
    return f"{n / 2**20:g} MB" if n >= 2**20 else f"{n} bytes"


def _os_reason(exc: OSError) -> str:
    """An OSError in a few words; a symlink loop says so (``stat`` alone would read as missing)."""
    if exc.errno == errno.ELOOP:
        return "a symlink loop"
    if exc.errno == errno.ENOENT:
        return "no such file"
    if exc.errno == errno.ENOTDIR:
        return "a path through something that is not a folder"
    if exc.errno == errno.EACCES:
        return "permission denied"
    if exc.errno == errno.ENAMETOOLONG:
        return "a file name too long"
    return exc.strerror or type(exc).__name__


def os_reason(exc: OSError) -> str:
    """Public spelling of the OSError-in-a-few-words rule, for writers and other readers."""
    return _os_reason(exc)


def resolve_path(path: str | os.PathLike[str], what: str = "a path", error: ErrorType = ConfigError) -> Path:
    """``Path.resolve()`` that reports a symlink loop in one line (Python < 3.13 raises
    RuntimeError, later ones OSError)."""
    p = Path(path)
    try:
        return p.resolve()
    except (RuntimeError, OSError):
        raise error(f"{p}: expected {what}, got a symlink loop") from None


# ----------------------------------------------------------------------------- the builder


def build_dataclass(cls: type[T], data: object, where: str, key: str, error: ErrorType = ConfigError) -> T:
    """``cls(**data)`` with every value checked against the field's type hint: bool, int (not
    bool), float (finite), str, Enum (by value or name), nested dataclasses, ``tuple[X, ...]``,
    ``X | None``. Missing keys take the field defaults; unknown keys are refused listing the
    known ones. Errors raised by ``cls`` itself (its ``__post_init__`` rules) get ``where`` and
    ``key`` prefixed."""
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise TypeError(f"build_dataclass: {cls!r} is not a dataclass")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    required = [
        n for n, f in fields.items() if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    ]
    doc = check_mapping(data, where, key, known=fields, required=required, error=error)
    hints = typing.get_type_hints(cls)
    prefix = f"{key}." if key else ""
    kwargs = {name: _convert(hints[name], value, where, prefix + name, error) for name, value in doc.items()}
    try:
        return cls(**kwargs)
    except VirtualBordersError as exc:
        msg = str(exc)
        head = _at(where, key)
        raise type(exc)(msg if head and msg.startswith(head) else f"{head}: {msg}" if head else msg) from None
    except (TypeError, ValueError) as exc:
        raise error(f"{_at(where, key)}: {exc}") from None


def _convert(hint: Any, value: Any, where: str, key: str, error: ErrorType) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        first: VirtualBordersError | None = None
        for a in (a for a in args if a is not type(None)):
            try:
                return _convert(a, value, where, key, error)
            except VirtualBordersError as exc:
                first = first or exc
        if first is not None:
            raise first
        fail(where, key, "a value", value, error)
    if hint is Any or hint is object:
        return value
    if hint is bool:
        return check_bool(value, where, key, error)
    if hint is int:
        return check_int(value, where, key, error=error)
    if hint is float:
        return check_number(value, where, key, error=error)
    if hint is str:
        return check_str(value, where, key, error=error)
    if isinstance(hint, type) and issubclass(hint, Enum):
        return check_enum(hint, value, where, key, error)
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return build_dataclass(hint, value, where, key, error)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            fail(where, key, "a list", value, error)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, where, f"{key}[{i}]", error) for i, v in enumerate(value))
        if args:
            if len(value) != len(args):
                fail(where, key, f"a list of {len(args)} values", value, error)
            return tuple(_convert(a, v, where, f"{key}[{i}]", error) for i, (a, v) in enumerate(zip(args, value)))
        return tuple(value)
    if origin is dict or hint is dict:
        return check_mapping(value, where, key, error=error)
    return value
