"""Benchmarks of 000's expert planners (`osl-lite bench`, keys `source_grid`,
`moth_step_us`, `bayes_step_us`).

- source_grid.default / .x4: one map update (push the period's wind, update at the
  robot's position) of the fixed-point grid and of the float64 reference, timed on the
  same seeded sequence of winds, positions and hits, interleaved update by update so that
  both see the same machine state: p50, p99, max [us]; `max_abs_error` is the largest
  max_i |P_fixed,i - P_float,i| over the sequence. `default` is config.Bayes (0.1 m cells
  over 9 x 4 m, 30 s window: 3600 cells); `x4` has four times the cells (0.05 m: 14400).
- source_grid.default.memory: tracemalloc's traced bytes before and after MEMORY_UPDATES
  fixed-point updates (after a warm-up), and the process's peak RSS before and after:
  7200 updates are 30 minutes of the 0.25 s sensor period (2 hours at dt_w = 1 s).
- moth_step_us / bayes_step_us: wall time of the whole `Controller.step` (perception,
  planner, arbitration, heading control, limits) over every step of the Table II trials
  (trace-table2-v1, seeds 0-9): p50, p99, max.

Measurements of this machine, never asserted in a test.
"""

from __future__ import annotations

import gc
import math
import resource
import time
import tracemalloc
from collections.abc import Callable

import numpy as np

from osl_lite.bench.stats import figures_text, percentiles_us, sci_text
from osl_lite.config import Bayes, SearchArea
from osl_lite.controller import Controller
from osl_lite.loop import SimBackend, run_loop
from osl_lite.planners.source_grid import FixedSourceGrid, FloatSourceGrid, GridSpec
from osl_lite.sim.env import OslEnv
from osl_lite.sim.scenarios import get_scenario
from osl_lite.trials import controller_config_for

GRID_SEED = 0
TIMED_UPDATES = {"default": 2000, "x4": 500}
GRID_SCALE = {"default": 1, "x4": 2}  # cell side divided by 2: four times the cells
MEMORY_UPDATES = 7200  # 30 min at the 0.25 s sensor period
MEMORY_WARMUP = 100
STEP_SCENARIO = "trace-table2-v1"
STEP_SEEDS = tuple(range(10))  # Table II's 10 tests: 5 from each start


def _sequence(count: int, seed: int = GRID_SEED):
    """Seeded winds (meandering, 0.05-0.5 m/s), a random walk inside 000's arena, and
    hits at 30 %: (ux [m/s], uy [m/s], x [m], y [m], hit)."""
    rng = np.random.default_rng(seed)
    heading = rng.uniform(-math.pi, math.pi)
    x, y = -0.5, 3.5
    for _ in range(count):
        heading += rng.normal(0.0, 0.2)
        speed = rng.uniform(0.05, 0.5)
        x = float(np.clip(x + rng.normal(0.0, 0.15), -2.4, 1.4))
        y = float(np.clip(y + rng.normal(0.0, 0.15), -0.9, 7.9))
        yield speed * math.cos(heading), speed * math.sin(heading), x, y, bool(rng.random() < 0.3)


def bench_grid(spec: GridSpec, updates: int) -> dict:
    """Fixed and float update times on one sequence, and their largest posterior gap."""
    fixed, ref = FixedSourceGrid(spec), FloatSourceGrid(spec)
    fixed_ns: list[int] = []
    float_ns: list[int] = []
    worst = 0.0
    for ux, uy, x, y, hit in _sequence(updates):
        began = time.perf_counter_ns()
        fixed.push_wind(ux, uy)
        fixed.update(x, y, hit)
        fixed_ns.append(time.perf_counter_ns() - began)
        began = time.perf_counter_ns()
        ref.push_wind(ux, uy)
        ref.update(x, y, hit)
        float_ns.append(time.perf_counter_ns() - began)
        worst = max(worst, float(np.max(np.abs(fixed.posterior() - ref.posterior()))))
    return {
        "cells": spec.cells,
        "nx": spec.nx,
        "ny": spec.ny,
        "cell_m": spec.cell_m,
        "window": spec.window,
        "q_log": fixed.q_log,
        "fixed_update_us": percentiles_us(fixed_ns),
        "float_update_us": percentiles_us(float_ns),
        "max_abs_error": float(f"{worst:.3g}"),
    }


def _peak_rss_bytes() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB


