"""Check README.md and docs/*.md against the code and the results they describe.

    python tools/check_docs.py            # check: one line per problem, exit status 1 if any
    python tools/check_docs.py --write    # regenerate the generated sections, then check

A generated section sits between two marker comments,

    <!-- begin generated: NAME (python tools/check_docs.py --write) -->
    ...
    <!-- end generated: NAME -->

and is rewritten from the code or from the JSON under results/ (GENERATORS says which);
by hand it is never edited. The check fails when a section differs from what the code or
the results would write now. Besides, it checks:

- every path in README.md's layout block exists (a name ending in / is a folder; `{a,b}.py`
  names two files) and every module under osl_lite/ is named there;
- every backticked repository path (first segment one of REPO_ROOTS) in README.md and
  docs/*.md exists, and every backticked `osl_lite.x.y` names a module or its attribute;
- every `osl-lite SUBCOMMAND` is a real subcommand of `osl_lite.cli.build_parser()`, each
  `--option` after it is one of that subcommand's options, and a lower-case `--scenario`,
  `--method` or experiment name is one that exists;
- README.md shows the two set-up commands exactly, and .ci/run runs the test command's steps;
- every ```toml block is a valid `--config` file (the CLI's own loaders), or, with a
  [sweep] table, a valid sweep grid file, every cell checked (osl_lite/sweep/grid.py), or,
  with `walls`, a valid site file (osl_lite/site.py);
- every backticked `controller.*`, `robot.*` or `scenario.*` key is one a --config file
  may set;
- every "`a` and `b` columns" names columns of the step log (`osl_lite.steplog.COLUMNS`).

Nothing is run: no trial, no benchmark. The generated tables read the JSON files that
`osl-lite experiment ... --json` and `osl-lite bench --json` wrote.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import importlib
import json
import re
import statistics
import sys
import tomllib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = ROOT / "docs"

# A backticked token whose first segment is one of these is a path that must exist.
REPO_ROOTS = (
    "osl_lite",
    "tools",
    "tests",
    "results",
    "docs",
    "examples",
    "firmware_protocol",
    ".ci",
)

BEGIN = re.compile(r"<!-- begin generated: ([\w-]+) \(python tools/check_docs\.py --write\) -->")
END = "<!-- end generated: {name} -->"
FENCE = re.compile(r"^```(\w*)\s*$")
INLINE_CODE = re.compile(r"`([^`\n]+)`")
PLACEHOLDER = re.compile(r"^[A-Z][A-Z0-9_]*(\.\w+)?$|[<>*]|\.\.\.")


# ----------------------------------------------------------------------- generated sections
def _pct(summary: dict[str, Any]) -> str:
    return f"{round(100 * summary['success_rate'])}%"


def _found(summary: dict[str, Any]) -> int:
    return summary["outcomes"].get("found", 0)


def _load(relative: str) -> dict[str, Any]:
    return json.loads((ROOT / relative).read_text())


def _cells(relative: str) -> dict[tuple[str, str], dict[str, Any]]:
    return {(c["scenario"], c["method"]): c for c in _load(relative)["cells"]}


def _md_escape(text: str) -> str:
    return text.replace("|", "\\|")


def behaviour_table() -> str:
    """The behaviour table of osl_lite/arbiter.py; a method's cell is the row's place in
    that method's order (1 is tried first)."""
    from osl_lite.arbiter import BEHAVIOURS
    from osl_lite.methods import METHOD_TABLES, METHODS

    methods = [m.name for m in METHOD_TABLES]
    lines = [
        "| id | behaviour | priority | guard | why | " + " | ".join(methods) + " |",
        "|---|---|---|---|---|" + "---|" * len(methods),
    ]
    for row in BEHAVIOURS:
        places = []
        for name in methods:
            ids = [r.id for r in METHODS[name]]
            places.append(str(ids.index(row.id) + 1) if row.id in ids else "")
        lines.append(
            f"| {row.id} | {row.name} | {row.priority} | `{row.guard.__name__}` "
            f"| {_md_escape(row.why)} | " + " | ".join(places) + " |"
        )
    return "\n".join(lines)


def _usage(parser: argparse.ArgumentParser) -> str:
    parts = []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        if isinstance(action, argparse._SubParsersAction):  # `osl-lite site check FILE ...`
            nested = [f"{name} {_usage(sub)}".strip() for name, sub in action.choices.items()]
            parts.append(f"[{' | '.join(nested)}]")
            continue
        if not action.option_strings:
            parts.append(f"[{action.dest}]" if action.nargs == "?" else action.dest)
            continue
        flag = action.option_strings[0]
        if action.nargs == 0:
            text = flag
        else:
            text = f"{flag} {action.metavar or action.dest.upper()}"
        parts.append(text if action.required else f"[{text}]")
    return " ".join(parts)


def command_line() -> str:
    """Every subcommand of `osl-lite`, its options and its one-line help."""
    from osl_lite.cli import build_parser

    helps = {a.dest: a.help for a in _subparsers_action(build_parser())._choices_actions}
    lines = ["| command | what it does |", "|---|---|"]
    for name, sub in _subcommands().items():
        usage = _usage(sub)
        command = f"osl-lite {name} {usage}".rstrip()
        lines.append(f"| `{_md_escape(command)}` | {helps[name]} |")
    return "\n".join(lines)


