"""Judge a network without the test arenas: how often it finds the source on drawn arenas
that no dataset holds, with its expert's result beside it.

    python tools/validate_policy.py --driver fnn-moth            # models_onnx/
    OSL_LITE_MODELS_DIR=runs/models/m1 python tools/validate_policy.py --driver lstm-moth

Two sets (docs/policies.md, "Choosing between networks without the test arenas"):
- open: trace-train-r900 .. r979, one trial each, seed 9000 on;
- wall: the first 30 drawn arenas from r1000 on whose source is within 1.0 m of a side
  wall (trace-unseen-a's kind of arena, train_arenas.near_wall_arenas), two trials each.
The training commands use no drawn arena from r900 on (docs/policies.md, "Making them
again") but r1500 .. r1699; the wall set ends at r1145. It runs the trials through
`osl-lite demos`' recorder (the driver drives, the expert labels in shadow) and prints
found / trials for the expert and the driver on each set.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from osl_lite.policy.demos import record, train_scenarios
from osl_lite.policy.train_arenas import near_wall_arenas

OPEN_FIRST, OPEN_COUNT = 900, 80
WALL_FIRST, WALL_COUNT, WALL_WITHIN_M, WALL_TRIALS_EACH = 1000, 30, 1.0, 2
SEED = 9000
TRAINED_FROM = 1500  # the round-2 DAgger arenas r1500 .. r1699 (docs/policies.md)
DRIVERS = ("fnn-moth", "lstm-moth", "fnn-bayes", "lstm-bayes")


def validation_sets(open_count: int = OPEN_COUNT, wall_count: int = WALL_COUNT) -> dict:
    """{set name: (scenario ids, trials)}."""
    wall = near_wall_arenas(wall_count, WALL_FIRST, WALL_WITHIN_M)
    last = int(wall[-1].removeprefix("trace-train-r").split("-v")[0])
    if last >= TRAINED_FROM:  # never into the round-2 DAgger arenas
        raise ValueError(f"the wall set reaches trace-train-r{last}, a training arena")
    return {
        "open": (train_scenarios(2, (), open_count, OPEN_FIRST), open_count),
        "wall": (wall, WALL_TRIALS_EACH * len(wall)),
    }


def found(expert: str, driver: str | None, scenarios: tuple[str, ...], trials: int) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        provenance = record(
            expert, trials, Path(tmp) / "validation.npz", SEED, scenarios=scenarios, driver=driver
        )
    return int(provenance["found"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--driver", choices=DRIVERS, required=True)
    parser.add_argument("--no-expert", action="store_true", help="skip the expert's runs")
    args = parser.parse_args(argv)
    expert = args.driver.split("-")[1]
    for name, (scenarios, trials) in validation_sets().items():
        line = f"{name}: {args.driver} {found(expert, args.driver, scenarios, trials)}/{trials}"
        if not args.no_expert:
            line += f", {expert} {found(expert, None, scenarios, trials)}/{trials}"
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
