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

At the end OUT/summary.json holds the grid file as read and, per cell in the grid's
order, its scenario, method, grid values ("overrides", dotted keys), file name, trials
and the headline metrics (HEADLINE).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from osl_lite import trials
from osl_lite.outputs import OutputError, check_writable_dir, check_writable_file, write_json_atomic
from osl_lite.sweep.grid import CheckedCell, Grid

SUMMARY_NAME = "summary.json"
SUMMARY_FORMAT = "osl-lite-sweep/1"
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
    if not path.exists():
        return None
    try:
        result = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise OutputError(f"{path}: cannot be read as a sweep cell ({exc}): delete it") from None
    expected = checked.cell.definition()
    stored = result.get("cell") if isinstance(result, dict) else None
    if stored != expected:
        raise OutputError(
            f"{path} holds another cell than its name says ({_difference(stored, expected)}): "
            f"delete it to run the cell again"
        )
    if len(result.get("per_trial", [])) != checked.cell.trials:
        raise OutputError(
            f"{path} holds {len(result.get('per_trial', []))} trials, its cell "
            f"{checked.cell.trials}: delete it to run the cell again"
        )
    return result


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