def fusion_table3(path: str = "results/fusion-table3.json", version: int = 1) -> str:
    """001 Table 3 beside `path`, run on the -v{version} scenarios."""
    from osl_lite.experiments import FUSION_TABLE3

    experiment = FUSION_TABLE3.at_version(version)
    ours = _cells(path)
    label = {
        "olfaction": "Olfaction-only",
        "vision": "Vision-only",
        "fusion": "Vision and Olfaction Fusion",
    }
    lines = [
        "| Airflow | Method | Success, paper | Success, ours | Mean time (s), paper "
        "| Mean time (s), ours | Mean time of successes (s), ours | Distance (m), paper "
        "| Distance (m), ours | Path efficiency, ours (median of successes) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cell in experiment.cells:
        paper, s = experiment.paper[cell], ours[cell]
        efficiency = s.get("median_path_efficiency")
        lines.append(
            f"| {_airflow(cell[0])} | {label[cell[1]]} | {paper.successes}/{paper.trials} "
            f"| {_found(s)}/{s['trials']} | {paper.mean_time_s:.1f} | {s['mean_time_s']:.1f} "
            f"| {s['mean_time_success_s']:.1f} | {paper.mean_distance_m:.1f} "
            f"| {s['mean_distance_m']:.1f} | {'-' if efficiency is None else f'{efficiency:.2f}'} |"
        )
    return "\n".join(lines)


def _airflow(scenario_id: str) -> str:
    """ "Laminar" or "Turbulent" for a fusion scenario of either version."""
    return scenario_id.split("-")[1].capitalize()


def trace_by_plume() -> str:
    """000 Table II (100 trials) and the unseen scenarios' success, on both plumes."""
    from osl_lite.experiments import TRACE_METHODS, TRACE_TABLE2

    runs = {
        v: (_cells(f"{folder}/trace-table2-100.json"), _cells(f"{folder}/trace-unseen-100.json"))
        for v, folder in ((1, "results"), (2, "results/v2"))
    }
    lines = [
        "| Method | paper, Table II | Table II, -v1 | Table II, -v2 "
        "| unseen a / b / c, -v1 | unseen a / b / c, -v2 |",
        "|---|---|---|---|---|---|",
    ]
    for method in TRACE_METHODS:
        paper = TRACE_TABLE2.paper.get(("trace-table2-v1", method))
        row = [
            method,
            f"{paper.successes}/{paper.trials}, {paper.mean_time_s:.1f} s" if paper else "-",
        ]
        for v, (table2, _) in runs.items():
            c = table2[f"trace-table2-v{v}", method]
            row.append(f"{_pct(c)}, {c['mean_time_s']:.1f} s")
        for v, (_, unseen) in runs.items():
            row.append(" / ".join(_pct(unseen[f"trace-unseen-{x}-v{v}", method]) for x in "abc"))
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


ARENA_STATS = (
    "fusion-laminar-v1",
    "fusion-laminar-v2",
    "fusion-turbulent-v1",
    "fusion-turbulent-v2",
    "trace-table2-v1",
    "trace-table2-v2",
)


def _span(points: list[dict[str, Any]], key: str, digits: int) -> str:
    """min-max of one statistic over the points."""
    values = [p[key] for p in points]
    return f"{min(values):.{digits}f}-{max(values):.{digits}f}"


def arena_patchiness() -> str:
    """How patchy each arena's plume is, from results/plume-stats-ID.json (`osl-lite
    plume-stats --scenario ID`): the three probes on the source-to-start-0 line, then the
    starts."""
    lines = [
        "| scenario | intermittency at 25 / 50 / 75 % of the way to start 0 "
        "| intermittency at the starts | wind direction std at the starts (deg) "
        "| mean C at the starts / C(25 %) |",
        "|---|---|---|---|---|",
    ]
    for scenario_id in ARENA_STATS:
        points = _load(f"results/plume-stats-{scenario_id}.json")["points"]
        line, starts = points[:3], points[3:]
        span = functools.partial(_span, starts)

        on_line = " / ".join(f"{p['intermittency']:.2f}" for p in line)
        lines.append(
            f"| {scenario_id} | {on_line} "
            f"| {span('intermittency', 2)} | {span('wind_direction_std_deg', 0)} "
            f"| {span('mean_c_norm', 2)} |"
        )
    return "\n".join(lines)


def results_by_plume() -> str:
    """001 Table 3: the paper, the lab's own one-fan runs, and ours on -v1, -v2 and -v3."""
    from osl_lite.experiments import FUSION_TABLE3

    v1 = _cells("results/fusion-table3.json")
    v2 = _cells("results/v2/fusion-table3.json")
    v3 = _cells("results/v3/fusion-table3.json")
    lab_runs = {c["method"]: c["lab"] for c in _load(LAB_COMPARE)["cells"]}
    lines = [
        "| Airflow | Method | paper: success, mean time | the lab's runs, one fan, 120 s "
        "| ours, -v1 wind | ours, -v2 meander | ours, -v3 the lab's arena |",
        "|---|---|---|---|---|---|---|",
    ]
    for cell in FUSION_TABLE3.cells:
        paper = FUSION_TABLE3.paper[cell]
        base = cell[0].removesuffix("-v1")
        a, b, c = v1[cell], v2[(base + "-v2", cell[1])], v3[(base + "-v3", cell[1])]
        lab = lab_runs.get(cell[1]) if "laminar" in cell[0] else None
        lab_text = (
            "held back"
            if lab is None
            else f"{lab['successes']}/{lab['runs']}, {lab['mean_time_s']:.1f} s"
        )
        lines.append(
            f"| {_airflow(cell[0])} | {cell[1]} | {paper.successes}/{paper.trials}, "
            f"{paper.mean_time_s:.1f} s | {lab_text} | {_pct(a)}, {a['mean_time_s']:.1f} s "
            f"| {_pct(b)}, {b['mean_time_s']:.1f} s | {_pct(c)}, {c['mean_time_s']:.1f} s |"
        )
    return "\n".join(lines)


LAB_COMPARE = "results/v3/lab-compare-one-fan.json"
# issue 21's targets on the one-fan runs: success within 0.15, mean time within 15 %,
# fusion's shares within 10 points, occupancy overlap at least 0.55
LAB_TARGETS = {"success": 0.15, "time": 0.15, "share_points": 10, "overlap": 0.55}


def lab_compare_table() -> str:
    """`osl-lite lab-compare` on the one-fan runs, -v3 and the lab's profile, per cell."""
    data = _load(LAB_COMPARE)
    lines = [
        "| method | success, lab | sim | mean time [s], lab | sim | mean path [m], lab | sim "
        "| shares V / A / O / C [%], lab | sim | occupancy overlap | lab's two halves "
        "| targets met |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    names = ("vision", "obstacle-avoid", "olfaction", "crosswind")

    def shares(side: dict) -> str:
        return " / ".join(f"{100 * side['behaviour_shares'].get(n, 0.0):.0f}" for n in names)

    for cell in data["cells"]:
        lab, sim = cell["lab"], cell["sim"]
        met = [
            abs(sim["success_rate"] - lab["success_rate"]) <= LAB_TARGETS["success"],
            abs(sim["mean_time_s"] / lab["mean_time_s"] - 1.0) <= LAB_TARGETS["time"],
            cell["occupancy_overlap"] >= LAB_TARGETS["overlap"],
        ]
        if cell["method"] == "fusion":
            met.append(
                all(
                    abs(sim["behaviour_shares"].get(n, 0.0) - lab["behaviour_shares"].get(n, 0.0))
                    <= LAB_TARGETS["share_points"] / 100
                    for n in names
                )
            )
        lines.append(
            f"| {cell['method']} | {lab['successes']}/{lab['runs']} "
            f"| {sim['successes']}/{sim['runs']} | {lab['mean_time_s']:.1f} "
            f"| {sim['mean_time_s']:.1f} | {lab['mean_path_m']:.2f} | {sim['mean_path_m']:.2f} "
            f"| {shares(lab)} | {shares(sim)} | {cell['occupancy_overlap']:.2f} "
            f"| {cell['lab_halves_overlap']:.2f} | {sum(met)} of {len(met)} |"
        )
    return "\n".join(lines)


_FUSION_LABEL = {
    "olfaction": "Olfaction-only",
    "vision": "Vision-only",
    "fusion": "Vision and Olfaction Fusion",
    "fusion-bayes": "fusion-bayes (beyond the papers)",
}


def fusion_bayes_table(path: str = "results/fusion-bayes.json", version: int = 1) -> str:
    """fusion-bayes beside 001's three methods and Table 3, from `path` (-v{version})."""
    from osl_lite.experiments import FUSION_BAYES

    experiment = FUSION_BAYES.at_version(version)
    ours = _cells(path)
    lines = [
        "| Airflow | Method | Success, paper | Success, ours | Mean time (s), paper "
        "| Mean time (s), ours | Mean time of successes (s) | Distance (m) "
        "| Path efficiency (median of successes) | Outcomes |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cell in experiment.cells:
        paper, s = experiment.paper.get(cell), ours[cell]
        efficiency = s.get("median_path_efficiency")
        success_time = s["mean_time_success_s"]
        outcomes = ", ".join(f"{k} {v}" for k, v in s["outcomes"].items() if v)
        lines.append(
            f"| {_airflow(cell[0])} | {_FUSION_LABEL[cell[1]]} "
            f"| {f'{paper.successes}/{paper.trials}' if paper else '-'} "
            f"| {_found(s)}/{s['trials']} | {f'{paper.mean_time_s:.1f}' if paper else '-'} "
            f"| {s['mean_time_s']:.1f} | {'-' if success_time is None else f'{success_time:.1f}'} "
            f"| {s['mean_distance_m']:.1f} | {'-' if efficiency is None else f'{efficiency:.2f}'} "
            f"| {outcomes} |"
        )
    return "\n".join(lines)


# The targets of the issue that asked for fusion-bayes.
FUSION_BAYES_SUCCESS_PERCENT = 98
FUSION_BAYES_TIME_CUT = 0.20  # mean search time at least 20 % below fusion's
FUSION_BAYES_EFFICIENCY = 0.75  # median path efficiency of the successes


def fusion_bayes_targets(path: str = "results/fusion-bayes.json", version: int = 1) -> str:
    """The targets of fusion-bayes, answered from `path` (-v{version})."""
    ours = _cells(path)
    success, speed, efficiency = [], [], []
    for scenario in (f"fusion-laminar-v{version}", f"fusion-turbulent-v{version}"):
        fb, f = ours[scenario, "fusion-bayes"], ours[scenario, "fusion"]
        word = _airflow(scenario).lower()
        rate = round(100 * fb["success_rate"])
        short = FUSION_BAYES_SUCCESS_PERCENT - rate
        success.append(
            f"{word} {'yes' if short <= 0 else 'no'} ({rate}%"
            + ("" if short <= 0 else f", {short} points short")
            + ")"
        )
        cut = 1.0 - fb["mean_time_s"] / f["mean_time_s"]
        speed.append(
            f"{word} {'yes' if cut >= FUSION_BAYES_TIME_CUT else 'no'} "
            f"({fb['mean_time_s']:.1f} s vs {f['mean_time_s']:.1f} s: {100 * cut:.0f} % below)"
        )
        e = fb["median_path_efficiency"]
        efficiency.append(f"{word} {'yes' if e >= FUSION_BAYES_EFFICIENCY else 'no'} ({e:.2f})")
    return "\n".join(
        [
            "| target | reached? |",
            "|---|---|",
            f"| success at least {FUSION_BAYES_SUCCESS_PERCENT} % in both airflows "
            f"| {'; '.join(success)} |",
            f"| mean search time at least {100 * FUSION_BAYES_TIME_CUT:.0f} % below fusion's, "
            f"both airflows | {'; '.join(speed)} |",
            f"| median path efficiency at least {FUSION_BAYES_EFFICIENCY} "
            f"| {'; '.join(efficiency)} |",
        ]
    )


def fusion_bayes_behaviours() -> str:
    """Each behaviour's share of the steps (tools/behaviour_time.py), per results file in
    results/fusion-bayes-behaviours/."""
    # by airflow, fusion before fusion-bayes
    files = sorted(
        (ROOT / "results/fusion-bayes-behaviours").glob("*.json"),
        key=lambda f: (f.stem.split("-")[0], len(f.stem)),
    )
    if not files:
        raise ValueError("results/fusion-bayes-behaviours/ holds no JSON")
    runs = [(f.stem, json.loads(f.read_text())) for f in files]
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


def _override_text(value: Any) -> str:
    if isinstance(value, dict):
        return ", ".join(f"{k} {_override_text(v)}" for k, v in value.items())
    return json.dumps(value) if not isinstance(value, bool) else str(value).lower()


def _sweep_table(name: str) -> str:
    """One row per cell of results/sweeps/NAME/summary.json: its grid values, per airflow."""
    summary = _load(f"results/sweeps/{name}/summary.json")
    keys = list(summary["cells"][0]["overrides"])
    by_point: dict[str, dict[str, dict[str, Any]]] = {}
    for cell in summary["cells"]:
        point = " | ".join(_override_text(cell["overrides"][k]) for k in keys)
        by_point.setdefault(point, {})[cell["scenario"]] = cell
    scenarios = list(dict.fromkeys(c["scenario"] for c in summary["cells"]))
    header = " | ".join(f"{_airflow(sc)}: success, mean time, efficiency" for sc in scenarios)
    lines = [
        f"| {' | '.join(f'`{k}`' for k in keys)} | {header} |",
        "|" + "---|" * (len(keys) + len(scenarios)),
    ]
    for point, cells in by_point.items():
        values = []
        for sc in scenarios:
            c = cells[sc]
            e = c["median_path_efficiency"]
            values.append(
                f"{_found(c)}/{c['trials']}, {c['mean_time_s']:.1f} s, "
                f"{'-' if e is None else f'{e:.2f}'}"
            )
        lines.append(f"| {point} | {' | '.join(values)} |")
    return "\n".join(lines)


def policy_results(folder: str = "results", version: int = 1) -> str:
    """The experts and their networks on Table II (10 and 100 trials) and the unseen
    scenarios at scenario version `version`, from the JSON in `folder` (results/: behind
    docs/results.md, -v1; results/v2/: -v2): found / trials, mean time (s)."""
    from osl_lite.experiments import TRACE_METHODS

    v = f"v{version}"
    runs = [
        (f"trace-table2-{v}, 10 trials", f"{folder}/trace-table2-10.json", f"trace-table2-{v}"),
        (f"trace-table2-{v}, 100 trials", f"{folder}/trace-table2-100.json", f"trace-table2-{v}"),
    ] + [
        (
            f"trace-unseen-{x}-{v}, 100 trials",
            f"{folder}/trace-unseen-100.json",
            f"trace-unseen-{x}-{v}",
        )
        for x in "abc"
    ]
    lines = [
        f"| cell | {' | '.join(TRACE_METHODS)} |",
        "|---|" + "---|" * len(TRACE_METHODS),
    ]
    for label, path, scenario in runs:
        cells = _cells(path)
        values = " | ".join(
            f"{_found(cells[scenario, m])}/{cells[scenario, m]['trials']}, "
            f"{cells[scenario, m]['mean_time_s']:.1f}"
            for m in TRACE_METHODS
        )
        lines.append(f"| {label} | {values} |")
    return "\n".join(lines)


def _settings(toml_path: Path) -> str:
    """`a.b.c = value` for every value a variant's TOML file sets."""

    def leaves(prefix: str, table: dict[str, Any]) -> Iterator[str]:
        for key, value in table.items():
            if isinstance(value, dict):
                yield from leaves(f"{prefix}{key}.", value)
            else:
                shown = json.dumps(value) if not isinstance(value, bool) else str(value).lower()
                yield f"`{prefix}{key} = {shown}`"

    return ", ".join(leaves("", tomllib.loads(toml_path.read_text())))


def _variants(folder: str) -> list[tuple[str, str, dict[tuple[str, str], dict[str, Any]]]]:
    """(name, settings, cells) of every NAME.toml with its NAME.json in `folder`."""
    out = []
    for toml_path in sorted((ROOT / folder).glob("*.toml")):
        json_path = toml_path.with_suffix(".json")
        out.append(
            (
                toml_path.stem,
                _settings(toml_path),
                _cells(str(json_path.relative_to(ROOT))),
            )
        )
    return out


# The foundation issue's targets for the paper's tables [%].
FUSION_TARGET_PERCENT = 95
UNSEEN_TARGET_PERCENT = 90


def fusion_targets(path: str = "results/fusion-table3.json", version: int = 1) -> str:
    """What the foundation issue asks of Table 3, answered from `path` (-v{version})."""
    ours = _cells(path)
    airflows = (f"fusion-laminar-v{version}", f"fusion-turbulent-v{version}")

    def rate(scenario: str, method: str) -> int:
        return round(100 * ours[scenario, method]["success_rate"])

    def time(scenario: str, method: str) -> float:
        return ours[scenario, method]["mean_time_s"]

    def word(scenario: str) -> str:
        return scenario.split("-")[1]

    success, speed, target = [], [], []
    for sc in airflows:
        f, o, v = rate(sc, "fusion"), rate(sc, "olfaction"), rate(sc, "vision")
        verdict = "yes" if f > max(o, v) else "tied" if f == max(o, v) else "no"
        success.append(f"{word(sc)} {verdict} ({f}% vs {o}% and {v}%)")
        tf, to, tv = time(sc, "fusion"), time(sc, "olfaction"), time(sc, "vision")
        verdict = "yes" if tf < min(to, tv) else "no"
        speed.append(f"{word(sc)} {verdict} ({tf:.1f} s vs {to:.1f} and {tv:.1f})")
        short = FUSION_TARGET_PERCENT - f
        target.append(
            f"{word(sc)} yes ({f}%)"
            if short <= 0
            else f"{word(sc)} no ({f}%, {short} points short)"
        )
    lam, tur = airflows
    worse = rate(tur, "olfaction") < rate(lam, "olfaction") and time(tur, "olfaction") > time(
        lam, "olfaction"
    )
    return "\n".join(
        [
            "| target | reached? |",
            "|---|---|",
            "| fusion ahead of olfaction-only and vision-only on success rate, both airflows "
            f"| {'; '.join(success)} |",
            f"| fusion ahead on mean search time, both airflows | {'; '.join(speed)} |",
            "| olfaction-only worse in turbulent than in laminar airflow "
            f"| {'yes' if worse else 'no'} ({rate(tur, 'olfaction')}% vs "
            f"{rate(lam, 'olfaction')}% success, {time(tur, 'olfaction'):.1f} vs "
            f"{time(lam, 'olfaction'):.1f} s) |",
            f"| fusion success at least {FUSION_TARGET_PERCENT} % in both airflows "
            f"| {'; '.join(target)} |",
        ]
    )


def fusion_sensitivity() -> str:
    """Success and mean search time per Table 3 cell, as shipped and per variant."""
    from osl_lite.experiments import FUSION_TABLE3

    header = " | ".join(
        f"{scenario.split('-')[1]} {method}" for scenario, method in FUSION_TABLE3.cells
    )
    lines = [f"| variant | setting | {header} |", "|---|---|" + "---|" * len(FUSION_TABLE3.cells)]
    rows = [("as shipped", "-", _cells("results/fusion-table3.json"))]
    rows += _variants("results/sensitivity")
    for name, setting, cells in rows:
        values = " | ".join(
            f"{_pct(cells[c])}, {cells[c]['mean_time_s']:.0f} s" for c in FUSION_TABLE3.cells
        )
        lines.append(f"| {name} | {setting} | {values} |")
    return "\n".join(lines)


def _per_start_means(summary: dict[str, Any], successes_only: bool) -> list[float]:
    by_start: dict[int, list[float]] = {}
    for trial in summary["per_trial"]:
        if successes_only and trial["outcome"] != "found":
            continue
        by_start.setdefault(trial["start"], []).append(trial["time_s"])
    return [statistics.mean(by_start[k]) for k in sorted(by_start)]


def trace_table2(folder: str = "results", version: int = 1) -> str:
    """000 Table II beside FOLDER/trace-table2-10.json and FOLDER/trace-table2-100.json,
    run on the -v{version} scenarios."""
    from osl_lite.experiments import TRACE_TABLE2

    experiment = TRACE_TABLE2.at_version(version)
    ten = _cells(f"{folder}/trace-table2-10.json")
    hundred = _cells(f"{folder}/trace-table2-100.json")
    label = {
        "moth": "Moth-inspired",
        "bayes": "Bayesian-inference",
        "fnn-moth": "FNN-Moth",
        "lstm-moth": "LSTM-Moth",
    }
    # the cells the paper has a row for and the results hold (the Bayesian networks have none)
    shown = [c for c in experiment.cells if c in experiment.paper and c in ten and c in hundred]
    lines = [
        "| Method | Success, paper | Success, ours 10 / 100 | Mean time (s), paper "
        "| Mean time (s), ours 10 / 100 | Std (s), paper | Std (s), ours 10 / 100 "
        "| Mean time per start (s), paper | Mean time per start (s), ours 100 |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for cell in shown:
        paper, a, b = experiment.paper[cell], ten[cell], hundred[cell]
        half = len(paper.test_times_s) // 2
        paper_starts = (
            statistics.mean(paper.test_times_s[:half]),
            statistics.mean(paper.test_times_s[half:]),
        )
        all_found = _found(b) == b["trials"]
        ours_starts = _per_start_means(b, successes_only=not all_found)
        lines.append(
            f"| {label[cell[1]]} | {paper.successes}/{paper.trials} "
            f"| {_found(a)}/{a['trials']}, {_found(b)}/{b['trials']} "
            f"| {paper.mean_time_s:.1f} | {a['mean_time_s']:.1f}, {b['mean_time_s']:.1f} "
            f"| {paper.std_time_s:.1f} | {a['std_time_s']:.1f}, {b['std_time_s']:.1f} "
            f"| {paper_starts[0]:.1f}, {paper_starts[1]:.1f} "
            f"| {', '.join(f'{t:.1f}' for t in ours_starts)}"
            f"{'' if all_found else ' (successes)'} |"
        )
    lines.append("")
    for cell in shown:
        b = hundred[cell]
        if _found(b) < b["trials"]:
            lines.append(
                f"{cell[1].capitalize()}'s {_found(b)} successes of {b['trials']} average "
                f"{b['mean_time_success_s']:.1f} s, std {b['std_time_success_s']:.1f}."
            )
    excess = "; ".join(
        f"{cell[1]} {ten[cell]['mean_time_s'] - experiment.paper[cell].mean_time_s:+.1f} s "
        f"(10 trials), {hundred[cell]['mean_time_s'] - experiment.paper[cell].mean_time_s:+.1f}"
        " s (100)"
        for cell in shown
    )
    lines.append(f"Our mean time minus the paper's: {excess}.")
    return "\n".join(lines)


def trace_unseen(path: str = "results/trace-unseen-100.json", version: int = 1) -> str:
    """The experts in 000's unseen environments, from `path` (-v{version})."""
    from osl_lite.experiments import TRACE_UNSEEN
    from osl_lite.sim.scenarios import get_scenario

    cells = _cells(path)
    shown = [
        c for c in TRACE_UNSEEN.at_version(version).cells if c in cells
    ]  # the methods the results hold
    scenarios = sorted({scenario for scenario, _ in shown})
    methods = sorted({m for _, m in shown}, key=[m for _, m in shown].index)
    lines = [
        "| Scenario | " + " | ".join(f"{m}: success, mean time (s)" for m in methods) + " |",
        "|---|" + "---|" * len(methods),
    ]
    for scenario in scenarios:
        values = " | ".join(
            f"{_found(cells[scenario, m])}/{cells[scenario, m]['trials']}, "
            f"{cells[scenario, m]['mean_time_s']:.1f}"
            for m in methods
        )
        lines.append(f"| {scenario}: {get_scenario(scenario).description} | {values} |")
    rates = [round(100 * cells[c]["success_rate"]) for c in shown if c[1] in ("moth", "bayes")]
    met = sum(rate >= UNSEEN_TARGET_PERCENT for rate in rates)
    lines.append("")
    lines.append(
        f"Success per cell: {min(rates)}-{max(rates)} %; at least {UNSEEN_TARGET_PERCENT} % "
        f"(the issue's target) in {met} of {len(rates)} cells of the experts."
    )
    return "\n".join(lines)


def trace_sensitivity() -> str:
    """Success per unseen cell, as shipped and per variant in results/trace-sensitivity/."""
    from osl_lite.experiments import TRACE_UNSEEN

    rows = [("as shipped", "-", _cells("results/trace-unseen-100.json"))]
    rows += _variants("results/trace-sensitivity")
    # the experts' cells: the variants change the experts' settings only
    shown = [c for c in TRACE_UNSEEN.cells if all(c in cells for _, _, cells in rows)]
    header = " | ".join(f"{scenario.split('-')[2]} {method}" for scenario, method in shown)
    lines = [f"| variant | setting | {header} |", "|---|---|" + "---|" * len(shown)]
    for name, setting, cells in rows:
        values = " | ".join(_pct(cells[c]) for c in shown)
        lines.append(f"| {name} | {setting} | {values} |")
    return "\n".join(lines)


def _p(stats: dict[str, Any], keys: tuple[str, ...], unit: str, digits: int = 0) -> str:
    return " / ".join(f"{stats[k]:.{digits}f}" for k in keys) + f" {unit}"


def _sci(value: float) -> str:
    """7.6e-4, as the paper-style tables write it (not Python's 7.6e-04)."""
    mantissa, exponent = f"{value:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def bench_controller() -> str:
    """The controller and simulator figures of results/bench.json."""
    bench = _load("results/bench.json")
    step = bench["controller_step_us"]
    trials = bench["sim_trials"]
    machine = bench["machine"]
    return "\n".join(
        [
            f"Measured on {machine['cpu']}, {machine['cores']} cores, Python {machine['python']}:",
            "",
            "| figure | target | measured |",
            "|---|---|---|",
            f"| `controller_step_us` p50 / p99 / max (whole {trials['method']} step without "
            f"vision inference, {step['samples']:,} steps) | p99 <= 200 us "
            f"| {step['p50']:.1f} / {step['p99']:.1f} / {step['max']:.0f} us |",
            f"| `sim_realtime_factor` ({len(trials['seeds'])} {trials['method']} trials "
            "on one core, "
            f"{trials['scenario']}: simulated s "
            f"per wall s; {trials['simulated_s']} simulated s in {trials['wall_s']} s) | >= 100 "
            f"| {bench['sim_realtime_factor']:.0f} |",
        ]
    )


def bench_planners() -> str:
    """The fixed-point grid and expert-step figures of results/bench.json."""
    bench = _load("results/bench.json")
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
            f"| p99 <= 1 ms | {_p(d['fixed_update_us'], keys, 'us')} |",
            f"| the same, float64 reference, same run | fixed no slower "
            f"| {_p(d['float_update_us'], keys, 'us')} |",
            f"| map update, four times the cells ({x4['cells']} of {x4['cell_m']} m): "
            f"fixed / float64 p50, p99 | - "
            f"| {x4['fixed_update_us']['p50']:.0f}, {x4['fixed_update_us']['p99']:.0f} / "
            f"{x4['float_update_us']['p50']:.0f}, {x4['float_update_us']['p99']:.0f} us |",
            f"| max_i \\|P_fixed - P_float\\| over the {d['fixed_update_us']['samples']} "
            f"benchmark updates (default / x4) | <= 1.5e-3, the bound "
            f"`tests/test_source_grid.py` checks "
            f"| {_sci(d['max_abs_error'])} / {_sci(x4['max_abs_error'])} |",
            f"| memory over {mem['updates']} fixed-point updates: traced growth, peak-RSS "
            f"growth (transient peak within an update) | flat "
            f"| {mem['traced_growth_bytes']} B, {mem['peak_rss_growth_bytes']} B "
            f"({mem['traced_peak_above_start_bytes'] / 1000:.0f} kB) |",
            "| `moth_step_us` p50 / p99 (whole controller step, "
            f"{bench['planner_steps']['scenario']}"
            f" trials, {bench['moth_step_us']['samples']} steps) | - "
            f"| {_p(bench['moth_step_us'], ('p50', 'p99'), 'us')} |",
            f"| `bayes_step_us` p50 / p99 (a map update every 10th step, "
            f"{bench['bayes_step_us']['samples']} steps) | - "
            f"| {_p(bench['bayes_step_us'], ('p50', 'p99'), 'us')} |",
        ]
    )


def bench_serial() -> str:
    """The serial figures of results/bench.json."""
    serial = _load("results/bench.json")["serial"]
    latency = serial["loop_latency_ms"]
    search = latency["search"]
    return "\n".join(
        [
            "| figure | target | measured |",
            "|---|---|---|",
            "| `decode_frames_per_s`: Sample frames through the board decoder (COBS, CRC, "
            f"codec), 4096-byte reads | >= 50,000 | {serial['decode_frames_per_s']:,} |",
            "| `loop_latency_ms` p50 / p99 / max: sample written by the emulated board to the "
            f"velocity command arriving at the emulated OpenCR ({latency['samples']} samples, "
            f"a {search['method']} search on {search['scenario']}, emulator in its own process) "
            f"| p99 <= 5 ms | {_p(latency, ('p50', 'p99', 'max'), 'ms', 2)} |",
        ]
    )


def bench_plume() -> str:
    """The plume figures of results/bench.json (issue 9's targets)."""
    plume = _load("results/bench.json")["plume"]
    rows = ["| figure | target | measured |", "|---|---|---|"]
    for puffs, step in plume["step_us"].items():
        rows.append(
            f"| `step_us.{puffs}` p50 / p99 / max: one plume step, meandering wind included "
            f"({step['live_puffs']:,} live puffs) | - | {_p(step, ('p50', 'p99', 'max'), 'us', 0)} |"
        )
    field = plume["field_ms"]
    rows.append(
        f"| `field_ms` p50 / p99 / max: {field['points']:,} query points at "
        f"{field['live_puffs']:,} puffs | milliseconds | {_p(field, ('p50', 'p99', 'max'), 'ms', 2)} |"
    )
    return "\n".join(rows)


def bench_policy() -> str:
    """The learned policies' query times in results/bench.json (issue 11's targets)."""
    policy = _load("results/bench.json")["policy"]
    rows = ["| figure | target | measured |", "|---|---|---|"]
    targets = {"fnn_us": "p99 <= 50 us", "lstm_us": "p99 <= 100 us"}
    for key in ("fnn_us", "lstm_us", "numpy_fnn_us", "numpy_lstm_us", "memory_us"):
        if key not in policy:  # memory_us: from the bench of session 8 on
            continue
        rows.append(
            f"| `{key}` p50 / p99 / max ({policy[key]['samples']:,} queries) | "
            f"{targets.get(key, '-')} | {_p(policy[key], ('p50', 'p99', 'max'), 'us', 1)} |"
        )
    return "\n".join(rows)


def bench_detector() -> str:
    """The plume detector's latency in results/bench.json (issue 10's target)."""
    rows = [
        "| model | input (h x w) | threads | detect_ms p50 / p99 | target |",
        "|---|---|---|---|---|",
    ]
    for entry in _load("results/bench.json")["detector"]:
        h, w = entry["input_size"]
        shipped = entry["model"].endswith(".onnx")  # the YOLOv8n-sized entries have no target
        target = "p99 <= 15 ms" if shipped and entry["threads"] == 1 else "-"
        measured = (
            f"skipped: {entry['skipped']}"
            if "skipped" in entry
            else _p(entry["detect_ms"], ("p50", "p99"), "ms", 2)
        )
        rows.append(
            f"| `{entry['model']}` | {h} x {w} | {entry['threads']} | {measured} | {target} |"
        )
    return "\n".join(rows)


def configuration_reference() -> str:
    """Every `--config` key: controller and robot defaults, and the scenario keys."""
    from osl_lite.config import ControllerConfig
    from osl_lite.hw.params import RobotIoParams
    from osl_lite.sim.scenarios import get_scenario

    lines = [
        "| key | default | unit | bounds | source |",
        "|---|---|---|---|---|",
    ]
    for prefix, obj in (
        ("controller.", ControllerConfig()),
        ("robot.", RobotIoParams()),
        ("scenario.", get_scenario("fusion-turbulent-v1")),
    ):
        lines.extend(_config_rows(prefix, obj))
    return "\n".join(lines)


def _config_rows(prefix: str, obj: Any) -> Iterator[str]:
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if f.name in ("id", "description"):
            continue
        if dataclasses.is_dataclass(value) and not isinstance(value, tuple):
            yield from _config_rows(f"{prefix}{f.name}.", value)
            continue
        meta = f.metadata
        lo, hi = meta.get("lo"), meta.get("hi")
        bounds = "-" if lo is None and hi is None else f"[{lo}, {hi}]"
        shown = _toml_value(value)
        yield (
            f"| `{prefix}{f.name}` | {_md_escape(shown)} "
            f"| {_md_escape(meta.get('unit', '')) or '-'} "
            f"| {bounds} | {_md_escape(meta.get('source', '')) or '-'} |"
        )


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if value is None:
        return "unset"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, tuple) and (
        len(value) > 3 or any(dataclasses.is_dataclass(v) for v in value)
    ):
        return f"{len(value)} items (per scenario)"
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if dataclasses.is_dataclass(value):
        return type(value).__name__
    return repr(value)


# (file relative to the repository root, section name) -> generator
GENERATORS: dict[tuple[str, str], Callable[[], str]] = {
    ("README.md", "behaviour-table"): behaviour_table,
    ("README.md", "command-line"): command_line,
    ("docs/results.md", "fusion-table3"): fusion_table3,
    ("docs/results.md", "fusion-targets"): fusion_targets,
    ("docs/results.md", "fusion-table3-v2"): lambda: fusion_table3(
        "results/v2/fusion-table3.json", 2
    ),
    ("docs/results.md", "fusion-targets-v2"): lambda: fusion_targets(
        "results/v2/fusion-table3.json", 2
    ),
    ("README.md", "results-by-plume"): results_by_plume,
    ("README.md", "trace-by-plume"): trace_by_plume,
    ("docs/results.md", "trace-table2-v2"): lambda: trace_table2("results/v2", 2),
    ("docs/lab.md", "lab-compare-one-fan"): lab_compare_table,
    ("docs/results.md", "trace-unseen-v2"): lambda: trace_unseen(
        "results/v2/trace-unseen-100.json", 2
    ),
    ("docs/plume.md", "arena-patchiness"): arena_patchiness,
    ("docs/results.md", "fusion-sensitivity"): fusion_sensitivity,
    ("docs/fusion-bayes.md", "fusion-bayes"): fusion_bayes_table,
    ("docs/fusion-bayes.md", "fusion-bayes-targets"): fusion_bayes_targets,
    ("docs/fusion-bayes.md", "fusion-bayes-v2"): lambda: fusion_bayes_table(
        "results/v2/fusion-bayes.json", 2
    ),
    ("docs/fusion-bayes.md", "fusion-bayes-targets-v2"): lambda: fusion_bayes_targets(
        "results/v2/fusion-bayes.json", 2
    ),
    ("docs/fusion-bayes.md", "fusion-bayes-behaviours"): fusion_bayes_behaviours,
    ("docs/fusion-bayes.md", "sweep-fusion-bayes-parts"): lambda: _sweep_table(
        "fusion-bayes-parts"
    ),
    ("docs/fusion-bayes.md", "sweep-fusion-bayes-map"): lambda: _sweep_table("fusion-bayes-map"),
    ("docs/policies.md", "policy-results"): policy_results,
    ("docs/policies.md", "policy-results-v2"): lambda: policy_results("results/v2", 2),
    ("docs/results.md", "trace-table2"): trace_table2,
    ("docs/results.md", "trace-unseen"): trace_unseen,
    ("docs/results.md", "trace-sensitivity"): trace_sensitivity,
    ("docs/benchmarks.md", "bench-controller"): bench_controller,
    ("docs/benchmarks.md", "bench-planners"): bench_planners,
    ("docs/benchmarks.md", "bench-serial"): bench_serial,
    ("docs/benchmarks.md", "bench-plume"): bench_plume,
    ("docs/benchmarks.md", "bench-policy"): bench_policy,
    ("docs/benchmarks.md", "bench-detector"): bench_detector,
    ("docs/configuration.md", "configuration-reference"): configuration_reference,
}


def regenerate(text: str, relative: str, problems: list[str]) -> str:
    """`text` with every generated section rewritten; a broken marker is a problem."""
    out = []
    position = 0
    seen = set()
    for match in BEGIN.finditer(text):
        name = match.group(1)
        end_marker = END.format(name=name)
        end = text.find(end_marker, match.end())
        if end < 0:
            problems.append(f"{relative}: section {name!r} has no {end_marker!r}")
            continue
        generator = GENERATORS.get((relative, name))
        if generator is None:
            problems.append(f"{relative}: no generator for section {name!r}")
            continue
        seen.add(name)
        try:
            body = generator()
        except (OSError, KeyError, ValueError) as exc:  # a results file missing or changed
            problems.append(f"{relative}: section {name!r} cannot be generated: {exc!r}")
            continue
        out.append(text[position : match.end()])
        out.append("\n" + body + "\n")
        position = end
    out.append(text[position:])
    for file, name in GENERATORS:
        if file == relative and name not in seen:
            problems.append(f"{relative}: generated section {name!r} is missing")
    return "".join(out)


# ------------------------------------------------------------------------------ the checks
def _subparsers_action(parser: argparse.ArgumentParser) -> argparse._SubParsersAction:
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    from osl_lite.cli import build_parser

    return dict(_subparsers_action(build_parser()).choices)


def documents() -> list[Path]:
    return [README, *sorted(DOCS.glob("*.md"))]


def code_spans(text: str) -> Iterator[tuple[int, str, str]]:
    """(line number, language, code) for every inline span and every fenced-block line."""
    language = None
    for number, line in enumerate(text.splitlines(), 1):
        fence = FENCE.match(line)
        if fence:
            language = None if language is not None else fence.group(1)
            continue
        if language is not None:
            yield number, language or "text", line
        else:
            for match in INLINE_CODE.finditer(line):
                yield number, "inline", match.group(1)


def layout_paths(text: str) -> list[tuple[int, str]]:
    """(line number, path) of every entry in the first code block under '## Layout'.

    Each line is one entry: its name first, then what it holds; two more spaces of indent
    than a folder's line put an entry inside that folder."""
    lines = text.splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if line.strip() == "## Layout")
        fence = next(i for i in range(start, len(lines)) if FENCE.match(lines[i]))
    except StopIteration:
        return []
    stack: list[tuple[int, str]] = []  # (indent, folder path)
    paths = []
    for i in range(fence + 1, len(lines)):
        line = lines[i]
        if FENCE.match(line):
            break
        if not line.strip():
            continue
        indent = len(line) - len(line.lstrip())
        name = line.split()[0]
        while stack and stack[-1][0] >= indent:
            stack.pop()
        parent = stack[-1][1] if stack else ""
        for expanded in _expand_braces(name):
            paths.append((i + 1, parent + expanded))
        if name.endswith("/"):
            stack.append((indent, parent + name))
    return paths


