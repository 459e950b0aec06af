"""The figures of a cell of runs, one function for the lab's runs and the simulator's.

A run is samples (t_s, x_m, y_m, behaviour), at any rate (the lab's 5 Hz, the step log's
10 Hz); every figure is judged from positions, the same way for both sides:

- **cap** (`data_cap_s`): the data's largest logged time, rounded to the nearest whole
  second (120.03 s -> 120 s). A run *stopped before the cap* when its last time is below
  cap - STOPPED_MARGIN_S.
- **stop circle** (`stop_circle`): a least-squares circle through the end positions of
  one method's runs that stopped before the cap (Kasa's fit, `fit_circle`); with fewer
  than MIN_STOPPED_RUNS of them (or points on one line), the given fallback circle.
- **success** (`run_figures`): the run's first sample within the stop circle's radius +
  SUCCESS_MARGIN_M of its centre, at or before the cap. Its time is that sample's; a
  failure counts as the cap. The run *up to the stop or the cap* is its samples up to
  that one (a failure: every sample at or before the cap); its steps are the intervals
  between them, each in the behaviour and the cell of the sample it starts from.
- **path**: the sum of the step distances up to the stop or the cap.
- **behaviour shares**: each behaviour's share of the steps, pooled over the successful
  runs of the cell.
- **occupancy** (`CellFigures.occupancy_s`): the time [s] of every step in each CELL_M
  square (grid anchored at x, y = 0), summed over the cell's runs, so every run weighs
  by its time. `overlap` of two occupancies is the histogram intersection of their
  shares of time: sum over squares of min(p_a, p_b), 1 = identical, 0 = disjoint.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from osl_lite.lab.runs import Run

STOPPED_MARGIN_S = 1.0  # a run that ended this long before the cap was stopped [s]
MIN_STOPPED_RUNS = 3  # stopped runs a circle fit needs (3 points fix a circle)
SUCCESS_MARGIN_M = 0.05  # success: within the stop circle's radius + this [m]
CELL_M = 0.5  # occupancy squares [m], issue 21
# the lab's behaviour names, which are the names of 001's rows in arbiter.BEHAVIOURS
SHARED_BEHAVIOURS = ("vision", "obstacle-avoid", "olfaction", "crosswind")


@dataclass(frozen=True)
class Circle:
    x_m: float
    y_m: float
    radius_m: float

    def as_json(self) -> dict[str, float]:
        return {
            "x_m": round(self.x_m, 3),
            "y_m": round(self.y_m, 3),
            "radius_m": round(self.radius_m, 3),
        }


@dataclass(frozen=True)
class StopCircle:
    """A method's stop circle, and whether it was fitted (on `stopped_runs` end points)."""

    circle: Circle
    stopped_runs: int
    fitted: bool


@dataclass(frozen=True)
class RunFigures:
    success: bool
    time_s: float  # the success's time, or the cap
    path_m: float
    end: int  # samples 0..end are the run up to the stop or the cap


@dataclass(frozen=True)
class CellFigures:
    """The figures of one cell's runs (the lab's or the simulator's)."""

    per_run: tuple[RunFigures, ...]
    behaviour_steps: dict[str, int]  # pooled over the successful runs
    occupancy_s: dict[tuple[int, int], float]  # (floor(x / CELL_M), floor(y / CELL_M)) -> s

    @property
    def runs(self) -> int:
        return len(self.per_run)

    @property
    def successes(self) -> int:
        return sum(f.success for f in self.per_run)

    @property
    def success_rate(self) -> float:
        return self.successes / self.runs if self.runs else math.nan

    @property
    def mean_time_s(self) -> float:
        return float(np.mean([f.time_s for f in self.per_run])) if self.runs else math.nan

    @property
    def mean_time_success_s(self) -> float | None:
        times = [f.time_s for f in self.per_run if f.success]
        return float(np.mean(times)) if times else None

    @property
    def mean_path_m(self) -> float:
        return float(np.mean([f.path_m for f in self.per_run])) if self.runs else math.nan

    def shares(self) -> dict[str, float] | None:
        """Each behaviour's share of the successful runs' steps (None: no step)."""
        total = sum(self.behaviour_steps.values())
        if total == 0:
            return None
        return {name: n / total for name, n in sorted(self.behaviour_steps.items())}


def data_cap_s(runs: Sequence[Run]) -> float:
    """The largest logged time, rounded to the nearest whole second [s]."""
    return float(round(max(float(run.t_s[-1]) for run in runs)))


