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
| any of the above but a signal, the motors confirmed stopped, and a record (the run's folder, steps.csv, run.json) not written whole: a full or failing disk | as above | 3 |

The stop path never raises: the motors are stopped first, then each record is written
best-effort, each failure one line in the log (and in run.json's `record_errors` when
run.json itself could be written, else a line saying why it was not).

A camera (`camera`, `--camera SOURCE`, osl_lite/hw/camera.py) captures and detects in its
own thread from before start-up to the end; each frame's vision is its newest detection
not handed out yet, in search time. A camera that fails only ends vision, never the run;
run.json counts its frames captured, frames detected and detections, and its error.

The laser (`laser_url`, `--laser`) is optional: without it no scan reaches the controller.
So is a WindSonic wired to the Pi (`windsonic_url`, `--windsonic`): with it, its wind
replaces the board's.

A `hook` (`--record`, `--foxglove`: osl_lite/record/recorder.py) watches the search:
`hook.start(run_dir, controller, origin_s)` once the run's folder exists returns the
controller the loop steps, and `hook.finish(summary)` is told how it ended, after the
motors are stopped. Without one nothing of it is imported.

`stop_motors(url)` is the service's ExecStopPost: velocity 0, torque off, nothing else.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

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
from osl_lite.outputs import write_text_atomic
from osl_lite.steplog import StepLog
from osl_lite.types import STOP, Pose, VisionSample

if TYPE_CHECKING:  # the camera brings OpenCV and onnxruntime: imported only with --camera
    from osl_lite.hw.camera import CameraVision

log = logging.getLogger("osl_lite.robot")

STEP_LOG = "steps.csv"  # in each run's folder, with run.json


EXIT_RECORD_INCOMPLETE = 3  # the motors stopped (confirmed), a record could not be written
STOP_RETRY_S = 3.0  # [s] a stop the OpenCR did not acknowledge is tried again this long
STOP_RETRY_PERIOD_S = 0.25  # [s] between those tries
_DEVICE_ERRORS = (DxlTimeout, StatusError)  # a device's failure to answer: one line, no trace


def _reason(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return f"{type(exc).__name__}: {exc}"


class _CountedLog(StepLog):
    """The step log, counting its rows (the steps completed when a run is cut short).

    It never raises once open: a write or a flush that fails (a full disk) is logged in
    one line, kept in `error`, and the rows after it are dropped; the search goes on."""

    rows = 0
    error = ""

    def __init__(self, path: Path) -> None:
        try:
            super().__init__(path)
        except OSError:
            handle = getattr(self, "_file", None)
            if handle is not None:  # opened, its header not flushed: dropped quietly
                with contextlib.suppress(OSError):
                    handle.close()
            raise

    def write(self, decision, step_us: float) -> None:
        if self.error:
            return
        # counted first: a signal that lands between the two leaves the count one ahead
        # of the rows (the step it cut), never one behind
        self.rows += 1
        try:
            super().write(decision, step_us)
        except OSError as exc:
            self.rows -= 1
            self._fail(f"{self.path}: rows after {self.rows} not written: {_reason(exc)}")

    def close(self) -> None:
        try:
            super().close()
        except OSError as exc:
            self._fail(f"{self.path}: its last rows not written: {_reason(exc)}")

    def _fail(self, reason: str) -> None:
        if not self.error:
            self.error = reason
            log.error("step log: %s; the record of this run is incomplete", reason)
        try:
            self._file.close()
        except OSError:
            pass  # the buffer is dropped with the file; the error above says so


class RunHook(Protocol):
    """What watches a run (module docstring): osl_lite/record/recorder.Recorder."""

    def start(self, run_dir: Path, controller: Controller, origin_s: float) -> Any: ...

    def finish(self, summary: RunSummary) -> None: ...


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
    overruns: int = 0  # steps whose controller step (and its recording) took over a period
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
    record_errors: list[str] = field(default_factory=list)  # what of the record is missing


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
    hook: RunHook | None = None,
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
            summary = _search(backend, controller, notifier, records, guard, hook)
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
        _write_run_json(summary, records)
    return summary


def _incomplete(summary: RunSummary, error: str) -> None:
    """A record that could not be written: kept, and the exit status says so (3) unless
    a signal's (130 / 143: the stop was asked for) or the motors are not confirmed."""
    summary.record_errors.append(error)
    if summary.exit_code in (0, EXIT_FAULT) and summary.motors_stopped:
        summary.exit_code = EXIT_RECORD_INCOMPLETE


def _write_run_json(summary: RunSummary, records: RunRecords) -> None:
    """run.json in the run's folder (made now if the run never started); never raises:
    a failure is one line in the log and exit status 3."""
    try:
        run_dir = Path(summary.run_dir) if summary.run_dir else records.new_run()
    except Exception as exc:
        _incomplete(summary, f"no run folder under {records.out_dir}: {_reason(exc)}")
        log.error("run.json not written: no run folder under %s: %s", records.out_dir, _reason(exc))
        return
    summary.run_dir = str(run_dir)
    path = run_dir / "run.json"
    try:
        text = json.dumps(dataclasses.asdict(summary), indent=2) + "\n"
    except (TypeError, ValueError) as exc:  # a counter that is not JSON: a bug, said so
        _incomplete(summary, f"{path}: {_reason(exc)}")
        log.error("run.json not written: %s", _reason(exc))
        return
    try:
        write_text_atomic(path, text)
    except Exception as exc:  # a full disk, a read-only remount, a folder removed
        _incomplete(summary, f"{path}: {_reason(exc)}")
        log.error("run.json not written: %s: %s", path, _reason(exc))


def _search(
    backend: RobotBackend,
    controller: Controller,
    notifier: Notifier,
    records: RunRecords,
    guard: SignalGuard,
    hook: RunHook | None = None,
) -> RunSummary:
    step_log: _CountedLog | None = None
    run_dir: Path | None = None
    record_errors: list[str] = []
    try:
        _start(backend)
        run_dir, step_log = _open_records(records, record_errors)
        if hook is not None and run_dir is not None:
            controller = hook.start(run_dir, controller, backend.t0_s)
        notifier.ready("searching")
        backend.pending_stop = guard.raise_pending
        report = run_loop(controller, backend, log=step_log, realtime=False)
        summary = RunSummary(
            report.outcome,
            f"search ended: {report.outcome}",
            0,
            steps=report.steps,
            overruns=report.overruns,
        )
    except StartError:
        guard.hold()
        if backend.torque_touched:
            backend.stop()
        raise
    except SafetyStop as exc:  # a signal, a stale device, a lost one, a wrong pose
        summary = _stop_summary(exc, guard.stop_requested or backend.fault)
    except Exception as exc:  # the robot stops whatever went wrong
        if isinstance(exc, _DEVICE_ERRORS):  # a device that did not answer: one line
            log.error("control loop: %s: %s", type(exc).__name__, exc)
        else:  # a bug: its traceback is what finds it
            log.exception("exception in the control loop")
        summary = _exception_summary(exc, guard.stop_requested or backend.fault)
    guard.hold()  # from here on a signal cannot interrupt the stop
    # the motors first; then the records, each best-effort (a full disk is one line)
    summary.motors_stopped = _stop_motors(backend)
    _best_effort("notify systemd", lambda: notifier.stopping(summary.reason))
    if step_log is not None:
        step_log.close()  # never raises: a failure is kept in step_log.error
        if summary.outcome in ("stopped", "fault"):
            summary.steps = step_log.rows  # the steps completed before the cut
        if step_log.error:
            record_errors.append(step_log.error)
    if run_dir is not None:
        summary.run_dir = str(run_dir)
        summary.log_path = str(run_dir / STEP_LOG)
    _best_effort("count the links", lambda: _fill_counters(summary, backend))
    if hook is not None:
        _best_effort("finish the recording", lambda: hook.finish(summary))
    for error in record_errors:
        _incomplete(summary, error)
    _log_summary(summary)
    return summary


def _stop_motors(backend: RobotBackend) -> bool:
    """backend.stop(); when the OpenCR is there but did not answer (a timeout, not a lost
    port: a stalled link, a board busy for a moment), tried again every
    STOP_RETRY_PERIOD_S for up to STOP_RETRY_S, the retries' own failures not logged, and
    one line saying how it ended. True once velocity zero and torque off are confirmed."""
    timeouts = backend.master.timeouts
    if backend.stop():
        return True
    if backend.master.timeouts == timeouts:  # the port is gone: nothing more reaches it
        return False
    began_s, tries = time.monotonic(), 1
    log.disabled = True  # the retries' "not acknowledged" lines: the first said it
    try:
        while time.monotonic() - began_s < STOP_RETRY_S:
            time.sleep(STOP_RETRY_PERIOD_S)
            tries += 1
            if backend.stop():
                break
        else:
            tries = -tries
    finally:
        log.disabled = False
    if tries > 0:
        log.warning(
            "stop: confirmed on try %d, %.1f s after the first", tries, time.monotonic() - began_s
        )
        return True
    log.error(
        "stop: not acknowledged in %d tries over %.1f s; the firmware stops the motors %.1f s "
        "after the last heartbeat",
        -tries,
        STOP_RETRY_S,
        opencr.HEARTBEAT_TIMEOUT_S,
    )
    return False


def _open_records(records: RunRecords, errors: list[str]) -> tuple[Path | None, _CountedLog | None]:
    """The run's folder and its step log; a failure (a full disk) is one line in the log
    and in `errors`, and the search runs without that record."""
    try:
        run_dir = records.new_run()
    except OSError as exc:
        errors.append(f"no run folder under {records.out_dir}: {_reason(exc)}")
        log.error("run record: %s; the search goes on without it", errors[-1])
        return None, None
    try:
        return run_dir, _CountedLog(run_dir / STEP_LOG)
    except OSError as exc:
        errors.append(f"{run_dir / STEP_LOG}: not written: {_reason(exc)}")
        log.error("step log: %s; the search goes on without it", errors[-1])
        return run_dir, None


def _best_effort(what: str, action: Callable[[], object]) -> None:
    """Run one step of the stop path that is not the motors; a failure is one line."""
    try:
        action()
    except Exception as exc:
        log.error("stopping: could not %s: %s", what, _reason(exc))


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
