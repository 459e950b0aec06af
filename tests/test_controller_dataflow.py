"""Data flows one way: frame -> perception -> planner -> arbiter -> behaviour -> command.

Perception alone reads the SensorFrame; a planner reads only the Percept; the Flags the
guards read are built once per step from the facts of the Percept and the Plan; and the
step log carries every field of all three, so a logged decision can be replayed from
its row.
"""

from __future__ import annotations

import ast
import dataclasses
import math
from pathlib import Path

import pytest
from percepts import quiet_percept

from osl_lite.arbiter import select
from osl_lite.controller import Controller, Decision
from osl_lite.loop import SimBackend, run_loop
from osl_lite.methods import METHOD_TABLES, method_rows
from osl_lite.perception.percept import NO_PLAN, Flags, Percept, Plan, flags_of
from osl_lite.sim.env import OslEnv
from osl_lite.sim.scenarios import get_scenario
from osl_lite.steplog import COLUMNS, StepLog, read_log
from osl_lite.trials import controller_config_for
from osl_lite.types import Command

PACKAGE = Path(__file__).resolve().parent.parent / "osl_lite"
FLAG_NAMES = tuple(f.name for f in dataclasses.fields(Flags))
PERCEPT_NAMES = {f.name for f in dataclasses.fields(Percept)}
PLAN_NAMES = {f.name for f in dataclasses.fields(Plan)}


def imports_of(path: Path) -> set[tuple[str, str]]:
    """(module, name) for every `from module import name` in a file."""
    tree = ast.parse(path.read_text())
    return {
        (node.module or "", alias.name)
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }


def test_every_flag_is_a_fact_of_exactly_one_source():
    for name in FLAG_NAMES:
        assert (name in PERCEPT_NAMES) != (name in PLAN_NAMES), name


@pytest.mark.parametrize("name", FLAG_NAMES)
def test_flags_of_copies_each_fact_to_its_own_flag_and_no_other(name):
    if name in PERCEPT_NAMES:
        flags = flags_of(quiet_percept(**{name: True}), NO_PLAN)
    else:
        flags = flags_of(quiet_percept(), Plan(**{name: True}))
    assert flags == Flags(**{name: True})


def test_nothing_sensed_and_no_plan_is_no_flag():
    assert flags_of(quiet_percept(), NO_PLAN) == Flags()


@pytest.mark.parametrize("path", sorted((PACKAGE / "planners").glob("*.py")), ids=lambda p: p.name)
def test_a_planner_reads_the_percept_never_the_frame_or_a_sensor(path):
    imported = imports_of(path)
    from_types = {name for module, name in imported if module == "osl_lite.types"}
    assert from_types <= {"Pose"}, from_types  # no SensorFrame, LaserScan, WindSample
    sensing = {
        module
        for module, _ in imported
        if module == "osl_lite.wind_convention"
        or (module.startswith("osl_lite.perception.") and module != "osl_lite.perception.percept")
    }
    assert not sensing, sensing


def test_odour_events_are_detected_in_perception_only():
    """A BoutDetector is built in perception/ alone (the experts' bouts, and the detection
    memory M of a learned method): nowhere above it is the reading read again."""
    builders = sorted(
        str(path.relative_to(PACKAGE))
        for path in PACKAGE.rglob("*.py")
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        if isinstance(node, ast.Call)
        and getattr(node.func, "id", getattr(node.func, "attr", None)) == "BoutDetector"
    )
    assert builders and all(name.startswith("perception/") for name in builders), builders


def test_the_wind_reading_is_converted_in_one_place():
    """Perception picks the conversion (controller.wind) and is its only caller: no module
    above it converts a reading again."""
    callers: dict[str, list[str]] = {}
    for path in PACKAGE.rglob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            name = getattr(node.func, "id", "") if isinstance(node, ast.Call) else ""
            if name in (
                "downwind_converter",
                "downwind_from_reading",
                "downwind_reading_minus_yaw",
            ):
                callers.setdefault(name, []).append(path.relative_to(PACKAGE).as_posix())
    assert callers == {"downwind_converter": ["perception/percept.py"]}


def test_only_the_methods_that_read_them_get_the_expert_senses():
    for method in METHOD_TABLES:
        assert method.expert_senses == (method.planner is not None), method.name


def test_the_log_has_a_column_for_every_flag_percept_and_plan_field():
    assert set(FLAG_NAMES) <= set(COLUMNS)
    for name in (PERCEPT_NAMES | PLAN_NAMES) - set(FLAG_NAMES) - {"t_s", "pose"}:
        stem = name.removesuffix("_rad").split("_xy_")[0].removesuffix("_m")
        assert any(column.startswith(stem) for column in COLUMNS), name
    assert len(set(COLUMNS)) == len(COLUMNS)


@pytest.mark.parametrize(
    ("scenario_id", "method"), [("trace-table2-v1", "moth"), ("trace-table2-v1", "bayes")]
)
def test_every_logged_decision_is_replayed_from_its_row(tmp_path, scenario_id, method):
    """An expert's log explains each step: its flag columns choose its behaviour column."""
    scenario = get_scenario(scenario_id)
    config = controller_config_for(scenario, {})
    backend = SimBackend(OslEnv(scenario), seed=3, start_index=0)
    log_path = tmp_path / "steps.csv"
    run_loop(Controller(config, method), backend, log=StepLog(log_path), max_steps=400)
    rows = read_log(log_path)
    rows_of_method = method_rows(method)
    seen = set()
    for row in rows:
        flags = Flags(**{name: row[name] == "1" for name in FLAG_NAMES})
        assert select(rows_of_method, flags).name == row["behaviour"], row["t"]
        seen.add(row["behaviour"])
    assert len(seen) >= 2, seen  # the run went past its first behaviour


def test_a_row_writes_each_value_by_its_unit(tmp_path):
    percept = quiet_percept(
        1.25, downwind_rad=math.pi / 2, path_blocked=True, air_velocity_xy_mps=(0.1, -0.3)
    )
    plan = Plan(plume_lost=True, cast_waypoint_xy_m=(1.25, -0.5))
    decision = Decision(Command(0.15, -0.3), 8, "track-out", percept, plan, flags_of(percept, plan))
    with StepLog(tmp_path / "steps.csv") as log:
        log.write(decision, 12.34)
    (row,) = read_log(tmp_path / "steps.csv")
    assert list(row) == list(COLUMNS)
    assert (row["t"], row["behaviour"], row["behaviour_id"]) == ("1.25", "track-out", "8")
    assert (row["plume_lost"], row["path_blocked"], row["at_source"]) == ("1", "1", "0")
    assert row["downwind_deg"] == "90.0" and row["air_downwind_deg"] == ""  # None: empty
    assert (row["air_velocity_x_mps"], row["air_velocity_y_mps"]) == ("0.10", "-0.30")
    assert (row["cast_waypoint_x_m"], row["cast_waypoint_y_m"]) == ("1.2500", "-0.5000")
    assert row["estimate_x_m"] == "" and row["plume_box_width_px"] == ""
    assert row["beams_front_m"] == "inf"  # no return
    assert (row["cmd_angular_radps"], row["step_us"]) == ("-0.30", "12.3")
