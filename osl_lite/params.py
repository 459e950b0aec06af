"""Typed, bounded parameters in frozen dataclasses, and validated TOML-style overrides.

A parameter is declared with `param(default, unit, lo, hi, source)`. Every frozen
dataclass built from `Params` checks its bounds on construction, so an out-of-range
value can never exist. `override(obj, mapping)` applies a nested mapping (as read from
a TOML file): each value is converted by its field's type hint (a section, a number, a
list of poses, a list of tables, ...), and any error names the key as the user wrote it,
with its full path (`scenario.fans[0].x_m`), and says what is valid.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import re
import types
import typing
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

T = TypeVar("T")

_MAX_SHOWN = 40  # characters of a rejected value quoted in a message


class ConfigError(ValueError):
    """A configuration value or key is wrong; the message names the key and what is valid."""


def param(
    default: Any, unit: str = "", lo: float | None = None, hi: float | None = None, source: str = ""
) -> Any:
    """A dataclass field with its unit, inclusive bounds and where the value comes from."""
    return dataclasses.field(
        default=default, metadata={"unit": unit, "lo": lo, "hi": hi, "source": source}
    )


class Params:
    """Mixin for frozen dataclasses: bounds are checked in __post_init__."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            check_value(f, getattr(self, f.name), f.name)


def show(value: Any) -> str:
    """`repr(value)`, cut short: a 400-digit integer is not quoted whole in a message."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        digits = math.floor(value.bit_length() * math.log10(2)) + 1  # within one
        return f"an integer of about {digits} digits"
    text = repr(value)
    return text if len(text) <= _MAX_SHOWN else f"{text[: _MAX_SHOWN - 3]}..."


def key_text(key: str) -> str:
    """A key as it is written in TOML: bare, or quoted (and escaped) when it must be."""
    if re.fullmatch(r"[A-Za-z0-9_-]+", key):
        return key
    return json.dumps(key, ensure_ascii=not key.isprintable())


def _bounds(f: dataclasses.Field) -> str:
    """'[lo, hi] unit' of a bounded field."""
    lo, hi, unit = f.metadata.get("lo"), f.metadata.get("hi"), f.metadata.get("unit", "")
    return f"[{lo}, {hi}] {unit}".rstrip()


def _valid_range(f: dataclasses.Field) -> str:
    """' in [lo, hi] unit', or '' for an unbounded field."""
    if f.metadata.get("lo") is None and f.metadata.get("hi") is None:
        return ""
    return f" in {_bounds(f)}"


def check_value(f: dataclasses.Field, value: Any, key: str) -> None:
    """Raise ConfigError unless `value` lies within the field's bounds (if it has any)."""
    lo, hi = f.metadata.get("lo"), f.metadata.get("hi")
    if lo is None and hi is None:
        return
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{key}: expected a number{_valid_range(f)}, got {show(value)}")
    finite = isinstance(value, int) or math.isfinite(value)  # an int is finite, however long
    if not finite or (lo is not None and value < lo) or (hi is not None and value > hi):
        raise ConfigError(f"{key} = {show(value)} is out of range: valid is {_bounds(f)}")


def override(obj: T, mapping: Any, prefix: str = "") -> T:
    """Return a copy of the frozen dataclass `obj` with `mapping` applied, recursively.

    Raises ConfigError naming the full key (`prefix` + key, lists indexed as `[i]`) for
    an unknown key, a wrong type, a wrong shape or an out-of-range value.
    """
    section = prefix.rstrip(".")
    if not isinstance(mapping, dict):
        raise ConfigError(f"'{section}' is a section: give it as a [{section}] table")
    fields = {f.name: f for f in dataclasses.fields(obj)}  # type: ignore[arg-type]
    hints = _hints(type(obj))
    changes: dict[str, Any] = {}
    for key, value in mapping.items():
        dotted = f"{prefix}{key_text(key)}"
        if key not in fields:
            valid = ", ".join(sorted(fields))
            raise ConfigError(f"unknown key '{dotted}': valid keys here are {valid}")
        current = getattr(obj, key)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, dict):
                raise ConfigError(f"'{dotted}' is a section: give it as a [{dotted}] table")
            changes[key] = override(current, value, dotted + ".")
            continue
        changes[key] = _convert(value, hints[key], dotted, fields[key])
    return _build(lambda: dataclasses.replace(obj, **changes), fields, section)  # type: ignore[type-var]


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _build(make: Callable[[], T], fields: dict[str, Any], section: str) -> T:
    """`make()`, its own checks (`__post_init__`) reported under the section's key."""
    try:
        return make()
    except (ValueError, TypeError, OverflowError) as exc:  # ConfigError is a ValueError
        message = str(exc)
        # 'name = ...', 'name: ...', 'name[i] ...': the message starts with a field's key
        named = re.match(r"([A-Za-z_]\w*)(?= =|:|\[)", message)
        if section and named and named.group(1) in fields:
            raise ConfigError(f"{section}.{message}") from None
        raise ConfigError(f"{section}: {message}" if section else message) from None


def _describe(hint: Any) -> str:
    """What a value of this type hint looks like in a TOML file."""
    hint = _without_none(hint)
    if hint is bool:
        return "true or false"
    if hint is int:
        return "an integer"
    if hint is float:
        return "a number"
    if hint is str:
        return "a string"
    if dataclasses.is_dataclass(hint):
        names = ", ".join(f.name for f in dataclasses.fields(hint))
        if _positional(hint):
            return f"[{names}] or a table of them"
        return f"a table of {names}"
    args = typing.get_args(hint)
    if typing.get_origin(hint) is tuple and len(args) == 2 and args[1] is Ellipsis:
        return f"a list of {_describe(args[0])}"
    if typing.get_origin(hint) is tuple:
        return f"a list of {len(args)} values [{', '.join(_describe(a) for a in args)}]"
    return getattr(hint, "__name__", str(hint))


