"""osl-lite: odour source localization for a Turtlebot3, with its own simulator.

A wrong name, option, config file or destination ends with one line on stderr that says
what is valid, and exit status 2; never a traceback. Results are checked writable before
the work starts, and written whole (osl_lite/outputs.py). Long commands draw a progress
line on stderr when it is a terminal (`--quiet` turns it off). Ctrl-C stops at once with
exit status 130, SIGTERM with 143 (osl_lite/signals.py), writing nothing partial.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import re
import sys
from pathlib import Path
from typing import Any

from osl_lite import signals
from osl_lite.onnx.models import DETECTOR_FILE
from osl_lite.sim_options import (
    DEFAULT_SCENARIO_VERSION,
    FUSION_VERSIONS,
    MAX_TRIALS,
    SCENARIO_VERSIONS,
)

EXIT_USAGE = 2
EXIT_FAILED = 1
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports Ctrl-C
DEFAULT_ROBOT_SCENARIO = "fusion-turbulent-v1"  # emulate / run without --site

DESCRIPTION = """\
Odour source localization for a Turtlebot3 (vision and olfaction fusion, and the
moth-inspired and Bayesian experts), with its own simulator. Search in simulation,
reproduce a paper's table, or drive the robot over its serial ports."""


class UsageError(Exception):
    """A user mistake: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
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


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Each command's help on its name's row: argparse measures the command names without
    the indent they are printed with, and wraps the longest onto a row of their own."""

    def add_argument(self, action: argparse.Action) -> None:
        super().add_argument(action)
        if isinstance(action, argparse._SubParsersAction):
            indent = self._current_indent + 2 * self._indent_increment
            longest = max(len(name) for name in action.choices)
            self._action_max_length = max(self._action_max_length, indent + longest)


def _bounded_int(lo: int, hi: int | None = None) -> Any:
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


def _max_workers() -> int:
    """More processes than 4 per core only wait for each other."""
    return 4 * (os.cpu_count() or 1)


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scenario", default="fusion-turbulent-v1", help="scenario id (see `osl-lite scenarios`)"
    )
    p.add_argument("--method", default="fusion", help="method (see `osl-lite methods`)")
    p.add_argument(
        "--seed", type=_bounded_int(0), default=0, help="random seed (first seed for trials)"
    )
    p.add_argument(
        "--config",
        type=Path,
        help="TOML file with [controller.*] / [scenario.*] ([robot.*] is allowed, for run)",
    )


def _add_sim_camera(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--camera",
        choices=("oracle", "rendered"),
        default=None,
        help="oracle: the detector's box from geometry (fast, the default); rendered: each "
        "processed frame drawn and put through the detector",
    )
    p.add_argument(
        "--detector",
        type=Path,
        metavar="MODEL",
        help=f"YOLO export in ONNX for --camera rendered (default: models_onnx/{DETECTOR_FILE})",
    )


def _add_record_options(p: argparse.ArgumentParser) -> None:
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


def _recorder(args: argparse.Namespace, kind: str, scenario, config, **run: Any):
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
        recorder = make(info, scene, live, args.record, laser_x_m=config.moth.guard_laser_x_m)
    except RecordError as exc:
        raise UsageError(str(exc)) from None
    if live is not None:
        print(f"foxglove: ws://{live[0]}:{recorder.live_port}", flush=True)
    return recorder


def _camera_overrides(args: argparse.Namespace, overrides: dict[str, Any]) -> dict[str, Any]:
    """The [scenario] overrides with --camera / --detector as sensors.camera.mode and
    detector_model (the options win over the file)."""
    if args.camera is None and args.detector is None:
        return overrides
    if args.detector is not None and args.camera != "rendered":
        raise UsageError("--detector needs --camera rendered")
    camera = {"mode": args.camera}
    if args.detector is not None:
        camera["detector_model"] = os.path.abspath(args.detector)  # a link loop is not resolved
    sensors = dict(overrides.get("sensors", {}))
    sensors["camera"] = {**sensors.get("camera", {}), **camera}
    return {**overrides, "sensors": sensors}


def _check_rendered(scenario) -> None:
    """A rendered camera's model, loaded once here: a missing or refused model is a
    usage error before the first trial, not a failed trial."""
    if scenario.sensors.camera.mode != "rendered":
        return
    from osl_lite.params import ConfigError
    from osl_lite.sim.camera_render import load_detector, model_path

    try:
        path = model_path(scenario.sensors.camera)
        load_detector(str(path), path.stat().st_mtime_ns)
    except ConfigError as exc:
        raise UsageError(str(exc)) from None


def _add_trials_options(p: argparse.ArgumentParser, required: bool) -> None:
    p.add_argument(
        "--trials",
        type=_bounded_int(1, MAX_TRIALS),
        required=required,
        default=None if required else 100,
        help=f"number of trials{'' if required else ' per cell'} (1..{MAX_TRIALS})",
    )
    _add_run_options(p)


def _add_run_options(p: argparse.ArgumentParser) -> None:
    """Where the trials run (--workers, --executor, --address) and --quiet."""
    p.add_argument(
        "--workers",
        type=_bounded_int(1, _max_workers()),
        default=None,
        help=f"processes of the local executor (1..{_max_workers()}; default: all cores)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    p.add_argument(
        "--executor",
        choices=("local", "ray"),
        default="local",
        help="local: this machine's worker processes (the default); ray: each trial a Ray "
        "task, on a local Ray or the cluster at --address (pip install 'osl-lite[cluster]')",
    )
    p.add_argument(
        "--address",
        metavar="HOST:PORT",
        help="with --executor ray: the Ray cluster's address (default: start a local Ray)",
    )


def _executor(args: argparse.Namespace, connect: bool = True):
    """The trial executor the options name, with `connect` its Ray joined or started: a
    missing Ray or an unreachable cluster is a usage error here, before any trial."""
    if args.executor == "local":
        if args.address is not None:
            raise UsageError("--address needs --executor ray")
        from osl_lite.trials import LocalExecutor

        return LocalExecutor(args.workers)
    if args.workers is not None:
        raise UsageError(
            "--workers is the local executor's: with --executor ray each trial is a task "
            "on one of the Ray cluster's CPUs"
        )
    if args.address is not None and not args.address.strip():
        raise UsageError("--address: expected the Ray cluster's HOST:PORT, got ''")
    from osl_lite.cluster import ClusterError, RayExecutor

    try:
        executor = RayExecutor(args.address)
        if connect:
            executor.connect()
    except ClusterError as exc:
        raise UsageError(f"--executor ray: {exc}") from None
    return executor


