"""tools/behaviour_time.py: each behaviour's share of the steps, from real step logs."""

from __future__ import annotations

import json

import pytest

from osl_lite.trials import controller_config_for, resolve_scenario, run_trials


@pytest.fixture(scope="module")
def behaviour_time(load_tool):
    """tools/behaviour_time.py as a module."""
    return load_tool("behaviour_time")


def test_shares_of_real_logs_add_up_and_split_by_outcome(tmp_path, behaviour_time):
    # two short trials: 20 s is too short to find the source from start 0, so both fail
    scenario = resolve_scenario("fusion-laminar-v1", {"time_limit_s": 20.0})
    config = controller_config_for(scenario, {})
    run_trials(scenario, "fusion", config, 2, workers=1, logs_dir=str(tmp_path))
    logs = sorted(tmp_path.glob("seed*-start*.csv"))
    assert len(logs) == 2
    result = behaviour_time.shares(logs)
    assert (result["trials"], result["found"]) == (2, 0)
    total = sum(s["all"] for s in result["behaviours"].values())
    assert total == pytest.approx(1.0, abs=1e-3)
    assert all(s["found"] is None for s in result["behaviours"].values())
    counts, found = behaviour_time.behaviour_counts(logs[0])
    assert not found and sum(counts.values()) == 201  # 0.0 .. 20.0 s at 10 Hz


def test_a_found_search_is_one_that_ends_in_declare(tmp_path, behaviour_time):
    log = tmp_path / "seed0000-start0.csv"
    log.write_text("t,behaviour\n0.0,crosswind\n0.1,olfaction\n0.2,olfaction\n0.3,declare\n")
    result = behaviour_time.shares([log])
    assert result["found"] == 1
    assert result["behaviours"]["olfaction"] == {"all": 0.5, "found": 0.5, "not_found": None}


def test_cli_writes_json_and_refuses_an_empty_folder(tmp_path, capsys, behaviour_time):
    log = tmp_path / "seed0000-start0.csv"
    log.write_text("t,behaviour\n0.0,crosswind\n")
    out = tmp_path / "shares.json"
    assert behaviour_time.main([str(tmp_path), "--json", str(out)]) == 0
    assert json.loads(out.read_text())["behaviours"]["crosswind"]["all"] == 1.0
    with pytest.raises(SystemExit) as exc:
        behaviour_time.main([str(tmp_path / "missing")])
    assert exc.value.code == 2
    (tmp_path / "seed0001-start1.csv").write_text("t,other\n0.0,x\n")
    assert behaviour_time.main([str(tmp_path)]) == 2
    assert "not a step log" in capsys.readouterr().err
