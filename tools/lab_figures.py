"""The figures of a lab's own runs that size the `-v3` arenas (docs/lab.md), recomputed.

    python tools/lab_figures.py ../shared/data/lab-runs
    python tools/lab_figures.py --step-logs DIR      # `osl-lite trials --logs DIR` runs

From runs in the layout of shared/data/lab-runs (or a folder of simulated step logs), on
the walls and obstacles of `fusion-laminar-v3`, it prints:

- **the avoid blips**: the share of samples in `obstacle-avoid` where the robot's centre
  is more than OPEN_CLEARANCE_M from every surface (no guard beam of the lab's controller
  reaches one there), for the fusion and llm runs, and the per-beam probability of a beam
  without a return that it implies over GUARD_BEAMS beams: d = 1 - (1 - share)^(1/7);
- **the headings upwind**: in `olfaction` steps (the lab's "In": the robot heads into the
  wind it measures) that last HALF_WINDOW_S either side and move at least
  MIN_MOVE_M over that window, the downwind angle heading + 180 deg; per 1 m strip of x,
  and pooled over x >= 0 (fan 1's tilt), x >= -1 m (the meander's spread) and
  x < -1.5 m (the room's far field): the count, the circular mean and the circular
  standard deviation sqrt(-2 ln R), R the mean resultant length; and, for x >= -1 m, the
  strips' standard deviations averaged by their counts (the spread about each strip's own
  mean, the figure the meander's gain is sized on). `--methods` picks whose runs.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

OPEN_CLEARANCE_M = 1.2  # the lab's longest guard distance, 1.0 m, plus the laser's offset
GUARD_BEAMS = 7  # 0, +-22.5, +-45, +-90 deg
HALF_WINDOW_S = 0.4  # a heading from the displacement over +-0.4 s
MIN_MOVE_M = 0.045  # 0.056 m/s over 0.8 s: driving, not turning on the spot
BLIP_METHODS = ("fusion", "llm")
POOLS = (
    ("x >= 0 m", 0.0, math.inf),
    ("x >= -1 m", -1.0, math.inf),
    ("x < -1.5 m", -math.inf, -1.5),
)


def clearance_m(arena, x_m: float, y_m: float) -> float:
    """Distance [m] from (x, y) to the nearest wall or obstacle edge."""
    polygons = (arena.wall_polygon(), *arena.obstacle_polygons())
    return min(p.boundary_distance_at(x_m, y_m) for p in polygons)


def blip_share(runs, arena, methods=BLIP_METHODS) -> tuple[float, float]:
    """(share of open-space samples in obstacle-avoid, seconds of open space)."""
    open_n = avoid_n = 0
    open_s = 0.0
    for run in runs:
        if run.method not in methods:
            continue
        dt_s = np.diff(run.t_s, append=run.t_s[-1])
        for x, y, b, dt in zip(run.x_m, run.y_m, run.behaviour, dt_s, strict=True):
            if clearance_m(arena, float(x), float(y)) > OPEN_CLEARANCE_M:
                open_n += 1
                open_s += float(dt)
                avoid_n += b == "obstacle-avoid"
    return (avoid_n / open_n if open_n else math.nan), open_s


def dropout_per_beam(share: float) -> float:
    """d = 1 - (1 - share)^(1 / GUARD_BEAMS): a beam's chance that makes `share` of scans
    have at least one guard beam without a return."""
    return 1.0 - (1.0 - share) ** (1.0 / GUARD_BEAMS)


def downwind_samples(runs, methods: tuple[str, ...]) -> list[tuple[float, float]]:
    """(x [m], downwind [rad]) of each sample inside a steady, moving olfaction step."""
    out = []
    for run in runs:
        if run.method not in methods:
            continue
        t, x, y, b = run.t_s, run.x_m, run.y_m, run.behaviour
        for i in range(len(t)):
            lo = int(np.searchsorted(t, t[i] - HALF_WINDOW_S - 1e-9))
            hi = int(np.searchsorted(t, t[i] + HALF_WINDOW_S + 1e-9, side="right")) - 1
            whole = t[i] - t[lo] >= HALF_WINDOW_S - 1e-6 and t[hi] - t[i] >= HALF_WINDOW_S - 1e-6
            if not whole or any(b[j] != "olfaction" for j in range(lo, hi + 1)):
                continue
            dx, dy = x[hi] - x[lo], y[hi] - y[lo]
            if math.hypot(dx, dy) < MIN_MOVE_M:
                continue
            out.append((float(x[i]), math.atan2(dy, dx) + math.pi))
    return out


def circular(angles_rad: list[float]) -> tuple[int, float, float]:
    """(count, circular mean [deg, 0-360), circular sd [deg])."""
    if not angles_rad:
        return 0, math.nan, math.nan
    a = np.asarray(angles_rad)
    c, s = float(np.cos(a).mean()), float(np.sin(a).mean())
    r = max(math.hypot(c, s), 1e-12)
    return (
        len(a),
        math.degrees(math.atan2(s, c)) % 360.0,
        math.degrees(math.sqrt(-2.0 * math.log(r))),
    )


def read_step_logs(folder: Path):
    """A folder of step logs (`osl-lite trials --logs`) as runs of the lab's layout."""
    from osl_lite.lab.runs import make_run
    from osl_lite.steplog import read_log

    runs = []
    for k, path in enumerate(sorted(folder.glob("*.csv"))):
        rows = read_log(path)
        runs.append(
            make_run(
                "sim",
                "one-fan",
                1,
                k + 1,
                [float(r["t"]) for r in rows],
                [float(r["x"]) for r in rows],
                [float(r["y"]) for r in rows],
                [r["behaviour"] for r in rows],
            )
        )
    return runs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data_dir", nargs="?", type=Path, help="a folder of lab runs")
    parser.add_argument("--step-logs", type=Path, help="a folder of simulated step logs")
    parser.add_argument("--scenario", default="fusion-laminar-v3", help="whose arena")
    parser.add_argument(
        "--methods", default="fusion,olfaction,vision", help="whose runs give the headings"
    )
    args = parser.parse_args(argv)
    if (args.data_dir is None) == (args.step_logs is None):
        parser.error("give a data folder or --step-logs, one of them")
    from osl_lite.lab.runs import LabDataError, read_lab_runs
    from osl_lite.sim.scenarios import get_scenario

    try:
        runs = read_lab_runs(args.data_dir) if args.data_dir else read_step_logs(args.step_logs)
    except (LabDataError, OSError) as exc:
        print(f"lab_figures: {exc}", file=sys.stderr)
        return 2
    if not runs:
        where = args.data_dir or args.step_logs
        print(f"lab_figures: {where}: no runs (a step log is a *.csv of `--logs`)", file=sys.stderr)
        return 2
    arena = get_scenario(args.scenario).arena
    methods = BLIP_METHODS if args.data_dir else ("sim",)
    share, open_s = blip_share(runs, arena, methods)
    print(f"avoid blips ({', '.join(methods)}): {100 * share:.1f} % of {open_s:.0f} s in open")
    print(f"  space -> {dropout_per_beam(share):.4f} per beam per scan over {GUARD_BEAMS} beams")
    heading_methods = tuple(args.methods.split(",")) if args.data_dir else ("sim",)
    samples = downwind_samples(runs, heading_methods)
    print(f"downwind in olfaction steps ({', '.join(heading_methods)}): n, mean, sd [deg]")
    near = []  # (n, sd) of the strips from x = -1 m
    for strip in sorted({math.floor(x) for x, _ in samples}):
        n, mean, sd = circular([a for x, a in samples if math.floor(x) == strip])
        print(f"  x {strip:+d}..{strip + 1:+d} m: {n:5d} {mean:6.1f} {sd:5.1f}")
        if strip >= -1:
            near.append((n, sd))
    for name, lo, hi in POOLS:
        n, mean, sd = circular([a for x, a in samples if lo <= x < hi])
        print(f"  {name:>10}: {n:5d} {mean:6.1f} {sd:5.1f}")
    if near:
        total = sum(n for n, _ in near)
        spread = sum(n * sd for n, sd in near) / total
        print(f"  the strips from x = -1 m: their sd averaged by count {spread:.1f} ({total})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
