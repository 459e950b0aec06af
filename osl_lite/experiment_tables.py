"""The experiments' results as the docs' Markdown tables: ours beside the papers'.

Each function renders the JSON that `osl-lite experiment ID --json` writes (a dict with
"cells", one summary per (scenario, method) cell; osl_lite/experiments.py names the cells
and holds the papers' numbers) into one table of docs/results.md, docs/fusion-bayes.md,
docs/policies.md or the README. `python tools/check_docs.py --write` reads the files under
results/ and splices what these return between a doc's generated-section markers; nothing
here reads a file or runs a trial.
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

from osl_lite.experiments import (
    FUSION_BAYES,
    FUSION_TABLE3,
    TRACE_METHODS,
    TRACE_TABLE2,
    TRACE_UNSEEN,
)

Cells = dict[tuple[str, str], dict[str, Any]]
# (variant name, its settings as text, its experiment JSON): one row of a sensitivity table
Variant = tuple[str, str, Mapping[str, Any]]

# The foundation issue's targets for the paper's tables [%].
FUSION_TARGET_PERCENT = 95
UNSEEN_TARGET_PERCENT = 90
# The targets of fusion-bayes (docs/fusion-bayes.md).
FUSION_BAYES_SUCCESS_PERCENT = 98
FUSION_BAYES_TIME_CUT = 0.20  # mean search time at least 20 % below fusion's
FUSION_BAYES_EFFICIENCY = 0.75  # median path efficiency of the successes

_FUSION_LABEL = {
    "olfaction": "Olfaction-only",
    "vision": "Vision-only",
    "fusion": "Vision and Olfaction Fusion",
    "fusion-bayes": "fusion-bayes (beyond the papers)",
}


def cells_of(result: Mapping[str, Any]) -> Cells:
    """An experiment JSON's summaries by (scenario, method)."""
    return {(c["scenario"], c["method"]): c for c in result["cells"]}


def percent(summary: Mapping[str, Any]) -> str:
    """A cell's success rate as a whole percentage, "82%"."""
    return f"{round(100 * summary['success_rate'])}%"


def found(summary: Mapping[str, Any]) -> int:
    """How many of a cell's trials found the source."""
    return summary["outcomes"].get("found", 0)


def airflow(scenario_id: str) -> str:
    """ "Laminar" or "Turbulent" for a fusion scenario of any version."""
    return scenario_id.split("-")[1].capitalize()