def bench_grid_memory(spec: GridSpec, updates: int = MEMORY_UPDATES) -> dict:
    """Traced and peak-RSS bytes before and after `updates` fixed-point updates."""
    grid = FixedSourceGrid(spec)
    steps = list(_sequence(updates + MEMORY_WARMUP, seed=GRID_SEED + 1))
    for ux, uy, x, y, hit in steps[:MEMORY_WARMUP]:
        grid.push_wind(ux, uy)
        grid.update(x, y, hit)
        grid.max_probability()
    gc.collect()
    tracemalloc.start()
    traced_before, _ = tracemalloc.get_traced_memory()
    rss_before = _peak_rss_bytes()
    for ux, uy, x, y, hit in steps[MEMORY_WARMUP:]:
        grid.push_wind(ux, uy)
        grid.update(x, y, hit)
        grid.max_probability()
    gc.collect()
    traced_after, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {
        "updates": updates,
        "traced_growth_bytes": traced_after - traced_before,
        "traced_peak_above_start_bytes": traced_peak - traced_before,
        "peak_rss_growth_bytes": _peak_rss_bytes() - rss_before,
    }


def bench_controller_steps(method: str) -> dict[str, float]:
    scenario = get_scenario(STEP_SCENARIO)
    config = controller_config_for(scenario, {})
    step_ns: list[int] = []
    for seed in STEP_SEEDS:
        env = OslEnv(scenario)
        backend = SimBackend(env, seed=seed, start_index=seed % len(scenario.starts))
        report = run_loop(Controller(config, method), backend, keep_timings=True)
        step_ns.extend(report.step_ns)
    return percentiles_us(step_ns)


def bench_planners(announce: Callable[[str], None] = lambda name: None) -> dict:
    """Every planner figure; `announce(name)` is called as each starts to be measured."""
    area = SearchArea()
    source_grid = {}
    for name, scale in GRID_SCALE.items():
        announce(f"source_grid.{name} (fixed-point and float64 map updates)")
        spec = GridSpec.from_config(Bayes(), area, scale=scale)
        source_grid[name] = bench_grid(spec, TIMED_UPDATES[name])
    announce(f"source_grid.default.memory ({MEMORY_UPDATES} updates)")
    memory = bench_grid_memory(GridSpec.from_config(Bayes(), area))
    source_grid["default"]["memory"] = memory
    source_grid["default"]["memory_growth_bytes"] = memory["traced_growth_bytes"]
    announce(f"moth_step_us ({len(STEP_SEEDS)} {STEP_SCENARIO} trials)")
    moth = bench_controller_steps("moth")
    announce(f"bayes_step_us ({len(STEP_SEEDS)} {STEP_SCENARIO} trials)")
    bayes = bench_controller_steps("bayes")
    return {
        "source_grid": source_grid,
        "moth_step_us": moth,
        "bayes_step_us": bayes,
        "planner_steps": {"scenario": STEP_SCENARIO, "seeds": list(STEP_SEEDS)},
    }


def markdown_table(bench: dict) -> str:
    """The fixed-point grid and expert-step figures of a bench JSON (docs/benchmarks.md)."""
    grid = bench["source_grid"]
    d, x4 = grid["default"], grid["x4"]
    mem = d["memory"]
    keys = ("p50", "p99", "max")
    return "\n".join(
        [
            "| figure | target | measured |",
            "|---|---|---|",
            f"| map update, default grid ({d['cells']} cells of {d['cell_m']} m, "
            f"{d['window']} s window, Q{d['q_log']}): fixed-point p50 / p99 / max "
            f"| p99 <= 1 ms | {figures_text(d['fixed_update_us'], keys, 'us')} |",
            f"| the same, float64 reference, same run | fixed no slower "
            f"| {figures_text(d['float_update_us'], keys, 'us')} |",
            f"| map update, four times the cells ({x4['cells']} of {x4['cell_m']} m): "
            f"fixed / float64 p50, p99 | - "
            f"| {x4['fixed_update_us']['p50']:.0f}, {x4['fixed_update_us']['p99']:.0f} / "
            f"{x4['float_update_us']['p50']:.0f}, {x4['float_update_us']['p99']:.0f} us |",
            f"| max_i \\|P_fixed - P_float\\| over the {d['fixed_update_us']['samples']} "
            f"benchmark updates (default / x4) | <= 1.5e-3, the bound "
            f"`tests/test_source_grid.py` checks "
            f"| {sci_text(d['max_abs_error'])} / {sci_text(x4['max_abs_error'])} |",
            f"| memory over {mem['updates']} fixed-point updates: traced growth, peak-RSS "
            f"growth (transient peak within an update) | flat "
            f"| {mem['traced_growth_bytes']} B, {mem['peak_rss_growth_bytes']} B "
            f"({mem['traced_peak_above_start_bytes'] / 1000:.0f} kB) |",
            "| `moth_step_us` p50 / p99 (whole controller step, "
            f"{bench['planner_steps']['scenario']}"
            f" trials, {bench['moth_step_us']['samples']} steps) | - "
            f"| {figures_text(bench['moth_step_us'], ('p50', 'p99'), 'us')} |",
            f"| `bayes_step_us` p50 / p99 (a map update every 10th step, "
            f"{bench['bayes_step_us']['samples']} steps) | - "
            f"| {figures_text(bench['bayes_step_us'], ('p50', 'p99'), 'us')} |",
        ]
    )