def _expand_braces(name: str) -> list[str]:
    match = re.search(r"\{([^{}]*)\}", name)
    if not match:
        return [name]
    head, tail = name[: match.start()], name[match.end() :]
    return [e for part in match.group(1).split(",") for e in _expand_braces(head + part + tail)]


def check_layout(text: str, problems: list[str]) -> None:
    """Every path in the layout block exists, and every module of osl_lite/ is in it."""
    paths = layout_paths(text)
    if not paths:
        problems.append("README.md: no '## Layout' section with a code block")
        return
    for number, path in paths:
        target = ROOT / path
        ok = target.is_dir() if path.endswith("/") else target.is_file()
        if not ok:
            problems.append(f"README.md:{number}: layout names {path}, which does not exist")
    named = {p for _, p in paths}
    for module in sorted((ROOT / "osl_lite").rglob("*.py")):
        relative = module.relative_to(ROOT).as_posix()
        if module.name != "__init__.py" and relative not in named:
            problems.append(f"README.md: the layout does not name {relative}")


def _is_repo_path(token: str) -> bool:
    return "/" in token and token.split("/")[0] in REPO_ROOTS


def check_paths_and_commands(problems: list[str]) -> None:
    subcommands = _subcommands()
    for document in documents():
        relative = document.relative_to(ROOT).as_posix()
        text = document.read_text()
        for match in re.finditer(r"!?\[[^\]]*\]\(([^)\s]+)\)", text):
            link = match.group(1)
            if "://" in link or link.startswith("#"):
                continue
            target = (document.parent / link.split("#")[0]).resolve()
            if not target.exists():
                number = text.count("\n", 0, match.start()) + 1
                problems.append(f"{relative}:{number}: link to {link}, which does not exist")
        check_log_columns(text, relative, problems)
        for number, language, code in code_spans(text):
            where = f"{relative}:{number}"
            if language == "toml":
                continue
            for token in re.split(r"[\s,;()'\"=]+", code):
                token = token.rstrip(".:")
                _check_token(token, where, problems, inline=language == "inline")
            _check_commands(code, where, subcommands, problems)