def _command(sub: Any, name: str, text: str) -> argparse.ArgumentParser:
    """A sub-command whose one line shows in `osl-lite --help` and heads its own help."""
    return sub.add_parser(name, help=text, description=f"osl-lite {name}: {text}.")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="osl-lite",
        description=DESCRIPTION,
        formatter_class=_HelpFormatter,
        epilog="`osl-lite COMMAND --help` gives a command's options.",
    )
    sub = parser.add_subparsers(
        dest="command", required=True, parser_class=_Parser, title="commands", metavar="COMMAND"
    )

    p = _command(sub, "sim", "one simulated search: its step log and trajectory picture")
    _add_common(p)
    p.add_argument(
        "--site",
        type=Path,
        metavar="FILE",
        help="instead of --scenario, a site file's arena (osl_lite/sim/site_scenario.py)",
    )
    p.add_argument(
        "--source",
        metavar="X,Y",
        help="with --site: the simulated source [m] (needed when the site's search ends by "
        "the sensors' rule; default the known source)",
    )
    _add_sim_camera(p)
    p.add_argument("--start", type=_bounded_int(0), default=0, help="index of the start pose")
    p.add_argument("--out", type=Path, default=Path("runs/sim"), help="folder for the log")
    _add_record_options(p)

    p = _command(sub, "trials", "repeated simulated searches: a Table 3 row or a JSON")
    _add_common(p)
    _add_sim_camera(p)
    _add_trials_options(p, required=True)
    p.add_argument("--json", type=Path, help="write the summary JSON here")
    p.add_argument("--logs", type=Path, help="keep every trial's step log in this folder")

    p = _command(sub, "experiment", "a paper's whole experiment, ours beside the paper's")
    p.add_argument("experiment", nargs="?", default="fusion-table3")
    p.add_argument("--seed", type=_bounded_int(0), default=0, help="first seed of every cell")
    _add_trials_options(p, required=False)
    p.add_argument("--config", type=Path, help="TOML file with [controller.*] / [scenario.*]")
    p.add_argument("--json", type=Path, help="write all summaries here")
    p.add_argument(
        "--scenario-version",
        type=int,
        choices=FUSION_VERSIONS,
        default=None,
        help="the cells' scenarios: -v3, the lab's own arena (001's default, docs/lab.md), "
        "-v2, Farrell's meandering wind (000's default), or -v1, each fan jet swinging "
        "rigidly (docs/plume.md)",
    )
    _add_sim_camera(p)

    p = _command(sub, "sweep", "a grid of scenarios x methods x overrides, resumable")
    p.add_argument("grid", type=Path, metavar="GRID.toml", help="the grid file (docs/sweeps.md)")
    p.add_argument(
        "--out",
        type=Path,
        required=True,
        metavar="DIR",
        help="folder of the cells' JSON and summary.json; a cell already there is not run again",
    )
    _add_run_options(p)

    _command(sub, "scenarios", "list the scenarios")
    _command(sub, "methods", "list the methods")

    p = _command(sub, "lab-compare", "a lab's own runs beside simulated runs of each cell")
    p.add_argument("data_dir", type=Path, metavar="DATA_DIR", help="folder with trajectories.csv")
    p.add_argument(
        "--scenario-version",
        type=_bounded_int(1),
        required=True,
        help="the fusion arenas' version the cells run on (fusion-laminar-vN, -turbulent-vN)",
    )
    p.add_argument("--config", type=Path, help="TOML file with [controller.*] / [scenario.*]")
    p.add_argument("--seed", type=_bounded_int(0), default=0, help="first seed of every cell")
    p.add_argument("--json", type=Path, help="write every figure here")
    p.add_argument("--png", type=Path, help="draw the lab's and the simulated runs here")
    p.add_argument(
        "--trials",
        type=_bounded_int(1, MAX_TRIALS),
        default=40,
        help=f"simulated trials per cell (1..{MAX_TRIALS})",
    )
    p.add_argument(
        "--workers",
        type=_bounded_int(1, _max_workers()),
        default=None,
        help=f"worker processes (1..{_max_workers()}; default: all cores)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")

    p = _command(sub, "bench", "latency and speed benchmarks of this machine")
    p.add_argument("--json", type=Path, help="write the results here")
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")

    p = _command(sub, "plume-stats", "how patchy a plume is: mean and intermittency at probes")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument(
        "--farrell",
        action="store_true",
        help="Farrell 2002's open field, beside pompy's reference values",
    )
    where.add_argument("--scenario", help="an arena's probes (see `osl-lite scenarios`)")
    p.add_argument(
        "--meander",
        choices=("large", "small"),
        default="large",
        help="with --farrell: Farrell's large (default) or small meander",
    )
    p.add_argument(
        "--seeds", type=_bounded_int(1, 1000), default=20, help="seeds 0..N-1 (default 20)"
    )
    p.add_argument(
        "--duration", type=float, default=200.0, help="simulated seconds per seed (default 200)"
    )
    p.add_argument("--json", type=Path, help="write the statistics here")
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")

    p = _command(sub, "emulate", "an emulated robot (OpenCR, sensor board, laser) on ptys")
    _add_robot_common(p)
    p.add_argument(
        "--seed", type=_bounded_int(0), default=0, help="random seed of the emulated physics"
    )
    p.add_argument(
        "--corrupt-every",
        type=_bounded_int(0),
        default=0,
        metavar="N",
        help="send every Nth sample frame with a bit flipped (0 = never)",
    )
    p.add_argument(
        "--windsonic",
        action="store_true",
        help="also a WindSonic wired to the Pi, on a fourth pty (Gill polar lines)",
    )
    p.add_argument(
        "--camera",
        action="store_true",
        help="also the rendered camera view as an MJPEG stream on a loopback HTTP port "
        "(printed as `camera: URL`; `osl-lite run --camera URL` reads it)",
    )
    p.add_argument(
        "--source",
        metavar="X,Y",
        help="with --site: the simulated source [m] (needed when the site's search ends by "
        "the sensors' rule; default the known source)",
    )
    p.add_argument(
        "--clean-air",
        action="store_true",
        help="the source closed, as for commissioning: no odour is released",
    )
    p.add_argument(
        "--mq3-warming",
        type=_adc_counts,
        default=0.0,
        metavar="ADC",
        help="a warming MQ-3: its readings this many counts high at start, settling with a "
        "5-minute time constant (`osl-lite commission` refuses its baseline)",
    )

    p = _command(sub, "run", "one search on the robot over serial")
    _add_robot_common(p)
    _add_devices(p)
    p.add_argument(
        "--baseline-adc",
        type=_adc_counts,
        metavar="N",
        help="the MQ-3's clean-air reading [ADC counts] instead of the site's commissioned "
        "one (said in the log)",
    )
    p.add_argument("--method", default="fusion", help="method (see `osl-lite methods`)")
    p.add_argument(
        "--out",
        type=Path,
        default=Path("runs/robot"),
        help="folder of the run records: each run writes steps.csv and run.json into its own "
        "OUT/<UTC time>/ folder, OUT/latest links the newest; past [robot.records] keep_runs "
        "(default 100) the oldest are removed",
    )
    _add_record_options(p)

    p = _command(sub, "replay", "a recorded run's sensor frames through a controller again")
    p.add_argument("recording", type=Path, metavar="RUN.mcap", help="a --record run's run.mcap")
    p.add_argument("--method", help="the method to replay with (default: the recording's)")
    p.add_argument(
        "--config", type=Path, help="TOML file whose [controller.*] applies over the recorded"
    )
    p.add_argument(
        "--detector",
        type=Path,
        metavar="MODEL",
        help="put the recorded camera frames through this YOLO export in ONNX instead",
    )
    p.add_argument("--json", type=Path, help="write the per-step differences and summary here")

    p = _command(sub, "demos", "expert demonstrations: S and C of every step, one dataset file")
    p.add_argument("--expert", required=True, choices=("moth", "bayes"), help="the expert")
    p.add_argument("--out", type=Path, required=True, help="the dataset file (.npz)")
    p.add_argument("--seed", type=_bounded_int(0), default=0, help="first seed per scenario")
    p.add_argument(
        "--scenario-version",
        type=int,
        choices=SCENARIO_VERSIONS,
        default=DEFAULT_SCENARIO_VERSION,
        help="record on trace-train-{a,b,c}-v2, Farrell's meandering wind (default), or -v1, "
        "each fan jet swinging rigidly (docs/plume.md), as experiment --scenario-version",
    )
    p.add_argument(
        "--arenas",
        nargs="*",
        choices=("a", "b", "c", "d"),
        default=["a", "b", "c"],
        help="training arenas trace-train-X (default: 000's a b c; d is ours, wind along x: "
        "docs/departures.md)",
    )
    p.add_argument(
        "--random-arenas",
        type=_bounded_int(0, 1000),
        default=0,
        help="and N drawn arenas trace-train-rNN (ours: osl_lite/training/train_arenas.py), "
        "from the first on",
    )
    p.add_argument(
        "--random-arenas-from",
        type=_bounded_int(0, 100000),
        default=0,
        metavar="K",
        help="the drawn arenas start at trace-train-rK (default 0): arenas K .. K+N-1, so that "
        "a set kept out of training can judge a network",
    )
    p.add_argument(
        "--driver",
        choices=("fnn-moth", "lstm-moth", "fnn-bayes", "lstm-bayes"),
        help="DAgger: this learned method drives and the expert labels its states in shadow "
        "(training/dagger.py); the network of the same expert",
    )
    _add_trials_options(p, required=False)

    p = _command(
        sub, "commission", "check the robot's devices; the MQ-3's clean-air baseline into the site"
    )
    _add_devices(p)
    p.add_argument("--site", type=Path, required=True, metavar="FILE", help="the site file")
    p.add_argument(
        "--seconds",
        type=float,
        default=60.0,
        help="the window the MQ-3 and the anemometer are read over, robot still and the air "
        "clean (5..3600, default 60)",
    )
    p.add_argument("--config", type=Path, help="TOML file with [robot.*]")

    p = _command(sub, "site", "write a simulated arena's site file, or check one and draw it")
    p.add_argument("--from-scenario", metavar="ID", help="the site of this scenario")
    p.add_argument("--start", type=_bounded_int(0), default=0, help="its start pose's index")
    p.add_argument("--out", type=Path, metavar="FILE", help="with --from-scenario: write here")
    check = p.add_subparsers(dest="site_action", parser_class=_Parser, metavar="check")
    c = check.add_parser("check", help="check a site file (exit 2, one line, if it is wrong)")
    c.add_argument("file", type=Path, metavar="FILE", help="the site file")
    c.add_argument("--png", type=Path, metavar="PATH", help="draw it here (needs matplotlib)")
    c.add_argument(
        "--commissioned",
        action="store_true",
        help="also require a commissioned baseline younger than [robot.commissioning] "
        "max_age_h (the service's ExecStartPre)",
    )
    c.add_argument("--config", type=Path, help="TOML file with [robot.*]")

    p = _command(sub, "stop-motors", "velocity zero and torque off (the service's stop hook)")
    p.add_argument("--opencr", required=True, help="OpenCR serial port, e.g. /dev/ttyACM0")
    p.add_argument("--config", type=Path, help="TOML file with [robot.opencr]")
    return parser


