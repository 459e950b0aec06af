"""The simulator's commands: sim, scenarios, methods, plume-stats, emulate and replay,
and the scenario options the lab's commands take too (--scenario, --camera...).

The simulator itself is imported inside the handlers, so that building the parser loads
none of it (the robot's commands share the parser: tests/test_imports.py).
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import Any

from osl_lite import signals
from osl_lite.cli.arenas import check_start, find_scenario, robot_start
from osl_lite.cli.common import (
    DEFAULT_ROBOT_SCENARIO,
    Command,
    Interrupted,
    UsageError,
    add_record_options,
    bounded_int,
    check_method,
    read_config,
    read_site,
    recorder,
    robot_overrides,
)
from osl_lite.cli.robot import adc_counts, add_robot_common, site_with_start
from osl_lite.onnx.models import DETECTOR_FILE


def add_common(p: argparse.ArgumentParser) -> None:
    """--scenario, --method, --seed and --config, as `sim` and `trials` take them."""
    p.add_argument(
        "--scenario", default="fusion-turbulent-v1", help="scenario id (see `osl-lite scenarios`)"
    )
    p.add_argument("--method", default="fusion", help="method (see `osl-lite methods`)")
    p.add_argument(
        "--seed", type=bounded_int(0), default=0, help="random seed (first seed for trials)"
    )
    p.add_argument(
        "--config",
        type=Path,
        help="TOML file with [controller.*] / [scenario.*] ([robot.*] is allowed, for run)",
    )


def add_sim_camera(p: argparse.ArgumentParser) -> None:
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


def camera_overrides(args: argparse.Namespace, overrides: dict[str, Any]) -> dict[str, Any]:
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


def check_rendered(scenario) -> None:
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


def _add_source(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--source",
        metavar="X,Y",
        help="with --site: the simulated source [m] (needed when the site's search ends by "
        "the sensors' rule; default the known source)",
    )


def _add_sim(p: argparse.ArgumentParser) -> None:
    add_common(p)
    p.add_argument(
        "--site",
        type=Path,
        metavar="FILE",
        help="instead of --scenario, a site file's arena (osl_lite/sim/site_scenario.py)",
    )
    _add_source(p)
    add_sim_camera(p)
    p.add_argument("--start", type=bounded_int(0), default=0, help="index of the start pose")
    p.add_argument("--out", type=Path, default=Path("runs/sim"), help="folder for the log")
    add_record_options(p)


def cmd_sim(args: argparse.Namespace) -> int:
    from osl_lite.controller import Controller
    from osl_lite.outputs import check_destination, check_writable_dir
    from osl_lite.trials import controller_config_for, run_trial_logged

    config_file = read_config(args.config)
    check_method(args.method)
    overrides = camera_overrides(args, config_file.scenario)
    if args.site is not None:
        scenario, config = _site_scenario(args, overrides, config_file.controller)
    else:
        if args.source is not None:
            raise UsageError("--source goes with --site")
        scenario = find_scenario(args.scenario, overrides)
        config = controller_config_for(scenario, config_file.controller)
    check_rendered(scenario)
    check_start(args.start, scenario)
    Controller(config, args.method)  # a learned method's model checked before --out is made
    check_writable_dir(args.out, "--out")
    log_path = args.out / "steps.csv"
    for name in (log_path, args.out / "trajectory.png"):
        check_destination(name, "--out")
    args.out.mkdir(parents=True, exist_ok=True)
    hook = recorder(args, "sim", scenario, config, seed=args.seed, start=args.start)
    watch = None
    if hook is not None:
        if args.record:
            hook.open(args.out / "run.mcap", overwrite=True)
        watch = hook.watch
    try:
        result, report = run_trial_logged(
            scenario, args.method, config, args.seed, args.start, log_path, watch=watch
        )
    except BaseException:
        if hook is not None:
            hook.close(None, "stopped", "the simulation was interrupted", fault=True)
        raise
    if hook is not None:
        hook.close(None, result.outcome, f"search ended: {result.outcome}", fault=False)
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

    site = read_site(args.site)
    scenario = override(scenario_from_site(site, _sim_source(args, site)), overrides, "scenario.")
    baseline_adc = clean_air_adc_counts(scenario.sensors.mq3)
    return scenario, controller_config_for_site(site, controller_part, baseline_adc)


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


def _add_plume_stats(p: argparse.ArgumentParser) -> None:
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
        "--seeds", type=bounded_int(1, 1000), default=20, help="seeds 0..N-1 (default 20)"
    )
    p.add_argument(
        "--duration", type=float, default=200.0, help="simulated seconds per seed (default 200)"
    )
    p.add_argument("--json", type=Path, help="write the statistics here")
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")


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
            scenario = find_scenario(args.scenario, {})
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


def _add_emulate(p: argparse.ArgumentParser) -> None:
    add_robot_common(p)
    p.add_argument(
        "--seed", type=bounded_int(0), default=0, help="random seed of the emulated physics"
    )
    p.add_argument(
        "--corrupt-every",
        type=bounded_int(0),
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
    _add_source(p)
    p.add_argument(
        "--clean-air",
        action="store_true",
        help="the source closed, as for commissioning: no odour is released",
    )
    p.add_argument(
        "--mq3-warming",
        type=adc_counts,
        default=0.0,
        metavar="ADC",
        help="a warming MQ-3: its readings this many counts high at start, settling with a "
        "5-minute time constant (`osl-lite commission` refuses its baseline)",
    )


def cmd_emulate(args: argparse.Namespace) -> int:
    import signal
    import threading

    from osl_lite.emulator.robot import RobotEmulator

    _, scenario_part, _ = robot_overrides(args.config)
    if args.site is not None:
        from osl_lite.params import override
        from osl_lite.sim.site_scenario import scenario_from_site

        site = site_with_start(args, read_site(args.site))
        source = _sim_source(args, site)
        scenario = override(scenario_from_site(site, source), scenario_part, "scenario.")
        start_pose = site.start_pose
    else:
        if args.source is not None:
            raise UsageError("--source goes with --site")
        scenario = find_scenario(args.scenario or DEFAULT_ROBOT_SCENARIO, scenario_part)
        start_pose = robot_start(args, scenario)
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


def _add_replay(p: argparse.ArgumentParser) -> None:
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


def cmd_replay(args: argparse.Namespace) -> int:
    from osl_lite.outputs import check_writable_file, write_json_atomic

    try:
        from osl_lite.record.reader import NotARecording, read_recording
        from osl_lite.record.replay import jpeg_detector, replay
    except ImportError as exc:
        raise UsageError(f"replay needs the mcap reader ({exc}): pip install 'osl-lite[foxglove]'")
    if args.method is not None:
        check_method(args.method)
    overrides = read_config(args.config).controller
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


COMMANDS = {
    "sim": Command("one simulated search: its step log and trajectory picture", _add_sim, cmd_sim),
    "scenarios": Command("list the scenarios", None, cmd_scenarios),
    "methods": Command("list the methods", None, cmd_methods),
    "plume-stats": Command(
        "how patchy a plume is: mean and intermittency at probes", _add_plume_stats, cmd_plume_stats
    ),
    "emulate": Command(
        "an emulated robot (OpenCR, sensor board, laser) on ptys", _add_emulate, cmd_emulate
    ),
    "replay": Command(
        "a recorded run's sensor frames through a controller again", _add_replay, cmd_replay
    ),
}
