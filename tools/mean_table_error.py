"""How far the meander's table of the jets' steady field is from the jets' formula.

    python tools/mean_table_error.py fusion-turbulent-v3 --subcells 6,12,25

Per table size (`MeanderParams.mean_subcells`: n x n cells a meander cell), the error
|U_table - U| [m/s] over points drawn uniformly on the arena's free floor (seeded): its
root mean square, 99th percentile and largest value, beside the mean and largest |U|, and
the time to build the table. docs/lab.md's row "the jets' steady field" quotes it.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

import numpy as np

from osl_lite.sim.arena import FREE
from osl_lite.sim.meander import MeanderingWind, mean_table
from osl_lite.sim.scenarios import UnknownScenario, get_scenario
from osl_lite.sim.wind import WindField

POINTS = 200_000  # drawn over the walls' bounding box; those on the free floor are kept


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", help="a scenario id with a meander, e.g. fusion-turbulent-v3")
    parser.add_argument("--subcells", default="6,12,25", help="table sizes n, e.g. 6,12,25")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    try:
        scenario = get_scenario(args.scenario)
        sizes = [int(n) for n in args.subcells.split(",")]
    except (UnknownScenario, ValueError) as exc:
        print(f"mean_table_error: {exc}")
        return 2
    if scenario.meander is None or min(sizes) < 1:
        print("mean_table_error: needs a scenario with a meander and sizes n >= 1")
        return 2
    # the meander's mean: the jets' steady field, as make_wind gives it
    formula = WindField(
        scenario.fans + scenario.image_fans, scenario.background_mps, scenario.circulation
    ).velocity_array
    arena = scenario.arena
    rng = np.random.default_rng(args.seed)
    x = rng.uniform(arena.x_min_m, arena.x_max_m, POINTS)
    y = rng.uniform(arena.y_min_m, arena.y_max_m, POINTS)
    free = arena.region_code(x, y) == FREE
    x, y = x[free], y[free]
    truth = formula(x, y)
    speed = np.hypot(truth[0], truth[1])
    print(
        f"{args.scenario}: {x.size} points on the free floor, |U| mean {speed.mean():.3f}, "
        f"largest {speed.max():.2f} m/s"
    )
    for n in sizes:
        params = dataclasses.replace(scenario.meander, mean_subcells=n)
        began = time.perf_counter()
        table = mean_table(formula, params)
        built_s = time.perf_counter() - began
        wind = MeanderingWind(formula, params, table=table)
        error = np.hypot(*(np.stack(wind.mean_velocity(x, y)) - truth))
        cell_cm = 100.0 * max(params.spacing_m) / n
        print(
            f"  n {n:3d} ({cell_cm:.1f} cm cells, {table.shape[1]:,} of them, built in "
            f"{1000 * built_s:.0f} ms): error rms {np.sqrt(np.mean(error**2)):.4f}, "
            f"p99 {np.quantile(error, 0.99):.4f}, largest {error.max():.3f} m/s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