def _add_robot_common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--site",
        type=Path,
        metavar="FILE",
        help="the site file: walls, obstacles, start pose, how the search ends, the "
        "commissioned baseline (docs/configuration.md)",
    )
    p.add_argument(
        "--scenario",
        help=f"instead of --site, a simulated arena's site (default {DEFAULT_ROBOT_SCENARIO} "
        "without --site): the emulator's shortcut",
    )
    p.add_argument("--start", type=_bounded_int(0), default=0, help="index of the start pose")
    p.add_argument(
        "--start-pose",
        metavar="X,Y,YAW",
        help="start pose [m, m, rad] instead, e.g. --start-pose -2.9,1.5,0",
    )
    p.add_argument(
        "--config", type=Path, help="TOML file with [controller.*] / [scenario.*] / [robot.*]"
    )


def _add_devices(p: argparse.ArgumentParser) -> None:
    """The robot's ports and camera, as `run` and `commission` take them."""
    p.add_argument("--opencr", required=True, help="OpenCR serial port, e.g. /dev/ttyACM0")
    p.add_argument("--sensors", required=True, help="sensor-board serial port, e.g. /dev/ttyUSB0")
    p.add_argument(
        "--laser",
        metavar="PATH",
        help="LDS-02 laser serial port, e.g. /dev/ttyUSB1 (default: no laser)",
    )
    p.add_argument(
        "--windsonic",
        metavar="PATH",
        help="WindSonic wired to the Pi, e.g. /dev/ttyUSB2; its wind replaces the "
        "board's (default: the board's; port settings in [robot.windsonic])",
    )
    p.add_argument(
        "--camera",
        default="none",
        metavar="SOURCE",
        help="'none' (no vision), a camera index (0), a video file, a stream URL "
        "(http://..., rtsp://...) or 'picamera2' (the Pi camera stack)",
    )
    p.add_argument(
        "--detector",
        type=Path,
        metavar="MODEL",
        help=f"YOLO export in ONNX for --camera (default: models_onnx/{DETECTOR_FILE})",
    )
    p.add_argument(
        "--detector-layout",
        default="auto",
        help="its output layout: auto, yolov5, yolov7-grid, yolov7-end2end, yolov8, yolov8-nms",
    )
    p.add_argument(
        "--detector-max-mb",
        type=_bounded_int(1, 1 << 16),
        default=256,
        metavar="MB",
        help="the largest detector model file read, in MiB (default 256)",
    )
    p.add_argument(
        "--detector-resize",
        default="letterbox",
        help="letterbox (grey 114, the exporters' default) or stretch (Roboflow 'Stretch to')",
    )