def _without_none(hint: Any) -> Any:
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        rest = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(rest) == 1:
            return rest[0]
    return hint


def _positional(cls: type) -> bool:
    """A record of plain numbers with no defaults (Pose, Box): may be written as a list."""
    fields = dataclasses.fields(cls)
    hints = _hints(cls)
    return all(
        f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        for f in fields
    ) and all(hints[f.name] is float for f in fields)


def _convert(value: Any, hint: Any, key: str, f: dataclasses.Field | None = None) -> Any:
    """`value` as read from TOML, converted to the type `hint`; ConfigError naming `key`."""
    hint = _without_none(hint)
    valid = _valid_range(f) if f is not None else ""
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: expected true or false, got {show(value)}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key}: expected an integer{valid}, got {show(value)}")
        if f is not None:
            check_value(f, value, key)
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key}: expected a number{valid}, got {show(value)}")
        try:
            number = float(value)
        except OverflowError:  # an integer of hundreds of digits
            raise ConfigError(
                f"{key} = {show(value)} is too large for a number: expected a number{valid}"
            ) from None
        if not math.isfinite(number):
            raise ConfigError(
                f"{key} = {show(value)} is not a finite number: expected a number{valid}"
            )
        if f is not None:
            check_value(f, number, key)
        return number
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected a string, got {show(value)}")
        return value
    if dataclasses.is_dataclass(hint):
        return _record(value, hint, key)
    if typing.get_origin(hint) is tuple:
        return _sequence(value, hint, key)
    raise ConfigError(f"{key}: cannot be set from a file (its type is {_describe(hint)})")


def _sequence(value: Any, hint: Any, key: str) -> tuple:
    args = typing.get_args(hint)
    if not isinstance(value, list):
        raise ConfigError(f"{key}: expected {_describe(hint)}, got {show(value)}")
    if len(args) == 2 and args[1] is Ellipsis:
        element_hints = [args[0]] * len(value)
    else:
        element_hints = list(args)
        if len(value) != len(args):
            raise ConfigError(
                f"{key}: expected {_describe(hint)}, got {len(value)} values: {show(value)}"
            )
    return tuple(
        _convert(item, item_hint, f"{key}[{i}]")
        for i, (item, item_hint) in enumerate(zip(value, element_hints, strict=True))
    )


def _record(value: Any, cls: type, key: str) -> Any:
    """A dataclass from a table (fields by name) or, for a plain record, a list."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = _hints(cls)
    if isinstance(value, list) and _positional(cls):
        if len(value) != len(fields):
            raise ConfigError(f"{key}: expected {_describe(cls)}, got {show(value)}")
        values = {
            name: _convert(item, hints[name], f"{key}[{i}] ({name})", fields[name])
            for i, (name, item) in enumerate(zip(fields, value, strict=True))
        }
        return _build(lambda: cls(**values), fields, key)
    if not isinstance(value, dict):
        raise ConfigError(f"{key}: expected {_describe(cls)}, got {show(value)}")
    missing = [
        name
        for name, f in fields.items()
        if name not in value
        and f.default is dataclasses.MISSING
        and f.default_factory is dataclasses.MISSING
    ]
    if missing:
        raise ConfigError(f"{key}: missing {', '.join(missing)} (expected {_describe(cls)})")
    if not _positional(cls) and all(
        f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
        for f in fields.values()
    ):
        return override(cls(), value, key + ".")  # every field has a default: start there
    values = {}
    for name, item in value.items():
        if name not in fields:
            valid = ", ".join(fields)
            raise ConfigError(f"unknown key '{key}.{key_text(name)}': valid keys here are {valid}")
        values[name] = _convert(item, hints[name], f"{key}.{name}", fields[name])
    return _build(lambda: cls(**values), fields, key)


# ------------------------------------------------------------- the docs' reference table
def reference_rows(prefix: str, obj: Any) -> Iterator[str]:
    """One Markdown row per parameter of `obj` and of its sections, keys under `prefix`:
    `| key | default | unit | bounds | source |` (docs/configuration.md)."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if f.name in ("id", "description"):
            continue
        if dataclasses.is_dataclass(value) and not isinstance(value, tuple):
            yield from reference_rows(f"{prefix}{f.name}.", value)
            continue
        meta = f.metadata
        lo, hi = meta.get("lo"), meta.get("hi")
        bounds = "-" if lo is None and hi is None else f"[{lo}, {hi}]"
        yield (
            f"| `{prefix}{f.name}` | {_cell(_default_text(value))} "
            f"| {_cell(meta.get('unit', '')) or '-'} "
            f"| {bounds} | {_cell(meta.get('source', '')) or '-'} |"
        )


def _cell(text: str) -> str:
    """Text for a Markdown table cell: its bars escaped."""
    return text.replace("|", "\\|")


def _default_text(value: Any) -> str:
    """A default as TOML would write it; a long or nested list by its length."""
    if isinstance(value, bool):
        return str(value).lower()
    if value is None:
        return "unset"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, tuple) and (
        len(value) > 3 or any(dataclasses.is_dataclass(v) for v in value)
    ):
        return f"{len(value)} items (per scenario)"
    if isinstance(value, tuple):
        return "[" + ", ".join(_default_text(v) for v in value) + "]"
    if dataclasses.is_dataclass(value):
        return type(value).__name__
    return repr(value)
