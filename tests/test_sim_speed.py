"""tools/sim_speed.py: the bench trials' speed per tree, the trees taking turns."""

from __future__ import annotations

import json
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_each_tree_gets_its_factor_per_scenario_from_its_own_worker(load_tool):
    sim_speed = load_tool("sim_speed")
    factors = sim_speed.measure([ROOT, ROOT], ("fusion-turbulent-v3",), (0,), 1)
    assert list(factors) == [ROOT]  # the same tree twice is one tree's entry
    factor = factors[ROOT]["fusion-turbulent-v3"]
    assert math.isfinite(factor) and factor > 1.0  # a 0.1 s step takes far less than 0.1 s


def test_each_tree_is_judged_on_its_own_trials(load_tool):
    sim_speed = load_tool("sim_speed")
    a, b = Path("/a"), Path("/b")
    fastest = {(a, "v3", 0): 1.0, (a, "v3", 1): 3.0, (b, "v3", 0): 2.0, (b, "v3", 1): 2.0}
    # tree b's numerics differ: its searches last longer
    simulated = {(a, "v3", 0): 100.0, (a, "v3", 1): 300.0, (b, "v3", 0): 100.0, (b, "v3", 1): 700.0}
    assert sim_speed.factors(simulated, fastest) == {a: {"v3": 100.0}, b: {"v3": 200.0}}


def test_the_command_prints_and_writes_the_factors_and_refuses_bad_input(
    load_tool, tmp_path, capsys
):
    sim_speed = load_tool("sim_speed")
    out = tmp_path / "speed.json"
    assert sim_speed.main([str(ROOT), "--passes", "1", "--seeds", "1", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"{ROOT}: -v2 " in printed and "-v3 / -v2 " in printed
    written = json.loads(out.read_text())
    assert set(written[str(ROOT)]) == {"fusion-turbulent-v2", "fusion-turbulent-v3"}
    assert sim_speed.main([str(tmp_path), "--passes", "1"]) == 2
    assert "is not an osl-lite source tree" in capsys.readouterr().out
    assert sim_speed.main([str(ROOT), "--passes", "0"]) == 2
    assert "--passes must be at least 1, got 0" in capsys.readouterr().out
    assert sim_speed.main([str(ROOT), "--seeds", "one"]) == 2
    assert "--seeds takes integers" in capsys.readouterr().out
