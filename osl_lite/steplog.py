"""The per-step CSV log: one row per control step, flushed as it goes.

When it reaches the file: the header at once (flushed when the log is opened), then each
row within FLUSH_PERIOD_S = 0.5 s of wall time: a write flushes the file when the last
flush is that old, and `close()` flushes the rest. A run killed without warning (SIGKILL,
power) loses at most the rows of its last 0.5 s, plus the step in progress, 5 rows at
10 Hz; a signal or a fault loses none.

The columns are derived from the fields of what the step decided (controller.Decision),
so the log explains every decision and a new field cannot be left out of it:

| column(s)                         | from                                             |
|-----------------------------------|--------------------------------------------------|
| t, x, y, heading                  | Percept.t_s [s]; Percept.pose: x, y [m], yaw [rad] |
| behaviour, behaviour_id           | the row the arbiter chose: name, permanent id    |
| one per field of Flags            | what the guards read, 1 = true (all of them)     |
| one per other field of Percept    | what Perception sensed                           |
| one per other field of Plan       | what the method's planner published (empty: none)|
| cmd_linear_mps, cmd_angular_radps | the command after the robot's limits             |
| step_us                           | wall time of the controller step [us]            |

A field's column is its name, its value written by its unit: booleans as 0/1, angles
(`_rad`) in degrees under the name ending `_deg`, nested records (Beams, PlumeBox: any
dataclass field, found from the type hints) as one column per field with the parent's
name as prefix (`beams_front_m`), point pairs (`_xy_m`) as `_x_m` and `_y_m`, None as an
empty cell. See Percept and Plan (perception/percept.py) for what each field means.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import time
import types
import typing
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from osl_lite.perception.percept import Flags, Percept, Plan

Value = Callable[[Any], Any]  # the decision -> one column's value (number, text or None)
Text = Callable[[Any], str]  # that value -> its text in the CSV
Column = tuple[str, Value, Text]

# decimals by the unit a field's name ends in; others use 4 significant digits
_DECIMALS_BY_UNIT = {
    "_m": 4,
    "_s": 2,
    "_mps": 2,
    "_adc": 1,
    "_cps": 1,
    "_px": 1,
    "_deg": 1,
}
_LEADING = ("t_s", "pose")  # written first, under the names the plots and tools read


def _number_text(unit_name: str) -> Text:
    decimals = next((d for u, d in _DECIMALS_BY_UNIT.items() if unit_name.endswith(u)), None)
    spec = f".{decimals}f" if decimals is not None else ".4g"

    def text(value: Any) -> str:
        if value is None:
            return ""
        if isinstance(value, bool):
            return str(int(value))
        if isinstance(value, int):
            return str(value)
        return format(value, spec)

    return text


def _fixed_text(spec: str) -> Text:
    return lambda value: format(value, spec)


def _record_type(hint: Any) -> type | None:
    """The dataclass a field holds (`Beams`, `PlumeBox | None`), else None."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        kinds = [arg for arg in typing.get_args(hint) if arg is not type(None)]
        hint = kinds[0] if len(kinds) == 1 else None
    return hint if isinstance(hint, type) and dataclasses.is_dataclass(hint) else None


def _field_columns(name: str, hint: Any, get: Value) -> list[Column]:
    """The columns of one field of type `hint`: (column name, decision -> value, text)."""
    record = _record_type(hint)
    if record is not None:
        prefix = name.removesuffix("_m")
        columns: list[Column] = []
        sub_hints = typing.get_type_hints(record)
        for sub in dataclasses.fields(record):

            def sub_get(d: Any, sub_name: str = sub.name) -> Any:
                value = get(d)
                return None if value is None else getattr(value, sub_name)

            columns += _field_columns(f"{prefix}_{sub.name}", sub_hints[sub.name], sub_get)
        return columns
    if "_xy_" in name:  # a point: one column per axis
        head, unit = name.split("_xy_")
        return [
            (f"{head}_{axis}_{unit}", _point_value(get, i), _number_text(f"_{unit}"))
            for i, axis in enumerate(("x", "y"))
        ]
    if name.endswith("_rad"):

        def degrees(d: Any) -> Any:
            value = get(d)
            return None if value is None else math.degrees(value)

        return [(name.removesuffix("_rad") + "_deg", degrees, _number_text("_deg"))]
    return [(name, get, _number_text(name))]


