"""Running a sweep: every cell of a grid through the trial runner, resumable.

A cell's result is what `osl-lite trials --json` writes for its scenario, method,
overrides, trials and seed (`trials.run_trials`, `trials.summarise`), with one key more,
"cell": its definition (sweep/grid.py). It is written atomically to
OUT/<scenario>--<method>--<key>.json, the key a hash of that definition, when the cell's
last trial is in; a cell cut short leaves nothing.

Resuming: before any trial runs, every cell's file is looked for. A file that holds the
cell's definition (and its trials) is the cell done: it is read, not run again. A file
under a cell's name that does not (it cannot be read, or it holds another definition) is
refused, naming the file: it is not this sweep's, and is not overwritten. Files of other
grids in the folder are left alone; summary.json names only this grid's cells.

A cell file is read as any input is (osl_lite/inputs.py: a regular file, at most
CELL_MAX_BYTES, its JSON nesting bounded), and its shape is checked before it counts as
done: an object with the cell's definition, `trials` and `per_trial` of the cell's count,
and every HEADLINE metric; anything else is refused, naming the file, before any trial.

One sweep at a time on a folder: `sweep_lock` holds an exclusive lock on OUT/.sweep.lock
(flock, released when the process ends however it ends) for the whole run; a second
sweep on the same folder is refused in one line.

At the end OUT/summary.json holds the grid file as read and, per cell in the grid's
order, its scenario, method, grid values ("overrides", dotted keys), file name, trials
and the headline metrics (HEADLINE).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from osl_lite import trials
from osl_lite.experiment_tables import airflow, found
from osl_lite.inputs import InputError, read_json
from osl_lite.outputs import OutputError, check_writable_dir, check_writable_file, write_json_atomic
from osl_lite.sweep.grid import CheckedCell, Grid

SUMMARY_NAME = "summary.json"
SUMMARY_FORMAT = "osl-lite-sweep/1"
LOCK_NAME = ".sweep.lock"
CELL_MAX_BYTES = 64 << 20  # a cell of MAX_TRIALS trials is a few MB
HEADLINE: tuple[str, ...] = (
    "success_rate",
    "mean_time_s",
    "mean_time_success_s",
    "median_path_efficiency",
    "mean_distance_m",
    "outcomes",
)


@dataclass(frozen=True)
class PlannedCell:
    """A checked cell and its result if the folder already holds it (None: to run)."""

    checked: CheckedCell
    done: dict[str, Any] | None


def plan(cells: list[CheckedCell], out_dir: Path) -> list[PlannedCell]:
    """Each cell with the result already in `out_dir`, if any; OutputError for a file
    under a cell's name that is not that cell's (nothing has run yet)."""
    check_writable_dir(out_dir, "--out")
    check_writable_file(out_dir / SUMMARY_NAME, "--out")
    return [PlannedCell(c, _done(out_dir / c.cell.file_name, c)) for c in cells]


def _done(path: Path, checked: CheckedCell) -> dict[str, Any] | None:
    """The cell's result in `path`, None if there is none; OutputError if `path` holds
    something else."""
    if not os.path.lexists(path):
        return None
    try:
        result = read_json(path, "sweep cell", CELL_MAX_BYTES)
    except InputError as exc:
        raise OutputError(f"{path}: cannot be read as a sweep cell ({exc}): delete it") from None
    expected = checked.cell.definition()
    stored = result.get("cell") if isinstance(result, dict) else None
    if stored != expected:
        raise OutputError(
            f"{path} holds another cell than its name says ({_difference(stored, expected)}): "
            f"delete it to run the cell again"
        )
    per_trial, count = result.get("per_trial"), result.get("trials")
    if not isinstance(per_trial, list):
        raise OutputError(
            f"{path}: per_trial must be a list of the trials' results, got "
            f"{type(per_trial).__name__}: delete it to run the cell again"
        )
    if len(per_trial) != checked.cell.trials:
        raise OutputError(
            f"{path} holds {len(per_trial)} trials, its cell "
            f"{checked.cell.trials}: delete it to run the cell again"
        )
    if isinstance(count, bool) or count != len(per_trial):
        raise OutputError(
            f"{path}: trials is {count!r}, its per_trial {len(per_trial)}: delete it to run the "
            f"cell again"
        )
    missing = [name for name in HEADLINE if name not in result]
    if missing:
        raise OutputError(f"{path} lacks {', '.join(missing)}: delete it to run the cell again")
    return result


@contextlib.contextmanager
def sweep_lock(out_dir: Path) -> Iterator[None]:
    """The folder's sweep lock for the block (module docstring); OutputError, before any
    trial, while another sweep holds it."""
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / LOCK_NAME
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise OutputError(
            f"--out {out_dir}: another sweep is running on this folder ({LOCK_NAME} is "
            f"locked): wait for it to end, or give another --out"
        ) from None
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            path.unlink()
        os.close(fd)


def _difference(stored: Any, expected: dict[str, Any]) -> str:
    if not isinstance(stored, dict):
        return "no cell definition"
    keys = [k for k in expected if stored.get(k) != expected[k]]
    keys += [k for k in stored if k not in expected]
    return "its " + ", ".join(keys) + (" differs" if len(keys) == 1 else " differ")


def run_sweep(
    grid: Grid,
    planned: list[PlannedCell],
    out_dir: Path,
    executor: trials.TrialExecutor,
    on_cell: Callable[[CheckedCell], None] | None = None,
    on_result: Callable[[trials.TrialResult], None] | None = None,
) -> dict[str, Any]:
    """Run every cell not done, in order, writing each cell's JSON when it is whole, then
    summary.json; returns the summary. `on_cell(cell)` is called as a cell starts,
    `on_result` with each trial's result."""
    results = []
    for item in planned:
        if item.done is not None:
            results.append(item.done)
            continue
        checked, cell = item.checked, item.checked.cell
        if on_cell is not None:
            on_cell(checked)
        rows = trials.run_trials(
            checked.scenario,
            cell.method,
            checked.config,
            cell.trials,
            cell.seed,
            on_result=on_result,
            executor=executor,
        )
        result = trials.summarise(checked.scenario, cell.method, rows, checked.config.motion)
        result["cell"] = cell.definition()
        write_json_atomic(out_dir / cell.file_name, result)
        results.append(result)
    summary = sweep_summary(grid, planned, results)
    write_json_atomic(out_dir / SUMMARY_NAME, summary)
    return summary


