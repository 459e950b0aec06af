"""Judge a network without the test arenas: how often it finds the source on drawn arenas
that no dataset holds, with its expert's result beside it.

    python tools/validate_policy.py --driver fnn-moth            # models_onnx/
    OSL_LITE_MODELS_DIR=runs/models/m1 python tools/validate_policy.py --driver lstm-moth

Four sets (docs/policies.md, "Choosing between networks without the test arenas"):
- open: trace-train-r900 .. r979, one trial each, seed 9000 on;
- wall: the first 30 drawn arenas from r1000 on whose source is within 1.0 m of a side
  wall (trace-unseen-a's kind of arena, train_arenas.near_wall_arenas), two trials each;
- upwind: the first 20 drawn arenas from r2000 on with the wind along x and the source
  within 0.75 m of the upwind wall (trace-unseen-a's and c's kind,
  train_arenas.upwind_wall_arenas), two trials each;
- corner: the first 20 drawn arenas from r3000 on whose source is within 1.0 m of a side
  wall and 1.0 m of the upwind wall (trace-unseen-a's kind, train_arenas.corner_arenas;
  all with the wind along y), two trials each.
The training commands use no drawn arena from r900 to r1127 or from r2000 to r3995
(docs/policies.md, "Making them again"); the wall set ends at r1127, the upwind set at
r2680, the corner set at r3995. It runs the trials through
`osl-lite demos`' recorder (the driver drives, the expert labels in shadow) and prints
found / trials for the expert and the driver on each set. `--seed` draws the same sets'
trials again with other seeds (trial i of a set runs with seed SEED + i): more trials on
the same arenas, where two networks are too close to tell apart.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from osl_lite.training.demos import record, train_scenarios
from osl_lite.training.train_arenas import corner_arenas, near_wall_arenas, upwind_wall_arenas

OPEN_FIRST, OPEN_COUNT = 900, 80
WALL_FIRST, WALL_COUNT, WALL_WITHIN_M, WALL_TRIALS_EACH = 1000, 30, 1.0, 2
UPWIND_FIRST, UPWIND_COUNT, UPWIND_WITHIN_M, UPWIND_TRIALS_EACH = 2000, 20, 0.75, 2
CORNER_FIRST, CORNER_COUNT, CORNER_WITHIN_M, CORNER_TRIALS_EACH = 3000, 20, 1.0, 2
SEED = 9000
DRIVERS = ("fnn-moth", "lstm-moth", "fnn-bayes", "lstm-bayes")
SETS = ("open", "wall", "upwind", "corner")


def _index(scenario_id: str) -> int:
    return int(scenario_id.removeprefix("trace-train-r").split("-v")[0])


def validation_sets(
    open_count: int = OPEN_COUNT,
    wall_count: int = WALL_COUNT,
    upwind_count: int = UPWIND_COUNT,
    corner_count: int = CORNER_COUNT,
) -> dict:
    """{set name: (scenario ids, trials)}."""
    wall = near_wall_arenas(wall_count, WALL_FIRST, WALL_WITHIN_M)
    if _index(wall[-1]) >= UPWIND_FIRST:  # the sets never share an arena
        raise ValueError(f"the wall set reaches {wall[-1]}, in the upwind set's range")
    upwind = upwind_wall_arenas(upwind_count, UPWIND_FIRST, UPWIND_WITHIN_M)
    if _index(upwind[-1]) >= CORNER_FIRST:
        raise ValueError(f"the upwind set reaches {upwind[-1]}, in the corner set's range")
    corner = corner_arenas(corner_count, CORNER_FIRST, CORNER_WITHIN_M, CORNER_WITHIN_M)
    return {
        "open": (train_scenarios(2, (), open_count, OPEN_FIRST), open_count),
        "wall": (wall, WALL_TRIALS_EACH * len(wall)),
        "upwind": (upwind, UPWIND_TRIALS_EACH * len(upwind)),
        "corner": (corner, CORNER_TRIALS_EACH * len(corner)),
    }


def found(
    expert: str, driver: str | None, scenarios: tuple[str, ...], trials: int, seed: int = SEED
) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        provenance = record(
            expert, trials, Path(tmp) / "validation.npz", seed, scenarios=scenarios, driver=driver
        )
    return int(provenance["found"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--driver", choices=DRIVERS, required=True)
    parser.add_argument("--no-expert", action="store_true", help="skip the expert's runs")
    parser.add_argument(
        "--sets", nargs="+", choices=SETS, default=list(SETS), help="the sets to run (all)"
    )
    parser.add_argument(
        "--seed", type=int, default=SEED, help=f"the first trial's seed (default {SEED})"
    )
    args = parser.parse_args(argv)
    expert = args.driver.split("-")[1]
    for name, (scenarios, trials) in validation_sets().items():
        if name not in args.sets:
            continue
        driven = found(expert, args.driver, scenarios, trials, args.seed)
        line = f"{name}: {args.driver} {driven}/{trials}"
        if not args.no_expert:
            line += f", {expert} {found(expert, None, scenarios, trials, args.seed)}/{trials}"
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