def _adc_counts(text: str) -> float:
    """An argparse type: a 10-bit ADC reading, 0..1023."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0.0 <= value <= 1023.0:
        raise argparse.ArgumentTypeError(f"expected ADC counts in 0..1023, got {text!r}")
    return value


def _read_config(path: Path | None):
    """The --config file, every table checked ([scenario] against each scenario later)."""
    from osl_lite.config import ConfigFile, read_config

    if path is None:
        return ConfigFile()
    config = read_config(path)
    _robot_params(config)  # one file serves every command: a bad [robot] fails everywhere
    return config


def _robot_params(config):
    """The [robot] table as checked RobotIoParams."""
    from osl_lite.hw.params import RobotIoParams
    from osl_lite.params import override

    return override(RobotIoParams(), config.robot, "robot.")


def _robot_overrides(path: Path | None):
    """(controller, scenario, robot) overrides; robot as a checked RobotIoParams."""
    config = _read_config(path)
    return config.controller, config.scenario, _robot_params(config)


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


def _robot_start(args: argparse.Namespace, scenario):
    if args.start_pose is not None:
        try:
            pose = parse_pose(args.start_pose)
        except ValueError as exc:
            raise UsageError(f"--start-pose: {exc}") from None
        arena = scenario.arena
        if arena.disc_collides(pose.x_m, pose.y_m, scenario.robot.radius_m):
            raise UsageError(
                f"--start-pose {args.start_pose}: a robot of radius {scenario.robot.radius_m} m "
                f"there meets a wall or box of {scenario.id} (walls x {arena.x_min_m}.."
                f"{arena.x_max_m}, y {arena.y_min_m}..{arena.y_max_m} m)"
            )
        return pose
    _check_start(args.start, scenario)
    return scenario.starts[args.start]


def _check_start(start: int, scenario) -> None:
    if not 0 <= start < len(scenario.starts):
        raise UsageError(f"--start must be in 0..{len(scenario.starts) - 1}, got {start}")


def _check_method(method: str) -> None:
    from osl_lite.methods import METHODS

    if method not in METHODS:
        raise UsageError(f"unknown method '{method}': valid are {', '.join(METHODS)}")


def _scenario(scenario_id: str, overrides: dict[str, Any]):
    from osl_lite.sim.scenarios import SCENARIOS
    from osl_lite.trials import resolve_scenario

    if scenario_id not in SCENARIOS:
        raise UsageError(f"unknown scenario '{scenario_id}': valid are {', '.join(SCENARIOS)}")
    return resolve_scenario(scenario_id, overrides)


def cmd_sim(args: argparse.Namespace) -> int:
    from osl_lite.controller import Controller
    from osl_lite.outputs import check_destination, check_writable_dir
    from osl_lite.trials import controller_config_for, run_trial_logged

    config_file = _read_config(args.config)
    _check_method(args.method)
    overrides = _camera_overrides(args, config_file.scenario)
    if args.site is not None:
        scenario, config = _site_scenario(args, overrides, config_file.controller)
    else:
        if args.source is not None:
            raise UsageError("--source goes with --site")
        scenario = _scenario(args.scenario, overrides)
        config = controller_config_for(scenario, config_file.controller)
    _check_rendered(scenario)
    _check_start(args.start, scenario)
    Controller(config, args.method)  # a learned method's model checked before --out is made
    check_writable_dir(args.out, "--out")
    log_path = args.out / "steps.csv"
    for name in (log_path, args.out / "trajectory.png"):
        check_destination(name, "--out")
    args.out.mkdir(parents=True, exist_ok=True)
    recorder = _recorder(args, "sim", scenario, config, seed=args.seed, start=args.start)
    watch = None
    if recorder is not None:
        if args.record:
            recorder.open(args.out / "run.mcap", overwrite=True)
        watch = recorder.watch
    try:
        result, report = run_trial_logged(
            scenario, args.method, config, args.seed, args.start, log_path, watch=watch
        )
    except BaseException:
        if recorder is not None:
            recorder.close(None, "stopped", "the simulation was interrupted", fault=True)
        raise
    if recorder is not None:
        recorder.close(None, result.outcome, f"search ended: {result.outcome}", fault=False)
    print(
        f"{scenario.id} {args.method} seed {args.seed} start {args.start}: {result.outcome} "
        f"in {result.time_s:.1f} s, travelled {result.distance_m:.2f} m, "
        f"{report.overruns} overrun steps"
    )
    shares = ", ".join(
        f"{k} {100 * v / report.steps:.0f} %" for k, v in sorted(report.behaviour_steps.items())
    )
    print(f"behaviours: {shares}")
    print(f"step log: {log_path}")
    if args.record:
        print(f"recording: {args.out / 'run.mcap'}")
    try:
        from osl_lite.plot import plot_trajectory
    except ImportError:
        print("trajectory picture skipped: matplotlib is not installed (pip install .[plot])")
    else:
        picture = plot_trajectory(
            scenario,
            log_path,
            args.out / "trajectory.png",
            title=f"{scenario.id} / {args.method} / seed {args.seed}",
        )
        print(f"trajectory: {picture}")
    return 0


def _sim_source(args: argparse.Namespace, site) -> tuple[float, float] | None:
    """--source X,Y [m] for a site's simulated source; None: the site's known source."""
    from osl_lite.site import KnownSource

    if args.source is None:
        if not isinstance(site.end, KnownSource):
            raise UsageError(
                f"{args.site} ends by the sensors' rule and names no source: give the "
                "simulated one with --source X,Y"
            )
        return None
    try:
        source = tuple(float(v) for v in args.source.split(","))
    except ValueError:
        source = ()
    if len(source) != 2 or not all(math.isfinite(v) for v in source):
        raise UsageError(f"--source {args.source}: expected X,Y in m, e.g. 3.0,1.5")
    return source


def _site_scenario(args: argparse.Namespace, overrides: dict[str, Any], controller_part):
    """`sim --site`: the site's scenario (osl_lite/sim/site_scenario.py) and its controller,
    given the simulated MQ-3's clean-air reading as its baseline."""
    from osl_lite.params import override
    from osl_lite.sim.sensors import clean_air_adc_counts
    from osl_lite.sim.site_scenario import scenario_from_site
    from osl_lite.site import controller_config_for_site

    site = _read_site(args.site)
    scenario = override(scenario_from_site(site, _sim_source(args, site)), overrides, "scenario.")
    baseline_adc = clean_air_adc_counts(scenario.sensors.mq3)
    return scenario, controller_config_for_site(site, controller_part, baseline_adc)


class _TrialCounter:
    """Trials done and found, drawn on a progress line (shared by the cells of an experiment)."""

    def __init__(self, total: int, label: str, quiet: bool) -> None:
        from osl_lite.progress import Progress

        self.progress = Progress(total, label, quiet=quiet)
        self.done = 0
        self.found = 0

    def start_cell(self, label: str) -> None:
        self.found = 0  # success so far, of this cell
        self.progress.update(self.done, self.found, label)

    def __call__(self, result) -> None:
        signals.raise_pending()  # a signal whose first raise was dropped ends it here
        self.done += 1
        self.found += result.outcome == "found"
        self.progress.update(self.done, self.found)


def _interrupted(counter: _TrialCounter, logs: Path | None = None) -> Exception:
    counter.progress.close()
    kept = "" if logs is None else f" (the finished trials' logs are in {logs})"
    return Interrupted(
        f"interrupted after {counter.done} of {counter.progress.total} trials: "
        f"no summary written{kept}"
    )


def cmd_trials(args: argparse.Namespace) -> int:
    from osl_lite.outputs import check_writable_dir, check_writable_file, write_json_atomic
    from osl_lite.trials import controller_config_for, run_trials, summarise, table3_rows

    config_file = _read_config(args.config)
    _check_method(args.method)
    scenario = _scenario(args.scenario, _camera_overrides(args, config_file.scenario))
    _check_rendered(scenario)
    config = controller_config_for(scenario, config_file.controller)
    if args.json:
        check_writable_file(args.json, "--json")
    if args.logs:
        check_writable_dir(args.logs, "--logs")
        args.logs.mkdir(parents=True, exist_ok=True)
    executor = _executor(args)
    counter = _TrialCounter(args.trials, f"{scenario.id} / {args.method}", args.quiet)
    try:
        with contextlib.closing(executor):
            results = run_trials(
                scenario,
                args.method,
                config,
                args.trials,
                args.seed,
                logs_dir=None if args.logs is None else str(args.logs),
                on_result=counter,
                executor=executor,
            )
    except KeyboardInterrupt:
        raise _interrupted(counter, args.logs) from None
    counter.progress.close()
    summary = summarise(scenario, args.method, results, config.motion)
    if args.json:
        write_json_atomic(args.json, summary)
        print(f"wrote {args.json}")
    else:
        print(table3_rows([summary]))
    return 0


