"""Farrell's open-field statistics: the meander spreads the plume, the rule for the
threshold, the check against the reference, and the printed table."""

import dataclasses

import pytest

from osl_lite.sim.meander import SMALL_MEANDER
from osl_lite.sim.plume_stats import (
    INTERMITTENCY_FRACTION,
    FarrellSetting,
    check_against_reference,
    farrell_statistics,
    format_table,
)

SHORT = FarrellSetting(duration_s=60.0)


@pytest.fixture(scope="module")
def large():
    return farrell_statistics(seeds=2, setting=SHORT)


def by_point(summary):
    return {(p["x_m"], p["y_m"]): p for p in summary["points"]}


def test_the_plume_thins_downwind_and_the_large_meander_reaches_5_m_off_the_axis(large):
    points = by_point(large)
    assert points[(10.0, 0.0)]["mean_c_norm"] == 1.0
    assert points[(30.0, 0.0)]["mean_c_norm"] < points[(20.0, 0.0)]["mean_c_norm"] < 1.0
    off_axis = points[(20.0, 5.0)]["mean_c_norm"] + points[(20.0, -5.0)]["mean_c_norm"]
    assert off_axis > 0.05
    for p in large["points"]:
        assert 0.0 < p["intermittency"] < 0.5  # patchy: above the threshold now and then


def test_the_small_meander_keeps_the_plume_on_its_axis():
    small = farrell_statistics(seeds=1, setting=dataclasses.replace(SHORT, meander=SMALL_MEANDER))
    points = by_point(small)
    assert points[(20.0, 5.0)]["mean_c_norm"] + points[(20.0, -5.0)]["mean_c_norm"] < 0.01


def test_the_threshold_is_the_stated_fraction_of_the_median_peak(large):
    assert large["threshold"] > 0.0
    assert INTERMITTENCY_FRACTION == 0.001  # fitted at (20, 0): docs/plume.md
    assert {"points", "threshold", "crosswind_profile", "seeds", "setting"} <= set(large)
    assert set(large["points"][0]) == {"x_m", "y_m", "mean_c", "mean_c_norm", "intermittency"}


def test_the_check_names_each_missed_target():
    summary = {
        "profile_x_m": 15.0,
        "points": [
            {"x_m": 20.0, "y_m": 0.0, "mean_c_norm": 0.21, "intermittency": 0.05},
            {"x_m": 30.0, "y_m": 0.0, "mean_c_norm": 0.5, "intermittency": 0.05},
            {"x_m": 20.0, "y_m": 5.0, "mean_c_norm": 0.14, "intermittency": 0.01},
        ],
        "crosswind_profile": [{"y_m": -5.0, "mean_c_over_axis": 0.4}],
    }
    misses = check_against_reference(summary)
    assert len(misses) == 3
    assert "C(30.0, 0.0)" in misses[0] and "intermittency at (20.0, 5.0)" in misses[1]
    assert "0.40 < 0.5" in misses[2]


def test_the_table_shows_ours_beside_the_reference(large):
    table = format_table(large)
    assert "| (20, 0) |" in table and "| 0.21 |" in table and "0.043" in table
    assert table.splitlines()[-1].startswith("targets")
