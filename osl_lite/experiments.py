"""The papers' experiments as lists of (scenario, method) cells, with the paper's numbers.

`osl-lite experiment ID` runs every cell and prints ours beside the paper's.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperRow:
    """One row of a paper's results table."""

    successes: int
    trials: int
    mean_time_s: float
    mean_distance_m: float | None


@dataclass(frozen=True)
class Experiment:
    id: str
    description: str
    cells: tuple[tuple[str, str], ...]  # (scenario id, method)
    paper: dict[tuple[str, str], PaperRow]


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
)

EXPERIMENTS: dict[str, Experiment] = {e.id: e for e in (FUSION_TABLE3,)}


def side_by_side(experiment: Experiment, summaries: list[dict]) -> str:
    """A Markdown table: the paper's row and ours for every cell."""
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