def cmd_experiment(args: argparse.Namespace) -> int:
    from osl_lite.experiments import EXPERIMENTS, side_by_side
    from osl_lite.outputs import check_writable_file, write_json_atomic
    from osl_lite.trials import controller_config_for, run_trials, summarise, table3_rows

    if args.experiment not in EXPERIMENTS:
        raise UsageError(
            f"unknown experiment '{args.experiment}': valid are {', '.join(EXPERIMENTS)}"
        )
    experiment = EXPERIMENTS[args.experiment]
    if args.scenario_version is None:
        args.scenario_version = experiment.default_version
    try:
        experiment = experiment.at_version(args.scenario_version)
    except ValueError as exc:
        raise UsageError(f"--scenario-version: {exc}") from None
    config_file = _read_config(args.config)
    # every cell's setup is checked before the first trial runs
    cells = []
    scenario_overrides = _camera_overrides(args, config_file.scenario)
    for scenario_id, method in experiment.cells:
        scenario = _scenario(scenario_id, scenario_overrides)
        _check_rendered(scenario)
        cells.append((scenario, method, controller_config_for(scenario, config_file.controller)))
    if args.json:
        check_writable_file(args.json, "--json")
    executor = _executor(args)
    counter = _TrialCounter(len(cells) * args.trials, experiment.id, args.quiet)
    summaries = []
    try:
        with contextlib.closing(executor):
            for number, (scenario, method, config) in enumerate(cells, 1):
                counter.start_cell(f"cell {number}/{len(cells)} {scenario.id} / {method}")
                results = run_trials(
                    scenario,
                    method,
                    config,
                    args.trials,
                    args.seed,
                    on_result=counter,
                    executor=executor,
                )
                summaries.append(summarise(scenario, method, results, config.motion))
    except KeyboardInterrupt:
        raise _interrupted(counter) from None
    counter.progress.close()
    print(table3_rows(summaries))
    print()
    print(side_by_side(experiment, summaries))
    if args.json:
        write_json_atomic(
            args.json,
            {
                "experiment": experiment.id,
                "scenario_version": args.scenario_version,
                "trials_per_cell": args.trials,
                "seed": args.seed,
                "cells": summaries,
            },
        )
        print(f"wrote {args.json}")
    return 0