LOG_COLUMNS = re.compile(r"((?:`\w+`(?:,\s*|\s+and\s+))*`\w+`)\s+columns?\b")


def check_log_columns(text: str, relative: str, problems: list[str]) -> None:
    """Every `name` in "the `a` and `b` columns" is a column of the step log."""
    from osl_lite.steplog import COLUMNS

    for match in LOG_COLUMNS.finditer(text):
        number = text.count("\n", 0, match.start()) + 1
        for name in re.findall(r"`(\w+)`", match.group(1)):
            if name not in COLUMNS:
                problems.append(f"{relative}:{number}: the step log has no column {name}")


def _check_token(token: str, where: str, problems: list[str], inline: bool) -> None:
    if inline and re.fullmatch(r"(controller|robot|scenario)(\.\w+)+", token):
        if not _is_config_key(token):
            problems.append(f"{where}: {token} is no --config key")
        return
    if re.fullmatch(r"osl_lite(\.\w+)+", token):
        if not _resolves(token):
            problems.append(f"{where}: {token} is no module or attribute")
        return
    if not _is_repo_path(token):
        if inline and token.endswith(".py") and "/" in token and not token.startswith("/"):
            problems.append(f"{where}: write {token} from the repository root")
        return
    segments = token.rstrip("/").split("/")
    kept = []
    for segment in segments:
        if PLACEHOLDER.search(segment):
            break
        kept.append(segment)
    if len(kept) < len(segments):  # a pattern: its fixed part must exist
        if not (ROOT / "/".join(kept)).is_dir():
            problems.append(f"{where}: {'/'.join(kept)}/ does not exist")
        return
    for expanded in _expand_braces(token):
        target = ROOT / expanded
        ok = target.is_dir() if expanded.endswith("/") else target.exists()
        if not ok:
            problems.append(f"{where}: {expanded} does not exist")


