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
