"""The command line: names and keys other checks rely on, and one-line usage errors."""

import json
import subprocess
import sys

import pytest

from osl_lite.cli import main

SHORT = "[scenario]\ntime_limit_s = 15.0\n"


def one_line_error(capsys, argv):
    status = main(argv)
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err
    return err


def test_unknown_scenario_lists_the_valid_ones(capsys):
    err = one_line_error(capsys, ["sim", "--scenario", "nowhere-v1"])
    assert "unknown scenario 'nowhere-v1'" in err and "fusion-laminar-v1" in err


def test_unknown_method_lists_the_valid_ones(capsys):
    err = one_line_error(capsys, ["trials", "--method", "magic", "--trials", "1"])
    assert "unknown method 'magic'" in err and "fusion" in err and "olfaction" in err


def test_bad_option_and_bad_values(capsys):
    assert "unrecognized arguments" in one_line_error(capsys, ["sim", "--speed", "3"])
    assert "argument --trials: expected an integer in 1..100000, got 0" in one_line_error(
        capsys, ["trials", "--trials", "0"]
    )
    assert "expected an integer in 1..100000, got 'many'" in one_line_error(
        capsys, ["trials", "--trials", "many"]
    )
    assert "--start must be in 0..4" in one_line_error(capsys, ["sim", "--start", "9"])


def test_bad_config_file_names_the_key(capsys, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[controller.motion]\ncruise_mps = 2.0\n")
    err = one_line_error(capsys, ["sim", "--config", str(path)])
    assert "controller.motion.cruise_mps = 2.0 is out of range" in err
    path.write_text("[scenario]\nno_such_key = 1\n")
    assert "unknown key 'scenario.no_such_key'" in one_line_error(
        capsys, ["sim", "--config", str(path)]
    )
    assert "config file not found" in one_line_error(
        capsys, ["sim", "--config", str(tmp_path / "none.toml")]
    )


def test_lists(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    assert "fusion-laminar-v1" in out and "fusion-turbulent-v1" in out
    assert main(["methods"]) == 0
    out = capsys.readouterr().out
    assert {"fusion", "olfaction", "vision"} <= {line.split(":")[0] for line in out.splitlines()}


def test_sim_writes_the_step_log(capsys, tmp_path):
    config = tmp_path / "short.toml"
    config.write_text(SHORT)
    out_dir = tmp_path / "run"
    status = main(
        [
            "sim",
            "--scenario",
            "fusion-laminar-v1",
            "--method",
            "fusion",
            "--seed",
            "3",
            "--config",
            str(config),
            "--out",
            str(out_dir),
        ]
    )
    out = capsys.readouterr().out
    assert status == 0
    assert "fusion-laminar-v1 fusion seed 3 start 0:" in out
    header = (out_dir / "steps.csv").read_text().splitlines()[0].split(",")
    for column in (
        "t",
        "x",
        "y",
        "heading",
        "behaviour",
        "mq3_adc",
        "odour_hit",
        "plume_visible",
        "downwind_deg",
        "cmd_linear_mps",
        "cmd_angular_radps",
    ):
        assert column in header
    rows = (out_dir / "steps.csv").read_text().splitlines()[1:]
    assert len(rows) == 151  # 15 s at 10 Hz, and the frame it ended on
    assert rows[-1].split(",")[0] == "15.00"
    pytest.importorskip("matplotlib")
    assert (out_dir / "trajectory.png").stat().st_size > 10_000


def test_trials_json_has_the_agreed_keys(capsys, tmp_path):
    config = tmp_path / "short.toml"
    config.write_text(SHORT)
    path = tmp_path / "t.json"
    status = main(
        [
            "trials",
            "--scenario",
            "fusion-turbulent-v1",
            "--method",
            "olfaction",
            "--trials",
            "3",
            "--seed",
            "5",
            "--workers",
            "1",
            "--config",
            str(config),
            "--json",
            str(path),
        ]
    )
    assert status == 0
    data = json.loads(path.read_text())
    for key in (
        "scenario",
        "method",
        "trials",
        "success_rate",
        "mean_time_s",
        "mean_time_success_s",
        "mean_distance_m",
        "outcomes",
        "per_trial",
    ):
        assert key in data
    assert data["trials"] == 3 and len(data["per_trial"]) == 3
    assert [t["seed"] for t in data["per_trial"]] == [5, 6, 7]
    assert [t["start"] for t in data["per_trial"]] == [0, 1, 2]
    for trial in data["per_trial"]:
        assert trial["outcome"] in ("found", "timeout", "collision")
        assert set(trial) >= {"seed", "start", "outcome", "time_s", "distance_m"}
    assert sum(data["outcomes"].values()) == 3


def test_console_entry_exits_2_without_traceback():
    proc = subprocess.run(
        [sys.executable, "-m", "osl_lite.cli", "sim", "--method", "x"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "unknown method 'x'" in proc.stderr


def test_every_group_command_is_in_the_help_order_once():
    """Each group (osl_lite/cli/robot.py, simulator.py, lab.py) adds its own commands; the
    order `osl-lite --help` lists them in names each once, so none is left unparsed."""
    from osl_lite.cli import ORDER, build_parser, lab, robot, simulator

    grouped = [*robot.COMMANDS, *simulator.COMMANDS, *lab.COMMANDS]
    assert sorted(grouped) == sorted(ORDER)
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert list(sub.choices) == list(ORDER)
