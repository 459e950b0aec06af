"""000's experiments in the registry: Table II's numbers as transcribed, and its table."""

from __future__ import annotations

import statistics

import pytest

from osl_lite.experiments import EXPERIMENTS, side_by_side
from osl_lite.methods import METHODS
from osl_lite.sim.scenarios import SCENARIOS, get_scenario
from osl_lite.trials import TrialResult, summarise


@pytest.mark.parametrize("experiment_id", ["trace-table2", "trace-unseen"])
def test_cells_name_registered_scenarios_and_methods(experiment_id):
    experiment = EXPERIMENTS[experiment_id]
    assert experiment.id == experiment_id
    for scenario_id, method in experiment.cells:
        assert scenario_id in SCENARIOS and method in METHODS
    assert {m for _, m in experiment.cells} == {
        "moth",
        "bayes",
        "fnn-moth",
        "lstm-moth",
        "fnn-bayes",
        "lstm-bayes",
    }


def test_table2_per_test_times_give_the_papers_mean_and_sample_std():
    """000 Table II lists 10 times per method and their mu, sigma: the transcription is
    consistent when the listed times reproduce both (sigma with n - 1)."""
    paper = EXPERIMENTS["trace-table2"].paper
    expected = {
        "moth": (23.0, 3.9),
        "bayes": (28.7, 7.0),
        "fnn-moth": (23.5, 4.0),
        "lstm-moth": (24.6, 4.4),
    }
    for (scenario_id, method), row in paper.items():
        assert scenario_id == "trace-table2-v1"
        assert len(row.test_times_s) == row.trials == row.successes == 10
        assert (row.mean_time_s, row.std_time_s) == expected[method]
        assert statistics.mean(row.test_times_s) == pytest.approx(row.mean_time_s, abs=0.05)
        assert statistics.stdev(row.test_times_s) == pytest.approx(row.std_time_s, abs=0.05)
    assert (
        paper[("trace-table2-v1", "moth")].mean_time_s
        < paper[("trace-table2-v1", "bayes")].mean_time_s
    )


def test_ten_trials_are_five_from_each_table2_start():
    starts = get_scenario("trace-table2-v1").starts
    assert [i % len(starts) for i in range(10)].count(0) == 5


def _result(seed: int, outcome: str, time_s: float) -> TrialResult:
    return TrialResult(seed, seed % 2, outcome, time_s, 3.0, 0)


def test_summary_std_counts_failures_at_the_limit_and_the_table_shows_it():
    scenario = get_scenario("trace-table2-v1")
    results = [_result(0, "found", 20.0), _result(1, "found", 30.0), _result(2, "timeout", 200.0)]
    summary = summarise(scenario, "moth", results)
    assert summary["std_time_s"] == pytest.approx(statistics.stdev([20.0, 30.0, 200.0]), abs=1e-3)
    assert summary["std_time_success_s"] == pytest.approx(statistics.stdev([20.0, 30.0]), abs=1e-3)
    table = side_by_side(EXPERIMENTS["trace-table2"], [summary])
    assert "Paper std (s)" in table.splitlines()[0]
    row = table.splitlines()[2].split("|")
    assert [cell.strip() for cell in row[3:9]] == [
        "10/10",
        "2/3",
        "23.0",
        f"{summary['mean_time_s']:.1f}",
        "3.9",
        f"{summary['std_time_s']:.1f}",
    ]
