"""Trials: seeded determinism of a whole search, and the Table 3 metrics."""

import csv
import math
import os
import signal
import subprocess
import sys
import time

import pytest

from osl_lite.sim.scenarios import get_scenario
from osl_lite.trials import (
    TrialResult,
    controller_config_for,
    resolve_scenario,
    run_trial,
    run_trials,
    summarise,
)


def trajectory(path):
    with open(path, newline="") as handle:
        return [{k: v for k, v in row.items() if k != "step_us"} for row in csv.DictReader(handle)]


def short(scenario_id, seconds=30.0):
    return resolve_scenario(scenario_id, {"time_limit_s": seconds})


def test_same_seed_same_trajectory_bit_for_bit(tmp_path):
    scenario = short("fusion-turbulent-v1")
    config = controller_config_for(scenario, {})
    run_trial(scenario, "fusion", config, seed=11, start_index=2, log_path=str(tmp_path / "a.csv"))
    run_trial(scenario, "fusion", config, seed=11, start_index=2, log_path=str(tmp_path / "b.csv"))
    run_trial(scenario, "fusion", config, seed=12, start_index=2, log_path=str(tmp_path / "c.csv"))
    a, b, c = (trajectory(tmp_path / n) for n in ("a.csv", "b.csv", "c.csv"))
    assert len(a) == 301
    assert a == b
    assert a != c


def test_parallel_trials_equal_serial_trials():
    scenario = short("fusion-laminar-v1", 10.0)
    config = controller_config_for(scenario, {})
    serial = run_trials(scenario, "fusion", config, trials=4, base_seed=3, workers=1)
    parallel = run_trials(scenario, "fusion", config, trials=4, base_seed=3, workers=2)
    assert serial == parallel
    assert [r.start for r in serial] == [0, 1, 2, 3]


def test_controller_is_told_the_scenario_source():
    scenario = get_scenario("fusion-laminar-v1")
    config = controller_config_for(scenario, {"declare": {"radius_m": 0.5}})
    assert (config.declare.source_x_m, config.declare.source_y_m) == scenario.source_xy_m
    assert config.declare.radius_m == 0.5
    assert config.loop.rate_hz == 1.0 / scenario.control_period_s


def test_failures_count_at_the_time_limit():
    scenario = get_scenario("fusion-laminar-v1")
    results = [
        TrialResult(0, 0, "found", 60.0, 5.0, 0),
        TrialResult(1, 1, "timeout", 200.0, 12.0, 0),
        TrialResult(2, 2, "collision", 40.0, 3.0, 0),
        TrialResult(3, 3, "found", 80.0, 7.0, 0),
    ]
    s = summarise(scenario, "fusion", results)
    assert s["success_rate"] == 0.5
    assert s["mean_time_s"] == (60.0 + 200.0 + 200.0 + 80.0) / 4
    assert s["mean_time_success_s"] == 70.0
    assert s["mean_distance_m"] == (5.0 + 12.0 + 3.0 + 7.0) / 4
    assert s["outcomes"] == {"found": 2, "timeout": 1, "collision": 1}


def test_a_found_search_ends_its_log_with_the_declaration(tmp_path):
    scenario = get_scenario("fusion-laminar-v1")
    config = controller_config_for(scenario, {})
    result, _ = run_trial(
        scenario, "fusion", config, seed=0, start_index=0, log_path=str(tmp_path / "log.csv")
    )
    rows = trajectory(tmp_path / "log.csv")
    assert result.outcome == "found"
    assert rows[-1]["behaviour"] == "declare" and rows[-1]["at_source"] == "1"
    assert float(rows[-1]["t"]) == result.time_s
    assert all(row["at_source"] == "0" for row in rows[:-1])


