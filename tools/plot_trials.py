"""One panel per trial, coloured by behaviour (as 001 Figure 10), from a folder of step logs.

    osl-lite trials --scenario fusion-turbulent-v1 --method fusion --trials 20 --logs runs/t
    python tools/plot_trials.py fusion-turbulent-v1 runs/t runs/t.png

Needs the `plot` extra (matplotlib).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from osl_lite.plot import plot_trials
from osl_lite.sim.scenarios import get_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", help="the scenario the logs were made in")
    parser.add_argument("logs", type=Path, help="folder of seedNNNN-startK.csv step logs")
    parser.add_argument("out", type=Path, help="PNG to write")
    parser.add_argument("--first", type=int, default=20, help="plot at most this many logs")
    args = parser.parse_args()
    paths = sorted(args.logs.glob("*.csv"))[: args.first]
    if not paths:
        parser.error(f"no step logs (*.csv) in {args.logs}")
    print(plot_trials(get_scenario(args.scenario), paths, args.out, title=args.scenario))


if __name__ == "__main__":
    main()
