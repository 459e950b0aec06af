"""Plume benchmarks (`osl-lite bench`, key `plume`).

- step_us["100" | "1000" | "3000"]: wall time of one plume step (advection in the
  meandering wind of sim/meander.py, dispersion, growth, confinement, release) with that
  many live puffs, the wind's own step included: p50, p99, max.
- field_ms: one `concentration_field` query of 10,000 points (a 100 x 100 probe grid over
  the plume) at 1,000 live puffs: p50, p99, max [ms].

The puffs are Farrell 2002's open-field plume (sim/plume_stats.py), spun up and then held
at the wanted count by the puff cap, so every step works on that many live puffs.
"""

from __future__ import annotations

import time

import numpy as np

from osl_lite.bench.stats import figures_text, percentiles_us
from osl_lite.sim.plume_stats import FarrellSetting, developed_plume, holding

PUFF_COUNTS = (100, 1000, 3000)
STEPS_PER_COUNT = 300
FIELD_QUERIES = 30
FIELD_GRID_SIDE = 100  # 100 x 100 = 10,000 query points


def bench_plume() -> dict:
    rng = np.random.default_rng(1)
    step_us = {}
    field = None
    for puffs in PUFF_COUNTS:
        setting = holding(FarrellSetting(), puffs)
        wind, plume, _ = developed_plume(setting, seed=0)
        dt_s = setting.plume.dt_s
        samples_ns = []
        for _ in range(STEPS_PER_COUNT):
            began = time.perf_counter_ns()
            wind.step(dt_s, rng)
            plume.step(dt_s, wind, setting.region, rng)
            samples_ns.append(time.perf_counter_ns() - began)
        step_us[str(puffs)] = percentiles_us(samples_ns) | {"live_puffs": plume.n_puffs}
        if puffs == 1000:
            xs, ys = np.meshgrid(
                np.linspace(5.0, 45.0, FIELD_GRID_SIDE), np.linspace(-10.0, 10.0, FIELD_GRID_SIDE)
            )
            field_ns = []
            for _ in range(FIELD_QUERIES):
                began = time.perf_counter_ns()
                plume.concentration_field(xs, ys, 0.0)
                field_ns.append(time.perf_counter_ns() - began)
            stats_us = percentiles_us(field_ns)
            field = {
                k: (round(v / 1000.0, 3) if k != "samples" else v) for k, v in stats_us.items()
            }
            field["points"] = FIELD_GRID_SIDE * FIELD_GRID_SIDE
            field["live_puffs"] = plume.n_puffs
    return {"step_us": step_us, "field_ms": field}


def markdown_table(bench: dict) -> str:
    """The plume figures of a bench JSON, for docs/benchmarks.md."""
    plume = bench["plume"]
    rows = ["| figure | target | measured |", "|---|---|---|"]
    for puffs, step in plume["step_us"].items():
        rows.append(
            f"| `step_us.{puffs}` p50 / p99 / max: one plume step, meandering wind included "
            f"({step['live_puffs']:,} live puffs) | - "
            f"| {figures_text(step, ('p50', 'p99', 'max'), 'us', 0)} |"
        )
    field = plume["field_ms"]
    rows.append(
        f"| `field_ms` p50 / p99 / max: {field['points']:,} query points at "
        f"{field['live_puffs']:,} puffs | milliseconds "
        f"| {figures_text(field, ('p50', 'p99', 'max'), 'ms', 2)} |"
    )
    return "\n".join(rows)


if __name__ == "__main__":
    import json

    print(json.dumps(bench_plume(), indent=2))