def _is_config_key(dotted: str) -> bool:
    """A `controller.*`, `robot.*` or `scenario.*` key that a --config file may set."""
    from osl_lite.config import ControllerConfig
    from osl_lite.hw.params import RobotIoParams
    from osl_lite.sim.scenarios import get_scenario

    section, *keys = dotted.split(".")
    roots = {
        "controller": ControllerConfig(),
        "robot": RobotIoParams(),
        "scenario": get_scenario("fusion-turbulent-v1"),
    }
    obj: Any = roots[section]
    for key in keys:
        if not dataclasses.is_dataclass(obj) or key not in {
            f.name for f in dataclasses.fields(obj)
        }:
            return False
        obj = getattr(obj, key)
    return True


def _resolves(dotted: str) -> bool:
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj: Any = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attribute in parts[cut:]:
            if not hasattr(obj, attribute):
                return False
            obj = getattr(obj, attribute)
        return True
    return False


def _check_commands(
    code: str,
    where: str,
    subcommands: dict[str, argparse.ArgumentParser],
    problems: list[str],
) -> None:
    from osl_lite.experiments import EXPERIMENTS
    from osl_lite.methods import METHODS
    from osl_lite.sim.scenarios import SCENARIOS

    for match in re.finditer(r"(?:^|[\s/])osl-lite\s+([a-z][\w-]*)(.*)", code):
        name, rest = match.group(1), match.group(2)
        if name not in subcommands:
            problems.append(f"{where}: osl-lite {name} is no subcommand")
            continue
        rest = re.split(r"&&|;|(?<!\\)\|(?!\|)|\s#", rest)[0]
        parser = subcommands[name]
        options = {s for a in parser._actions for s in a.option_strings}
        tokens = rest.split()
        for action in parser._actions:  # a nested action (`osl-lite site check`): its options
            if isinstance(action, argparse._SubParsersAction):
                for word in tokens:
                    nested = action.choices.get(word.lstrip("["))
                    if nested is not None:
                        options |= {s for a in nested._actions for s in a.option_strings}
        for i, token in enumerate(tokens):
            option = re.match(r"\[?(--?[a-z][\w-]*)", token)
            if option and option.group(1) not in options:
                problems.append(f"{where}: osl-lite {name} has no option {option.group(1)}")
            value = tokens[i + 1] if i + 1 < len(tokens) else ""
            if not re.fullmatch(r"[a-z][\w.-]*", value):
                continue
            if token == "--scenario" and value not in SCENARIOS:
                problems.append(f"{where}: no scenario {value}")
            if token == "--method" and value not in METHODS:
                problems.append(f"{where}: no method {value}")
        experiment = tokens[0] if name == "experiment" and tokens else ""
        if re.fullmatch(r"[a-z][\w-]*", experiment) and experiment not in EXPERIMENTS:
            problems.append(f"{where}: no experiment {experiment}")


