"""What every group of commands shares: the one-line usage errors and exit statuses, the
argument types, the --config file, the site file, the method's name and --record.

The robot's commands import this module, so it loads nothing of the simulator or the lab,
not even inside a function (tests/test_imports.py).
"""

from __future__ import annotations

import argparse
import math
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

EXIT_USAGE = 2
EXIT_FAILED = 1
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports Ctrl-C
DEFAULT_ROBOT_SCENARIO = "fusion-turbulent-v1"  # emulate / run without --site


class UsageError(Exception):
    """A user mistake: printed as one line, exit status 2."""


class Interrupted(Exception):
    """Ctrl-C: one line says what was done, exit status 130."""


class Parser(argparse.ArgumentParser):
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        # argparse reads an argument that starts with '-' as an option unless it matches
        # this pattern; its own (anchored: '-2.9' but not '-2.9,1.5,0') turns the
        # `--start-pose -2.9,1.5,0` that most of the fusion arena needs into "expected one
        # argument". No option of ours looks like a number, so '-' then a digit (or '.'
        # and a digit) is always a value. The attribute is argparse's, unchanged since 2.7.
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def error(self, message: str) -> None:  # one line instead of usage + message
        raise UsageError(f"{message} (see {self.prog} --help)")


class Command(NamedTuple):
    """A sub-command of a group: its one line in `osl-lite --help` (which heads its own
    help too), the function that adds its options (None: it has none), its handler."""

    help: str
    add_options: Callable[[argparse.ArgumentParser], None] | None
    run: Callable[[argparse.Namespace], int]


def bounded_int(lo: int, hi: int | None = None) -> Any:
    """An argparse type: an integer in lo..hi (hi None: no upper bound)."""
    valid = f"an integer in {lo}..{hi}" if hi is not None else f"an integer >= {lo}"

    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {valid}, got {text!r}") from None
        if value < lo or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError(f"expected {valid}, got {value}")
        return value

    convert.__name__ = valid  # argparse names the type in some messages
    return convert


def max_workers() -> int:
    """More processes than 4 per core only wait for each other."""
    return 4 * (os.cpu_count() or 1)


def add_record_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--record",
        action="store_true",
        help="also write run.mcap beside the step log: every step for Foxglove and `osl-lite "
        "replay` (pip install 'osl-lite[foxglove]'; docs/robot.md)",
    )
    p.add_argument(
        "--foxglove",
        nargs="?",
        const="127.0.0.1:8765",
        metavar="[HOST:]PORT",
        help="serve the run live to Foxglove on a WebSocket (default 127.0.0.1:8765; "
        "another host only when named)",
    )


def recorder(args: argparse.Namespace, kind: str, scenario, config, **run: Any):
    """The Recorder that --record / --foxglove ask for (None without either); the live
    server listens from here on. foxglove-sdk is imported only here."""
    if not args.record and args.foxglove is None:
        return None
    try:
        from osl_lite.record.address import parse_address
        from osl_lite.record.recorder import Recorder, RecordError, RunInfo, Site
        from osl_lite.record.sim import SimRecorder
    except ImportError as exc:
        raise UsageError(
            f"--record / --foxglove need foxglove-sdk ({exc}): pip install 'osl-lite[foxglove]'"
        ) from None
    live = None
    if args.foxglove is not None:
        try:
            live = parse_address(args.foxglove)
        except ValueError as exc:
            raise UsageError(f"--foxglove: {exc}") from None
    make = SimRecorder if kind == "sim" else Recorder
    is_site = not hasattr(scenario, "arena")  # the robot's site file, not a scenario
    name = getattr(scenario, "id", "site")
    info = RunInfo(kind, args.method, config, name, **run)
    scene = Site.of_site(scenario) if is_site else Site.of(scenario)
    try:
        made = make(info, scene, live, args.record, laser_x_m=config.moth.guard_laser_x_m)
    except RecordError as exc:
        raise UsageError(str(exc)) from None
    if live is not None:
        print(f"foxglove: ws://{live[0]}:{made.live_port}", flush=True)
    return made


def read_config(path: Path | None):
    """The --config file, every table checked ([scenario] against each scenario later)."""
    from osl_lite.config import ConfigFile, read_config

    if path is None:
        return ConfigFile()
    config = read_config(path)
    robot_params(config)  # one file serves every command: a bad [robot] fails everywhere
    return config


def robot_params(config):
    """The [robot] table as checked RobotIoParams."""
    from osl_lite.hw.params import RobotIoParams
    from osl_lite.params import override

    return override(RobotIoParams(), config.robot, "robot.")


def robot_overrides(path: Path | None):
    """(controller, scenario, robot) overrides; robot as a checked RobotIoParams."""
    config = read_config(path)
    return config.controller, config.scenario, robot_params(config)


def read_site(path: Path):
    from osl_lite.site import read_site

    return read_site(path)  # a ConfigError: one line naming the key, exit status 2


def parse_pose(text: str):
    """'x,y,yaw' in m, m, rad -> Pose; ValueError saying what is valid."""
    from osl_lite.types import Pose

    expected = "pose must be 'x,y,yaw': three finite numbers in m, m, rad, e.g. -2.9,1.5,0"
    parts = text.split(",")
    if len(parts) != 3:
        raise ValueError(f"{expected}; got {text!r}")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        raise ValueError(f"{expected}; got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{expected}; got {text!r}")
    return Pose(*values)


def check_method(method: str) -> None:
    from osl_lite.methods import METHODS

    if method not in METHODS:
        raise UsageError(f"unknown method '{method}': valid are {', '.join(METHODS)}")
