"""How the searches that found the source got there: along a wall, or through open air.

    osl-lite trials --scenario fusion-turbulent-v2 --method olfaction --trials 100 --logs runs/t
    python tools/arrivals.py fusion-turbulent-v2 runs/t

For every step log whose last row is `declare` it takes the last `--window` seconds before
the source was declared and asks: was the robot within `--wall` of a wall (or a box) on
most of those steps, and which behaviour ran most of them? It prints the counts, and the
arrival points' side of the source (the bearing from the source to the last pose, in
quarters: +x, +y, -x, -y). Reads the step log's t, x, y and behaviour columns
(osl_lite/steplog.py) and the scenario's arena.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from collections import Counter
from pathlib import Path

from osl_lite.sim.arena import Arena
from osl_lite.sim.scenarios import UnknownScenario, get_scenario

FOUND_BEHAVIOUR = "declare"  # the row that ends a found search (arbiter.py, id 1)
QUARTERS = ("+x", "+y", "-x", "-y")  # bearing from the source, centred on each axis


def wall_distance_m(arena: Arena, x_m: float, y_m: float) -> float:
    """Distance [m] from a point to the nearest wall or box face (0 inside a box)."""
    walls = min(x_m - arena.x_min_m, arena.x_max_m - x_m, y_m - arena.y_min_m, arena.y_max_m - y_m)
    boxes = [
        math.hypot(
            max(b.x_min_m - x_m, 0.0, x_m - b.x_max_m), max(b.y_min_m - y_m, 0.0, y_m - b.y_max_m)
        )
        for b in arena.boxes
    ]
    return min([walls, *boxes])


def arrival(rows: list[dict[str, str]], arena: Arena, window_s: float, wall_m: float) -> dict:
    """One found search's last `window_s` seconds: share of steps near a wall, the behaviour
    of most steps (the final `declare` row left out) and the last pose."""
    t_end = float(rows[-1]["t"])
    last = [r for r in rows[:-1] if float(r["t"]) >= t_end - window_s] or rows[-1:]
    near = sum(wall_distance_m(arena, float(r["x"]), float(r["y"])) <= wall_m for r in last)
    behaviour = Counter(r["behaviour"] for r in last).most_common(1)[0][0]
    return {
        "near_wall_share": near / len(last),
        "behaviour": behaviour,
        "x_m": float(rows[-1]["x"]),
        "y_m": float(rows[-1]["y"]),
    }


def quarter(source_xy_m: tuple[float, float], x_m: float, y_m: float) -> str:
    """The side of the source a point lies on: the nearest of +x, +y, -x, -y."""
    bearing = math.atan2(y_m - source_xy_m[1], x_m - source_xy_m[0])
    return QUARTERS[round(bearing / (0.5 * math.pi)) % 4]


def arrivals(scenario_id: str, logs: list[Path], window_s: float, wall_m: float) -> dict:
    """{"trials", "found", "along_walls", "behaviours": {name: n}, "sides": {quarter: n}}."""
    scenario = get_scenario(scenario_id)
    along, behaviours, sides, found = 0, Counter(), Counter(), 0
    for log in logs:
        with log.open(newline="") as f:
            rows = list(csv.DictReader(f))
        if not rows or rows[-1]["behaviour"] != FOUND_BEHAVIOUR:
            continue
        found += 1
        a = arrival(rows, scenario.arena, window_s, wall_m)
        along += a["near_wall_share"] > 0.5
        behaviours[a["behaviour"]] += 1
        sides[quarter(scenario.source_xy_m, a["x_m"], a["y_m"])] += 1
    return {
        "scenario": scenario_id,
        "trials": len(logs),
        "found": found,
        "window_s": window_s,
        "wall_m": wall_m,
        "along_walls": along,
        "behaviours": dict(behaviours.most_common()),
        "sides": {q: sides[q] for q in QUARTERS},
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", help="the scenario id the logs were run on")
    parser.add_argument("logs", type=Path, help="folder of step logs (`trials --logs`)")
    parser.add_argument("--window", type=float, default=15.0, help="seconds before arrival")
    parser.add_argument("--wall", type=float, default=0.6, help="near a wall within [m]")
    parser.add_argument("--json", type=Path, help="write the counts here")
    args = parser.parse_args(argv)
    logs = sorted(args.logs.glob("*.csv"))
    if not logs:
        print(f"arrivals: no step logs (*.csv) in {args.logs}", file=sys.stderr)
        return 2
    if not (args.window > 0 and args.wall > 0):
        print("arrivals: --window and --wall must be positive", file=sys.stderr)
        return 2
    try:
        result = arrivals(args.scenario, logs, args.window, args.wall)
    except UnknownScenario as exc:
        print(f"arrivals: {exc}", file=sys.stderr)
        return 2
    if args.json:
        args.json.write_text(json.dumps(result, indent=1) + "\n")
    print(
        f"{result['scenario']}: {result['found']} of {result['trials']} found; "
        f"{result['along_walls']} spent most of their last {args.window:g} s within "
        f"{args.wall:g} m of a wall or box"
    )
    print(
        "behaviour of most of those steps: "
        + ", ".join(f"{k} {v}" for k, v in result["behaviours"].items())
    )
    print(
        "arrival side of the source: " + ", ".join(f"{k} {v}" for k, v in result["sides"].items())
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