def check_toml_blocks(problems: list[str]) -> None:
    from osl_lite.config import ConfigError, load_controller_config, split_sections
    from osl_lite.hw.params import RobotIoParams
    from osl_lite.params import override
    from osl_lite.site import site_from_dict
    from osl_lite.sweep.grid import check_cells, parse_grid
    from osl_lite.trials import resolve_scenario

    for document in documents():
        relative = document.relative_to(ROOT).as_posix()
        block: list[str] | None = None
        start = 0
        for number, line in enumerate(document.read_text().splitlines(), 1):
            fence = FENCE.match(line)
            if fence and block is None and fence.group(1) == "toml":
                block, start = [], number
            elif fence and block is not None:
                try:
                    data = tomllib.loads("\n".join(block))
                    if "sweep" in data:
                        check_cells(parse_grid(data))
                        block = None
                        continue
                    if "walls" in data:  # a site file (osl_lite/site.py)
                        site_from_dict(data)
                        block = None
                        continue
                    robot = data.pop("robot", {})
                    controller, scenario = split_sections(data)
                    load_controller_config(controller)
                    resolve_scenario("fusion-turbulent-v1", scenario)
                    override(RobotIoParams(), robot, "robot.")
                except (tomllib.TOMLDecodeError, ConfigError) as exc:
                    problems.append(f"{relative}:{start}: the toml block is no valid config: {exc}")
                block = None
            elif block is not None:
                block.append(line)


