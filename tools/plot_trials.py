"""One panel per trial, coloured by behaviour (as 001 Figure 10), from a folder of step logs.

    osl-lite trials --scenario fusion-turbulent-v1 --method fusion --trials 20 --logs runs/t
    python tools/plot_trials.py fusion-turbulent-v1 runs/t runs/t.png

Needs the `plot` extra (matplotlib).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from osl_lite.config import read_toml, split_sections
from osl_lite.plot import plot_trials
from osl_lite.trials import resolve_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", help="the scenario the logs were made in")
    parser.add_argument("logs", type=Path, help="folder of seedNNNN-startK.csv step logs")
    parser.add_argument("out", type=Path, help="PNG to write")
    parser.add_argument("--first", type=int, default=20, help="plot at most this many logs")
    parser.add_argument("--config", type=Path, help="the TOML the trials ran with")
    args = parser.parse_args()
    scenario_part = split_sections(read_toml(args.config))[1] if args.config else {}
    paths = sorted(args.logs.glob("*.csv"))[: args.first]
    if not paths:
        parser.error(f"no step logs (*.csv) in {args.logs}")
    scenario = resolve_scenario(args.scenario, scenario_part)
    print(plot_trials(scenario, paths, args.out, title=args.scenario))


if __name__ == "__main__":
    main()
