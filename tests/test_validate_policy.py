"""tools/validate_policy.py: the validation arenas are drawn ones no training command uses."""

from __future__ import annotations

import re
from pathlib import Path

from osl_lite.training.train_arenas import (
    side_wall_distance_m,
    training_scenario,
    upwind_wall_distance_m,
)

ROOT = Path(__file__).resolve().parents[1]


def _index(scenario_id: str) -> int:
    return int(scenario_id.removeprefix("trace-train-r").split("-v")[0])


def test_the_sets_are_drawn_arenas_outside_every_training_range(load_tool):
    tool = load_tool("validate_policy")
    sets = tool.validation_sets()
    open_ids, open_trials = sets["open"]
    wall_ids, wall_trials = sets["wall"]
    upwind_ids, upwind_trials = sets["upwind"]
    corner_ids, corner_trials = sets["corner"]
    assert (len(open_ids), open_trials) == (80, 80)
    assert (len(corner_ids), corner_trials) == (20, 40)
    assert (len(wall_ids), wall_trials) == (30, 60)
    assert (len(upwind_ids), upwind_trials) == (20, 40)
    # the ranges the training commands of docs/policies.md draw from
    trained = [range(900)]
    for scenario_id in open_ids + wall_ids + upwind_ids + corner_ids:
        assert scenario_id.endswith("-v2")
        assert not any(_index(scenario_id) in r for r in trained)
    for scenario_id in wall_ids:
        assert side_wall_distance_m(training_scenario(scenario_id)) <= 1.0
    for scenario_id in upwind_ids:
        scenario = training_scenario(scenario_id)
        assert scenario.background_mps[0] != 0 and scenario.background_mps[1] == 0
        assert upwind_wall_distance_m(scenario) <= 0.75
    for scenario_id in corner_ids:
        scenario = training_scenario(scenario_id)
        assert side_wall_distance_m(scenario) <= 1.0 and upwind_wall_distance_m(scenario) <= 1.0
    everything = set(open_ids) | set(wall_ids) | set(upwind_ids) | set(corner_ids)
    assert len(everything) == 150  # no overlap


def test_the_training_commands_in_the_docs_draw_none_of_the_validation_arenas(load_tool):
    """Every drawn range of docs/policies.md's recipes misses every validation arena."""
    tool = load_tool("validate_policy")
    validation = {_index(i) for ids, _ in tool.validation_sets().values() for i in ids}
    text = (ROOT / "docs/policies.md").read_text(encoding="utf-8")
    recipe = text[text.index("## Making them again") : text.index("## Training data on -v2")]
    ranges = re.findall(r"--random-arenas (\d+)(?: --random-arenas-from (\d+))?", recipe)
    assert len(ranges) >= 9  # the demonstrations and the DAgger rounds, both recipes
    for count, first in ranges:
        drawn = range(int(first or 0), int(first or 0) + int(count))
        assert validation.isdisjoint(drawn), (first, count)


def test_seed_draws_the_sets_trials_again_with_other_seeds(load_tool, monkeypatch, capsys):
    tool = load_tool("validate_policy")
    calls = []

    def fake_record(expert, trials, out, seed, scenarios, driver):
        calls.append((expert, trials, seed, driver))
        return {"found": trials - 1}

    monkeypatch.setattr(tool, "record", fake_record)
    assert (
        tool.main(["--driver", "fnn-moth", "--no-expert", "--sets", "open", "--seed", "19000"]) == 0
    )
    assert calls == [("moth", 80, 19000, "fnn-moth")]
    assert capsys.readouterr().out == "open: fnn-moth 79/80\n"
    calls.clear()
    assert tool.main(["--driver", "lstm-moth", "--sets", "upwind"]) == 0
    assert calls == [("moth", 40, tool.SEED, "lstm-moth"), ("moth", 40, tool.SEED, None)]
