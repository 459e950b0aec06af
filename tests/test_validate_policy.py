"""tools/validate_policy.py: the validation arenas are drawn ones no training command uses."""

from __future__ import annotations

from pathlib import Path

from osl_lite.policy.train_arenas import side_wall_distance_m, training_scenario

ROOT = Path(__file__).resolve().parents[1]


def _index(scenario_id: str) -> int:
    return int(scenario_id.removeprefix("trace-train-r").split("-v")[0])


def test_the_sets_are_drawn_arenas_outside_every_training_range(load_tool):
    tool = load_tool("validate_policy")
    sets = tool.validation_sets()
    open_ids, open_trials = sets["open"]
    wall_ids, wall_trials = sets["wall"]
    assert (len(open_ids), open_trials) == (80, 80)
    assert (len(wall_ids), wall_trials) == (30, 60)
    # the ranges the training commands of docs/policies.md draw from
    trained = [range(800), range(1500, 1700)]
    for scenario_id in open_ids + wall_ids:
        assert scenario_id.endswith("-v2")
        assert not any(_index(scenario_id) in r for r in trained)
    for scenario_id in wall_ids:
        assert side_wall_distance_m(training_scenario(scenario_id)) <= 1.0
    assert len(set(open_ids) | set(wall_ids)) == 110  # the two sets do not overlap


def test_the_ranges_in_the_docs_are_the_ones_checked():
    text = (ROOT / "docs/policies.md").read_text(encoding="utf-8")
    for flag in ("--random-arenas-from 200", "--random-arenas-from 400"):
        assert flag in text
    for flag in ("--random-arenas-from 600", "--random-arenas-from 1500"):
        assert flag in text
    assert "--random-arenas 200 --seed 3000" in text  # r00 .. r199
