"""`osl-lite lab-compare`: a lab's runs and simulated runs of the same cells, side by side.

`plan_comparison` reads the data and checks every cell's scenario and controller before a
trial runs; `run_comparison` runs each cell's trials and computes both sides' figures with
the one function of metrics.py; `report_text` and `report_json` show them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from osl_lite.config import ConfigFile
from osl_lite.lab import metrics
from osl_lite.lab.metrics import CellFigures, StopCircle
from osl_lite.lab.runs import AIRFLOWS, LabDataError, Run, read_lab_runs
from osl_lite.lab.simulate import SimCell, base_cell, declare_circle, lab_cell, simulate
from osl_lite.methods import METHODS
from osl_lite.progress import Progress
from osl_lite.trials import TrialResult


@dataclass(frozen=True)
class Plan:
    """What a comparison will run: the data, its cap, each method's stop circle, the cells."""

    data_dir: Path
    scenario_version: int
    cap_s: float
    lab_runs: tuple[Run, ...]
    skipped: tuple[str, ...]  # the data's methods the simulator does not have
    circles: dict[str, StopCircle]
    cells: tuple[SimCell, ...]  # as the lab ran them (lab_cell)


@dataclass(frozen=True)
class CellComparison:
    cell: SimCell
    lab_runs: tuple[Run, ...]
    sim_runs: tuple[Run, ...]
    lab: CellFigures
    sim: CellFigures
    sim_outcomes: dict[str, int]  # the trials' endings: timeout (the cap) or collision
    overlap: float | None  # occupancy overlap, lab against simulator
    halves_overlap: float | None  # the lab's repeats 1-2 against 3-4: the reference


def plan_comparison(data_dir: Path, scenario_version: int, config_file: ConfigFile) -> Plan:
    """The data read and every cell checked (LabDataError / ConfigError: one line)."""
    runs = read_lab_runs(data_dir)
    skipped = tuple(sorted({r.method for r in runs if r.method not in METHODS}))
    ours = tuple(r for r in runs if r.method in METHODS)
    if not ours:
        raise LabDataError(
            f"{data_dir}: no run of a method the simulator has (the data has "
            f"{', '.join(skipped)}; the simulator has {', '.join(METHODS)})"
        )
    cap_s = metrics.data_cap_s(runs)
    if cap_s < 1.0:
        raise LabDataError(f"{data_dir}: the runs' cap is {cap_s:g} s: no run lasts 0.5 s")
    keys = sorted(
        {(r.method, r.airflow) for r in ours},
        key=lambda k: (list(METHODS).index(k[0]), AIRFLOWS.index(k[1])),
    )
    cells = [
        base_cell(
            method,
            airflow,
            scenario_version,
            config_file,
            tuple(sorted({r.start for r in ours if (r.method, r.airflow) == (method, airflow)})),
        )
        for method, airflow in keys
    ]
    circles: dict[str, StopCircle] = {}
    for cell in cells:
        if cell.method not in circles:
            method_runs = [r for r in ours if r.method == cell.method]
            circles[cell.method] = metrics.stop_circle(
                method_runs, cap_s, declare_circle(cell.config)
            )
    return Plan(
        data_dir=data_dir,
        scenario_version=scenario_version,
        cap_s=cap_s,
        lab_runs=ours,
        skipped=skipped,
        circles=circles,
        cells=tuple(lab_cell(c, cap_s, circles[c.method].circle) for c in cells),
    )


def run_comparison(
    plan: Plan, trials: int, seed: int, workers: int | None, progress: Progress
) -> list[CellComparison]:
    """Every cell's trials (seeds seed..seed + trials - 1), and both sides' figures."""
    done = 0
    compared = []
    for number, cell in enumerate(plan.cells, start=1):
        progress.update(
            done, label=f"cell {number}/{len(plan.cells)} {cell.method} / {cell.airflow}"
        )

        def counted(_result: TrialResult) -> None:
            nonlocal done
            done += 1
            progress.update(done)

        sim_runs, results = simulate(cell, trials, seed, workers, counted)
        compared.append(compare_cell(plan, cell, sim_runs, results))
    return compared


