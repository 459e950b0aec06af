"""The systemd unit in tools/: the settings the robot relies on, and commands the CLI accepts."""

import configparser
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest

from osl_lite.cli import build_parser

UNIT = Path(__file__).resolve().parent.parent / "tools" / "osl-lite.service"


def unit() -> configparser.ConfigParser:
    parser = configparser.ConfigParser(strict=False, interpolation=None)
    parser.optionxform = str  # keys are case-sensitive
    parser.read(UNIT)
    return parser


def test_the_unit_has_the_settings_the_robot_relies_on():
    service = unit()["Service"]
    assert service["Type"] == "notify"
    assert service["NotifyAccess"] == "main"
    assert float(service["WatchdogSec"]) > 0
    assert service["Restart"] == "on-failure"
    from osl_lite.cli import EXIT_USAGE
    from osl_lite.hw.robot_run import EXIT_RECORD_INCOMPLETE

    prevented = service["RestartPreventExitStatus"].split()
    assert prevented == [str(EXIT_USAGE), str(EXIT_RECORD_INCOMPLETE)]
    assert service["SuccessExitStatus"] == "143"
    assert service["KillSignal"] == "SIGTERM"


@pytest.mark.parametrize("key, command", [("ExecStart", "run"), ("ExecStopPost", "stop-motors")])
def test_the_unit_commands_parse_with_the_cli(key, command):
    argv = shlex.split(unit()["Service"][key].lstrip("-"))
    assert argv[0].endswith("/osl-lite")
    args = build_parser().parse_args(argv[1:])
    assert args.command == command
    assert args.opencr == "/dev/ttyACM0"


def test_systemd_analyze_finds_nothing_but_the_missing_install():
    if shutil.which("systemd-analyze") is None:
        pytest.skip("systemd-analyze is not installed")
    result = subprocess.run(
        ["systemd-analyze", "verify", str(UNIT)], capture_output=True, text=True, timeout=60
    )
    problems = [
        line
        for line in (result.stdout + result.stderr).splitlines()
        if line.strip() and "is not executable: No such file or directory" not in line
    ]
    assert problems == []


def test_the_unit_checks_the_site_it_runs_before_each_start():
    """ExecCondition checks the very site file ExecStart runs on, commissioned; a failing
    check (exit 2) skips the start once, which ExecStartPre would not (see the unit)."""
    service = unit()["Service"]
    assert "ExecStartPre" not in service
    check = build_parser().parse_args(shlex.split(service["ExecCondition"])[1:])
    run = build_parser().parse_args(shlex.split(service["ExecStart"])[1:])
    assert (check.command, check.site_action, check.commissioned) == ("site", "check", True)
    assert run.site is not None and check.file == run.site
    assert run.scenario is None  # the real arena is the site's, never a simulated one


def test_the_site_check_refuses_a_bad_or_uncommissioned_site_in_one_line(tmp_path):
    import sys

    good = tmp_path / "site.toml"
    good.write_text(
        "walls = [[0, 0], [4, 0], [4, 3], [0, 3]]\nstart_pose = [1, 1, 0]\n"
        '[end]\nrule = "known-source"\nsource_xy_m = [3, 2]\n'
    )
    bad = tmp_path / "bad.toml"
    bad.write_text(good.read_text().replace("start_pose = [1, 1, 0]", "start_pose = [9, 1, 0]"))
    command = [sys.executable, "-m", "osl_lite.cli", "site", "check", "--commissioned"]
    for path, fragment in ((bad, "start_pose [9, 1, 0]"), (good, "no [commissioned] table")):
        result = subprocess.run([*command, str(path)], capture_output=True, text=True)
        assert result.returncode == 2
        (line,) = result.stderr.strip().splitlines()
        assert line.startswith("osl-lite: error:") and fragment in line