def test_the_standard_deviations_are_the_sample_ones():
    scenario = get_scenario("fusion-laminar-v1")
    results = [
        TrialResult(0, 0, "found", 60.0, 5.0, 0),
        TrialResult(1, 1, "timeout", 200.0, 12.0, 0),
        TrialResult(2, 2, "collision", 40.0, 3.0, 0),
        TrialResult(3, 3, "found", 80.0, 7.0, 0),
    ]
    s = summarise(scenario, "fusion", results)
    # times with failures at the limit: 60, 200, 200, 80; mean 135; squares 17100 / (4 - 1)
    assert s["std_time_s"] == round(math.sqrt(17100 / 3), 3) == 75.498
    assert s["std_time_success_s"] == round(math.sqrt(200), 3)  # 60 and 80
    one = summarise(scenario, "fusion", results[:1])
    assert one["std_time_s"] == 0.0 and one["mean_time_success_s"] == 60.0


def test_ctrl_c_stops_the_pool_with_one_line_and_status_130(tmp_path):
    """SIGINT to the whole process group, as a terminal sends Ctrl-C: the workers ignore
    it, the parent terminates them and exits 130; no traceback, no partial file."""
    logs = tmp_path / "logs"
    summary = tmp_path / "t.json"
    argv = ["trials", "--scenario", "fusion-laminar-v1", "--trials", "1000", "--workers", "2"]
    argv += ["--logs", str(logs), "--json", str(summary)]
    # As from an interactive shell: a test run started in the background of a script has
    # SIGINT ignored (POSIX, for asynchronous commands), the command would inherit that,
    # and Python then leaves Ctrl-C ignored. So the command starts with it restored.
    launcher = (
        "import runpy, signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
        "sys.argv = ['osl-lite', *sys.argv[1:]]; runpy.run_module('osl_lite.cli', run_name='__main__')"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", launcher, *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, the workers in it
    )
    try:
        deadline = time.monotonic() + 120.0  # generous: only a bound on a hung test
        while not list(logs.glob("*.csv")) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert list(logs.glob("*.csv")), "no trial finished"
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("osl-lite: interrupted after ")
    assert f" of 1000 trials: no summary written (the finished trials' logs are in {logs})" in err
    assert not summary.exists()
    assert not [p.name for p in logs.iterdir() if not p.name.endswith(".csv")]
    with pytest.raises(ProcessLookupError):  # no worker outlives the command
        os.killpg(proc.pid, 0)


def test_every_trial_carries_its_path_efficiency_and_time_lower_bound():
    from osl_lite.config import Motion
    from osl_lite.sim.shortest_path import shortest_path_m

    scenario = get_scenario("fusion-laminar-v1")
    pose = scenario.starts[0]
    shortest = shortest_path_m(
        scenario.arena,
        (pose.x_m, pose.y_m),
        scenario.source_xy_m,
        scenario.success_radius_m,
        scenario.robot.radius_m,
    )
    results = [
        TrialResult(0, 0, "found", 90.0, 2.0 * shortest, 0),
        TrialResult(5, 0, "found", 60.0, 1.25 * shortest, 0),
        TrialResult(10, 0, "timeout", 200.0, 16.0, 0),
    ]
    s = summarise(scenario, "fusion", results, Motion(cruise_mps=0.08))
    rows = s["per_trial"]
    assert [r["path_efficiency"] for r in rows[:2]] == [0.5, 0.8]
    assert rows[0]["time_lower_bound_s"] == round(shortest / 0.08, 2)
    assert s["median_path_efficiency"] == 0.65  # over the two that found the source
    assert all(0.0 < r["path_efficiency"] <= 1.0 for r in rows)
    # the experts drive at trace_cruise_mps
    expert = summarise(scenario, "moth", results[:1], Motion(trace_cruise_mps=0.15))
    assert expert["per_trial"][0]["time_lower_bound_s"] == round(shortest / 0.15, 2)
    # fusion-bayes drives its 001 rows, most of its steps, at cruise_mps
    beyond = summarise(scenario, "fusion-bayes", results[:1], Motion(cruise_mps=0.08))
    assert beyond["per_trial"][0]["time_lower_bound_s"] == round(shortest / 0.08, 2)