def cmd_lab_compare(args: argparse.Namespace) -> int:
    """osl-lite lab-compare (docs/lab.md): the work is osl_lite/lab/'s."""
    from osl_lite.lab.compare import plan_comparison, report_json, report_text, run_comparison
    from osl_lite.outputs import check_writable_file, write_json_atomic
    from osl_lite.progress import Progress

    plan = plan_comparison(args.data_dir, args.scenario_version, _read_config(args.config))
    if args.json:
        check_writable_file(args.json, "--json")
    if args.png:
        check_writable_file(args.png, "--png")
        try:
            from osl_lite.lab import picture
        except ImportError as exc:
            raise UsageError(f"--png: {exc}") from None
    progress = Progress(len(plan.cells) * args.trials, "lab-compare", quiet=args.quiet)
    try:
        compared = run_comparison(plan, args.trials, args.seed, args.workers, progress)
    except KeyboardInterrupt:
        progress.close()
        raise Interrupted(
            f"interrupted after {progress.done} of {progress.total} trials: nothing written"
        ) from None
    progress.close()
    print(report_text(plan, compared))
    if args.json:
        write_json_atomic(
            args.json, report_json(plan, compared, args.trials, args.seed, args.config)
        )
        print(f"wrote {args.json}")
    if args.png:
        print(f"wrote {picture.plot_comparison(plan, compared, args.png)}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from osl_lite.sweep.grid import check_cells, read_grid
    from osl_lite.sweep.run import SUMMARY_NAME, plan, run_sweep, summary_table, sweep_lock

    grid = read_grid(args.grid)
    cells = check_cells(grid)  # every cell's scenario and controller, before any trial
    for scenario in {id(c.scenario): c.scenario for c in cells}.values():
        _check_rendered(scenario)
    planned = plan(cells, args.out)  # the cells already done, and a folder that is not ours
    to_run = [p for p in planned if p.done is None]
    executor = _executor(args, connect=bool(to_run))
    counter = _TrialCounter(len(to_run) * grid.trials, "sweep", args.quiet)
    started = 0

    def on_cell(checked) -> None:
        nonlocal started
        started += 1
        cell = checked.cell
        point = "".join(f" / {k} = {v}" for k, v in cell.point.items())
        counter.start_cell(
            f"cell {started}/{len(to_run)} {cell.scenario_id} / {cell.method}{point}"
        )

    try:
        with sweep_lock(args.out), contextlib.closing(executor):
            summary = run_sweep(grid, planned, args.out, executor, on_cell, on_result=counter)
    except OSError as exc:  # a full disk: the cells written are kept, the command resumes
        counter.progress.close()
        print(
            f"osl-lite: error: sweep: cannot write in {args.out}: {exc.strerror or exc}; the "
            f"cells written are kept and the same command resumes",
            file=sys.stderr,
        )
        return EXIT_FAILED
    except KeyboardInterrupt:
        counter.progress.close()
        finished = sum(1 for p in to_run if (args.out / p.checked.cell.file_name).exists())
        raise Interrupted(
            f"interrupted after {counter.done} trials: {finished} of {len(to_run)} cells "
            f"to run are written in {args.out}; the same command resumes"
        ) from None
    counter.progress.close()
    print(summary_table(grid, summary))
    print(
        f"{len(planned)} cells: {len(to_run)} run, {len(planned) - len(to_run)} already in "
        f"{args.out}; wrote {args.out / SUMMARY_NAME}"
    )
    return 0


def cmd_scenarios(_: argparse.Namespace) -> int:
    from osl_lite.sim.scenarios import SCENARIOS

    for scenario in SCENARIOS.values():
        print(f"{scenario.id}: {scenario.description}")
    return 0


def cmd_methods(_: argparse.Namespace) -> int:
    from osl_lite.methods import METHODS, describe_method

    for name in METHODS:
        print(f"{name}: {describe_method(name)}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from osl_lite.bench.run import BENCH_GROUPS, flat_figures, run_benchmarks
    from osl_lite.outputs import check_writable_file, write_json_atomic
    from osl_lite.progress import Progress

    if args.json:
        check_writable_file(args.json, "--json")
    progress = Progress(len(BENCH_GROUPS), "bench", quiet=args.quiet, show_remaining=False)
    measured = 0

    def announce(name: str) -> None:
        nonlocal measured
        signals.raise_pending()
        progress.update(measured, note=f"measuring {name}")
        measured += 1

    try:
        results = run_benchmarks(announce)
    except KeyboardInterrupt:
        progress.close()
        raise Interrupted("bench interrupted: nothing written") from None
    progress.update(measured)
    progress.close()
    for key, value in flat_figures(results):
        print(f"{key}: {value}")
    if args.json:
        write_json_atomic(args.json, results)
        print(f"wrote {args.json}")
    return 0


def cmd_plume_stats(args: argparse.Namespace) -> int:
    from osl_lite.outputs import check_writable_file, write_json_atomic
    from osl_lite.progress import Progress
    from osl_lite.sim import plume_stats
    from osl_lite.sim.meander import LARGE_MEANDER, SMALL_MEANDER

    if not (math.isfinite(args.duration) and 1.0 <= args.duration <= 1e5):
        raise UsageError(f"--duration {args.duration:g}: expected seconds in 1..100000")
    if args.json:
        check_writable_file(args.json, "--json")
    progress = Progress(args.seeds, "plume-stats", quiet=args.quiet, show_remaining=True)
    done = 0

    def on_seed(_: int) -> None:
        nonlocal done
        signals.raise_pending()
        done += 1
        progress.update(done)

    try:
        if args.farrell:
            meander = LARGE_MEANDER if args.meander == "large" else SMALL_MEANDER
            setting = plume_stats.FarrellSetting(meander=meander, duration_s=args.duration)
            summary = plume_stats.farrell_statistics(args.seeds, setting, on_seed)
            text = plume_stats.format_table(summary)
        else:
            scenario = _scenario(args.scenario, {})
            summary = plume_stats.scenario_statistics(scenario, args.seeds, args.duration, on_seed)
            text = plume_stats.format_points(summary)
    except KeyboardInterrupt:
        progress.close()
        raise Interrupted("plume-stats interrupted: nothing written") from None
    progress.close()
    print(text)
    if args.json:
        write_json_atomic(args.json, summary)
        print(f"wrote {args.json}")
    return 0


def cmd_emulate(args: argparse.Namespace) -> int:
    import signal
    import threading

    from osl_lite.emulator.robot import RobotEmulator

    _, scenario_part, _ = _robot_overrides(args.config)
    if args.site is not None:
        from osl_lite.params import override
        from osl_lite.sim.site_scenario import scenario_from_site

        site = _site_with_start(args, _read_site(args.site))
        source = _sim_source(args, site)
        scenario = override(scenario_from_site(site, source), scenario_part, "scenario.")
        start_pose = site.start_pose
    else:
        if args.source is not None:
            raise UsageError("--source goes with --site")
        scenario = _scenario(args.scenario or DEFAULT_ROBOT_SCENARIO, scenario_part)
        start_pose = _robot_start(args, scenario)
    if args.corrupt_every < 0:
        raise UsageError(f"--corrupt-every must be 0 or positive, got {args.corrupt_every}")
    emulator = RobotEmulator(
        scenario,
        seed=args.seed,
        start_pose=start_pose,
        corrupt_every=args.corrupt_every,
        windsonic=args.windsonic,
        clean_air=args.clean_air,
        mq3_warming_adc=args.mq3_warming,
    )
    stop = threading.Event()

    def on_signal(signum: int, _frame: object) -> None:
        stop.set()

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, on_signal)
    with emulator:
        stream = None
        if args.camera:
            from osl_lite.emulator.camera_stream import CameraStream

            stream = CameraStream(emulator, seed=args.seed)
            stream.start()
        opencr_path, sensors_path = emulator.paths
        print(f"opencr: {opencr_path}", flush=True)
        print(f"sensors: {sensors_path}", flush=True)
        print(f"laser: {emulator.laser_path}", flush=True)
        if args.windsonic:
            print(f"windsonic: {emulator.windsonic_path}", flush=True)
        if stream is not None:
            print(f"camera: {stream.url}", flush=True)
        print(
            f"emulating {scenario.id} seed {args.seed} from ({start_pose.x_m}, {start_pose.y_m}, "
            f"{start_pose.yaw_rad}) until SIGINT or SIGTERM",
            flush=True,
        )
        emulator.serve(stop)
        if stream is not None:
            stream.stop()
    pose = emulator.true_pose()
    reached = (
        "not reached"
        if emulator.reached_source_s is None
        else f"reached at {emulator.reached_source_s:.1f} s"
    )
    print(
        f"emulator stopped after {emulator.steps} steps: true pose ({pose.x_m:.2f}, "
        f"{pose.y_m:.2f}) m, source {reached}, {emulator.velocity_writes} velocity writes"
    )
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    import logging

    from osl_lite.hw.robot_run import StartError, run_robot, summary_line
    from osl_lite.hw.transport import PortError
    from osl_lite.outputs import OutputError
    from osl_lite.site import KnownSource, controller_config_for_site

    _setup_robot_logging()
    controller_part, scenario_part, io_params = _robot_overrides(args.config)
    _check_method(args.method)
    site, where = _robot_site(args, scenario_part)
    baseline_adc = _baseline_adc(args.baseline_adc, site, where, io_params)
    camera = _camera(args)
    if camera is None and not isinstance(site.end, KnownSource):
        logging.getLogger("osl_lite.robot").warning(
            "%s ends the search by the sensors' rule, which needs a plume box: without "
            "--camera the search ends at its time limit",
            where,
        )
    config = controller_config_for_site(site, controller_part, baseline_adc)
    pose = (site.start_pose.x_m, site.start_pose.y_m, site.start_pose.yaw_rad)
    detector = "" if camera is None else str(camera.detector.path)
    recorder = _recorder(args, "robot", site, config, start_pose=pose, detector=detector)
    if recorder is not None and camera is not None:
        camera.on_detected = recorder.camera_clock_frame
    try:
        summary = run_robot(
            args.opencr,
            args.sensors,
            site.search_task(),
            args.method,
            config,
            site.start_pose,
            args.out,
            io_params,
            laser_url=args.laser,
            windsonic_url=args.windsonic,
            camera=camera,
            hook=recorder,
        )
    except (PortError, StartError) as exc:
        print(f"osl-lite: error: {exc}", file=sys.stderr)
        return 1
    except OutputError as exc:  # refused before any port was opened
        raise UsageError(str(exc)) from None
    finally:
        if recorder is not None:  # a run that never started: the live server stops
            recorder.close(None, "stopped", "the run did not start", fault=True)
    print(summary_line(summary))
    print(f"step log: {summary.log_path}")
    if recorder is not None and recorder.path is not None:
        print(f"recording: {recorder.path}")
    return summary.exit_code


def _read_site(path: Path):
    from osl_lite.site import read_site

    return read_site(path)  # a ConfigError: one line naming the key, exit status 2


def _site_with_start(args: argparse.Namespace, site):
    """The site with --start-pose as its start (checked against its walls); --start is a
    scenario's index, not a site's."""
    import dataclasses

    from osl_lite.params import ConfigError
    from osl_lite.site import check_geometry

    if args.start != 0:
        raise UsageError("--start picks a scenario's start pose: with --site give --start-pose")
    if args.start_pose is None:
        return site
    try:
        site = dataclasses.replace(site, start_pose=parse_pose(args.start_pose))
        check_geometry(site)
    except (ValueError, ConfigError) as exc:  # a ConfigError is a ValueError
        raise UsageError(f"--start-pose: {exc}") from None
    return site


def _robot_site(args: argparse.Namespace, scenario_part: dict[str, Any]):
    """(the site, how to name it): --site FILE, or --scenario ID's simulated arena, its
    baseline the simulated MQ-3's clean-air reading (the emulator's shortcut)."""
    if args.site is not None:
        if args.scenario is not None:
            raise UsageError("give --site FILE or --scenario ID, not both")
        return _site_with_start(args, _read_site(args.site)), str(args.site)
    from osl_lite.sim.site_scenario import emulator_site

    scenario = _scenario(args.scenario or DEFAULT_ROBOT_SCENARIO, scenario_part)
    site = emulator_site(scenario, _robot_start(args, scenario))
    return site, f"the simulated site of {scenario.id}"


def _baseline_adc(override_adc: float | None, site, where: str, io_params) -> float:
    """The MQ-3's clean-air baseline the run starts from: --baseline-adc, else the site's
    commissioned one, refused when missing or older than [robot.commissioning] max_age_h."""
    import datetime as dt
    import logging

    log = logging.getLogger("osl_lite.robot")
    if override_adc is not None:
        log.warning(
            "MQ-3 clean-air baseline %.1f ADC counts from --baseline-adc, not from %s",
            override_adc,
            where,
        )
        return override_adc
    c = _fresh_commissioning(site, where, io_params, dt.datetime.now(dt.UTC))
    if site.commissioned.devices.opencr.startswith("simulated"):
        return c.clean_air_adc  # the --scenario shortcut: as the emulator has always run
    log.info(
        "MQ-3 clean-air baseline %.1f ADC counts (spread %.2f), commissioned %s (%s)",
        c.clean_air_adc,
        c.clean_air_spread_adc,
        c.time_utc,
        where,
    )
    return c.clean_air_adc


def _fresh_commissioning(site, where: str, io_params, now):
    """The site's [commissioned] table; UsageError when it has none or it is too old."""
    c = site.commissioned
    again = "commission the robot (osl-lite commission ... --site FILE) or give --baseline-adc N"
    if c is None:
        raise UsageError(f"{where} has no [commissioned] table: {again}")
    age_h = c.age_s(now) / 3600.0
    max_h = io_params.commissioning.max_age_h
    if age_h > max_h:
        raise UsageError(
            f"{where}: the MQ-3 baseline was commissioned at {c.time_utc}, {age_h:.1f} h ago, "
            f"more than [robot.commissioning] max_age_h = {max_h:g} h: {again}"
        )
    if age_h < -0.1:
        raise UsageError(
            f"{where}: commissioned at {c.time_utc}, after this machine's clock: is the clock "
            f"set? ({again})"
        )
    return c


def cmd_commission(args: argparse.Namespace) -> int:
    from osl_lite.hw.commission import commission
    from osl_lite.outputs import check_writable_file
    from osl_lite.site import write_commissioned

    _, _, io_params = _robot_overrides(args.config)
    _read_site(args.site)  # a wrong site is refused before any port is opened
    check_writable_file(args.site, "--site")
    if not (math.isfinite(args.seconds) and 5.0 <= args.seconds <= 3600.0):
        raise UsageError(f"--seconds {args.seconds:g}: expected seconds in 5..3600")
    camera = _camera(args)
    print(f"commissioning for {args.seconds:g} s: keep the robot still and the air clean")
    report = commission(
        args.opencr,
        args.sensors,
        args.seconds,
        io_params,
        laser_url=args.laser,
        windsonic_url=args.windsonic,
        camera=camera,
    )
    for line in report.lines():
        print(line)
    if not report.ok:
        print(
            f"osl-lite: error: commissioning failed: nothing written to {args.site}",
            file=sys.stderr,
        )
        return 1
    write_commissioned(args.site, report.commissioned())
    print(f"wrote [commissioned] ({report.time_utc}) into {args.site}")
    return 0


def cmd_site(args: argparse.Namespace) -> int:
    if args.site_action == "check":
        if args.from_scenario is not None or args.out is not None:
            raise UsageError("--from-scenario and --out write a site; `check` reads one")
        return _site_check(args, args.file)
    if args.from_scenario is None or args.out is None:
        raise UsageError(
            "give `osl-lite site --from-scenario ID --out FILE` or `osl-lite site check FILE`"
        )
    from osl_lite.outputs import check_writable_file, write_text_atomic
    from osl_lite.sim.site_scenario import site_from_scenario
    from osl_lite.site import site_toml

    scenario = _scenario(args.from_scenario, {})
    _check_start(args.start, scenario)
    check_writable_file(args.out, "--out")
    site = site_from_scenario(scenario, args.start)
    header = f"the site of {scenario.id} (start {args.start}): {scenario.description}"
    write_text_atomic(args.out, site_toml(site, header))
    print(f"wrote {args.out}: the site of {scenario.id}, not commissioned")
    return 0


def _site_check(args: argparse.Namespace, path: Path) -> int:
    import datetime as dt

    from osl_lite.site import KnownSource

    _, _, io_params = _robot_overrides(args.config)
    site = _read_site(path)
    x_min, x_max, y_min, y_max = site.walls.bounds_m
    pose = site.start_pose
    end = site.end
    ending = (
        f"found within {end.radius_m:g} m of ({end.source_xy_m[0]:g}, {end.source_xy_m[1]:g}) m"
        if isinstance(end, KnownSource)
        else f"declared by the sensors (odour +{end.odour_margin_adc:g} counts, box "
        f">= {end.box_width_fraction:g} of the image, for {end.hold_s:g} s)"
    )
    print(
        f"{path}: walls of {len(site.walls.vertices_m)} vertices within x {x_min:g}..{x_max:g}"
        f", y {y_min:g}..{y_max:g} m, {len(site.obstacles)} obstacles; start ({pose.x_m:g}, "
        f"{pose.y_m:g}, {pose.yaw_rad:g}); ends {ending} or at {site.time_limit_s:g} s"
    )
    if args.commissioned:
        c = _fresh_commissioning(site, str(path), io_params, dt.datetime.now(dt.UTC))
        print(f"commissioned at {c.time_utc}: clean air {c.clean_air_adc:g} ADC counts")
    elif site.commissioned is None:
        print("not commissioned: osl-lite commission ... --site FILE records the baseline")
    if args.png is not None:
        from osl_lite.outputs import check_writable_file

        check_writable_file(args.png, "--png")
        try:
            from osl_lite.plot import plot_site
        except ImportError:
            print("picture skipped: matplotlib is not installed (pip install .[plot])")
        else:
            print(f"picture: {plot_site(site, args.png, title=str(path))}")
    return 0


def _camera(args: argparse.Namespace):
    """The --camera SOURCE with its --detector, or None for 'none'; a model that cannot be
    used is refused here, before any port is opened."""
    if args.camera == "none":
        if args.detector is not None:
            raise UsageError("--detector needs --camera SOURCE")
        return None
    from osl_lite.hw.camera import CameraVision, check_source
    from osl_lite.inputs import InputError
    from osl_lite.onnx.models import detector_model
    from osl_lite.perception.detector import ModelRefused, PlumeDetector, sidecar_options

    try:
        check_source(args.camera)  # a file must be a regular one: a FIFO would hang OpenCV
    except InputError as exc:
        raise UsageError(f"--camera: {exc}") from None
    model = args.detector
    if model is None:
        model = detector_model()
        if not model.is_file():
            raise UsageError(
                f"--camera {args.camera}: no plume detector model at {model} (none is shipped "
                f"in this build); give your YOLO export with --detector MODEL.onnx"
            )
    try:
        options = sidecar_options(model)  # the model's own settings, then the options
        if args.detector_layout != "auto":
            options["layout"] = args.detector_layout
        if args.detector_resize != "letterbox":
            options["resize"] = args.detector_resize
        detector = PlumeDetector(model, max_bytes=args.detector_max_mb << 20, **options)
    except ModelRefused as exc:
        raise UsageError(f"--detector {model}: {exc}") from None
    return CameraVision(args.camera, detector)


def cmd_replay(args: argparse.Namespace) -> int:
    from osl_lite.outputs import check_writable_file, write_json_atomic

    try:
        from osl_lite.record.reader import NotARecording, read_recording
        from osl_lite.record.replay import jpeg_detector, replay
    except ImportError as exc:
        raise UsageError(f"replay needs the mcap reader ({exc}): pip install 'osl-lite[foxglove]'")
    if args.method is not None:
        _check_method(args.method)
    overrides = _read_config(args.config).controller
    if args.json:
        check_writable_file(args.json, "--json")
    try:
        recording = read_recording(args.recording)
    except NotARecording as exc:
        raise UsageError(str(exc)) from None
    detect = None
    if args.detector is not None:
        from osl_lite.perception.detector import ModelRefused, PlumeDetector, sidecar_options

        try:
            detector = PlumeDetector(args.detector, **sidecar_options(args.detector))
        except ModelRefused as exc:
            raise UsageError(f"--detector {args.detector}: {exc}") from None
        detect = jpeg_detector(detector, int(recording.metadata.get("plume_class", "0")))
    try:
        report = replay(recording, args.method, overrides, detect)
    except NotARecording as exc:
        raise UsageError(str(exc)) from None
    for difference in report.differences:
        print(difference.line())
    print(report.summary())
    if args.json:
        write_json_atomic(args.json, report.as_json())
        print(f"wrote {args.json}")
    return 0


def cmd_stop_motors(args: argparse.Namespace) -> int:
    from osl_lite.hw.robot_run import stop_motors
    from osl_lite.hw.transport import PortError

    _, _, io_params = _robot_overrides(args.config)
    try:
        failures = stop_motors(args.opencr, io_params)
    except PortError as exc:
        print(f"osl-lite: error: {exc}", file=sys.stderr)
        return 1
    if failures:
        print(
            f"osl-lite: error: stop-motors on {args.opencr}: {'; '.join(failures)}", file=sys.stderr
        )
        return 1
    print(f"motors stopped on {args.opencr}: velocity 0, torque off")
    return 0


def cmd_demos(args: argparse.Namespace) -> int:
    from osl_lite.outputs import check_writable_file
    from osl_lite.training.demos import record, train_scenarios

    check_writable_file(args.out, "--out")
    repeated = sorted({a for a in args.arenas if args.arenas.count(a) > 1})
    if repeated:
        raise UsageError(f"--arenas: {' '.join(repeated)} given twice; each arena once")
    scenarios = train_scenarios(
        args.scenario_version, tuple(args.arenas), args.random_arenas, args.random_arenas_from
    )
    if not scenarios:
        raise UsageError("no training arenas: give --arenas or --random-arenas")
    if args.trials < len(scenarios):
        raise UsageError(f"--trials must be at least {len(scenarios)} (one per scenario)")
    if args.driver is not None and not args.driver.endswith(f"-{args.expert}"):
        raise UsageError(f"--driver {args.driver} is not trained on the {args.expert} expert")
    executor = _executor(args)
    label = args.expert if args.driver is None else f"{args.driver} / {args.expert} in shadow"
    counter = _TrialCounter(args.trials, f"demos / {label}", args.quiet)
    try:
        with contextlib.closing(executor):
            provenance = record(
                args.expert,
                args.trials,
                args.out,
                args.seed,
                scenarios=scenarios,
                on_result=counter,
                executor=executor,
                driver=args.driver,
            )
    except KeyboardInterrupt:
        raise _interrupted(counter) from None
    counter.progress.close()
    print(
        f"{label}: {provenance['trials']} trials on {', '.join(scenarios)}, "
        f"{provenance['found']} found; dataset {args.out}"
    )
    return 0


def _setup_robot_logging() -> None:
    import logging

    logging.basicConfig(level=logging.INFO, format="osl-lite: %(message)s", stream=sys.stderr)


COMMANDS = {
    "sim": cmd_sim,
    "trials": cmd_trials,
    "experiment": cmd_experiment,
    "sweep": cmd_sweep,
    "lab-compare": cmd_lab_compare,
    "scenarios": cmd_scenarios,
    "methods": cmd_methods,
    "bench": cmd_bench,
    "plume-stats": cmd_plume_stats,
    "emulate": cmd_emulate,
    "run": cmd_run,
    "replay": cmd_replay,
    "commission": cmd_commission,
    "site": cmd_site,
    "stop-motors": cmd_stop_motors,
    "demos": cmd_demos,
}


def _one_line(exc: Exception) -> str:
    """The message on one line, whatever text it quotes (a file name, a library's reason)."""
    return " ".join(str(exc).splitlines())


class Interrupted(Exception):
    """Ctrl-C: one line says what was done, exit status 130."""


def _loaded_errors(names: tuple[tuple[str, str], ...]) -> tuple[type[Exception], ...]:
    """The exception classes (module, class) of the modules this command loaded: one of a
    module never imported cannot have been raised, and importing it only to catch it
    would load the simulator into the robot's commands (tests/test_imports.py)."""
    return tuple(
        getattr(sys.modules[module], name) for module, name in names if module in sys.modules
    )


# Raised by the simulator side only: caught when their modules were loaded.
USAGE_ERRORS_OF = (("osl_lite.cluster", "ClusterError"),)
FAILURES_OF = (("osl_lite.trials", "TrialFailed"),)


def main(argv: list[str] | None = None) -> int:
    from osl_lite.inputs import InputError
    from osl_lite.outputs import OutputError
    from osl_lite.params import ConfigError
    from osl_lite.policy.contract import ContractError

    previous = signals.handlers()
    signals.install()  # SIGTERM ends a command as Ctrl-C does, with 143
    try:
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as exc:  # --help printed its text
            return exc.code if isinstance(exc.code, int) else EXIT_USAGE
        return COMMANDS[args.command](args)
    except (UsageError, ConfigError, OutputError, ContractError, InputError) as exc:
        print(f"osl-lite: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except Interrupted as exc:
        signals.delivered()
        print(f"osl-lite: {exc}", file=sys.stderr)
        return signals.exit_status()
    except KeyboardInterrupt:
        signals.delivered()
        print("osl-lite: interrupted", file=sys.stderr)
        return signals.exit_status()
    except BrokenPipeError:  # output piped into `head` and closed: not an error of ours
        sys.stderr.close()
        return 0
    except Exception as exc:
        if isinstance(exc, _loaded_errors(USAGE_ERRORS_OF)):
            print(f"osl-lite: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_USAGE
        if isinstance(exc, _loaded_errors(FAILURES_OF)):
            print(f"osl-lite: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_FAILED
        raise
    finally:
        signals.restore(previous)


if __name__ == "__main__":
    sys.exit(main())