def _point_value(get: Value, axis: int) -> Value:
    def value(d: Any) -> Any:
        point = get(d)
        return None if point is None else point[axis]

    return value


def _derive_columns() -> tuple[Column, ...]:
    flag_names = tuple(f.name for f in dataclasses.fields(Flags))
    columns: list[Column] = [
        ("t", lambda d: d.percept.t_s, _fixed_text(".2f")),
        ("x", lambda d: d.percept.pose.x_m, _fixed_text(".4f")),
        ("y", lambda d: d.percept.pose.y_m, _fixed_text(".4f")),
        ("heading", lambda d: d.percept.pose.yaw_rad, _fixed_text(".4f")),
        ("behaviour", lambda d: d.behaviour_name, str),
        ("behaviour_id", lambda d: d.behaviour_id, str),
    ]
    for name in flag_names:
        columns.append((name, lambda d, n=name: int(getattr(d.flags, n)), str))
    for record, kind in (("percept", Percept), ("plan", Plan)):
        hints = typing.get_type_hints(kind)
        for f in dataclasses.fields(kind):
            if f.name in flag_names or f.name in _LEADING:
                continue

            def get(d: Any, r: str = record, n: str = f.name) -> Any:
                return getattr(getattr(d, r), n)

            columns += _field_columns(f.name, hints[f.name], get)
    columns += [
        ("cmd_linear_mps", lambda d: d.command.linear_mps, _fixed_text(".2f")),
        ("cmd_angular_radps", lambda d: d.command.angular_radps, _fixed_text(".2f")),
    ]
    return tuple(columns)


_CELLS = _derive_columns()
COLUMNS: tuple[str, ...] = tuple(name for name, _, _ in _CELLS) + ("step_us",)
if len(set(COLUMNS)) != len(COLUMNS):
    raise ImportError(f"step log columns are not unique: {COLUMNS}")

FLUSH_PERIOD_S = 0.5  # a row reaches the file at most this long after it is written [s]


class StepLog:
    """Append-only CSV writer for the step log; use as a context manager."""

    def __init__(self, path: str | Path, clock: Callable[[], float] = time.monotonic) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[str] = open(self.path, "w", newline="")
        self._writer = csv.writer(self._file)
        self._clock = clock
        self._writer.writerow(COLUMNS)
        self._flush()  # a reader (or a crash) finds the header from the first moment

    def write(self, decision: Any, step_us: float) -> None:
        """One row for a controller.Decision."""
        row = [text(value(decision)) for _, value, text in _CELLS]
        row.append(f"{step_us:.1f}")
        self._writer.writerow(row)
        if self._clock() - self._flushed_s >= FLUSH_PERIOD_S:
            self._flush()

    def _flush(self) -> None:
        self._file.flush()
        self._flushed_s = self._clock()

    def close(self) -> None:
        if not self._file.closed:
            self._file.flush()
            self._file.close()

    def __enter__(self) -> StepLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def step_values(decision: Any, step_us: float) -> dict[str, Any]:
    """One row of the log as values, by column: what the CSV writes, unrounded (numbers
    in the columns' units, flags and booleans as 0/1, the behaviour's name as text, None
    for an empty cell). The recording's per-step message (osl_lite/record/)."""
    values = {name: value(decision) for name, value, _ in _CELLS}
    for name, value in values.items():
        if isinstance(value, bool):
            values[name] = int(value)
    values["step_us"] = step_us
    return values


def read_log(path: str | Path) -> list[dict[str, str]]:
    """Read a step log back as a list of rows (column name -> text)."""
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))
