"""osl-lite lab-compare: bad data refused in one line, the simulated cells set up as the
lab ran them, and a tiny end-to-end run on -v2 that writes the JSON and the PNG."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from osl_lite.cli import main
from osl_lite.config import ConfigFile
from osl_lite.lab.compare import plan_comparison
from osl_lite.lab.runs import read_lab_runs
from osl_lite.lab.simulate import simulate
from osl_lite.sim.scenarios import get_scenario
from tests.lab_data import HEADER, known_lines, straight_run, write_data

LAB_DATA = Path("/work/shared/data/lab-runs")  # the fusion lab's one-fan runs (issue 21)


def one_line_error(capsys, argv):
    status = main(argv)
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert status == 2, (status, captured.out, err)
    assert len(err.splitlines()) == 1, err
    assert err.startswith("osl-lite: error: ") and "Traceback" not in err
    return err


def compare_args(folder, *more):
    return ["lab-compare", str(folder), "--scenario-version", "2", "--quiet", *more]


GOOD = "fusion,one-fan,1,1,0.0,-2.9,1.5,crosswind"
BAD_FILES = [
    (HEADER.replace(",x_m", ""), [GOOD], "line 1: missing column x_m"),
    (HEADER, ["fusion,one-fan,1,1,0.0,abc,1.5,crosswind"], "line 2, column x_m: expected a finite"),
    (HEADER, [GOOD, "fusion,one-fan,1,1,0.2,nan,1.5,crosswind"], "line 3, column x_m"),
    (
        HEADER,
        ["fusion,one-fan,x,1,0.0,-2.9,1.5,crosswind"],
        "line 2, column start: expected an int",
    ),
    (
        HEADER,
        ["fusion,one-fan,0,1,0.0,-2.9,1.5,crosswind"],
        "column start: expected an integer >= 1",
    ),
    (
        HEADER,
        ["fusion,three-fan,1,1,0.0,-2.9,1.5,vision"],
        "column airflow: expected one of one-fan",
    ),
    (HEADER, ["fusion,one-fan,1,1,-1.0,-2.9,1.5,vision"], "line 2, column t_s: -1 is negative"),
    (HEADER, ["fusion,one-fan,1,1,0.0,-2.9,1.5,"], "line 2, column behaviour: expected a name"),
    (HEADER, [GOOD, GOOD], "line 3, column t_s: 0 s is not after the run's previous time 0 s"),
    (HEADER, ["fusion,one-fan,1,1,0.0,-2.9"], "line 2: 6 values, the header names 8"),
    (HEADER, [], "no runs (only the header)"),
    (HEADER + ",x_m", [GOOD + ",1"], "line 1: column x_m named twice"),
]


@pytest.mark.parametrize(("header", "lines", "message"), BAD_FILES)
def test_bad_data_is_one_line_naming_file_line_and_column(tmp_path, capsys, header, lines, message):
    folder = write_data(tmp_path / "lab", lines, header)
    err = one_line_error(capsys, compare_args(folder))
    assert f"{folder / 'trajectories.csv'}" in err and message in err, err


def test_a_folder_without_the_file_and_a_missing_folder(tmp_path, capsys):
    tmp_path.joinpath("empty").mkdir()
    assert "no such file" in one_line_error(capsys, compare_args(tmp_path / "empty"))
    assert "not a folder" in one_line_error(capsys, compare_args(tmp_path / "nowhere"))


def test_binary_data_is_one_line(tmp_path, capsys):
    folder = tmp_path / "lab"
    folder.mkdir()
    (folder / "trajectories.csv").write_bytes(HEADER.encode() + b"\n\xff\xfe\x00\n")
    assert "not UTF-8 text" in one_line_error(capsys, compare_args(folder))


def test_only_unknown_methods_is_one_line(tmp_path, capsys):
    folder = write_data(tmp_path / "lab", known_lines(method="llm"))
    err = one_line_error(capsys, compare_args(folder))
    assert "no run of a method the simulator has (the data has llm;" in err


def test_an_unknown_scenario_version_and_a_start_the_arena_lacks(tmp_path, capsys):
    folder = write_data(tmp_path / "lab", known_lines())
    err = one_line_error(
        capsys, ["lab-compare", str(folder), "--scenario-version", "99", "--quiet"]
    )
    assert "no scenario fusion-laminar-v99 for the data's one-fan runs; versions" in err
    far = write_data(tmp_path / "far", straight_run(1, 0.0, 0.0, 0.1, 0.0, 3, str, start=6))
    assert "start 6 is not one of fusion-laminar-v2's starts 1..5" in one_line_error(
        capsys, compare_args(far)
    )


def test_outputs_are_checked_before_any_trial(tmp_path, capsys):
    folder = write_data(tmp_path / "lab", known_lines())
    err = one_line_error(capsys, [*compare_args(folder), "--json", str(tmp_path)])
    assert "--json" in err and "is a directory" in err


def test_the_cells_run_as_the_lab_ran(tmp_path):
    lines = known_lines() + straight_run(1, -2.0, 0.6, 0.1, 0.0, 5, str, method="llm", start=4)
    lines += straight_run(1, -2.0, 0.6, 0.1, 0.0, 5, lambda k: "vision", method="vision", start=4)
    plan = plan_comparison(write_data(tmp_path / "lab", lines), 2, ConfigFile())
    assert plan.skipped == ("llm",) and plan.cap_s == 10.0
    fusion, vision = plan.cells
    assert (fusion.method, vision.method) == ("fusion", "vision")
    table2 = get_scenario("fusion-laminar-v2").starts
    assert fusion.scenario.starts == (table2[0],) and vision.scenario.starts == (table2[3],)
    assert fusion.scenario.time_limit_s == 10.0 and fusion.scenario.success_radius_m == 0.0
    declare = fusion.config.declare  # fusion's fitted circle
    assert (declare.source_x_m, declare.source_y_m, declare.radius_m) == pytest.approx(
        (3.0, 1.5, 0.5)
    )
    # one vision run, none stopped: the fallback is the config's declare circle, 001's
    assert not plan.circles["vision"].fitted
    declare = vision.config.declare
    assert (declare.source_x_m, declare.source_y_m, declare.radius_m) == (3.0, 1.5, 0.9)


def test_end_to_end_on_v2_writes_the_json_and_the_png(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    start_2 = get_scenario("fusion-laminar-v2").starts[1]
    lines = known_lines() + straight_run(
        5, start_2.x_m, start_2.y_m, 0.1, 0.0, 21, lambda k: "crosswind", start=2
    )
    folder = write_data(tmp_path / "lab", lines)
    out_json, out_png = tmp_path / "out" / "lab.json", tmp_path / "out" / "lab.png"
    argv = [*compare_args(folder, "--trials", "2", "--workers", "1")]
    status = main([*argv, "--json", str(out_json), "--png", str(out_png)])
    out = capsys.readouterr().out
    assert status == 0
    assert "fusion / one-fan: 5 lab runs | 2 trials on fusion-laminar-v2" in out
    (success,) = [line for line in out.splitlines() if "success within 10 s" in line]
    assert success.split()[:6] == ["success", "within", "10", "s", "3/5", "(60"], success
    report = json.loads(out_json.read_text())
    assert report["cap_s"] == 10.0 and report["scenario_version"] == 2
    (cell,) = report["cells"]
    assert cell["scenario"] == "fusion-laminar-v2" and cell["starts"] == [1, 2]
    assert cell["lab"]["successes"] == 3 and cell["lab"]["mean_time_s"] == pytest.approx(7.4)
    sim = cell["sim"]
    assert [r["start"] for r in sim["per_run"]] == [1, 2]  # trial i from the i-th start
    assert sum(sim["outcomes"].values()) == 2
    assert all(r["time_s"] <= 10.0 for r in sim["per_run"])
    assert 0.0 <= cell["occupancy_overlap"] <= 1.0
    lab_s = {(i, j): s for i, j, s in cell["lab"]["occupancy_s"]}
    assert lab_s[(0, 3)] == 1.0 and sum(lab_s.values()) == pytest.approx(27.0 + 10.0)
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.skipif(not LAB_DATA.is_dir(), reason="the lab's runs are not on this machine")
def test_the_lab_runs_give_the_stop_circles_of_issue_21():
    runs = read_lab_runs(LAB_DATA)
    plan = plan_comparison(LAB_DATA, 2, ConfigFile())
    assert plan.cap_s == 120.0 and plan.skipped == ("llm",) and len(runs) == 64
    found = {m: plan.circles[m].circle for m in ("fusion", "olfaction", "vision")}
    for method, (x, y, r) in {
        "fusion": (2.99, 1.50, 0.69),
        "olfaction": (3.20, 1.50, 0.80),
        "vision": (3.19, 1.50, 0.79),
    }.items():
        c = found[method]
        assert (c.x_m, c.y_m, c.radius_m) == pytest.approx((x, y, r), abs=0.005), method
    assert not any(math.isnan(c.radius_m) for c in found.values())


def test_ctrl_c_is_exit_130_and_writes_nothing(tmp_path, capsys, monkeypatch):
    from osl_lite.lab import compare

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(compare, "simulate", interrupted)
    folder = write_data(tmp_path / "lab", known_lines())
    out_json = tmp_path / "lab.json"
    assert main([*compare_args(folder), "--json", str(out_json)]) == 130
    err = capsys.readouterr().err.strip()
    assert err == "osl-lite: interrupted after 0 of 40 trials: nothing written"
    assert not out_json.exists()


def test_png_without_matplotlib_is_refused_before_any_trial(tmp_path, capsys, monkeypatch):
    import sys

    import osl_lite.lab

    for name in ("osl_lite.plot", "osl_lite.lab.picture"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    monkeypatch.delattr(osl_lite.lab, "picture", raising=False)  # `from .. import` reads it
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib fails
    folder = write_data(tmp_path / "lab", known_lines())
    err = one_line_error(capsys, [*compare_args(folder), "--png", str(tmp_path / "lab.png")])
    assert err == (
        "osl-lite: error: --png: pictures need matplotlib: pip install 'osl-lite[plot]' "
        "(or matplotlib)"
    )


def test_the_simulated_robot_starts_where_the_data_does_and_stops_on_the_stop_circle(tmp_path):
    """Three runs from start 1 stop on a 0.3 m circle round that start; a fourth from start
    4 runs to the cap (5 s). Simulated, start 1 is inside the stop circle: the controller
    declares at once and the robot stands there; start 4's robot drives off."""
    table2 = get_scenario("fusion-laminar-v2").starts
    x1, y1 = table2[0].x_m, table2[0].y_m
    lines = []
    for repeat, (dx, dy) in enumerate(((0.3, 0.0), (0.0, 0.3), (0.0, -0.3)), start=1):
        lines += straight_run(repeat, x1, y1, dx, dy, 3, lambda k: "crosswind")  # ends at 1 s
    lines += straight_run(4, table2[3].x_m, table2[3].y_m, 0.05, 0.0, 11, str, start=4)
    plan = plan_comparison(write_data(tmp_path / "lab", lines), 2, ConfigFile())
    circle = plan.circles["fusion"].circle
    assert (circle.x_m, circle.y_m, circle.radius_m) == pytest.approx((x1, y1, 0.3))
    (cell,) = plan.cells
    runs, results = simulate(cell, 2, 0, workers=1)
    at_start_1, at_start_4 = runs
    assert (at_start_1.start, at_start_4.start) == (1, 4)
    for run, pose in ((at_start_1, table2[0]), (at_start_4, table2[3])):
        assert (run.x_m[0], run.y_m[0]) == pytest.approx((pose.x_m, pose.y_m), abs=1e-4)
        assert run.t_s[0] == 0.0 and run.t_s[-1] == pytest.approx(5.0)  # to the cap
    assert set(at_start_1.behaviour) == {"declare"}
    assert np.ptp(at_start_1.x_m) == 0.0 and np.ptp(at_start_1.y_m) == 0.0
    assert (
        np.hypot(at_start_4.x_m[-1] - at_start_4.x_m[0], at_start_4.y_m[-1] - at_start_4.y_m[0])
        > 0.1
    )
    assert [r.outcome for r in results] == ["timeout", "timeout"]