def _optional(value: float | None, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def fusion_table3(result: Mapping[str, Any], version: int = 1) -> str:
    """001 Table 3 beside an experiment fusion-table3 JSON run on the -v{version} scenarios."""
    experiment = FUSION_TABLE3.at_version(version)
    ours = cells_of(result)
    lines = [
        "| Airflow | Method | Success, paper | Success, ours | Mean time (s), paper "
        "| Mean time (s), ours | Mean time of successes (s), ours | Distance (m), paper "
        "| Distance (m), ours | Path efficiency, ours (median of successes) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cell in experiment.cells:
        paper, s = experiment.paper[cell], ours[cell]
        lines.append(
            f"| {airflow(cell[0])} | {_FUSION_LABEL[cell[1]]} | {paper.successes}/{paper.trials} "
            f"| {found(s)}/{s['trials']} | {paper.mean_time_s:.1f} | {s['mean_time_s']:.1f} "
            f"| {s['mean_time_success_s']:.1f} | {paper.mean_distance_m:.1f} "
            f"| {s['mean_distance_m']:.1f} | {_optional(s.get('median_path_efficiency'), 2)} |"
        )
    return "\n".join(lines)


def fusion_targets(result: Mapping[str, Any], version: int = 1) -> str:
    """What the foundation issue asks of Table 3, answered from a fusion-table3 JSON."""
    ours = cells_of(result)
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


def fusion_bayes_table(result: Mapping[str, Any], version: int = 1) -> str:
    """fusion-bayes beside 001's three methods and Table 3, from a fusion-bayes JSON."""
    experiment = FUSION_BAYES.at_version(version)
    ours = cells_of(result)
    lines = [
        "| Airflow | Method | Success, paper | Success, ours | Mean time (s), paper "
        "| Mean time (s), ours | Mean time of successes (s) | Distance (m) "
        "| Path efficiency (median of successes) | Outcomes |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cell in experiment.cells:
        paper, s = experiment.paper.get(cell), ours[cell]
        outcomes = ", ".join(f"{k} {v}" for k, v in s["outcomes"].items() if v)
        lines.append(
            f"| {airflow(cell[0])} | {_FUSION_LABEL[cell[1]]} "
            f"| {f'{paper.successes}/{paper.trials}' if paper else '-'} "
            f"| {found(s)}/{s['trials']} | {f'{paper.mean_time_s:.1f}' if paper else '-'} "
            f"| {s['mean_time_s']:.1f} | {_optional(s['mean_time_success_s'], 1)} "
            f"| {s['mean_distance_m']:.1f} | {_optional(s.get('median_path_efficiency'), 2)} "
            f"| {outcomes} |"
        )
    return "\n".join(lines)


def fusion_bayes_targets(result: Mapping[str, Any], version: int = 1) -> str:
    """The targets of fusion-bayes, answered from a fusion-bayes JSON (-v{version})."""
    ours = cells_of(result)
    success, speed, efficiency = [], [], []
    for scenario in (f"fusion-laminar-v{version}", f"fusion-turbulent-v{version}"):
        fb, f = ours[scenario, "fusion-bayes"], ours[scenario, "fusion"]
        word = airflow(scenario).lower()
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


def results_by_plume(
    by_version: Mapping[int, Mapping[str, Any]], lab_compare: Mapping[str, Any]
) -> str:
    """001 Table 3: the paper, the lab's one-fan runs (an `osl-lite lab-compare` JSON) and
    ours on -v1, -v2 and -v3 (by_version: the fusion-table3 JSON of each version)."""
    v1, v2, v3 = (cells_of(by_version[v]) for v in (1, 2, 3))
    lab_runs = {c["method"]: c["lab"] for c in lab_compare["cells"]}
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
            f"| {airflow(cell[0])} | {cell[1]} | {paper.successes}/{paper.trials}, "
            f"{paper.mean_time_s:.1f} s | {lab_text} | {percent(a)}, {a['mean_time_s']:.1f} s "
            f"| {percent(b)}, {b['mean_time_s']:.1f} s | {percent(c)}, {c['mean_time_s']:.1f} s |"
        )
    return "\n".join(lines)


def trace_by_plume(
    by_version: Mapping[int, tuple[Mapping[str, Any], Mapping[str, Any]]],
) -> str:
    """000 Table II (100 trials) and the unseen scenarios' success, per scenario version:
    by_version maps a version to its (trace-table2, trace-unseen) JSON."""
    runs = {v: (cells_of(table2), cells_of(unseen)) for v, (table2, unseen) in by_version.items()}
    lines = [
        "| Method | paper, Table II | "
        + " | ".join(f"Table II, -v{v}" for v in runs)
        + " | "
        + " | ".join(f"unseen a / b / c, -v{v}" for v in runs)
        + " |",
        "|---|---|" + "---|" * (2 * len(runs)),
    ]
    for method in TRACE_METHODS:
        paper = TRACE_TABLE2.paper.get(("trace-table2-v1", method))
        row = [
            method,
            f"{paper.successes}/{paper.trials}, {paper.mean_time_s:.1f} s" if paper else "-",
        ]
        for v, (table2, _) in runs.items():
            c = table2[f"trace-table2-v{v}", method]
            row.append(f"{percent(c)}, {c['mean_time_s']:.1f} s")
        for v, (_, unseen) in runs.items():
            row.append(" / ".join(percent(unseen[f"trace-unseen-{x}-v{v}", method]) for x in "abc"))
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def _per_start_means(summary: Mapping[str, Any], successes_only: bool) -> list[float]:
    by_start: dict[int, list[float]] = {}
    for trial in summary["per_trial"]:
        if successes_only and trial["outcome"] != "found":
            continue
        by_start.setdefault(trial["start"], []).append(trial["time_s"])
    return [statistics.mean(by_start[k]) for k in sorted(by_start)]


def trace_table2(ten: Mapping[str, Any], hundred: Mapping[str, Any], version: int = 1) -> str:
    """000 Table II beside the trace-table2 JSON of 10 trials and of 100, run on the
    -v{version} scenarios."""
    experiment = TRACE_TABLE2.at_version(version)
    ten_cells, hundred_cells = cells_of(ten), cells_of(hundred)
    label = {
        "moth": "Moth-inspired",
        "bayes": "Bayesian-inference",
        "fnn-moth": "FNN-Moth",
        "lstm-moth": "LSTM-Moth",
    }
    # the cells the paper has a row for and the results hold (the Bayesian networks have none)
    shown = [
        c
        for c in experiment.cells
        if c in experiment.paper and c in ten_cells and c in hundred_cells
    ]
    lines = [
        "| Method | Success, paper | Success, ours 10 / 100 | Mean time (s), paper "
        "| Mean time (s), ours 10 / 100 | Std (s), paper | Std (s), ours 10 / 100 "
        "| Mean time per start (s), paper | Mean time per start (s), ours 100 |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for cell in shown:
        paper, a, b = experiment.paper[cell], ten_cells[cell], hundred_cells[cell]
        half = len(paper.test_times_s) // 2
        paper_starts = (
            statistics.mean(paper.test_times_s[:half]),
            statistics.mean(paper.test_times_s[half:]),
        )
        all_found = found(b) == b["trials"]
        ours_starts = _per_start_means(b, successes_only=not all_found)
        lines.append(
            f"| {label[cell[1]]} | {paper.successes}/{paper.trials} "
            f"| {found(a)}/{a['trials']}, {found(b)}/{b['trials']} "
            f"| {paper.mean_time_s:.1f} | {a['mean_time_s']:.1f}, {b['mean_time_s']:.1f} "
            f"| {paper.std_time_s:.1f} | {a['std_time_s']:.1f}, {b['std_time_s']:.1f} "
            f"| {paper_starts[0]:.1f}, {paper_starts[1]:.1f} "
            f"| {', '.join(f'{t:.1f}' for t in ours_starts)}"
            f"{'' if all_found else ' (successes)'} |"
        )
    lines.append("")
    for cell in shown:
        b = hundred_cells[cell]
        if found(b) < b["trials"]:
            lines.append(
                f"{cell[1].capitalize()}'s {found(b)} successes of {b['trials']} average "
                f"{b['mean_time_success_s']:.1f} s, std {b['std_time_success_s']:.1f}."
            )
    excess = "; ".join(
        f"{cell[1]} {ten_cells[cell]['mean_time_s'] - experiment.paper[cell].mean_time_s:+.1f}"
        " s (10 trials), "
        f"{hundred_cells[cell]['mean_time_s'] - experiment.paper[cell].mean_time_s:+.1f}"
        " s (100)"
        for cell in shown
    )
    lines.append(f"Our mean time minus the paper's: {excess}.")
    return "\n".join(lines)


def trace_unseen(result: Mapping[str, Any], version: int = 1) -> str:
    """The experts in 000's unseen environments, from a trace-unseen JSON (-v{version})."""
    from osl_lite.sim.scenarios import get_scenario

    cells = cells_of(result)
    # the methods the results hold
    shown = [c for c in TRACE_UNSEEN.at_version(version).cells if c in cells]
    scenarios = sorted({scenario for scenario, _ in shown})
    methods = sorted({m for _, m in shown}, key=[m for _, m in shown].index)
    lines = [
        "| Scenario | " + " | ".join(f"{m}: success, mean time (s)" for m in methods) + " |",
        "|---|" + "---|" * len(methods),
    ]
    for scenario in scenarios:
        values = " | ".join(
            f"{found(cells[scenario, m])}/{cells[scenario, m]['trials']}, "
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


def policy_results(
    ten: Mapping[str, Any],
    hundred: Mapping[str, Any],
    unseen: Mapping[str, Any],
    version: int = 1,
) -> str:
    """The experts and their networks on Table II (the trace-table2 JSON of 10 trials and
    of 100) and the unseen scenarios (a trace-unseen JSON) at scenario version `version`:
    found / trials, mean time (s)."""
    v = f"v{version}"
    runs = [
        (f"trace-table2-{v}, 10 trials", ten, f"trace-table2-{v}"),
        (f"trace-table2-{v}, 100 trials", hundred, f"trace-table2-{v}"),
    ] + [(f"trace-unseen-{x}-{v}, 100 trials", unseen, f"trace-unseen-{x}-{v}") for x in "abc"]
    lines = [
        f"| cell | {' | '.join(TRACE_METHODS)} |",
        "|---|" + "---|" * len(TRACE_METHODS),
    ]
    for label, result, scenario in runs:
        cells = cells_of(result)
        values = " | ".join(
            f"{found(cells[scenario, m])}/{cells[scenario, m]['trials']}, "
            f"{cells[scenario, m]['mean_time_s']:.1f}"
            for m in TRACE_METHODS
        )
        lines.append(f"| {label} | {values} |")
    return "\n".join(lines)


def settings_text(config: Mapping[str, Any]) -> str:
    """`a.b.c = value` for every value a variant's --config table sets."""

    def leaves(prefix: str, table: Mapping[str, Any]) -> Iterator[str]:
        for key, value in table.items():
            if isinstance(value, dict):
                yield from leaves(f"{prefix}{key}.", value)
            else:
                yield f"`{prefix}{key} = {_toml_text(value)}`"

    return ", ".join(leaves("", config))


def _toml_text(value: Any) -> str:
    return json.dumps(value) if not isinstance(value, bool) else str(value).lower()


def fusion_sensitivity(shipped: Mapping[str, Any], variants: Sequence[Variant]) -> str:
    """Success and mean search time per Table 3 cell, as shipped (a fusion-table3 JSON) and
    per variant."""
    header = " | ".join(
        f"{scenario.split('-')[1]} {method}" for scenario, method in FUSION_TABLE3.cells
    )
    lines = [f"| variant | setting | {header} |", "|---|---|" + "---|" * len(FUSION_TABLE3.cells)]
    for name, setting, result in [("as shipped", "-", shipped), *variants]:
        cells = cells_of(result)
        values = " | ".join(
            f"{percent(cells[c])}, {cells[c]['mean_time_s']:.0f} s" for c in FUSION_TABLE3.cells
        )
        lines.append(f"| {name} | {setting} | {values} |")
    return "\n".join(lines)


def trace_sensitivity(shipped: Mapping[str, Any], variants: Sequence[Variant]) -> str:
    """Success per unseen cell, as shipped (a trace-unseen JSON) and per variant."""
    rows = [(name, setting, cells_of(result)) for name, setting, result in variants]
    rows.insert(0, ("as shipped", "-", cells_of(shipped)))
    # the experts' cells: the variants change the experts' settings only
    shown = [c for c in TRACE_UNSEEN.cells if all(c in cells for _, _, cells in rows)]
    header = " | ".join(f"{scenario.split('-')[2]} {method}" for scenario, method in shown)
    lines = [f"| variant | setting | {header} |", "|---|---|" + "---|" * len(shown)]
    for name, setting, cells in rows:
        values = " | ".join(percent(cells[c]) for c in shown)
        lines.append(f"| {name} | {setting} | {values} |")
    return "\n".join(lines)
