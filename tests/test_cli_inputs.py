"""Every input the command line takes is answered: one line on stderr and exit status 2,
naming the key or option as the user wrote it and saying what is valid; never a traceback."""

import shlex
from pathlib import Path

import pytest

from osl_lite.cli import COMMANDS, build_parser, main
from osl_lite.cli.arenas import robot_start
from osl_lite.cli.common import DEFAULT_ROBOT_SCENARIO, parse_pose
from osl_lite.sim.scenarios import get_scenario
from osl_lite.types import Pose

ROOT = Path(__file__).resolve().parent.parent
SHORT = "[scenario]\ntime_limit_s = 0.5\n"


def one_line_error(capsys, argv):
    status = main(argv)
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert status == 2, (status, captured.out, err)
    assert len(err.splitlines()) == 1, err
    assert err.startswith("osl-lite: error: ") and "Traceback" not in err
    return err


BAD_CONFIGS = [
    (b"controller = 3\n", "'controller' is a section: give it as a [controller] table"),
    (b"robot = 3\n", "'robot' is a section: give it as a [robot] table"),
    (b"scenario = [1, 2]\n", "'scenario' is a section"),
    (
        b"[controller.motion]\ncruise_mps = 1" + b"0" * 400 + b"\n",
        "controller.motion.cruise_mps = an integer of about 401 digits is too large "
        "for a number: expected a number in [0.0, 0.26] m/s",
    ),
    (b"[controller.motion]\ncruise_mps = nan\n", "controller.motion.cruise_mps = nan is not a"),
    (b"[controller.moth]\ncast_legs = 2.5\n", "controller.moth.cast_legs: expected an integer"),
    (
        b"[scenario]\nstarts = [[nan, nan, 0]]\n",
        "scenario.starts[0][0] (x_m) = nan is not a finite number",
    ),
    (
        b'[scenario]\nstarts = [[1, "a", 0]]\n',
        "scenario.starts[0][1] (y_m): expected a number, got 'a'",
    ),
    (b"[scenario]\nstarts = [[1, 0]]\n", "scenario.starts[0]: expected [x_m, y_m, yaw_rad]"),
    (b"[scenario]\nstarts = []\n", "scenario.starts: at least one start pose is needed"),
    (b"[scenario]\nstarts = [[3.7, 1.5, 0.0]]\n", "scenario.starts[0] = Pose"),
    (
        b'[scenario]\nbackground_mps = ["a", 1]\n',
        "scenario.background_mps[0]: expected a number, got 'a'",
    ),
    (b"[scenario]\nbackground_mps = [1]\n", "scenario.background_mps: expected a list of 2"),
    (b"[scenario]\nbackground_mps = 0.1\n", "scenario.background_mps: expected a list of 2"),
    (
        b'[scenario.arena]\nboxes = [["a", 2, 0, 1]]\n',
        "scenario.arena.boxes[0][0] (x_min_m): expected a number, got 'a'",
    ),
    (b"[scenario.arena]\nboxes = [[2, 1, 0, 1]]\n", "scenario.arena.boxes[0]: box has no area"),
    (b"[scenario.arena]\nx_max_m = inf\n", "scenario.arena.x_max_m = inf is not a finite"),
    (
        b"[[scenario.fans]]\nx_m = 2000\n",
        "scenario.fans[0].x_m = 2000.0 is out of range: valid is [-1000.0, 1000.0] m",
    ),
    (b"[[scenario.fans]]\nspeed = 1\n", "unknown key 'scenario.fans[0].speed'"),
    (b"[scenario]\nfans = [3]\n", "scenario.fans[0]: expected a table of x_m, y_m"),
    (
        b"[scenario]\ncontrol_period_s = 10.0\n",
        "scenario.control_period_s = 10.0 is out of range: valid is [0.005, 2.0] s",
    ),
    (b"[scenario]\nsuccess_radius_m = 50\n", "scenario.success_radius_m = 50.0 is out of range"),
    (b"[scenario]\ntime_limit_s = true\n", "scenario.time_limit_s: expected a number in"),
    (b"[scenario.plume]\nmax_puffs = 1" + b"0" * 400 + b"\n", "scenario.plume.max_puffs = an"),
    (b"[scenario]\ntime_limit_s = 1" + b"0" * 5000 + b"\n", "is not a usable TOML file"),
    (b'[scenario]\nid = "fusion-laminar-v1"\n', "scenario.id may not be set from a file: the id"),
    (b"[controller.loop]\nrate_hz = 20.0\n", "controller.loop.rate_hz may not be set from a file"),
    (b"[robot.opencr]\nretries = -1\n", "robot.opencr.retries = -1 is out of range"),
    (b"[robot.safety]\nnope = 1\n", "unknown key 'robot.safety.nope'"),
    (b"[robotics]\n", "unknown top-level key 'robotics': valid are controller, scenario, robot"),
    (b"\xff\xfe[scenario]\n", "is not UTF-8 text (byte 0xff at offset 0)"),
    (b"a = [" * 2000 + b"]" * 2000, "config file"),
]