def sweep_summary(
    grid: Grid, planned: list[PlannedCell], results: list[dict[str, Any]]
) -> dict[str, Any]:
    cells = []
    for item, result in zip(planned, results, strict=True):
        cell = item.checked.cell
        cells.append(
            {
                "scenario": cell.scenario_id,
                "method": cell.method,
                "overrides": cell.point,
                "file": cell.file_name,
                "trials": result["trials"],
                **{name: result[name] for name in HEADLINE},
            }
        )
    return {"format": SUMMARY_FORMAT, "grid": grid.data, "cells": cells}


def summary_table(grid: Grid, summary: dict[str, Any]) -> str:
    """The cells as `trials`' Table 3 rows, a column per [grid] key."""
    columns = {key: [c["overrides"][key] for c in summary["cells"]] for key, _ in grid.axes}
    return trials.table3_rows(summary["cells"], columns)


def _override_text(value: Any) -> str:
    if isinstance(value, dict):
        return ", ".join(f"{k} {_override_text(v)}" for k, v in value.items())
    return json.dumps(value) if not isinstance(value, bool) else str(value).lower()


def markdown_table(summary: dict[str, Any]) -> str:
    """A summary.json as the docs' table: one row per grid point, its values, then per
    scenario the cell's success, mean time and median path efficiency."""
    keys = list(summary["cells"][0]["overrides"])
    by_point: dict[str, dict[str, dict[str, Any]]] = {}
    for cell in summary["cells"]:
        point = " | ".join(_override_text(cell["overrides"][k]) for k in keys)
        by_point.setdefault(point, {})[cell["scenario"]] = cell
    scenarios = list(dict.fromkeys(c["scenario"] for c in summary["cells"]))
    header = " | ".join(f"{airflow(sc)}: success, mean time, efficiency" for sc in scenarios)
    lines = [
        f"| {' | '.join(f'`{k}`' for k in keys)} | {header} |",
        "|" + "---|" * (len(keys) + len(scenarios)),
    ]
    for point, cells in by_point.items():
        values = []
        for sc in scenarios:
            c = cells[sc]
            e = c["median_path_efficiency"]
            values.append(
                f"{found(c)}/{c['trials']}, {c['mean_time_s']:.1f} s, "
                f"{'-' if e is None else f'{e:.2f}'}"
            )
        lines.append(f"| {point} | {' | '.join(values)} |")
    return "\n".join(lines)
