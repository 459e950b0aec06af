"""The site file (osl_lite/site.py): every key checked in one line, written back whole, the
controller it gives, and the sensors' declaration rule in the simulator."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from osl_lite.hw.commissioned import Commissioned, CommissionedDevices
from osl_lite.loop import SimBackend
from osl_lite.params import ConfigError
from osl_lite.sim.env import OslEnv
from osl_lite.sim.scenarios import get_scenario
from osl_lite.sim.sensors import clean_air_adc_counts
from osl_lite.sim.site_scenario import scenario_from_site, site_from_scenario
from osl_lite.site import (
    KnownSource,
    controller_config_for_site,
    read_site,
    site_from_dict,
    site_toml,
    write_commissioned,
)
from osl_lite.trials import controller_config_for

ROOT = Path(__file__).resolve().parent.parent
OSL_LITE = [sys.executable, "-m", "osl_lite.cli"]
GOOD = """\
# my lab
walls = [[0, 0], [4, 0], [4, 3], [0, 3]]   # the room
obstacles = [
  [[1.5, 1.0], [2.0, 1.0], [2.0, 1.5], [1.5, 1.5]],
]
start_pose = [0.5, 0.5, 0.0]
time_limit_s = 120

[end]
rule = "known-source"
source_xy_m = [3.5, 2.5]
radius_m = 0.5
"""


def good() -> dict:
    return tomllib.loads(GOOD)


def test_a_good_site_reads_as_written():
    site = site_from_dict(good())
    assert site.walls.bounds_m == (0.0, 4.0, 0.0, 3.0) and len(site.obstacles) == 1
    assert (site.start_pose.x_m, site.time_limit_s) == (0.5, 120.0)
    assert site.end == KnownSource((3.5, 2.5), 0.5) and site.commissioned is None
    task = site.search_task()
    assert (task.source_xy_m, task.success_radius_m, task.time_limit_s) == ((3.5, 2.5), 0.5, 120)


@pytest.mark.parametrize(
    "change, fragment",
    [
        ({"wall": [[0, 0]]}, "unknown key 'wall': valid keys are walls, obstacles"),
        ({"walls": None}, "missing walls"),
        ({"walls": [[0, 0], [4, 3], [4, 0], [0, 2]]}, "walls: polygon is not simple"),
        ({"walls": [[0, 0], [4, "x"], [0, 3]]}, "walls: expected a list of [x_m, y_m] vertices"),
        ({"obstacles": [[[3, 2], [5, 2], [5, 2.5]]]}, "obstacles[0]: its vertex [5, 2]"),
        ({"obstacles": {"a": 1}}, "obstacles: expected a list of polygons"),
        ({"start_pose": [9, 1, 0]}, "start_pose [9, 1, 0]: a robot of radius 0.22 m"),
        ({"start_pose": [1.7, 1.2, 0]}, "start_pose [1.7, 1.2, 0]"),  # in the box
        ({"start_pose": [0.1, 1.0, 0]}, "start_pose [0.1, 1, 0]"),  # its disc meets a wall
        ({"start_pose": [1, 1]}, "start_pose: expected [x_m, y_m, yaw_rad]"),
        ({"time_limit_s": 0}, "time_limit_s = 0 is out of range: valid is [1.0, 100000.0] s"),
        ({"time_limit_s": "long"}, "time_limit_s: expected a number"),
        ({"end": {"rule": "near"}}, "end.rule = 'near': valid are 'known-source', 'sensors'"),
        ({"end": {"rule": "known-source"}}, "end.source_xy_m: missing"),
        ({"end": {"rule": "known-source", "source_xy_m": [9, 9]}}, "end.source_xy_m [9, 9]"),
        (
            {"end": {"rule": "known-source", "source_xy_m": [3, 2], "radius_m": 20}},
            "end.radius_m = 20.0 is out of range",
        ),
        ({"end": {"rule": "sensors", "radius_m": 1}}, "unknown key 'end.radius_m'"),
        ({"end": {"rule": "sensors", "hold_s": -1}}, "end.hold_s = -1.0 is out of range"),
        ({"end": "sensors"}, "'end' is a section"),
        ({"commissioned": {"clean_air_adc": 17.0}}, "commissioned.time_utc: missing"),
        (
            {"commissioned": {"time_utc": "yesterday", "clean_air_adc": 17.0}},
            "commissioned.time_utc: expected an ISO 8601 time",
        ),
        (
            {"commissioned": {"time_utc": "2026-12-21T10:00:00", "clean_air_adc": 17.0}},
            "commissioned.time_utc: expected an ISO 8601 time with its offset",
        ),
        (
            {"commissioned": {"time_utc": "2026-12-21T10:00:00+00:00", "clean_air_adc": 2000}},
            "commissioned.clean_air_adc = 2000.0 is out of range",
        ),
        (
            {"commissioned": {"time_utc": "2026-12-21T10:00:00Z", "clean_air_adc": 17.0, "x": 1}},
            "unknown key 'commissioned.x'",
        ),
    ],
)
def test_a_wrong_key_is_one_line_naming_it(change, fragment):
    data = good()
    for key, value in change.items():
        if value is None:
            data.pop(key)
        else:
            data[key] = value
    with pytest.raises(ConfigError) as caught:
        site_from_dict(data)
    message = str(caught.value)
    assert fragment in message and "\n" not in message


def test_a_tilted_site_is_checked_against_its_own_walls():
    """The example's room runs 20 deg off the map's axes: a start inside its bounding box
    but outside the room is refused, the example's own start is not."""
    site = read_site(ROOT / "examples" / "site.toml")
    assert not site.walls.is_axis_aligned_rectangle
    data = tomllib.loads((ROOT / "examples" / "site.toml").read_text())
    x_min, x_max, y_min, y_max = site.walls.bounds_m
    assert x_min < 5.0 < x_max and y_min < 0.5 < y_max  # (5, 0.5): in the box, not the room
    data["start_pose"] = [5.0, 0.5, 0.0]
    with pytest.raises(ConfigError, match=r"start_pose \[5, 0.5, 0\]"):
        site_from_dict(data)