@pytest.mark.parametrize(("content", "fragment"), BAD_CONFIGS)
def test_a_bad_config_file_is_one_line_naming_the_key(capsys, tmp_path, content, fragment):
    config = tmp_path / "bad.toml"
    config.write_bytes(content)
    out = tmp_path / "out"
    err = one_line_error(capsys, ["sim", "--config", str(config), "--out", str(out)])
    assert fragment in err
    assert not out.exists()  # refused before anything was written


def test_a_config_that_is_a_directory(capsys, tmp_path):
    err = one_line_error(capsys, ["trials", "--trials", "1", "--config", str(tmp_path)])
    assert f"config file {tmp_path} is a directory, expected a TOML file" in err


def test_one_config_file_serves_sim_trials_and_run(capsys, tmp_path):
    config = tmp_path / "robot.toml"
    config.write_text(SHORT + "[robot.opencr]\nretries = 3\n[robot.safety]\nstale_sensor_s = 1.0\n")
    assert main(["sim", "--config", str(config), "--out", str(tmp_path / "sim")]) == 0
    args = ["trials", "--trials", "1", "--workers", "1", "--config", str(config), "--quiet"]
    assert main(args) == 0
    assert "fusion-turbulent-v1" in capsys.readouterr().out


@pytest.mark.parametrize("command", ["sim", "trials", "experiment"])
def test_a_negative_seed_is_refused_before_any_work(capsys, command):
    argv = [command, "--seed", "-1"] + (["--trials", "2"] if command == "trials" else [])
    assert "argument --seed: expected an integer >= 0, got -1" in one_line_error(capsys, argv)


@pytest.mark.parametrize(
    ("option", "value", "valid"),
    [
        ("--trials", "1000000000000", "1..100000"),
        ("--workers", "0", "1.."),
        ("--workers", "100000", "1.."),
    ],
)
def test_counts_have_bounds(capsys, option, value, valid):
    argv = ["trials", "--trials", "1", option, value]
    err = one_line_error(capsys, argv)
    assert f"argument {option}: expected an integer in {valid}" in err


@pytest.mark.parametrize("command", ["run", "emulate"])
def test_a_negative_start_pose_is_a_value_not_an_option(command):
    ports = ["--opencr", "/dev/null", "--sensors", "/dev/null"] if command == "run" else []
    args = build_parser().parse_args([command, *ports, "--start-pose", "-2.9,1.5,0"])
    assert args.start_pose == "-2.9,1.5,0"
    scenario = get_scenario(args.scenario or DEFAULT_ROBOT_SCENARIO)  # no --site: the shortcut
    assert robot_start(args, scenario) == Pose(-2.9, 1.5, 0.0)
    args = build_parser().parse_args([command, *ports, "--start-pose", "-.5,-1e-1,-3"])
    assert parse_pose(args.start_pose) == Pose(-0.5, -0.1, -3.0)


def test_the_service_unit_takes_the_start_pose_its_comment_asks_for():
    unit = (ROOT / "tools" / "osl-lite.service").read_text()
    assert "--start-pose X,Y,YAW" in unit  # what the comment tells the user to add
    exec_start = next(line for line in unit.splitlines() if line.startswith("ExecStart="))
    argv = shlex.split(exec_start.split("=", 1)[1])[1:]  # without the program
    args = build_parser().parse_args([*argv, "--start-pose", "-2.9,1.5,0"])
    assert args.command == "run" and args.start_pose == "-2.9,1.5,0"


def test_run_accepts_the_negative_pose_and_reaches_the_ports(capsys, tmp_path):
    status = main(
        [
            "run",
            "--opencr",
            str(tmp_path / "no-such-port"),
            "--sensors",
            str(tmp_path / "no-such-port-either"),
            "--start-pose",
            "-2.9,1.5,0",
            "--out",
            str(tmp_path / "run"),
        ]
    )
    err = capsys.readouterr().err
    assert status == 1 and "no-such-port" in err  # past the options, at the first port
    assert "expected one argument" not in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("pose", "fragment"),
    [
        ("nan,0,0", "three finite numbers"),
        ("0,inf,0", "three finite numbers"),
        ("1,2", "three finite numbers"),
        ("1,2,3,4", "three finite numbers"),
        ("a,b,c", "three finite numbers"),
        ("", "three finite numbers"),
        ("9,9,0", "meets a wall or box of fusion-turbulent-v1"),
        ("-0.75,0.5,0", "meets a wall or box"),  # inside box A
    ],
)
def test_a_bad_start_pose_is_one_line(capsys, pose, fragment):
    err = one_line_error(capsys, ["emulate", f"--start-pose={pose}"])
    assert "--start-pose" in err and fragment in err


def test_help_describes_the_tool_and_lists_every_command(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "Odour source localization for a Turtlebot3" in out
    lines = out.splitlines()
    for name in COMMANDS:
        row = next((line.split() for line in lines if line.split()[:1] == [name]), None)
        assert row is not None and len(row) > 1, f"{name} has no one-line help"


def test_the_trial_list_is_generated_lazily():
    import itertools
    from collections.abc import Iterator

    from osl_lite.trials import trial_jobs

    jobs = trial_jobs(10**12, 7, 5)
    assert isinstance(jobs, Iterator)
    assert list(itertools.islice(jobs, 3)) == [(0, 7, 0), (1, 8, 1), (2, 9, 2)]
