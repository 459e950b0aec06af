"""Every way a robot run stops, proven against the emulator: motors zero, torque off,
the reason logged, the step log flushed."""

import dataclasses
import json
import logging
import math
import os
import re
import signal
import socket
import struct
import subprocess
import threading
import time

import pytest
from emulator_harness import (
    NEAR_SOURCE,
    OSL_LITE,
    ROOT,
    SCENARIO,
    HookedController,
    motors_stopped,
    running_emulator,
    search,
    stale_age_s,
    wait_for,
    wait_sim_s,
)

from osl_lite.geometry import Polygon
from osl_lite.hw import robot_run
from osl_lite.hw.opencr import control_table as opencr
from osl_lite.hw.opencr import dynamixel as dxl
from osl_lite.hw.params import RobotIoParams, SafetyParams
from osl_lite.hw.robot_run import StartError
from osl_lite.hw.safety import OutsideArena, SignalGuard, StopRequested, check_pose_in_arena
from osl_lite.hw.sdnotify import Notifier
from osl_lite.hw.task import SearchTask
from osl_lite.steplog import read_log
from osl_lite.types import STOP, Command, Pose

FAR_START = SCENARIO.starts[4]  # (-1.8, 0.7): nowhere near the source, nothing found soon


def log_rows(path) -> list[dict]:
    text = path.read_text()
    assert text.endswith("\n"), "the step log was not flushed to its last row"
    return read_log(path)