# The README's two set-up commands, exactly; CI's .ci/run runs the second one's steps.
SETUP_COMMANDS = (
    "python3 -m venv .venv && .venv/bin/pip install -e '.[plot]' && "
    ".venv/bin/osl-lite sim --scenario fusion-turbulent-v1 --method fusion --seed 0",
    "python3 -m venv .venv && .venv/bin/pip install -e '.[test,plot,lint,gym,cluster,foxglove]' && "
    ".venv/bin/ruff check . && .venv/bin/ruff format --check . && .venv/bin/python -m pytest",
)
CI_STEPS = (
    "pip install --quiet -e '.[test,plot,lint,gym,cluster,foxglove]'",
    "ruff check .",
    "ruff format --check .",
    "python -m pytest",
)


def check_setup_commands(text: str, ci_script: str, problems: list[str]) -> None:
    """The README shows both set-up commands as they are, and CI runs the test command."""
    lines = {line.strip() for line in text.splitlines()}
    for command in SETUP_COMMANDS:
        if command not in lines:
            problems.append(f"README.md: the set-up command is missing or changed: {command}")
    for step in CI_STEPS:
        if step not in ci_script:
            problems.append(f".ci/run does not run {step!r}, which the README's test command does")


def check(write: bool) -> list[str]:
    problems: list[str] = []
    for document in documents():
        relative = document.relative_to(ROOT).as_posix()
        text = document.read_text()
        fresh = regenerate(text, relative, problems)
        if fresh != text:
            if write:
                document.write_text(fresh)
            else:
                problems.append(
                    f"{relative}: generated sections are stale: python tools/check_docs.py --write"
                )
    for relative, _ in GENERATORS:
        if not (ROOT / relative).is_file():
            problems.append(f"{relative} is missing (it holds generated sections)")
    check_setup_commands(README.read_text(), (ROOT / ".ci" / "run").read_text(), problems)
    check_layout(README.read_text(), problems)
    check_paths_and_commands(problems)
    check_toml_blocks(problems)
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="regenerate the generated sections")
    args = parser.parse_args(argv)
    problems = check(args.write)
    for problem in problems:
        print(problem, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
