"""Sweeps: the grid file and its refusals, the product of cells, resuming, summary.json,
the command's exit statuses, and the Ray executor against the local pool."""

import io
import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import osl_lite.training.demos  # bound to the real run_trials before a test patches it
import osl_lite.trials
from osl_lite.cli import main
from osl_lite.params import ConfigError
from osl_lite.sweep.grid import MAX_CELLS, check_cells, parse_grid, read_grid
from osl_lite.sweep.run import HEADLINE, SUMMARY_NAME

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "sweep-bayes-map.toml"

# Two cells of two 5 s trials each: a sweep that runs in about a second.
TINY = """\
[sweep]
scenarios = ["fusion-laminar-v1"]
methods = ["bayes"]
trials = 2
seed = 3

[grid]
"controller.bayes.cell_m" = [0.1, 0.2]

[scenario]
time_limit_s = 5.0
"""


def with_grid(lines: str) -> str:
    """TINY with more lines in its [grid] table."""
    return TINY.replace("[grid]\n", "[grid]\n" + lines)


def grid_of(text: str):
    return parse_grid(tomllib.loads(text))


def write(tmp_path, text=TINY, name="grid.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def one_line_error(capsys, argv):
    status = main(argv)
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert status == 2, (status, captured.out, err)
    assert len(err.splitlines()) == 1 and err.startswith("osl-lite: error: "), err
    return err


@pytest.fixture
def counted(monkeypatch):
    """run_trials, counted: the (method, cell_m, time limit) of every call."""
    calls = []
    real = osl_lite.trials.run_trials

    def counting(scenario, method, config, *args, **kwargs):
        calls.append((method, config.bayes.cell_m, scenario.time_limit_s))
        return real(scenario, method, config, *args, **kwargs)

    monkeypatch.setattr(osl_lite.trials, "run_trials", counting)
    return calls


@pytest.fixture
def no_work(monkeypatch):
    """Any trial that starts fails the test: every refusal comes first."""

    def refuse(*args, **kwargs):
        raise AssertionError("a trial started before the grid was checked")

    monkeypatch.setattr(osl_lite.trials, "run_trials", refuse)
    monkeypatch.setattr(osl_lite.trials, "run_trial", refuse)


# ------------------------------------------------------------------------- the grid file
def test_the_documented_example_is_the_checked_in_file_and_parses():
    grid = read_grid(EXAMPLE)
    cells = check_cells(grid)
    assert len(cells) == 2 * 1 * 2 * 2  # scenarios x methods x cell_m x release_area_m2
    assert {c.config.bayes.release_area_m2 for c in cells} == {0.25, 1.0}
    doc = (ROOT / "docs" / "sweeps.md").read_text()
    blocks = re.findall(r"```toml\n(.*?)```", doc, re.DOTALL)
    assert EXAMPLE.read_text() in blocks


def test_cells_are_the_product_in_the_files_order_with_the_fixed_overrides():
    grid = grid_of(
        """
        [sweep]
        scenarios = ["fusion-laminar-v1", "fusion-turbulent-v1"]
        methods = ["fusion", "moth"]
        trials = 7
        [grid]
        "controller.motion.cruise_mps" = [0.05, 0.1]
        scenario.time_limit_s = [20, 30, 40]   # a dotted bare key is the same key
        [controller.motion]
        heading_gain_radps_per_deg = 0.02
        """
    )
    cells = grid.cells()
    assert len(cells) == 2 * 2 * 2 * 3
    order = [(c.scenario_id, c.method, *c.point.values()) for c in cells]
    assert order[:7] == [
        ("fusion-laminar-v1", "fusion", 0.05, 20),
        ("fusion-laminar-v1", "fusion", 0.05, 30),
        ("fusion-laminar-v1", "fusion", 0.05, 40),
        ("fusion-laminar-v1", "fusion", 0.1, 20),
        ("fusion-laminar-v1", "fusion", 0.1, 30),
        ("fusion-laminar-v1", "fusion", 0.1, 40),
        ("fusion-laminar-v1", "moth", 0.05, 20),
    ]
    assert order[-1] == ("fusion-turbulent-v1", "moth", 0.1, 40)
    assert cells[3].controller == {
        "motion": {"heading_gain_radps_per_deg": 0.02, "cruise_mps": 0.1}
    }
    assert cells[3].scenario == {"time_limit_s": 20}
    assert (grid.trials, grid.seed) == (7, 0)
    assert len({c.file_name for c in cells}) == len(cells)
    checked = check_cells(grid)
    assert checked[3].config.motion.cruise_mps == 0.1
    assert checked[3].config.motion.heading_gain_radps_per_deg == 0.02
    assert checked[3].scenario.time_limit_s == 20.0


def test_a_cells_key_is_its_definition_not_the_files_layout():
    moved = grid_of(
        TINY.replace('"controller.bayes.cell_m" = [0.1, 0.2]', "").replace(
            "[scenario]", "[controller.bayes]\ncell_m = 0.1\n[scenario]"
        )
    )
    assert moved.cells()[0].file_name == grid_of(TINY).cells()[0].file_name
    assert grid_of(TINY.replace("trials = 2", "trials = 3")).cells()[0].key != (
        grid_of(TINY).cells()[0].key
    )


def test_a_grid_without_a_grid_table_is_one_cell_per_scenario_and_method():
    grid = grid_of(
        '[sweep]\nscenarios = ["fusion-laminar-v1"]\nmethods = ["fusion", "moth"]\ntrials = 1\n'
    )
    assert [(c.method, c.point) for c in grid.cells()] == [("fusion", {}), ("moth", {})]


REFUSALS = [
    ("", "a grid file needs a [sweep] table"),
    ("[robot]\nx = 1\n" + TINY, "unknown top-level key 'robot': valid are sweep, grid,"),
    ("sweep = 1\n", "'sweep' is a section: give it as a [sweep] table"),
    (TINY.replace("seed = 3", "seeds = 3"), "unknown key 'sweep.seeds': valid keys here are"),
    (TINY.replace('scenarios = ["fusion-laminar-v1"]', ""), "sweep.scenarios is missing"),
    (TINY.replace('["fusion-laminar-v1"]', "[]"), "sweep.scenarios: expected a non-empty list"),
    (TINY.replace('["fusion-laminar-v1"]', '"fusion-laminar-v1"'), "sweep.scenarios: expected"),
    (TINY.replace("fusion-laminar-v1", "fusion-lamniar-v1"), "unknown scenario 'fusion-lamniar"),
    (TINY.replace('["bayes"]', '["bayes", "bayes"]'), "sweep.methods: 'bayes' is listed twice"),
    (TINY.replace('["bayes"]', '["bayse"]'), "sweep.methods: unknown method 'bayse': valid are"),
    (TINY.replace("trials = 2", ""), "sweep.trials is missing: an integer in 1..100000"),
    (TINY.replace("trials = 2", "trials = 0"), "sweep.trials = 0 is out of range"),
    (TINY.replace("trials = 2", "trials = 100001"), "sweep.trials = 100001 is out of range"),
    (TINY.replace("trials = 2", "trials = 2.5"), "sweep.trials: expected an integer in 1..100000"),
    (TINY.replace("trials = 2", "trials = true"), "sweep.trials: expected an integer"),
    (TINY.replace("seed = 3", "seed = -1"), "sweep.seed = -1 is out of range: expected an int"),
    (TINY.replace('"controller.bayes.cell_m"', '"bayes.cell_m"'), "[grid] key 'bayes.cell_m' is"),
    (TINY.replace('"controller.bayes.cell_m"', '"controller"'), "[grid] key 'controller' is not"),
    (TINY.replace("[0.1, 0.2]", "0.1"), 'grid."controller.bayes.cell_m": expected a list of'),
    (TINY.replace("[0.1, 0.2]", "[]"), 'grid."controller.bayes.cell_m": expected a list of'),
    (TINY.replace("[0.1, 0.2]", "[0.1, 0.1]"), "the value 0.1 is listed twice"),
    # the --config file's own errors, naming the full key
    (TINY.replace("cell_m", "cel_m"), "unknown key 'controller.bayes.cel_m': valid keys here"),
    (TINY.replace("[0.1, 0.2]", "[0.1, 5.0]"), "controller.bayes.cell_m = 5.0 is out of range"),
    (TINY.replace("time_limit_s = 5.0", "time_limit_s = -5.0"), "scenario.time_limit_s = -5.0"),
    (TINY + "[controller.bayes]\nwindow = 3\n", "unknown key 'controller.bayes.window'"),
    (with_grid('"scenario.id" = ["x"]\n'), "scenario.id may not be set from a file"),
    (TINY.replace("[scenario]", '[scenario]\nid = "x"'), "scenario.id may not be set from a file"),
    (TINY + "[controller.bayes]\ncell_m = 0.3\n", "'controller.bayes.cell_m' is set twice"),
    (
        with_grid('"controller.bayes" = [{window_s = 10.0}]\n'),
        "[grid] key 'controller.bayes.cell_m' lies inside 'controller.bayes'",
    ),
    (with_grid('"scenario.time_limit_s" = [9.0]\n'), "'scenario.time_limit_s' is set twice"),
    (
        with_grid(f'"controller.moth.cast_legs" = {list(range(1, MAX_CELLS))}\n'),
        f"the grid has {2 * (MAX_CELLS - 1)} cells, over {MAX_CELLS}: split it",
    ),
    ("[sweep\n", "is not valid TOML"),
]


@pytest.mark.parametrize(("text", "expected"), REFUSALS)
def test_every_wrong_grid_is_one_line_and_status_2_before_any_trial(
    capsys, tmp_path, no_work, text, expected
):
    err = one_line_error(capsys, ["sweep", write(tmp_path, text), "--out", str(tmp_path / "o")])
    assert expected in err
    assert not (tmp_path / "o").exists()


def test_a_wrong_key_is_the_same_error_as_in_a_config_file(capsys, tmp_path, no_work):
    config = write(tmp_path, "[controller.bayes]\ncell_m = 5.0\n", "config.toml")
    from_config = one_line_error(capsys, ["trials", "--trials", "1", "--config", config])
    grid = write(tmp_path, TINY.replace("[0.1, 0.2]", "[5.0]"))
    from_grid = one_line_error(capsys, ["sweep", grid, "--out", str(tmp_path / "o")])
    assert from_grid == from_config


@pytest.mark.parametrize(
    ("options", "expected"),
    [
        (["--address", "head:6379"], "--address needs --executor ray"),
        (["--executor", "ray", "--workers", "2"], "--workers is the local executor's"),
        (["--executor", "ray", "--address", "head"], "address 'head': expected HOST:PORT"),
        (["--executor", "dask"], "argument --executor: invalid choice: 'dask'"),
    ],
)
def test_the_executors_options_are_checked(capsys, tmp_path, no_work, options, expected):
    err = one_line_error(capsys, ["sweep", write(tmp_path), "--out", str(tmp_path / "o"), *options])
    assert expected in err


@pytest.mark.parametrize("command", ["sweep", "trials", "demos"])
def test_without_ray_the_ray_executor_says_what_to_install(
    capsys, monkeypatch, tmp_path, no_work, command
):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    argv = {
        "sweep": ["sweep", write(tmp_path), "--out", str(tmp_path / "o")],
        "trials": ["trials", "--trials", "2"],
        "demos": ["demos", "--expert", "moth", "--out", str(tmp_path / "d.npz")],
    }[command]
    err = one_line_error(capsys, [*argv, "--executor", "ray"])
    assert err == (
        "osl-lite: error: --executor ray: Ray is not installed: pip install 'osl-lite[cluster]'"
    )


# ------------------------------------------------------------------ running and resuming
def simulated(value):
    """`value` without its "overruns": they count the control steps that took longer than
    the period on the wall clock, a measurement of the machine's load, not a result of the
    simulation (a busy machine may overrun a step in one run and not in the next)."""
    if isinstance(value, dict):
        return {k: simulated(v) for k, v in value.items() if k != "overruns"}
    if isinstance(value, list):
        return [simulated(v) for v in value]
    return value


def test_each_cell_is_what_trials_computes_and_summary_json_has_its_headline(
    capsys, tmp_path, counted
):
    out = tmp_path / "out"
    assert main(["sweep", write(tmp_path), "--out", str(out), "--workers", "1"]) == 0
    printed = capsys.readouterr().out
    assert "| controller.bayes.cell_m |" in printed.splitlines()[0]
    assert f"2 cells: 2 run, 0 already in {out}; wrote {out / SUMMARY_NAME}" in printed
    assert counted == [("bayes", 0.1, 5.0), ("bayes", 0.2, 5.0)]
    summary = json.loads((out / SUMMARY_NAME).read_text())
    assert summary["format"] == "osl-lite-sweep/1"
    assert summary["grid"] == tomllib.loads(TINY)
    assert [c["overrides"] for c in summary["cells"]] == [
        {"controller.bayes.cell_m": 0.1},
        {"controller.bayes.cell_m": 0.2},
    ]
    keys = {"scenario", "method", "overrides", "file", "trials", *HEADLINE}
    assert all(set(c) == keys for c in summary["cells"])
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted([SUMMARY_NAME, *(c["file"] for c in summary["cells"])])
    # the cell's JSON is `trials --json`'s for the same settings, plus its definition
    config = write(tmp_path, "[controller.bayes]\ncell_m = 0.2\n[scenario]\ntime_limit_s = 5.0\n")
    argv = ["trials", "--scenario", "fusion-laminar-v1", "--method", "bayes", "--trials", "2"]
    argv += [
        "--seed",
        "3",
        "--workers",
        "1",
        "--config",
        config,
        "--json",
        str(tmp_path / "t.json"),
    ]
    assert main(argv) == 0
    cell = json.loads((out / summary["cells"][1]["file"]).read_text())
    assert cell.pop("cell")["overrides"]["controller"] == {"bayes": {"cell_m": 0.2}}
    assert simulated(cell) == simulated(json.loads((tmp_path / "t.json").read_text()))
    assert {k: cell[k] for k in HEADLINE} == {k: summary["cells"][1][k] for k in HEADLINE}


def test_a_rerun_runs_only_the_cells_whose_file_is_missing(capsys, tmp_path, counted):
    grid = write(tmp_path, TINY.replace("[0.1, 0.2]", "[0.1, 0.2, 0.3]"))
    out = tmp_path / "out"
    argv = ["sweep", grid, "--out", str(out), "--workers", "1"]
    assert main(argv) == 0
    first = json.loads((out / SUMMARY_NAME).read_text())
    kept = {p.name: simulated(json.loads(p.read_text())) for p in out.iterdir()}
    (out / first["cells"][1]["file"]).unlink()
    counted.clear()
    capsys.readouterr()
    assert main(argv) == 0
    assert counted == [("bayes", 0.2, 5.0)]  # that cell alone
    assert "3 cells: 1 run, 2 already in" in capsys.readouterr().out
    # the same results
    assert {p.name: simulated(json.loads(p.read_text())) for p in out.iterdir()} == kept
    counted.clear()
    assert main(argv) == 0 and counted == []


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_line_names_the_cells_to_run(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("COLUMNS", "200")  # the whole line, whatever runs the tests
    out = tmp_path / "out"
    argv = ["sweep", write(tmp_path), "--out", str(out), "--workers", "1"]
    for expected in (
        ["cell 1/2 fusion-laminar-v1 / bayes / controller.bayes.cell_m = 0.1", "4/4 100%"],
        ["cell 1/1 fusion-laminar-v1 / bayes / controller.bayes.cell_m = 0.2", "2/2 100%"],
    ):
        terminal = FakeTerminal()
        monkeypatch.setattr("sys.stderr", terminal)
        assert main(argv) == 0
        assert all(text in terminal.getvalue() for text in expected), terminal.getvalue()
        (out / json.loads((out / SUMMARY_NAME).read_text())["cells"][1]["file"]).unlink()
    terminal = FakeTerminal()
    monkeypatch.setattr("sys.stderr", terminal)
    assert main([*argv, "--quiet"]) == 0 and terminal.getvalue() == ""


def test_a_changed_grid_runs_new_cells_and_leaves_the_old_files(capsys, tmp_path, counted):
    out = tmp_path / "out"
    assert main(["sweep", write(tmp_path), "--out", str(out), "--workers", "1"]) == 0
    old = sorted(p.name for p in out.iterdir() if p.name != SUMMARY_NAME)
    counted.clear()
    longer = write(tmp_path, TINY.replace("time_limit_s = 5.0", "time_limit_s = 6.0"))
    assert main(["sweep", longer, "--out", str(out), "--workers", "1"]) == 0
    assert counted == [("bayes", 0.1, 6.0), ("bayes", 0.2, 6.0)]
    summary = json.loads((out / SUMMARY_NAME).read_text())
    new = [c["file"] for c in summary["cells"]]
    assert not set(new) & set(old)
    assert sorted(p.name for p in out.iterdir()) == sorted([*old, *new, SUMMARY_NAME])


@pytest.mark.parametrize(
    ("damage", "expected"),
    [
        (lambda cell: {**cell, "cell": {**cell["cell"], "trials": 5}}, "its trials differs"),
        (lambda cell: {k: v for k, v in cell.items() if k != "cell"}, "no cell definition"),
        (lambda cell: {**cell, "per_trial": cell["per_trial"][:1]}, "holds 1 trials, its cell 2"),
        (lambda cell: "not json", "cannot be read as a sweep cell"),
    ],
)
def test_a_file_under_a_cells_name_that_is_not_that_cell_is_refused(
    capsys, monkeypatch, tmp_path, damage, expected
):
    out = tmp_path / "out"
    assert main(["sweep", write(tmp_path), "--out", str(out), "--workers", "1"]) == 0
    name = json.loads((out / SUMMARY_NAME).read_text())["cells"][0]["file"]
    damaged = damage(json.loads((out / name).read_text()))
    (out / name).write_text(damaged if isinstance(damaged, str) else json.dumps(damaged))
    (out / json.loads((out / SUMMARY_NAME).read_text())["cells"][1]["file"]).unlink()
    monkeypatch.setattr(osl_lite.trials, "run_trials", None)  # nothing may run
    err = one_line_error(capsys, ["sweep", write(tmp_path), "--out", str(out)])
    assert str(out / name) in err and expected in err and "delete it" in err


def test_an_out_that_is_a_file_is_refused(capsys, tmp_path, no_work):
    (tmp_path / "o").write_text("a file\n")
    err = one_line_error(capsys, ["sweep", write(tmp_path), "--out", str(tmp_path / "o")])
    assert "--out" in err and "is not a directory" in err


def test_a_failed_trial_is_status_1_and_ctrl_c_is_130(capsys, monkeypatch, tmp_path):
    def failing(*args, **kwargs):
        raise osl_lite.trials.TrialFailed("trial seed 3 start 0 failed: ValueError: broken")

    monkeypatch.setattr(osl_lite.trials, "run_trials", failing)
    assert main(["sweep", write(tmp_path), "--out", str(tmp_path / "a"), "--quiet"]) == 1
    assert capsys.readouterr().err.strip() == (
        "osl-lite: error: trial seed 3 start 0 failed: ValueError: broken"
    )
    real = osl_lite.trials.run_trial
    started = []

    def interrupted_in_the_second_cell(*args, **kwargs):
        started.append(1)
        if len(started) > 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.undo()
    monkeypatch.setattr(osl_lite.trials, "run_trial", interrupted_in_the_second_cell)
    out = tmp_path / "b"
    assert main(["sweep", write(tmp_path), "--out", str(out), "--workers", "1"]) == 130
    assert capsys.readouterr().err.strip() == (
        f"osl-lite: interrupted after 2 trials: 1 of 2 cells to run are written in {out}; "
        "the same command resumes"
    )
    assert len(list(out.iterdir())) == 1 and not (out / SUMMARY_NAME).exists()


def test_sweep_is_in_the_command_list(capsys):
    assert main(["--help"]) == 0
    assert re.search(r"^\s+sweep\s+a grid of scenarios", capsys.readouterr().out, re.MULTILINE)


def test_an_executor_and_workers_together_are_refused():
    scenario = osl_lite.trials.resolve_scenario("fusion-laminar-v1", {"time_limit_s": 1.0})
    config = osl_lite.trials.controller_config_for(scenario, {})
    local = osl_lite.trials.LocalExecutor(1)
    with pytest.raises(ValueError, match="workers is the local executor's"):
        osl_lite.trials.run_trials(scenario, "fusion", config, 1, workers=2, executor=local)


def test_table3_rows_takes_the_grids_columns():
    from osl_lite.trials import table3_rows

    row = {
        "scenario": "s",
        "method": "m",
        "trials": 4,
        "success_rate": 0.25,
        "outcomes": {"found": 1, "timeout": 3},
        "mean_time_s": 150.0,
        "mean_time_success_s": 30.0,
        "mean_distance_m": 4.0,
        "median_path_efficiency": 0.5,
    }
    plain = table3_rows([row]).splitlines()
    wide = table3_rows([row], {"controller.bayes.cell_m": [0.1], "k": ["text"]}).splitlines()
    assert wide[0] == plain[0].replace("| Method |", "| Method | controller.bayes.cell_m | k |")
    assert wide[1] == plain[1] + "---|---|"
    assert wide[2] == plain[2].replace("| m |", "| m | 0.1 | text |")


def test_a_config_error_names_the_grid_key_not_a_python_error():
    with pytest.raises(ConfigError, match=r"^controller\.bayes\.cell_m: expected a number"):
        check_cells(grid_of(TINY.replace("[0.1, 0.2]", '["wide"]')))


# ------------------------------------------------------------------------------ with Ray
def test_ray_tasks_give_the_local_pools_results_and_demonstrations(tmp_path):
    """The same jobs on both executors: the same per-trial results, and the same
    demonstrations file byte for byte (its step logs come back from the tasks). In a
    process of its own at nice 10 (tests/ray_executor_check.py): starting Ray is a burst
    of processes that would otherwise slow the wall-clock tests beside it."""
    pytest.importorskip("ray")
    run = subprocess.run(
        [sys.executable, str(ROOT / "tests" / "ray_executor_check.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        # only a bound on a hung Ray: at nice 10 on a loaded 2-core machine it took 123 s
        # alone and more than 180 s beside the rest of the suite
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    rows = json.loads(run.stdout.splitlines()[-1])
    assert simulated(rows["ray"]) == simulated(rows["local"])
    assert [(r["seed"], r["start"]) for r in rows["ray"]] == [(11 + i, i % 5) for i in range(6)]
    assert (tmp_path / "ray.npz").read_bytes() == (tmp_path / "local.npz").read_bytes()
    assert rows["left_up"]  # a Ray the caller started is the caller's to stop