def test_the_command_line_refuses_a_bad_site_in_one_line(tmp_path, capsys):
    from osl_lite.cli import main

    bad = tmp_path / "site.toml"
    bad.write_text(GOOD.replace("radius_m = 0.5", "radius_m = -1"))
    for argv in (
        ["site", "check", str(bad)],
        ["run", "--site", str(bad), "--opencr", "x", "--sensors", "y"],
        ["commission", "--site", str(bad), "--opencr", "x", "--sensors", "y"],
        ["sim", "--site", str(bad), "--out", str(tmp_path / "sim")],
    ):
        assert main(argv) == 2, argv
        (line,) = capsys.readouterr().err.strip().splitlines()
        assert f"site file {bad}: end.radius_m = -1.0 is out of range" in line


@pytest.mark.parametrize("scenario_id", ["fusion-turbulent-v1", "trace-train-a-v2"])
def test_a_scenario_site_reads_back_the_same_and_gives_the_same_controller(scenario_id):
    scenario = get_scenario(scenario_id)
    site = site_from_scenario(scenario)
    assert site_from_dict(tomllib.loads(site_toml(site, "a header"))) == site
    baseline = round(clean_air_adc_counts(scenario.sensors.mq3), 1)
    # the robot's controller (the site's) is the simulator's (the scenario's)
    assert controller_config_for_site(site, {}, baseline) == controller_config_for(scenario, {})