def compare_cell(
    plan: Plan, cell: SimCell, sim_runs: list[Run], results: list[TrialResult]
) -> CellComparison:
    """Both sides of one cell through metrics.cell_figures, and their overlaps."""
    circle = plan.circles[cell.method].circle
    lab_runs = [r for r in plan.lab_runs if (r.method, r.airflow) == (cell.method, cell.airflow)]
    lab = metrics.cell_figures(lab_runs, circle, plan.cap_s)
    sim = metrics.cell_figures(sim_runs, circle, plan.cap_s)
    split = metrics.halves(lab_runs)
    halves_overlap = None
    if split is not None:
        first, second = (metrics.cell_figures(h, circle, plan.cap_s) for h in split)
        halves_overlap = metrics.overlap(first.occupancy_s, second.occupancy_s)
    outcomes: dict[str, int] = {}
    for r in results:
        outcomes[r.outcome] = outcomes.get(r.outcome, 0) + 1
    return CellComparison(
        cell=cell,
        lab_runs=tuple(lab_runs),
        sim_runs=tuple(sim_runs),
        lab=lab,
        sim=sim,
        sim_outcomes=outcomes,
        overlap=metrics.overlap(lab.occupancy_s, sim.occupancy_s),
        halves_overlap=halves_overlap,
    )


# ----------------------------------------------------------------- the report
def report_text(plan: Plan, compared: list[CellComparison]) -> str:
    """Per cell, the lab's figures beside the simulator's."""
    lines = []
    if plan.skipped:
        lines.append(
            f"skipped: {', '.join(plan.skipped)} (not a method of the simulator; "
            f"it has {', '.join(METHODS)})"
        )
    cap = f"{plan.cap_s:g} s"
    for c in compared:
        stop = plan.circles[c.cell.method]
        circle = stop.circle
        how = (
            f"fitted to {stop.stopped_runs} stopped runs"
            if stop.fitted
            else f"the declare circle: {stop.stopped_runs} runs stopped, fewer than "
            f"{metrics.MIN_STOPPED_RUNS}"
        )
        lines += [
            "",
            f"{c.cell.method} / {c.cell.airflow}: {len(c.lab_runs)} lab runs | "
            f"{len(c.sim_runs)} trials on {c.cell.scenario.id}; stop circle "
            f"({circle.x_m:.2f}, {circle.y_m:.2f}) r {circle.radius_m:.2f} m ({how}), cap {cap}",
            f"  {'':28}{'lab':>14} | sim",
            _row(f"success within {cap}", _success(c.lab), _success(c.sim)),
            _row("mean time [s]", _number(c.lab.mean_time_s, 1), _number(c.sim.mean_time_s, 1)),
            _row("mean path [m]", _number(c.lab.mean_path_m, 2), _number(c.sim.mean_path_m, 2)),
        ]
        lab_shares, sim_shares = c.lab.shares(), c.sim.shares()
        for name in (*metrics.SHARED_BEHAVIOURS, "other"):
            lines.append(_row(f"{name} share", _share(lab_shares, name), _share(sim_shares, name)))
        halves = "-" if c.halves_overlap is None else f"{c.halves_overlap:.2f}"
        lines.append(
            _row("occupancy overlap", _number(c.overlap, 2), f"(lab's two halves: {halves})")
        )
        ended = ", ".join(f"{k} {v}" for k, v in sorted(c.sim_outcomes.items()))
        lines.append(f"  {'simulated trials ended':28}{'':>14} | {ended}")
    return "\n".join(lines[1:] if lines and not lines[0] else lines)


def _row(name: str, lab: str, sim: str) -> str:
    return f"  {name:28}{lab:>14} | {sim}"


def _success(f: CellFigures) -> str:
    return f"{f.successes}/{f.runs} ({100 * f.success_rate:.0f} %)"


def _number(value: float | None, decimals: int) -> str:
    return "-" if value is None or math.isnan(value) else f"{value:.{decimals}f}"


def _share(shares: dict[str, float] | None, name: str) -> str:
    """A share in %; `other` sums every name outside SHARED_BEHAVIOURS."""
    if shares is None:
        return "-"
    if name == "other":
        value = sum(v for k, v in shares.items() if k not in metrics.SHARED_BEHAVIOURS)
    else:
        value = shares.get(name, 0.0)
    return f"{100 * value:.0f} %"


def report_json(
    plan: Plan, compared: list[CellComparison], trials: int, seed: int, config: Path | None
) -> dict:
    """Everything the report shows, each run's figures and each side's occupancy."""
    return {
        "data_dir": str(plan.data_dir),
        "scenario_version": plan.scenario_version,
        "config": None if config is None else str(config),
        "trials_per_cell": trials,
        "seed": seed,
        "cap_s": plan.cap_s,
        "occupancy_cell_m": metrics.CELL_M,
        "skipped_methods": list(plan.skipped),
        "stop_circles": {
            method: stop.circle.as_json()
            | {"fitted": stop.fitted, "stopped_runs": stop.stopped_runs}
            for method, stop in plan.circles.items()
        },
        "cells": [_cell_json(c) for c in compared],
    }


