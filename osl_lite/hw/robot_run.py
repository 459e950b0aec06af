"""One search on the robot (or the emulator) through the serial code, and every way it ends.

    open ports -> RobotBackend.start() (ping, hello, torque on, velocity 0) -> READY=1
    -> run_loop (paced by the sensor board) -> ...
    -> always: hold signals, STOPPING=1, velocity 0 and torque off, step log flushed,
       the reason logged and written to run.json

Each run writes into its own folder, OUT/<UTC start time>/ (steps.csv, run.json), with
OUT/latest linking the newest (osl_lite/hw/run_records.py); --out is checked before any
port is opened. run.json is written atomically (osl_lite/outputs.py). A second signal
while the run stops is only logged: the exit status stays 143 / 130 and run.json and the
summary are always written.

| how it ends                 | outcome  | exit status |
|-----------------------------|----------|-------------|
| at the source / time limit  | found / timeout | 0    |
| SIGTERM / SIGINT            | stopped  | 143 / 130   |
| stale sensor, stale laser, stale windsonic, outside arena | fault | 1 |
| a device lost mid-run ("OpenCR on PORT disconnected") | fault | 1 |
| any other exception         | fault    | 1           |
| a device missing or wrong at start-up | StartError (one line) | 1 |

A camera (`camera`, `--camera SOURCE`, osl_lite/hw/camera.py) captures and detects in its
own thread from before start-up to the end; each frame's vision is its newest detection
not handed out yet, in search time. A camera that fails only ends vision, never the run;
run.json counts its frames captured, frames detected and detections, and its error.

The laser (`laser_url`, `--laser`) is optional: without it no scan reaches the controller.
So is a WindSonic wired to the Pi (`windsonic_url`, `--windsonic`): with it, its wind
replaces the board's.

`stop_motors(url)` is the service's ExecStopPost: velocity 0, torque off, nothing else.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from osl_lite.config import ControllerConfig
from osl_lite.controller import Controller
from osl_lite.hw.lds02.decoder import BAUD as LASER_BAUD
from osl_lite.hw.lds02.link import LaserSilent
from osl_lite.hw.opencr import control_table as opencr
from osl_lite.hw.opencr.dynamixel import StatusError
from osl_lite.hw.opencr.master import DxlMaster, DxlTimeout
from osl_lite.hw.params import RobotIoParams
from osl_lite.hw.robot_backend import OpenCrMismatch, RobotBackend
from osl_lite.hw.run_records import RunRecords
from osl_lite.hw.safety import EXIT_FAULT, SafetyStop, SignalGuard, StopRequested
from osl_lite.hw.sdnotify import Notifier
from osl_lite.hw.sensor_board import protocol as proto
from osl_lite.hw.sensor_board.link import BoardSilent
from osl_lite.hw.task import SearchTask
from osl_lite.hw.transport import DeviceDisconnected, DevicePort, open_port
from osl_lite.hw.windsonic.link import WindSonicSilent
from osl_lite.loop import run_loop
from osl_lite.outputs import write_json_atomic
from osl_lite.steplog import StepLog
from osl_lite.types import STOP, Pose, VisionSample

if TYPE_CHECKING:  # the camera brings OpenCV and onnxruntime: imported only with --camera
    from osl_lite.hw.camera import CameraVision

log = logging.getLogger("osl_lite.robot")

STEP_LOG = "steps.csv"  # in each run's folder, with run.json


class _CountedLog(StepLog):
    """The step log, counting its rows (the steps completed when a run is cut short)."""

    rows = 0

    def write(self, decision, step_us: float) -> None:
        super().write(decision, step_us)
        self.rows += 1


class StartError(RuntimeError):
    """A device is missing, silent or not what it should be; one line says which."""


@dataclass
class RunSummary:
    """How a robot run ended and what the links counted (written to run.json)."""

    outcome: str
    reason: str
    exit_code: int
    time_s: float = 0.0
    steps: int = 0
    samples: int = 0
    skipped_samples: int = 0
    bad_frames: int = 0
    bad_reasons: dict[str, int] = field(default_factory=dict)
    board_error_reports: int = 0
    dxl_transactions: int = 0
    dxl_timeouts: int = 0
    dxl_retries: int = 0
    motors_stopped: bool = False
    final_pose: tuple[float, float, float] | None = None
    log_path: str = ""  # the step log, RUN_DIR/steps.csv ("" when the run never started)
    run_dir: str = ""  # this run's folder under --out (osl_lite/hw/run_records.py)
    laser_scans: int = 0  # whole revolutions decoded (0 without --laser)
    laser_bad_packets: int = 0
    laser_bad_reasons: dict[str, int] = field(default_factory=dict)
    windsonic_good_lines: int = 0  # good lines from a WindSonic on its own port (--windsonic)
    windsonic_bad_lines: int = 0
    windsonic_bad_reasons: dict[str, int] = field(default_factory=dict)
    camera_frames_captured: int = 0  # frames read from --camera (0 without one)
    camera_frames_detected: int = 0  # frames the detector ran on (every detect_every-th)
    camera_detections: int = 0  # boxes those frames gave, every class
    camera_frames_refused: int = 0  # frames the detector could not read
    camera_error: str = ""  # why the camera stopped ("" while it ran to the end)


def run_robot(
    opencr_url: str,
    sensors_url: str,
    task: SearchTask,
    method: str,
    config: ControllerConfig,
    start_pose: Pose,
    out_dir: Path,
    io_params: RobotIoParams | None = None,
    notifier: Notifier | None = None,
    controller: Controller | None = None,
    vision: Callable[[], VisionSample | None] | None = None,
    time_limit_s: float | None = None,
    laser_url: str | None = None,
    windsonic_url: str | None = None,
    clock: Callable[[], float] = time.monotonic,
    camera: CameraVision | None = None,
) -> RunSummary:
    """One search; always leaves the motors stopped. StartError when a device is wrong.

    `task` is the search as the robot sees it (the site's, osl_lite/site.py
    `Site.search_task`; SearchTask.from_scenario in the emulator's tests); `time_limit_s`,
    when given, replaces its time limit. `clock` [s] times the search, the devices' stale
    limits and the heartbeat: the emulator's SimulatedClock in tests, else monotonic.
    `camera`, when given (and `vision` is not), is started here and stopped at the end.
    The controller is built first: a learned method's model that is missing or breaks
    its contract is a ContractError before any port is opened."""
    io_params = io_params or RobotIoParams()
    notifier = notifier or Notifier()
    records = RunRecords(out_dir, io_params.records.keep_runs)
    records.check()  # OutputError before any port is opened; nothing is created
    # a learned method's model is loaded and checked here, so a missing or wrong one is
    # refused (ContractError, one line) before any port is opened or the camera started
    controller = controller or Controller(config, method)
    if time_limit_s is not None:
        task = dataclasses.replace(task, time_limit_s=time_limit_s)
    ports: list[DevicePort] = []
    # Held from the first port to the last byte of run.json: a second signal while the
    # run stops is only logged, and once a signal stopped the run both signals stay
    # ignored after the guard (SignalGuard), so nothing kills the process before its
    # summary is printed or changes its exit status.
    backend: RobotBackend | None = None
    if camera is not None and vision is None:
        camera.start()

        def vision() -> VisionSample | None:
            return camera.take(backend.t0_s if backend is not None else clock())

    with SignalGuard() as guard:
        try:
            ports.append(open_port(opencr_url, device="OpenCR"))
            ports.append(open_port(sensors_url, baud=proto.BAUD, device="sensor board"))
            laser_port = windsonic_port = None
            if laser_url is not None:
                laser_port = open_port(laser_url, baud=LASER_BAUD, device="laser")
                ports.append(laser_port)
            if windsonic_url is not None:
                ws = io_params.windsonic
                windsonic_port = open_port(
                    windsonic_url, baud=ws.baud, framing=ws.framing, device="WindSonic"
                )
                ports.append(windsonic_port)
            backend = RobotBackend(
                ports[0],
                ports[1],
                start_pose,
                task,
                io_params,
                notifier,
                vision,
                clock=clock,
                laser_port=laser_port,
                windsonic_port=windsonic_port,
            )
            summary = _search(backend, controller, notifier, records, guard)
        except StopRequested as exc:  # a signal while the ports were being opened
            guard.hold()
            summary = RunSummary("stopped", exc.reason, exc.exit_code)
            _log_summary(summary)
        finally:
            guard.hold()
            for port in ports:
                port.close()
            if camera is not None:
                camera.stop()
        if camera is not None:
            for key, value in camera.counters().items():
                setattr(summary, key, value)
        run_dir = Path(summary.run_dir) if summary.run_dir else records.new_run()
        summary.run_dir = str(run_dir)
        write_json_atomic(run_dir / "run.json", dataclasses.asdict(summary))
    return summary


def _search(
    backend: RobotBackend,
    controller: Controller,
    notifier: Notifier,
    records: RunRecords,
    guard: SignalGuard,
) -> RunSummary:
    step_log: _CountedLog | None = None
    run_dir: Path | None = None
    try:
        _start(backend)
        run_dir = records.new_run()
        step_log = _CountedLog(run_dir / STEP_LOG)
        notifier.ready("searching")
        backend.pending_stop = guard.raise_pending
        report = run_loop(controller, backend, log=step_log, realtime=False)
        summary = RunSummary(
            report.outcome, f"search ended: {report.outcome}", 0, steps=report.steps
        )
    except StartError:
        guard.hold()
        if backend.torque_touched:
            backend.stop()
        raise
    except SafetyStop as exc:  # a signal, a stale device, a lost one, a wrong pose
        summary = _stop_summary(exc, guard.stop_requested or backend.fault)
    except Exception as exc:  # the robot stops whatever went wrong
        log.exception("exception in the control loop")
        summary = _exception_summary(exc, guard.stop_requested or backend.fault)
    guard.hold()  # from here on a signal cannot interrupt the stop
    if step_log is not None:
        step_log.close()
        if summary.outcome in ("stopped", "fault"):
            summary.steps = step_log.rows  # the steps completed before the cut
    if run_dir is not None:
        summary.run_dir = str(run_dir)
        summary.log_path = str(run_dir / STEP_LOG)
    notifier.stopping(summary.reason)
    summary.motors_stopped = backend.stop()
    _fill_counters(summary, backend)
    _log_summary(summary)
    return summary


def _log_summary(summary: RunSummary) -> None:
    level = logging.INFO if summary.exit_code == 0 else logging.ERROR
    log.log(
        level,
        "stopped (%s): %s; motors %s",
        summary.outcome,
        summary.reason,
        "stopped" if summary.motors_stopped else "NOT CONFIRMED STOPPED",
    )


def _outcome_of(stop: SafetyStop) -> str:
    return "stopped" if isinstance(stop, StopRequested) else "fault"


def _stop_summary(exc: SafetyStop, first: SafetyStop | None) -> RunSummary:
    """A safety stop; when another came first (a signal, then the loop's own STOP failing
    on a lost OpenCR), that first cause leads the reason."""
    if first is None or first is exc:
        return RunSummary(_outcome_of(exc), exc.reason, exc.exit_code)
    return RunSummary(_outcome_of(first), f"{first.reason} (then {exc.reason})", first.exit_code)


def _exception_summary(exc: Exception, first: SafetyStop | None) -> RunSummary:
    """An exception in the loop; when it came while a stop was already on its way out
    (the loop's own STOP failing, say), that first cause leads the reason."""
    text = f"{type(exc).__name__}: {exc}"
    if first is None:
        return RunSummary("fault", f"exception: {text}", EXIT_FAULT)
    return RunSummary(_outcome_of(first), f"{first.reason} (then {text})", first.exit_code)


def _start(backend: RobotBackend) -> None:
    """backend.start(), a missing or wrong device as a one-line StartError."""
    try:
        backend.start()
    except (DxlTimeout, StatusError, OpenCrMismatch) as exc:
        raise StartError(f"OpenCR: {exc}") from None
    except (
        BoardSilent,
        proto.SchemaMismatchError,
        LaserSilent,
        WindSonicSilent,
        DeviceDisconnected,
    ) as exc:
        raise StartError(str(exc)) from None


def _fill_counters(summary: RunSummary, backend: RobotBackend) -> None:
    frame = backend.frame
    board, master = backend.board, backend.master
    summary.time_s = round(frame.t_s, 3) if frame is not None else 0.0
    summary.samples = board.samples
    summary.skipped_samples = board.skipped_samples
    summary.bad_frames = board.bad_frames
    summary.bad_reasons = dict(board.decoder.bad_reasons)
    summary.board_error_reports = board.error_reports
    summary.dxl_transactions = master.transactions
    summary.dxl_timeouts = master.timeouts
    summary.dxl_retries = master.retried
    if backend.laser is not None:
        decoder = backend.laser.decoder
        summary.laser_scans = decoder.scans
        summary.laser_bad_packets = decoder.bad_packets
        summary.laser_bad_reasons = dict(decoder.bad_reasons)
    if backend.windsonic is not None:
        reader = backend.windsonic.reader
        summary.windsonic_good_lines = reader.good_lines
        summary.windsonic_bad_lines = reader.bad_lines
        summary.windsonic_bad_reasons = dict(reader.bad_reasons)
    pose = backend.odometry.pose
    summary.final_pose = (round(pose.x_m, 3), round(pose.y_m, 3), round(pose.yaw_rad, 3))


def stop_motors(opencr_url: str, io_params: RobotIoParams | None = None) -> list[str]:
    """Velocity zero, then torque off; the failures, one line each (empty = both done)."""
    p = (io_params or RobotIoParams()).opencr
    port = open_port(opencr_url, device="OpenCR")
    failures: list[str] = []
    try:
        master = DxlMaster(port, p.reply_timeout_s, p.retries)
        for what, packet in (
            ("velocity zero", opencr.velocity_packet(STOP, p.dxl_id)),
            ("torque off", opencr.torque_packet(False, p.dxl_id)),
        ):
            try:
                master.send(packet, p.dxl_id)
            except (DxlTimeout, StatusError) as exc:
                failures.append(f"{what}: {exc}")
    finally:
        port.close()
    return failures


def summary_line(summary: RunSummary) -> str:
    return (
        f"{summary.outcome} ({summary.reason}) after {summary.time_s:.1f} s, "
        f"{summary.steps} steps, {summary.samples} samples, {summary.bad_frames} bad frames, "
        f"motors {'stopped' if summary.motors_stopped else 'NOT confirmed stopped'}"
    )
