"""The papers' experiments as lists of (scenario, method) cells, with the paper's numbers.

`osl-lite experiment ID` runs every cell and prints ours beside the paper's.

| id | paper table | cells |
|---|---|---|
| fusion-table3 | 001 Table 3 | fusion-{laminar,turbulent}-v1 x olfaction, vision, fusion |
| fusion-bayes | 001 Table 3 and beyond | fusion-table3's cells and fusion-bayes on both airflows |
| trace-table2 | 000 Table II | trace-table2-v1 x the six trace methods |
| trace-unseen | 000 IV.B (no numbers given) | trace-unseen-{a,b,c}-v1 x the six trace methods |

The six trace methods are the two experts (moth, bayes) and the four networks trained on
them (fnn-moth, lstm-moth, fnn-bayes, lstm-bayes; models_onnx/).

The cells are written on the -v1 scenarios; `Experiment.at_version(2)` runs the same cells
on the -v2 ones (Farrell's meandering wind, sim/scenarios.py), `at_version(3)` 001's on the
lab's own arena (docs/lab.md). `osl-lite experiment` runs an experiment's default version
(-v3 for 001's, -v2 for 000's) unless told `--scenario-version N`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

# the versions' home is sim_options.py (the parser reads them there); named here too
from osl_lite.sim_options import (
    DEFAULT_SCENARIO_VERSION,
    FUSION_VERSIONS,
    SCENARIO_VERSIONS,
)


@dataclass(frozen=True)
class PaperRow:
    """One row of a paper's results table."""

    successes: int
    trials: int
    mean_time_s: float
    mean_distance_m: float | None
    std_time_s: float | None = None  # sample standard deviation (n - 1) [s]
    test_times_s: tuple[float, ...] = ()  # the paper's per-test times, where it lists them [s]


@dataclass(frozen=True)
class Experiment:
    id: str
    description: str
    cells: tuple[tuple[str, str], ...]  # (scenario id, method)
    paper: dict[tuple[str, str], PaperRow]
    versions: tuple[int, ...] = SCENARIO_VERSIONS  # the scenario versions its cells have
    default_version: int = DEFAULT_SCENARIO_VERSION  # what `osl-lite experiment` runs

    def at_version(self, version: int) -> Experiment:
        """The same cells on the scenarios' -v{version}; the paper's rows carry over."""
        if version not in self.versions:
            raise ValueError(
                f"{self.id} has scenario versions {', '.join(map(str, self.versions))}, "
                f"not {version}"
            )

        def moved(scenario_id: str) -> str:
            return scenario_id.removesuffix("-v1") + f"-v{version}"

        return dataclasses.replace(
            self,
            cells=tuple((moved(scenario), method) for scenario, method in self.cells),
            paper={(moved(scenario), m): row for (scenario, m), row in self.paper.items()},
        )


# 001 Table 3 (5 real runs per cell; failures counted at 200 s in the mean time).
FUSION_TABLE3 = Experiment(
    id="fusion-table3",
    description="001 Table 3: three methods in laminar and turbulent airflow",
    cells=tuple(
        (scenario, method)
        for scenario in ("fusion-laminar-v1", "fusion-turbulent-v1")
        for method in ("olfaction", "vision", "fusion")
    ),
    paper={
        ("fusion-laminar-v1", "olfaction"): PaperRow(5, 5, 68.3, 6.1),
        ("fusion-laminar-v1", "vision"): PaperRow(1, 5, 189.9, 11.7),
        ("fusion-laminar-v1", "fusion"): PaperRow(5, 5, 67.6, 6.2),
        ("fusion-turbulent-v1", "olfaction"): PaperRow(2, 5, 173.7, 9.7),
        ("fusion-turbulent-v1", "vision"): PaperRow(1, 5, 180.6, 13.7),
        ("fusion-turbulent-v1", "fusion"): PaperRow(5, 5, 101.6, 7.8),
    },
    versions=FUSION_VERSIONS,
    default_version=3,  # the lab's own arena (docs/lab.md)
)

# Beyond the papers (docs/fusion-bayes.md): 001's fusion with 000's Bayesian map, beside
# 001's three methods; the paper's rows are Table 3's.
FUSION_BAYES = Experiment(
    id="fusion-bayes",
    description="fusion-bayes beside 001's three methods in laminar and turbulent airflow",
    cells=tuple(
        (scenario, method)
        for scenario in ("fusion-laminar-v1", "fusion-turbulent-v1")
        for method in ("olfaction", "vision", "fusion", "fusion-bayes")
    ),
    paper=FUSION_TABLE3.paper,
    versions=FUSION_VERSIONS,
    default_version=3,
)