def start_run(emulator, out, *extra: str) -> subprocess.Popen:
    """`osl-lite run` from start 4 against the emulator, in its own process."""
    argv = ["run", "--opencr", emulator.paths[0], "--sensors", emulator.paths[1]]
    argv += ["--start", "4", "--camera", "none", "--out", str(out), *extra]
    return subprocess.Popen(
        OSL_LITE + argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


@pytest.mark.realtime
def test_smoke_two_signals_stop_the_osl_lite_run_process(tmp_path):
    """The one wall-clock check of the stop path (a separate process cannot share the
    simulated clock): `osl-lite run` against a real-time emulator, SIGTERM and then SIGINT
    2 ms later: exit 143 with the reason, the summary line, run.json and the step log
    written, no traceback. The margins are wide (20 s to start, 60 s to stop); every
    other stop is proven on simulated time below."""
    out = tmp_path / "run"
    with running_emulator(start_pose=FAR_START, realtime=True) as emulator:
        proc = start_run(emulator, out)
        try:
            wait_for(lambda: emulator.velocity_command()[0] > 0, 20, "the robot to drive")
            wait_for(lambda: emulator.velocity_writes > 8, 20, "a few steps")
            assert emulator.torque_enabled()
            proc.send_signal(signal.SIGTERM)
            time.sleep(0.002)
            proc.send_signal(signal.SIGINT)
            out_text, err = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
        assert motors_stopped(emulator)
    assert proc.returncode == 143, err
    assert "Traceback" not in err
    assert "stopped (stopped): SIGTERM received; motors stopped" in err
    assert out_text.startswith("stopped ("), "the summary line was not printed"
    summary = json.loads((out / "latest" / "run.json").read_text())
    assert summary["outcome"] == "stopped" and summary["motors_stopped"] is True
    assert summary["exit_code"] == 143 and summary["reason"] == "SIGTERM received"
    rows = log_rows(out / "latest" / "steps.csv")
    # every completed step is in the log (the one the signal cut may be missing); the
    # emulator's > 8 velocity writes include some that are no logged step (the start's
    # velocity zero, the stop's), so the row count is checked loosely
    assert summary["steps"] - 1 <= len(rows) <= summary["steps"] and len(rows) >= 5


def is_write_of(packet, address: int, value: bytes) -> bool:
    """A WRITE instruction of `value` at `address` of the control table."""
    return (
        packet.instruction == dxl.INST_WRITE
        and packet.params[:2] == struct.pack("<H", address)
        and packet.params[2:] == value
    )


# where the second signal lands: in the first one's wake (still inside the step), while
# the stop writes velocity zero, while it turns torque off, while run.json is written
SECOND_SIGNAL_AT = ("at-once", "velocity-zero", "torque-off", "run-json")


@pytest.mark.parametrize("second_at", SECOND_SIGNAL_AT)
@pytest.mark.parametrize(
    "first, second, code",
    [(signal.SIGTERM, signal.SIGINT, 143), (signal.SIGINT, signal.SIGTERM, 130)],
)
def test_a_second_signal_during_the_stop_never_cuts_the_record_short(
    tmp_path, monkeypatch, caplog, first, second, code, second_at
):
    """On simulated time, in this process: the first signal at step 3, the second at each
    point of the stop path in turn (sent by the emulated OpenCR as the stop's packet
    arrives, so it lands while the host waits for the reply). The run stops with the
    first's reason and exit status, the second is only logged, the motors stop, the step
    log and run.json are whole."""
    sent: list[str] = []

    def send(signum):
        sent.append(signal.Signals(signum).name)
        os.kill(os.getpid(), signum)

    def hook(step):
        if step == 3:
            try:
                send(first)
                time.sleep(5.0)  # the handler raises here, at once
            finally:
                if second_at == "at-once":
                    send(second)

    stop_packets = {
        "velocity-zero": (opencr.ADDR_CMD_VELOCITY, opencr.velocity_bytes(STOP)),
        "torque-off": (opencr.ADDR_TORQUE_ENABLE, b"\x00"),
    }
    write_text = robot_run.write_text_atomic

    def write_text_after_a_signal(path, text):
        if second_at == "run-json" and path.name == "run.json":
            send(second)
        write_text(path, text)

    monkeypatch.setattr(robot_run, "write_text_atomic", write_text_after_a_signal)
    caplog.set_level(logging.INFO, logger="osl_lite.robot")
    with running_emulator(start_pose=FAR_START) as emulator:
        handle = emulator.slave.handle

        def handle_and_signal(packet, now_s):
            stopping = len(sent) == 1 and second_at in stop_packets
            if stopping and is_write_of(packet, *stop_packets[second_at]):
                send(second)  # before the reply: the host is waiting for it
            return handle(packet, now_s)

        emulator.slave.handle = handle_and_signal
        summary = search(
            emulator, tmp_path / "run", start_pose=FAR_START, controller=HookedController(hook)
        )
        assert motors_stopped(emulator)
    first_name, second_name = signal.Signals(first).name, signal.Signals(second).name
    assert sent == [first_name, second_name]
    assert (summary.outcome, summary.exit_code, summary.motors_stopped) == ("stopped", code, True)
    assert summary.reason == f"{first_name} received"
    assert f"{second_name} received while stopping: the stop goes on" in caplog.text
    assert f"stopped (stopped): {first_name} received; motors stopped" in caplog.text
    record = json.loads((tmp_path / "run" / "latest" / "run.json").read_text())
    assert record["outcome"] == "stopped" and record["exit_code"] == code
    assert record["reason"] == summary.reason and record["steps"] == summary.steps == 3
    assert len(log_rows(tmp_path / "run" / "latest" / "steps.csv")) == 3


@pytest.mark.realtime
def test_a_device_that_disappears_mid_run_is_named_in_one_line(tmp_path):
    """The emulator killed mid-run: "<device> on <port> disconnected", in run.json and
    on stderr, with no traceback; exit status 1 (a fault: the service restarts)."""
    emulate = subprocess.Popen(
        OSL_LITE + ["emulate", "--start", "4"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    out = tmp_path / "run"
    run = None
    try:
        paths = dict(emulate.stdout.readline().strip().split(": ") for _ in range(2))
        argv = ["run", "--opencr", paths["opencr"], "--sensors", paths["sensors"]]
        argv += ["--start", "4", "--camera", "none", "--out", str(out)]
        run = subprocess.Popen(
            OSL_LITE + argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        steps = out / "latest" / "steps.csv"
        wait_for(
            lambda: steps.exists() and len(steps.read_text().splitlines()) > 3, 20, "a few steps"
        )
        emulate.kill()
        _, err = run.communicate(timeout=15)
    finally:
        for proc in (emulate, run):
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.communicate()
    assert run.returncode == 1, err
    assert "Traceback" not in err, err
    reason = json.loads((out / "latest" / "run.json").read_text())["reason"]
    ports = f"({paths['sensors']}|{paths['opencr']})"
    assert re.match(rf"(sensor board|OpenCR) on {ports} disconnected", reason), reason
    last = err.strip().splitlines()[-1]
    assert f"stopped (fault): {reason}; motors NOT CONFIRMED STOPPED" in last
    assert len(err.strip().splitlines()) <= 4, err  # the reason, the stop's, no more


class NotifyListener:
    """systemd's side: (arrival time, message) for each datagram, read by a thread."""

    def __init__(self, path: str) -> None:
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.sock.bind(path)
        self.sock.settimeout(0.05)
        self.messages: list[tuple[float, str]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._collect, daemon=True)
        self._thread.start()

    def _collect(self) -> None:
        while not self._stop.is_set():
            try:
                self.messages.append((time.monotonic(), self.sock.recv(4096).decode()))
            except TimeoutError:
                pass

    def close(self) -> list[tuple[float, str]]:
        self._stop.set()
        self._thread.join(timeout=2)
        self.sock.close()
        return self.messages


@dataclasses.dataclass(frozen=True)
class PausedDevice:
    """One streaming device for the stale tests: how to silence it, what must stop."""

    pause: str  # the emulator's switch
    options: dict  # running_emulator's and search()'s device option
    limit: str  # SafetyParams field of its stale limit
    reason: str  # the start of the stop's reason
    silent_start: str  # the StartError when it is silent from the start ("" = none)
    start_limit: str  # SafetyParams field of its start-up timeout


PAUSED_DEVICES = {
    "board": PausedDevice(
        "pause_sensors", {}, "stale_sensor_s", "no sensor-board sample for ", "", ""
    ),
    "laser": PausedDevice(
        "pause_laser",
        {"laser": True},
        "stale_laser_s",
        "no laser revolution for ",
        "laser: no LDS-02 revolution within 0.5 s",
        "laser_start_timeout_s",
    ),
    "windsonic": PausedDevice(
        "pause_windsonic",
        {"windsonic": True},
        "stale_windsonic_s",
        "no good WindSonic line for ",
        "windsonic: no good line within 0.5 s",
        "windsonic_start_timeout_s",
    ),
}


@pytest.mark.parametrize("name", list(PAUSED_DEVICES))
def test_a_paused_device_stops_the_motors_and_the_watchdog(tmp_path, name):
    """Each streaming device silenced at step 10: the run stops on its stale limit
    (simulated seconds), the motors zero, and systemd's watchdog got one ping per healthy
    frame and none while the device was silent."""
    device = PAUSED_DEVICES[name]
    limit_s = 0.5
    params = RobotIoParams(safety=SafetyParams(**{device.limit: limit_s}))
    listener = NotifyListener(str(tmp_path / "notify"))
    emulator_options = {"windsonic": True} if name == "windsonic" else {}
    try:
        with running_emulator(start_pose=FAR_START, **emulator_options) as emulator:
            notifier = Notifier(
                environ={"NOTIFY_SOCKET": str(tmp_path / "notify"), "WATCHDOG_USEC": "100000"},
                clock=emulator.clock,
            )

            def hook(step):
                if step == 10:
                    setattr(emulator, device.pause, True)

            summary = search(
                emulator,
                tmp_path / "run",
                controller=HookedController(hook),
                start_pose=FAR_START,
                notifier=notifier,
                io_params=params,
                time_limit_s=10.0,
                **device.options,
            )
            assert motors_stopped(emulator)
    finally:
        messages = listener.close()
    assert (summary.outcome, summary.exit_code, summary.motors_stopped) == ("fault", 1, True)
    assert summary.reason.startswith(device.reason)
    assert f"limit {device.limit} = {limit_s} s" in summary.reason
    # the limit, give or take the control period in which the last value came
    assert limit_s <= stale_age_s(summary.reason) < limit_s + 0.15
    rows = log_rows(tmp_path / "run" / "latest" / "steps.csv")
    # every step up to the pause, and those of the values already on their way (a laser
    # revolution takes 0.2 s, a WindSonic line 0.25 s), but not a step past the limit
    assert 11 <= len(rows) == summary.steps <= 11 + round(limit_s / 0.1)
    # one ping per healthy frame after the first (the watchdog's 0.05 s < a step), none
    # while the device is silent; STOPPING last, with the reason
    pings = [m for _, m in messages if m == "WATCHDOG=1"]
    assert len(pings) == len(rows) - 1
    assert messages[-1][1].startswith(f"STOPPING=1\nSTATUS={device.reason}")


@pytest.mark.parametrize("name", [n for n, d in PAUSED_DEVICES.items() if d.silent_start])
def test_a_device_silent_from_the_start_is_a_one_line_start_error_before_torque(tmp_path, name):
    device = PAUSED_DEVICES[name]
    params = RobotIoParams(safety=SafetyParams(**{device.start_limit: 0.5}))
    emulator_options = {"windsonic": True} if name == "windsonic" else {}
    with running_emulator(start_pose=FAR_START, **emulator_options) as emulator:
        setattr(emulator, device.pause, True)
        with pytest.raises(StartError, match=device.silent_start):
            search(emulator, tmp_path, start_pose=FAR_START, io_params=params, **device.options)
        assert not emulator.torque_enabled()


def test_a_pose_outside_the_arena_stops_the_motors(tmp_path):
    # the run is told a wrong start pose near the east wall; the robot drives forward
    told = Pose(3.5, -0.5, 0.0)
    params = RobotIoParams(safety=SafetyParams(arena_margin_m=0.1))
    with running_emulator(start_pose=NEAR_SOURCE) as emulator:
        summary = search(
            emulator,
            tmp_path / "run",
            start_pose=told,
            io_params=params,
            controller=HookedController(lambda step: Command(0.2, 0.0)),
        )
        assert motors_stopped(emulator)
    assert (summary.outcome, summary.exit_code, summary.motors_stopped) == ("fault", 1, True)
    assert "is outside the arena by 0.1" in summary.reason and "x -4.4..3.8" in summary.reason
    x_m = summary.final_pose[0]
    assert 3.9 <= x_m < 3.95  # stopped on the first step past wall + margin (0.02 m/step)
    assert len(log_rows(tmp_path / "run" / "latest" / "steps.csv")) == summary.steps


def test_an_exception_in_the_loop_stops_the_motors(tmp_path):
    def hook(step):
        if step == 8:
            raise RuntimeError("injected fault")

    with running_emulator(start_pose=FAR_START) as emulator:
        summary = search(
            emulator, tmp_path / "run", start_pose=FAR_START, controller=HookedController(hook)
        )
        assert motors_stopped(emulator)
    assert (summary.outcome, summary.exit_code) == ("fault", 1)
    assert summary.reason == "exception: RuntimeError: injected fault"
    assert summary.steps == 8 and len(log_rows(tmp_path / "run" / "latest" / "steps.csv")) == 8
    assert (
        json.loads((tmp_path / "run" / "latest" / "run.json").read_text())["reason"]
        == summary.reason
    )


def test_a_lost_opencr_link_is_a_fault_and_the_firmware_heartbeat_stops_the_robot(tmp_path):
    with running_emulator(start_pose=FAR_START) as emulator:

        def hook(step):
            if step == 8:
                emulator.slave.dxl_id = 99  # the OpenCR falls silent for id 200

        summary = search(
            emulator, tmp_path / "run", start_pose=FAR_START, controller=HookedController(hook)
        )
        assert summary.outcome == "fault" and "DxlTimeout" in summary.reason
        assert summary.motors_stopped is False  # nothing acknowledged: said, not hidden
        assert emulator.velocity_command()[0] > 0  # the last command is still in the table
        wait_sim_s(emulator, 0.6)  # no heartbeat since the link went: the dead-man rule
        assert emulator.slave.command(emulator.clock()) == STOP


def test_a_stale_sensor_stays_the_reason_when_the_stop_itself_then_fails(tmp_path):
    params = RobotIoParams(safety=SafetyParams(stale_sensor_s=1.0))
    with running_emulator(start_pose=FAR_START) as emulator:

        def silence_opencr_after(paused_s):
            def after_tick(now_s):
                if now_s >= paused_s + 0.3:
                    emulator.slave.dxl_id = 99

            return after_tick

        def hook(step):
            if step == 8:
                emulator.pause_sensors = True  # stale 1 s from now ...
                # ... the OpenCR gone 0.3 s (simulated) before that
                emulator.after_tick = silence_opencr_after(emulator.clock())

        summary = search(
            emulator,
            tmp_path / "run",
            start_pose=FAR_START,
            io_params=params,
            controller=HookedController(hook),
        )
    assert (summary.outcome, summary.exit_code, summary.motors_stopped) == ("fault", 1, False)
    assert summary.reason.startswith("no sensor-board sample for ")
    assert 1.0 <= stale_age_s(summary.reason) < 1.15
    assert "(then DxlTimeout: no status packet from id 200" in summary.reason


def test_malformed_frames_are_counted_and_skipped_never_fatal(tmp_path):
    with running_emulator(start_pose=FAR_START, corrupt_every=2) as emulator:
        summary = search(emulator, tmp_path / "run", start_pose=FAR_START, time_limit_s=4.0)
        corrupted = emulator.samples_sent // 2
        assert motors_stopped(emulator)
    assert (summary.outcome, summary.exit_code) == ("timeout", 0)
    assert corrupted >= 15 and summary.bad_frames >= corrupted
    assert set(summary.bad_reasons) <= {"cobs", "crc", "short", "length", "unknown id"}
    assert summary.steps >= 15


def test_check_pose_in_arena_allows_the_margin_only():
    walls = SearchTask.from_scenario(SCENARIO).walls
    x_min, x_max, y_min, y_max = walls.bounds_m
    check_pose_in_arena(Pose(x_max + 0.29, 0.0, 0.0), walls, 0.3)
    check_pose_in_arena(Pose(x_max + 0.2, y_min - 0.2, 0.0), walls, 0.3)  # 0.28 m off the corner
    for pose in (
        Pose(x_max + 0.31, 0.0, 0.0),
        Pose(0.0, y_min - 0.31, 0.0),
        Pose(x_min - 0.31, 0.0, 0.0),
        Pose(0.0, y_max + 0.31, 0.0),
        Pose(x_max + 0.22, y_min - 0.22, 0.0),  # 0.31 m off the corner: the distance counts
    ):
        with pytest.raises(OutsideArena, match="outside the arena"):
            check_pose_in_arena(pose, walls, 0.3)


def test_check_pose_in_arena_follows_a_tilted_wall():
    """A 30 deg tilted square: a pose inside its bounding box but 0.5 m past a wall stops."""
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    square = [(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)]
    walls = Polygon(tuple((c * x - s * y, s * x + c * y) for x, y in square))
    check_pose_in_arena(Pose(0.0, 0.0, 0.0), walls, 0.3)
    outward = (c * 2.5 - s * 0.0, s * 2.5 + c * 0.0)  # 0.5 m beyond the east wall's middle
    x_min, x_max, y_min, y_max = walls.bounds_m
    assert x_min < outward[0] < x_max and y_min < outward[1] < y_max
    with pytest.raises(OutsideArena, match="by 0.50 m"):
        check_pose_in_arena(Pose(*outward, 0.0), walls, 0.3)
    check_pose_in_arena(Pose(c * 2.2, s * 2.2, 0.0), walls, 0.3)  # 0.2 m past: the margin


@pytest.fixture(autouse=True)
def signals_as_they_were():
    """A guard that stopped on a signal leaves both ignored (the process is on its way
    out); in this process, put the handlers back after each test."""
    handlers = {signum: signal.getsignal(signum) for signum in SignalGuard.SIGNALS}
    yield
    for signum, handler in handlers.items():
        signal.signal(signum, handler)


def test_signal_guard_restores_the_handlers_when_no_signal_came():
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    with SignalGuard() as guard:
        guard.hold()
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before


def test_signal_guard_raises_once_then_holds_and_keeps_holding_after_a_signal():
    with SignalGuard() as guard:
        with pytest.raises(StopRequested) as raised:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1.0)  # the handler runs here
        assert raised.value.exit_code == 143 and raised.value.reason == "SIGTERM received"
        os.kill(os.getpid(), signal.SIGTERM)  # the stop path is running: only logged
        time.sleep(0.05)
    assert guard.received == ["SIGTERM", "SIGTERM"]
    # the process is on its way out: a third signal is ignored, no default action
    assert signal.getsignal(signal.SIGTERM) == signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(0.05)
    assert guard.received == ["SIGTERM", "SIGTERM"]


class SignalsInFinaliser:
    """Sends SIGTERM from its finaliser, where Python drops the handler's exception."""

    def __del__(self):
        os.kill(os.getpid(), signal.SIGTERM)


DROPPED = pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")


@DROPPED
def test_a_signal_whose_exception_was_dropped_is_raised_again():
    Finalised = SignalsInFinaliser

    with SignalGuard() as guard:
        Finalised()  # collected at once: the StopRequested is "ignored" by Python
        assert guard.stop_requested is not None
        with pytest.raises(StopRequested, match="SIGTERM received"):
            guard.raise_pending()
        guard.hold()  # the stop path has begun: nothing more is raised
        guard.raise_pending()
    assert guard.received == ["SIGTERM"]


@DROPPED
def test_a_dropped_signal_still_stops_the_search(tmp_path):
    def hook(step):
        if step == 8:
            SignalsInFinaliser()  # the StopRequested is dropped inside the step

    with running_emulator(start_pose=FAR_START) as emulator:
        summary = search(
            emulator, tmp_path / "run", start_pose=FAR_START, controller=HookedController(hook)
        )
        assert motors_stopped(emulator)
    assert (summary.outcome, summary.exit_code, summary.motors_stopped) == ("stopped", 143, True)
    assert summary.reason == "SIGTERM received"
    assert summary.steps <= 10  # the next read raised it again