def _cell_json(c: CellComparison) -> dict[str, Any]:
    return {
        "method": c.cell.method,
        "airflow": c.cell.airflow,
        "scenario": c.cell.scenario.id,
        "starts": list(c.cell.data_starts),
        "lab": _figures_json(c.lab, c.lab_runs),
        "sim": _figures_json(c.sim, c.sim_runs) | {"outcomes": c.sim_outcomes},
        "occupancy_overlap": _rounded(c.overlap, 4),
        "lab_halves_overlap": _rounded(c.halves_overlap, 4),
    }


def _figures_json(f: CellFigures, runs: tuple[Run, ...]) -> dict[str, Any]:
    shares = f.shares()
    return {
        "runs": f.runs,
        "successes": f.successes,
        "success_rate": _rounded(f.success_rate, 4),
        "mean_time_s": _rounded(f.mean_time_s, 2),
        "mean_time_success_s": _rounded(f.mean_time_success_s, 2),
        "mean_path_m": _rounded(f.mean_path_m, 3),
        "behaviour_shares": None if shares is None else {k: round(v, 4) for k, v in shares.items()},
        "behaviour_steps": dict(sorted(f.behaviour_steps.items())),
        # [i, j, seconds]: the square x in [i, i + 1) CELL_M, y in [j, j + 1) CELL_M
        "occupancy_s": [[i, j, round(s, 2)] for (i, j), s in sorted(f.occupancy_s.items())],
        "per_run": [
            {
                "start": run.start,
                "repeat": run.repeat,
                "success": fig.success,
                "time_s": round(fig.time_s, 2),
                "path_m": round(fig.path_m, 3),
            }
            for run, fig in zip(runs, f.per_run, strict=True)
        ],
    }


def _rounded(value: float | None, decimals: int) -> float | None:
    return None if value is None or math.isnan(value) else round(value, decimals)


# ----------------------------------------------------------------- the docs' table
# the calibration's targets on the one-fan runs (docs/lab.md): success within 0.15, mean
# time within 15 %, fusion's behaviour shares within 10 points, occupancy overlap >= 0.55
TARGETS = {"success": 0.15, "time": 0.15, "share_points": 10, "overlap": 0.55}
# "within" is inclusive, and the rates are ratios of counts: 36/40 - 12/16 is 0.15 exactly
# but 0.15000000000000002 in floating point, so differences are compared to this slack
WITHIN_SLACK = 1e-9


def _within(difference: float, bound: float) -> bool:
    return abs(difference) <= bound + WITHIN_SLACK


def markdown_table(report: dict[str, Any]) -> str:
    """A `report_json` (`osl-lite lab-compare --json`) as docs/lab.md's table: per cell, the
    lab's figures beside the simulator's and how many of the targets are met."""
    lines = [
        "| method | success, lab | sim | mean time [s], lab | sim | mean path [m], lab | sim "
        "| shares V / A / O / C [%], lab | sim | occupancy overlap | lab's two halves "
        "| targets met |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    names = metrics.SHARED_BEHAVIOURS

    def shares(side: dict) -> str:
        return " / ".join(f"{100 * side['behaviour_shares'].get(n, 0.0):.0f}" for n in names)

    for cell in report["cells"]:
        lab, sim = cell["lab"], cell["sim"]
        met = [
            _within(sim["success_rate"] - lab["success_rate"], TARGETS["success"]),
            _within(sim["mean_time_s"] / lab["mean_time_s"] - 1.0, TARGETS["time"]),
            cell["occupancy_overlap"] >= TARGETS["overlap"],
        ]
        if cell["method"] == "fusion":
            met.append(
                all(
                    _within(
                        sim["behaviour_shares"].get(n, 0.0) - lab["behaviour_shares"].get(n, 0.0),
                        TARGETS["share_points"] / 100,
                    )
                    for n in names
                )
            )
        lines.append(
            f"| {cell['method']} | {lab['successes']}/{lab['runs']} "
            f"| {sim['successes']}/{sim['runs']} | {lab['mean_time_s']:.1f} "
            f"| {sim['mean_time_s']:.1f} | {lab['mean_path_m']:.2f} | {sim['mean_path_m']:.2f} "
            f"| {shares(lab)} | {shares(sim)} | {cell['occupancy_overlap']:.2f} "
            f"| {cell['lab_halves_overlap']:.2f} | {sum(met)} of {len(met)} |"
        )
    return "\n".join(lines)