def stopped_before_cap(run: Run, cap_s: float) -> bool:
    return float(run.t_s[-1]) < cap_s - STOPPED_MARGIN_S


def fit_circle(x_m: np.ndarray, y_m: np.ndarray) -> Circle | None:
    """Kasa's least-squares circle: solve [2x 2y 1] [cx cy c]^T = x^2 + y^2, then
    r = sqrt(c + cx^2 + cy^2); None for fewer than 3 points or points on one line."""
    x, y = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
    if x.size < 3:
        return None
    a = np.column_stack((2.0 * x, 2.0 * y, np.ones_like(x)))
    (cx, cy, c), _, rank, _ = np.linalg.lstsq(a, x * x + y * y, rcond=None)
    r2 = c + cx * cx + cy * cy
    if rank < 3 or r2 <= 0.0:
        return None
    return Circle(float(cx), float(cy), float(math.sqrt(r2)))


def stop_circle(runs: Sequence[Run], cap_s: float, fallback: Circle) -> StopCircle:
    """The circle fitted to the end points of the runs that stopped before the cap, or
    `fallback` where fewer than MIN_STOPPED_RUNS stopped or they do not fix a circle."""
    stopped = [run for run in runs if stopped_before_cap(run, cap_s)]
    fitted = None
    if len(stopped) >= MIN_STOPPED_RUNS:
        fitted = fit_circle(
            np.array([run.x_m[-1] for run in stopped]), np.array([run.y_m[-1] for run in stopped])
        )
    if fitted is None:
        return StopCircle(fallback, len(stopped), fitted=False)
    return StopCircle(fitted, len(stopped), fitted=True)


def run_figures(run: Run, circle: Circle, cap_s: float) -> RunFigures:
    """Success, time and path of one run, and where it ends (the stop or the cap)."""
    t, x, y = run.t_s, run.x_m, run.y_m
    in_time = t <= cap_s + 1e-9
    arrived = np.hypot(x - circle.x_m, y - circle.y_m) <= circle.radius_m + SUCCESS_MARGIN_M
    hits = np.flatnonzero(in_time & arrived)
    if hits.size:
        end, success, time_s = int(hits[0]), True, float(t[hits[0]])
    else:
        end, success, time_s = max(int(np.count_nonzero(in_time)) - 1, 0), False, cap_s
    path_m = float(np.hypot(np.diff(x[: end + 1]), np.diff(y[: end + 1])).sum())
    return RunFigures(success, time_s, path_m, end)


def cell_figures(runs: Sequence[Run], circle: Circle, cap_s: float) -> CellFigures:
    """The figures of a cell's runs: the one function both sides go through."""
    per_run = tuple(run_figures(run, circle, cap_s) for run in runs)
    steps: dict[str, int] = {}
    occupancy_s: dict[tuple[int, int], float] = {}
    for run, figures in zip(runs, per_run, strict=True):
        end = figures.end
        if figures.success:
            for name in run.behaviour[:end]:
                steps[name] = steps.get(name, 0) + 1
        if end == 0:
            continue
        dt_s = np.diff(run.t_s[: end + 1])
        ix = np.floor(run.x_m[:end] / CELL_M).astype(int)
        iy = np.floor(run.y_m[:end] / CELL_M).astype(int)
        for i, j, seconds in zip(ix.tolist(), iy.tolist(), dt_s.tolist(), strict=True):
            occupancy_s[(i, j)] = occupancy_s.get((i, j), 0.0) + seconds
    return CellFigures(per_run, steps, occupancy_s)


def overlap(a_s: dict[tuple[int, int], float], b_s: dict[tuple[int, int], float]) -> float | None:
    """Histogram intersection of two occupancies' shares of time (None: one is empty)."""
    total_a, total_b = sum(a_s.values()), sum(b_s.values())
    if total_a <= 0.0 or total_b <= 0.0:
        return None
    return sum(min(a_s[k] / total_a, b_s[k] / total_b) for k in a_s.keys() & b_s.keys())


def halves(runs: Sequence[Run]) -> tuple[list[Run], list[Run]] | None:
    """The runs of the lower half of the repeat numbers and the rest (repeats 1-2 and
    3-4 of four); None where all runs share one repeat number."""
    repeats = sorted({run.repeat for run in runs})
    if len(repeats) < 2:
        return None
    first = set(repeats[: len(repeats) // 2])
    return [r for r in runs if r.repeat in first], [r for r in runs if r.repeat not in first]
