"""The robot's commands: run, commission, stop-motors and site, what runs on the Pi.

Nothing here loads the simulator, the lab's commands or the extras the robot does not
install (tests/test_imports.py checks the imports here and what each command really
loads), unless an option asks for it: `run --scenario ID` and `site --from-scenario ID`,
the emulator's shortcuts to a simulated arena's site, import osl_lite/cli/arenas.py inside
their handlers, `site check --png` imports the plot extra and `run --record` the
foxglove one (osl_lite/cli/common.py's recorder).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from osl_lite.cli.common import (
    DEFAULT_ROBOT_SCENARIO,
    Command,
    Parser,
    UsageError,
    add_record_options,
    bounded_int,
    check_method,
    parse_pose,
    read_site,
    recorder,
    robot_overrides,
)
from osl_lite.onnx.models import DETECTOR_FILE


def add_robot_common(p: argparse.ArgumentParser) -> None:
    """Where the robot is: --site or --scenario, its start, --config (run and emulate)."""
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
    p.add_argument("--start", type=bounded_int(0), default=0, help="index of the start pose")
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
        type=bounded_int(1, 1 << 16),
        default=256,
        metavar="MB",
        help="the largest detector model file read, in MiB (default 256)",
    )
    p.add_argument(
        "--detector-resize",
        default="letterbox",
        help="letterbox (grey 114, the exporters' default) or stretch (Roboflow 'Stretch to')",
    )


def adc_counts(text: str) -> float:
    """An argparse type: a 10-bit ADC reading, 0..1023."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0.0 <= value <= 1023.0:
        raise argparse.ArgumentTypeError(f"expected ADC counts in 0..1023, got {text!r}")
    return value


def _add_run(p: argparse.ArgumentParser) -> None:
    add_robot_common(p)
    _add_devices(p)
    p.add_argument(
        "--baseline-adc",
        type=adc_counts,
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
    add_record_options(p)


def cmd_run(args: argparse.Namespace) -> int:
    import logging

    from osl_lite.hw.robot_run import StartError, run_robot, summary_line
    from osl_lite.hw.transport import PortError
    from osl_lite.outputs import OutputError
    from osl_lite.site import KnownSource, controller_config_for_site

    _setup_robot_logging()
    controller_part, scenario_part, io_params = robot_overrides(args.config)
    check_method(args.method)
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
    hook = recorder(args, "robot", site, config, start_pose=pose, detector=detector)
    if hook is not None and camera is not None:
        camera.on_detected = hook.camera_clock_frame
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
            hook=hook,
        )
    except (PortError, StartError) as exc:
        print(f"osl-lite: error: {exc}", file=sys.stderr)
        return 1
    except OutputError as exc:  # refused before any port was opened
        raise UsageError(str(exc)) from None
    finally:
        if hook is not None:  # a run that never started: the live server stops
            hook.close(None, "stopped", "the run did not start", fault=True)
    print(summary_line(summary))
    print(f"step log: {summary.log_path}")
    if hook is not None and hook.path is not None:
        print(f"recording: {hook.path}")
    return summary.exit_code


def site_with_start(args: argparse.Namespace, site):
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
        return site_with_start(args, read_site(args.site)), str(args.site)
    from osl_lite.cli.arenas import scenario_site  # the simulator, only for --scenario

    return scenario_site(args, scenario_part)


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


def _setup_robot_logging() -> None:
    import logging

    logging.basicConfig(level=logging.INFO, format="osl-lite: %(message)s", stream=sys.stderr)


def _add_commission(p: argparse.ArgumentParser) -> None:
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


def cmd_commission(args: argparse.Namespace) -> int:
    from osl_lite.hw.commission import commission
    from osl_lite.outputs import check_writable_file
    from osl_lite.site import write_commissioned

    _, _, io_params = robot_overrides(args.config)
    read_site(args.site)  # a wrong site is refused before any port is opened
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


def _add_site(p: argparse.ArgumentParser) -> None:
    p.add_argument("--from-scenario", metavar="ID", help="the site of this scenario")
    p.add_argument("--start", type=bounded_int(0), default=0, help="its start pose's index")
    p.add_argument("--out", type=Path, metavar="FILE", help="with --from-scenario: write here")
    check = p.add_subparsers(dest="site_action", parser_class=Parser, metavar="check")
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


def cmd_site(args: argparse.Namespace) -> int:
    if args.site_action == "check":
        if args.from_scenario is not None or args.out is not None:
            raise UsageError("--from-scenario and --out write a site; `check` reads one")
        return _site_check(args, args.file)
    if args.from_scenario is None or args.out is None:
        raise UsageError(
            "give `osl-lite site --from-scenario ID --out FILE` or `osl-lite site check FILE`"
        )
    from osl_lite.cli.arenas import write_scenario_site  # the simulator, only here

    return write_scenario_site(args)


def _site_check(args: argparse.Namespace, path: Path) -> int:
    import datetime as dt

    from osl_lite.site import KnownSource

    _, _, io_params = robot_overrides(args.config)
    site = read_site(path)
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
            from osl_lite.plot import plot_site  # the plot extra, only with --png
        except ImportError:
            print("picture skipped: matplotlib is not installed (pip install .[plot])")
        else:
            print(f"picture: {plot_site(site, args.png, title=str(path))}")
    return 0


def _add_stop_motors(p: argparse.ArgumentParser) -> None:
    p.add_argument("--opencr", required=True, help="OpenCR serial port, e.g. /dev/ttyACM0")
    p.add_argument("--config", type=Path, help="TOML file with [robot.opencr]")


def cmd_stop_motors(args: argparse.Namespace) -> int:
    from osl_lite.hw.robot_run import stop_motors
    from osl_lite.hw.transport import PortError

    _, _, io_params = robot_overrides(args.config)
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


COMMANDS = {
    "run": Command("one search on the robot over serial", _add_run, cmd_run),
    "commission": Command(
        "check the robot's devices; the MQ-3's clean-air baseline into the site",
        _add_commission,
        cmd_commission,
    ),
    "site": Command(
        "write a simulated arena's site file, or check one and draw it", _add_site, cmd_site
    ),
    "stop-motors": Command(
        "velocity zero and torque off (the service's stop hook)", _add_stop_motors, cmd_stop_motors
    ),
}