# 000 Table II: 10 real tests per method, source (-1, 5), tests 1-5 from (-0.7, 2) and
# 6-10 from (-1.2, 1); every test found the source. mu and sigma are the table's last row
# (sigma is the sample standard deviation: the listed times give 3.94 and 7.01).
# Our trial i starts from start i mod 2, so 10 trials are 5 from each start as well.
_MOTH_TABLE2_S = (18.0, 21.0, 19.0, 20.0, 19.0, 26.0, 27.0, 28.0, 25.0, 27.0)
_BAYES_TABLE2_S = (40.0, 24.0, 23.0, 22.0, 23.0, 28.0, 28.0, 42.0, 30.0, 27.0)
_FNN_MOTH_TABLE2_S = (21.0, 19.0, 20.0, 20.0, 20.0, 25.0, 28.0, 25.0, 30.0, 27.0)
_LSTM_MOTH_TABLE2_S = (20.0, 20.0, 21.0, 21.0, 21.0, 30.0, 28.0, 26.0, 29.0, 30.0)
TRACE_METHODS = ("moth", "bayes", "fnn-moth", "lstm-moth", "fnn-bayes", "lstm-bayes")
TRACE_TABLE2 = Experiment(
    id="trace-table2",
    description="000 Table II: the two experts and their four networks, 10 repeated tests",
    cells=tuple(("trace-table2-v1", method) for method in TRACE_METHODS),
    paper={
        ("trace-table2-v1", "moth"): PaperRow(10, 10, 23.0, None, 3.9, _MOTH_TABLE2_S),
        ("trace-table2-v1", "bayes"): PaperRow(10, 10, 28.7, None, 7.0, _BAYES_TABLE2_S),
        ("trace-table2-v1", "fnn-moth"): PaperRow(10, 10, 23.5, None, 4.0, _FNN_MOTH_TABLE2_S),
        ("trace-table2-v1", "lstm-moth"): PaperRow(10, 10, 24.6, None, 4.4, _LSTM_MOTH_TABLE2_S),
    },
)

# 000 IV.B runs only its networks in the unseen environments (Fig. 8) and gives no
# numbers: the moth networks found the source, the Bayesian ones in "only a few" tests.
TRACE_UNSEEN = Experiment(
    id="trace-unseen",
    description="000 IV.B unseen environments (Fig. 7): the experts and their networks",
    cells=tuple(
        (f"trace-unseen-{letter}-v1", method)
        for letter in ("a", "b", "c")
        for method in TRACE_METHODS
    ),
    paper={},
)

EXPERIMENTS: dict[str, Experiment] = {
    e.id: e for e in (FUSION_TABLE3, FUSION_BAYES, TRACE_TABLE2, TRACE_UNSEEN)
}


def side_by_side(experiment: Experiment, summaries: list[dict]) -> str:
    """A Markdown table: the paper's row and ours for every cell (with the standard
    deviations of the search time where the paper gives them)."""
    if any(row.std_time_s is not None for row in experiment.paper.values()):
        return _side_by_side_with_std(experiment, summaries)
    lines = [
        "| Scenario | Method | Paper success | Ours success | Paper mean time (s) "
        "| Ours mean time (s) | Paper distance (m) | Ours distance (m) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in summaries:
        row = experiment.paper.get((s["scenario"], s["method"]))
        found = s["outcomes"].get("found", 0)
        paper_success = f"{row.successes}/{row.trials}" if row else "-"
        paper_time = f"{row.mean_time_s:.1f}" if row else "-"
        paper_dist = f"{row.mean_distance_m:.1f}" if row and row.mean_distance_m else "-"
        lines.append(
            f"| {s['scenario']} | {s['method']} | {paper_success} | {found}/{s['trials']} "
            f"| {paper_time} | {s['mean_time_s']:.1f} | {paper_dist} | {s['mean_distance_m']:.1f} |"
        )
    return "\n".join(lines)


def _side_by_side_with_std(experiment: Experiment, summaries: list[dict]) -> str:
    """As 000 Table II: success, mean and standard deviation of the search time [s]."""
    lines = [
        "| Scenario | Method | Paper success | Ours success | Paper mean time (s) "
        "| Ours mean time (s) | Paper std (s) | Ours std (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in summaries:
        row = experiment.paper.get((s["scenario"], s["method"]))
        found = s["outcomes"].get("found", 0)
        std = s.get("std_time_s")
        lines.append(
            f"| {s['scenario']} | {s['method']} "
            f"| {f'{row.successes}/{row.trials}' if row else '-'} | {found}/{s['trials']} "
            f"| {f'{row.mean_time_s:.1f}' if row else '-'} | {s['mean_time_s']:.1f} "
            f"| {f'{row.std_time_s:.1f}' if row and row.std_time_s is not None else '-'} "
            f"| {'-' if std is None else f'{std:.1f}'} |"
        )
    return "\n".join(lines)
