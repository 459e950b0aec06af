"""A lab's robot runs, read from DATA_DIR/trajectories.csv and checked value by value.

The file has one row per logged sample, with (at least) these columns, in any order:

| column    | meaning                                                     | valid            |
|-----------|-------------------------------------------------------------|------------------|
| method    | the controller's method (`osl-lite methods` names ours)     | a non-empty name |
| airflow   | `one-fan` (laminar) or `two-fan` (turbulent)                | one of AIRFLOWS  |
| start     | the start, 1-based, in the order of 001's Table 2           | an integer >= 1  |
| repeat    | which repeat of that start                                  | an integer >= 1  |
| t_s       | time since the run began [s]                                | finite, >= 0     |
| x_m, y_m  | the robot base's position in the map frame [m]              | finite numbers   |
| behaviour | the behaviour the controller ran at that sample             | a non-empty name |

A run is the rows of one (method, airflow, start, repeat), in file order, each time
after the one before. Other columns are allowed and ignored. Anything else is a
LabDataError (a ConfigError: one line, exit status 2) naming the file, the line and the
column.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from osl_lite.params import ConfigError

TRAJECTORIES = "trajectories.csv"
COLUMNS = ("method", "airflow", "start", "repeat", "t_s", "x_m", "y_m", "behaviour")
AIRFLOWS = ("one-fan", "two-fan")


class LabDataError(ConfigError):
    """A data folder or file that cannot be read as lab runs; names file, line, column."""


@dataclass(frozen=True, eq=False)
class Run:
    """One run: its samples in time order (times [s], positions [m], behaviour names)."""

    method: str
    airflow: str
    start: int
    repeat: int
    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    behaviour: tuple[str, ...] = field(repr=False)

    @property
    def key(self) -> tuple[str, str, int, int]:
        return (self.method, self.airflow, self.start, self.repeat)


def make_run(
    method: str,
    airflow: str,
    start: int,
    repeat: int,
    t_s: Iterable[float],
    x_m: Iterable[float],
    y_m: Iterable[float],
    behaviour: Iterable[str],
) -> Run:
    """A Run from sequences of equal length (at least one sample)."""
    t, x, y = (np.asarray(list(v), dtype=float) for v in (t_s, x_m, y_m))
    names = tuple(behaviour)
    if not (len(t) == len(x) == len(y) == len(names)) or len(t) == 0:
        raise ValueError("a run needs t_s, x_m, y_m and behaviour of one length, at least 1")
    return Run(method, airflow, start, repeat, t, x, y, names)


def read_lab_runs(data_dir: Path) -> list[Run]:
    """Every run of DATA_DIR/trajectories.csv, in the order each first appears."""
    if not data_dir.is_dir():
        raise LabDataError(f"{data_dir}: not a folder (expected a data folder with {TRAJECTORIES})")
    path = data_dir / TRAJECTORIES
    if not path.is_file():
        raise LabDataError(f"{path}: no such file (a data folder holds {TRAJECTORIES})")
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            return _read_rows(path, csv.reader(handle))
    except UnicodeDecodeError as exc:
        raise LabDataError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except csv.Error as exc:
        raise LabDataError(f"{path}: not CSV: {exc}") from None
    except OSError as exc:
        raise LabDataError(f"{path}: cannot be read: {exc.strerror or exc}") from None


def _read_rows(path: Path, reader: Iterable[list[str]]) -> list[Run]:
    rows = iter(reader)
    header = next(rows, None)
    if header is None:
        raise LabDataError(f"{path}: empty file: line 1 must name the columns {', '.join(COLUMNS)}")
    header = [name.strip() for name in header]
    missing = [name for name in COLUMNS if name not in header]
    if missing:
        raise LabDataError(
            f"{path} line 1: missing column{'s' * (len(missing) > 1)} {', '.join(missing)}: "
            f"the header must name {', '.join(COLUMNS)}"
        )
    doubled = sorted({name for name in header if header.count(name) > 1})
    if doubled:
        raise LabDataError(f"{path} line 1: column {', '.join(doubled)} named twice")
    where = {name: header.index(name) for name in COLUMNS}
    samples: dict[tuple[str, str, int, int], list[tuple[float, float, float, str]]] = {}
    for line, values in enumerate(rows, start=2):
        if not values:
            continue  # a blank line
        if len(values) != len(header):
            raise LabDataError(
                f"{path} line {line}: {len(values)} values, the header names {len(header)}"
            )
        cell = _Cell(path, line, values, where)
        key = (
            cell.name("method"),
            cell.airflow(),
            cell.integer("start"),
            cell.integer("repeat"),
        )
        t_s = cell.number("t_s", "s")
        if t_s < 0.0:
            raise LabDataError(f"{path} line {line}, column t_s: {t_s:g} is negative")
        sample = (t_s, cell.number("x_m", "m"), cell.number("y_m", "m"), cell.name("behaviour"))
        run = samples.setdefault(key, [])
        if run and t_s <= run[-1][0]:
            raise LabDataError(
                f"{path} line {line}, column t_s: {t_s:g} s is not after the run's previous "
                f"time {run[-1][0]:g} s (a run's rows are in time order)"
            )
        run.append(sample)
    if not samples:
        raise LabDataError(f"{path}: no runs (only the header)")
    runs = []
    for key, rows_of_run in samples.items():
        t_s, x_m, y_m, names = zip(*rows_of_run, strict=True)
        runs.append(make_run(*key, t_s, x_m, y_m, names))
    return runs


@dataclass(frozen=True)
class _Cell:
    """The values of one line, read by column name with one-line errors."""

    path: Path
    line: int
    values: list[str]
    where: dict[str, int]

    def text(self, column: str) -> str:
        return self.values[self.where[column]].strip()

    def _error(self, column: str, expected: str) -> LabDataError:
        return LabDataError(
            f"{self.path} line {self.line}, column {column}: expected {expected}, "
            f"got {self.text(column)!r}"
        )

    def name(self, column: str) -> str:
        value = self.text(column)
        if not value:
            raise self._error(column, "a name")
        return value

    def airflow(self) -> str:
        value = self.text("airflow")
        if value not in AIRFLOWS:
            raise self._error("airflow", f"one of {', '.join(AIRFLOWS)}")
        return value

    def integer(self, column: str) -> int:
        try:
            value = int(self.text(column))
        except ValueError:
            raise self._error(column, "an integer >= 1") from None
        if value < 1:
            raise self._error(column, "an integer >= 1")
        return value

    def number(self, column: str, unit: str) -> float:
        try:
            value = float(self.text(column))
        except ValueError:
            raise self._error(column, f"a finite number [{unit}]") from None
        if not math.isfinite(value):
            raise self._error(column, f"a finite number [{unit}]")
        return value
