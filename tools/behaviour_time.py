"""Where a method's time goes: the share of control steps each behaviour ran, from step logs.

    osl-lite trials --scenario fusion-turbulent-v1 --method fusion-bayes --trials 100 --logs runs/t
    python tools/behaviour_time.py runs/t

For every behaviour it prints the share of all steps, of the steps of the trials that found
the source (a log whose last row is `declare`) and of those that did not; a Markdown table
(or `--json PATH`). Reads only the step log's `behaviour` column (osl_lite/steplog.py).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections import Counter
from pathlib import Path

FOUND_BEHAVIOUR = "declare"  # the row that ends a found search (arbiter.py, id 1)


def behaviour_counts(log: Path) -> tuple[Counter[str], bool]:
    """Steps per behaviour in one step log, and whether the search found the source."""
    counts: Counter[str] = Counter()
    last = None
    with log.open(newline="") as f:
        for row in csv.DictReader(f):
            last = row["behaviour"]
            counts[last] += 1
    return counts, last == FOUND_BEHAVIOUR


def shares(logs: list[Path]) -> dict:
    """{"trials", "found", "behaviours": {name: {"all", "found", "not_found"}}} in [0, 1]."""
    totals = {"all": Counter(), "found": Counter(), "not_found": Counter()}
    found = 0
    for log in logs:
        counts, was_found = behaviour_counts(log)
        found += was_found
        totals["all"].update(counts)
        totals["found" if was_found else "not_found"].update(counts)

    def share(group: str, name: str) -> float | None:
        steps = sum(totals[group].values())
        return round(totals[group][name] / steps, 4) if steps else None

    names = [name for name, _ in totals["all"].most_common()]
    return {
        "trials": len(logs),
        "found": found,
        "behaviours": {name: {group: share(group, name) for group in totals} for name in names},
    }


def table(result: dict) -> str:
    def pct(value: float | None) -> str:
        return "-" if value is None else f"{100 * value:.1f} %"

    lines = [
        f"{result['found']} of {result['trials']} trials found the source",
        "",
        "| behaviour | all steps | steps of found trials | steps of the others |",
        "|---|---|---|---|",
    ]
    for name, s in result["behaviours"].items():
        lines.append(f"| {name} | {pct(s['all'])} | {pct(s['found'])} | {pct(s['not_found'])} |")
    return "\n".join(lines)


def comparison_table(runs: list[tuple[str, dict]]) -> str:
    """Several runs' shares side by side (docs/fusion-bayes.md): a column per (name,
    `shares` result), a row per behaviour any of them ran; in parentheses the share in the
    trials that did not find the source."""
    names: list[str] = []
    for _, run in runs:
        names += [n for n in run["behaviours"] if n not in names]
    header = " | ".join(f"{stem} ({run['found']}/{run['trials']} found)" for stem, run in runs)
    lines = [f"| behaviour | {header} |", "|---|" + "---|" * len(runs)]
    for name in names:
        cells = []
        for _, run in runs:
            share = run["behaviours"].get(name)
            if share is None:
                cells.append("-")
            else:
                others = share["not_found"]
                cells.append(
                    f"{100 * share['all']:.1f} %"
                    + ("" if others is None else f" (failures {100 * others:.1f} %)")
                )
        lines.append(f"| {name} | {' | '.join(cells)} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("logs", type=Path, help="folder of seedNNNN-startK.csv step logs")
    parser.add_argument("--json", type=Path, help="write the shares here")
    args = parser.parse_args(argv)
    paths = sorted(args.logs.glob("seed*-start*.csv")) if args.logs.is_dir() else []
    if not paths:
        parser.error(f"{args.logs} holds no seedNNNN-startK.csv step logs")
    try:
        result = shares(paths)
    except (KeyError, csv.Error, UnicodeDecodeError) as exc:
        print(f"behaviour_time: error: not a step log ({exc!r})", file=sys.stderr)
        return 2
    print(table(result))
    if args.json:
        args.json.write_text(json.dumps(result, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