def _report_cell(method, lab_successes, sim_successes, sim_time_s, overlap, sim_shares):
    lab_shares = {"vision": 0.54, "obstacle-avoid": 0.25, "olfaction": 0.21, "crosswind": 0.0}
    return {
        "method": method,
        "occupancy_overlap": overlap,
        "lab_halves_overlap": 0.65,
        "lab": {
            "successes": lab_successes,
            "runs": 16,
            "success_rate": lab_successes / 16,
            "mean_time_s": 100.0,
            "mean_path_m": 6.0,
            "behaviour_shares": lab_shares,
        },
        "sim": {
            "successes": sim_successes,
            "runs": 40,
            "success_rate": sim_successes / 40,
            "mean_time_s": sim_time_s,
            "mean_path_m": 5.0,
            "behaviour_shares": sim_shares,
        },
    }


def test_the_docs_table_counts_a_target_met_on_its_bound():
    from osl_lite.lab.compare import markdown_table

    on_bound = {"vision": 0.44, "obstacle-avoid": 0.35, "olfaction": 0.21, "crosswind": 0.0}
    past = {"vision": 0.43, "obstacle-avoid": 0.36, "olfaction": 0.21, "crosswind": 0.0}
    report = {
        "cells": [
            # 36/40 - 12/16 = 0.15 exactly, time +15 %, overlap 0.55, shares 10 points off
            _report_cell("fusion", 12, 36, 115.0, 0.55, on_bound),
            # 37/40 - 12/16 = 0.175, time +16 %, overlap 0.549, shares 11 points off
            _report_cell("fusion", 12, 37, 116.0, 0.549, past),
        ]
    }
    rows = markdown_table(report).splitlines()[2:]
    assert rows[0].endswith("| 4 of 4 |")
    assert rows[1].endswith("| 0 of 4 |")