def test_site_from_scenario_writes_a_file_site_check_accepts(tmp_path):
    out = tmp_path / "lab" / "site.toml"
    argv = [*OSL_LITE, "site", "--from-scenario", "fusion-laminar-v1", "--start", "2"]
    result = subprocess.run([*argv, "--out", str(out)], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    site = read_site(out)
    assert site.start_pose == get_scenario("fusion-laminar-v1").starts[2]
    result = subprocess.run(
        [*OSL_LITE, "site", "check", str(out)], capture_output=True, text=True, cwd=ROOT
    )
    assert result.returncode == 0 and "not commissioned" in result.stdout


def commissioned(adc: float = 17.25) -> Commissioned:
    return Commissioned(
        time_utc="2026-12-21T18:30:00+00:00",
        samples=600,
        clean_air_adc=adc,
        clean_air_spread_adc=2.1,
        devices=CommissionedDevices(opencr="Turtlebot3 OpenCR", sensor_board='sketch "7"'),
    )


def test_commissioning_replaces_its_table_and_keeps_every_other_line(tmp_path):
    path = tmp_path / "site.toml"
    path.write_text(GOOD)
    write_commissioned(path, commissioned(17.25))
    first = path.read_text()
    assert first.startswith(GOOD)  # comments, layout and all
    assert read_site(path).commissioned == commissioned(17.25)
    write_commissioned(path, commissioned(18.5))  # again: the old table replaced
    second = path.read_text()
    assert second.startswith(GOOD) and second.count("[commissioned]") == 1
    assert read_site(path).commissioned.clean_air_adc == 18.5
    # a table after [commissioned] stays too: here the [end] moved below it
    moved = GOOD.replace(
        '[end]\nrule = "known-source"\nsource_xy_m = [3.5, 2.5]\nradius_m = 0.5\n', ""
    )
    path.write_text(moved + second[len(GOOD) :] + '\n[end]\nrule = "sensors"\n')
    write_commissioned(path, commissioned(19.0))
    site = read_site(path)
    assert site.end.rule == "sensors" and site.commissioned.clean_air_adc == 19.0


def test_the_sensors_rule_declares_near_the_true_source_in_the_simulator():
    """fusion-turbulent-v1 with no known source: the search ends only by the sensors' rule
    (the MQ-3 odour_margin_adc above clean air and a plume box box_width_fraction wide
    for hold_s). Seeded: in 3 or more of 4 trials it declares, each time within the
    success radius of the true source, never anywhere else."""
    from osl_lite.controller import Controller

    scenario = get_scenario("fusion-turbulent-v1")
    site = dataclasses.replace(site_from_scenario(scenario), end=site_from_dict(
        {**good(), "end": {"rule": "sensors"}}).end)  # fmt: skip
    sim = dataclasses.replace(scenario_from_site(site, scenario.source_xy_m), success_radius_m=0.0)
    sim = dataclasses.replace(sim, fans=scenario.fans, background_mps=scenario.background_mps)
    sim = dataclasses.replace(sim, starts=scenario.starts, arena=scenario.arena)
    config = controller_config_for_site(site, {}, clean_air_adc_counts(sim.sensors.mq3))
    assert config.declare.rule == "sensors" and config.declare.source_x_m is None
    sx, sy = scenario.source_xy_m
    declared = []
    for seed in range(4):
        backend = SimBackend(OslEnv(sim), seed=seed, start_index=seed)
        controller = Controller(config, "fusion")
        while backend.outcome is None:  # success radius 0: only the time limit ends it
            frame = backend.read()
            decision = controller.step(frame)
            if decision.flags.at_source:
                declared.append(math.hypot(frame.pose.x_m - sx, frame.pose.y_m - sy))
                break
            backend.send(decision.command)
    assert len(declared) >= 3
    assert max(declared) <= scenario.success_radius_m, declared


@pytest.mark.parametrize(
    "table, extra, status, fragment",
    [
        ("", [], 2, "has no [commissioned] table: commission the robot"),
        (
            '[commissioned]\ntime_utc = "2000-01-01T00:00:00+00:00"\nclean_air_adc = 17.0\n',
            [],
            2,
            "more than [robot.commissioning] max_age_h = 24 h",
        ),
        (
            '[commissioned]\ntime_utc = "2999-01-01T00:00:00+00:00"\nclean_air_adc = 17.0\n',
            [],
            2,
            "after this machine's clock",
        ),
        ("", ["--baseline-adc", "21"], 1, "cannot open serial port"),  # past the baseline
    ],
)
def test_run_refuses_a_missing_or_stale_baseline(
    tmp_path, capsys, caplog, table, extra, status, fragment
):
    from osl_lite.cli import main

    site = tmp_path / "site.toml"
    site.write_text(GOOD + "\n" + table)
    argv = ["run", "--site", str(site), "--opencr", str(tmp_path / "tty"), "--sensors", "x"]
    assert main([*argv, "--out", str(tmp_path / "runs"), *extra]) == status
    err = capsys.readouterr().err
    assert fragment in err.strip().splitlines()[-1]
    if extra:  # the override is said in the log
        assert "MQ-3 clean-air baseline 21.0 ADC counts from --baseline-adc" in caplog.text


def test_run_starts_from_the_commissioned_baseline(tmp_path, caplog, monkeypatch):
    """The controller `run --site` builds has the site's baseline and end, not the
    simulator's (the run stops at the missing port, after the controller is built)."""
    import logging

    from osl_lite.cli import main
    from osl_lite.hw import robot_run

    caplog.set_level(logging.INFO, logger="osl_lite.robot")
    built = {}

    def fake_run_robot(opencr, sensors, task, method, config, start_pose, *args, **kwargs):
        built.update(task=task, config=config, start_pose=start_pose)
        raise robot_run.StartError("stopped here by the test")

    monkeypatch.setattr(robot_run, "run_robot", fake_run_robot)
    site = tmp_path / "site.toml"
    now = "2026-12-21T10:00:00+00:00"
    site.write_text(GOOD + f'\n[commissioned]\ntime_utc = "{now}"\nclean_air_adc = 23.4\n')
    monkeypatch.setattr(
        "osl_lite.site.Commissioned.age_s", lambda self, when: 3600.0
    )  # an hour ago, whatever today is
    argv = ["run", "--site", str(site), "--opencr", "x", "--sensors", "y", "--start-pose", "1,2,0"]
    assert main(argv) == 1
    assert "MQ-3 clean-air baseline 23.4 ADC counts (spread 0.00), commissioned" in caplog.text
    config = built["config"]
    assert config.threshold.clean_air_adc == 23.4
    assert (config.declare.source_x_m, config.declare.source_y_m) == (3.5, 2.5)
    assert (config.area.x_min_m, config.area.x_max_m) == (0.0, 4.0)
    assert built["task"].walls.bounds_m == (0.0, 4.0, 0.0, 3.0)
    assert (built["start_pose"].x_m, built["start_pose"].y_m) == (1.0, 2.0)


def test_sim_runs_on_a_site_file(tmp_path, capsys, monkeypatch):
    """`sim --site`: the example's tilted room in the simulator (its polygon walls), and a
    sensors-rule site needs its simulated source named. (No picture: its time-averaged
    plume would take most of the test's time.)"""
    from osl_lite.cli import main

    monkeypatch.setitem(sys.modules, "osl_lite.plot", None)  # "import" raises ImportError
    out = tmp_path / "sim"
    assert main(["sim", "--site", str(ROOT / "examples" / "site.toml"), "--out", str(out)]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith("site fusion seed 0 start 0: ")
    assert (out / "steps.csv").is_file()
    sensors = tmp_path / "sensors.toml"
    sensors.write_text(GOOD.split("[end]")[0] + '[end]\nrule = "sensors"\n')
    assert main(["sim", "--site", str(sensors), "--out", str(out)]) == 2
    assert "give the simulated one with --source X,Y" in capsys.readouterr().err
