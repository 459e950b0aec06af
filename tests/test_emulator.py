"""The robot emulator on pseudo-terminals, driven by the real serial code end to end."""

import itertools
import math
import os
import queue
import signal
import socket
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
    wait_sim_s,
)

from osl_lite.hw.lds02.link import LaserLink
from osl_lite.hw.opencr import control_table as opencr
from osl_lite.hw.opencr.master import DxlMaster
from osl_lite.hw.params import OpenCrParams, RobotIoParams
from osl_lite.hw.robot_run import StartError
from osl_lite.hw.sdnotify import Notifier
from osl_lite.hw.sensor_board.link import SensorBoardLink
from osl_lite.hw.transport import open_port
from osl_lite.steplog import read_log
from osl_lite.types import Command

FAR_START = SCENARIO.starts[4]


class NotifyListener:
    """A datagram socket standing in for systemd, read by a thread (its queue is short)."""

    def __init__(self, path: str) -> None:
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.sock.bind(path)
        self.sock.settimeout(0.05)
        self.messages: list[str] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._collect, daemon=True)
        self._thread.start()

    def _collect(self) -> None:
        while not self._stop.is_set():
            try:
                self.messages.append(self.sock.recv(4096).decode())
            except TimeoutError:
                pass

    def close(self) -> list[str]:
        self._stop.set()
        self._thread.join(timeout=2)
        self.sock.close()
        return self.messages


def test_a_whole_search_through_the_emulator_finds_the_source(tmp_path):
    """Every 7th sample frame is corrupted on the wire: counted, skipped, never fatal."""
    notify_path = str(tmp_path / "notify")
    listener = NotifyListener(notify_path)
    try:
        with running_emulator(corrupt_every=7) as emulator:
            notifier = Notifier(
                environ={"NOTIFY_SOCKET": notify_path, "WATCHDOG_USEC": "1000000"},
                clock=emulator.clock,
            )
            summary = search(emulator, tmp_path / "run", time_limit_s=25.0, notifier=notifier)
            true_pose = emulator.true_pose()
            corrupted = emulator.samples_sent // 7
            assert motors_stopped(emulator)
            reached_s = emulator.reached_source_s
    finally:
        messages = listener.close()

    assert (summary.outcome, summary.exit_code, summary.motors_stopped) == ("found", 0, True)
    assert reached_s is not None, "the simulated robot itself never reached the source"
    assert summary.steps >= 40
    assert corrupted >= 5 and summary.bad_frames >= corrupted
    # the OpenCR's replies cross a real pty on the wall clock: a loaded machine may miss the
    # reply window now and then; each miss is retried, and the search is not disturbed
    assert summary.dxl_timeouts <= max(1, summary.dxl_transactions // 20)
    # the odometry (wheel ticks + IMU yaw through the control table) tracks the true pose
    x, y, yaw = summary.final_pose
    assert math.hypot(x - true_pose.x_m, y - true_pose.y_m) < 0.05
    assert abs(yaw - true_pose.yaw_rad) < 0.01
    # the step log: one row per step plus the final frame, sensible commands
    rows = read_log(tmp_path / "run" / "latest" / "steps.csv")
    assert len(rows) == summary.steps + 1
    linear = [float(r["cmd_linear_mps"]) for r in rows]
    assert all(0.0 <= v <= 0.26 for v in linear) and max(linear) > 0.0
    assert all(abs(float(r["cmd_angular_radps"])) <= 1.82 for r in rows)
    assert rows[-1]["at_source"] == "1"
    # the wind and the MQ-3 came through the sensor-board codec
    assert sum(r["downwind_deg"] != "" for r in rows) > len(rows) // 2
    assert max(float(r["wind_speed_mps"]) for r in rows) > 0.05
    assert len({r["mq3_adc"] for r in rows}) > 5
    # systemd heard READY first, watchdog pings while healthy, STOPPING last
    assert messages[0].startswith("READY=1")
    assert sum(m == "WATCHDOG=1" for m in messages) >= 10
    assert messages[-1].startswith("STOPPING=1")
    assert "search ended: found" in messages[-1]


@pytest.mark.parametrize("pose_source", ["wheels+imu", "wheels"])
def test_both_pose_sources_track_the_true_pose_through_the_control_table(tmp_path, pose_source):
    """Ticks and the IMU quaternion written by the emulator, read back by the odometry."""
    params = RobotIoParams(opencr=OpenCrParams(pose_source=pose_source))
    with running_emulator(start_pose=FAR_START) as emulator:
        summary = search(
            emulator,
            tmp_path,
            time_limit_s=3.0,
            start_pose=FAR_START,
            io_params=params,
            controller=HookedController(lambda step: Command(0.1, 0.6 if step < 15 else -0.4)),
        )
        true_pose = emulator.true_pose()
    assert summary.outcome == "timeout" and summary.steps >= 25
    x, y, yaw = summary.final_pose
    assert math.hypot(x - FAR_START.x_m, y - FAR_START.y_m) > 0.2  # it did drive
    assert math.hypot(x - true_pose.x_m, y - true_pose.y_m) < 0.02
    assert abs(yaw - true_pose.yaw_rad) < 0.02


def test_a_robot_section_in_the_config_is_checked_and_named(tmp_path):
    config = tmp_path / "robot.toml"
    config.write_text("[robot.safety]\nstale_sensor_s = 99.0\n")
    result = subprocess.run(
        OSL_LITE + ["run", "--opencr", "x", "--sensors", "y", "--config", str(config)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert result.returncode == 2
    assert "robot.safety.stale_sensor_s = 99.0 is out of range" in result.stderr


def test_the_firmware_heartbeat_timeout_stops_the_robot_after_500_ms():
    """On simulated time: the emulated firmware's dead-man rule, 0.5 s after the last
    heartbeat, whatever the wall clock did meanwhile."""
    with running_emulator() as emulator:
        port = open_port(emulator.paths[0])
        try:
            master = DxlMaster(port)
            master.send(opencr.torque_packet(True), opencr.OPENCR_ID)
            master.send(opencr.velocity_packet(Command(0.2, 0.0)), opencr.OPENCR_ID)
            master.send(opencr.heartbeat_packet(1), opencr.OPENCR_ID)  # and never again
            start_x = emulator.true_pose().x_m
            wait_sim_s(emulator, 0.3)
            assert emulator.true_pose().x_m > start_x + 0.02, "the robot should be driving"
            wait_sim_s(emulator, 0.5)
            held_x = emulator.true_pose().x_m
            wait_sim_s(emulator, 0.35)
            assert emulator.true_pose().x_m == held_x, "still driving after the timeout"
            # 0.5 s at 0.2 m/s, give or take a control period
            assert 0.06 <= held_x - start_x <= 0.14
            assert emulator.velocity_command() == (20, 0)  # the table keeps the last write
        finally:
            port.close()


def test_a_slow_host_is_never_overtaken_on_simulated_time():
    """The clock moves on without an answer only once the host's reads come back empty
    (osl_lite/emulator/clock.py), never after some wall time: a host that takes 80 ms of
    wall time between a sample and its velocity write gets one physics step per answer
    and every sample, and one that waits for a paused board still sees time go by."""
    with running_emulator() as emulator:
        board_port = open_port(emulator.paths[1], baud=115200)
        opencr_port = open_port(emulator.paths[0])
        try:
            board = SensorBoardLink(board_port, emulator.clock)
            master = DxlMaster(opencr_port, clock=emulator.clock)
            board.wait_hello(3.0)  # samples that came while it waited are skipped: not counted
            skipped = board.skipped_samples
            arrivals_s = []
            for _ in range(4):
                assert board.wait(emulator.clock() + 1.0) is not None
                arrivals_s.append(board.last_value_s)
                steps = emulator.steps
                time.sleep(0.08)  # a long controller step on a loaded machine
                assert emulator.steps == steps, "the emulator stepped while the host computed"
                master.send(opencr.velocity_packet(Command(0.0, 0.0)), opencr.OPENCR_ID)
            assert board.skipped_samples == skipped  # one sample per answer, none skipped
            assert [round(b - a, 6) for a, b in itertools.pairwise(arrivals_s)] == [0.1] * 3
            assert board.wait(emulator.clock() + 1.0) is not None  # the last answer's
            emulator.pause_sensors = True
            start_s = emulator.clock()
            assert board.wait(start_s + 0.5) is None  # no sample: the wait's empty reads ...
            assert emulator.clock() >= start_s + 0.5  # ... moved the clock to its deadline
        finally:
            board_port.close()
            opencr_port.close()


@pytest.mark.realtime
def test_emulate_prints_the_device_paths_and_stops_on_sigterm():
    proc = subprocess.Popen(
        OSL_LITE + ["emulate", "--start-pose", "1.5,1.5,0", "--seed", "3"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        lines_queue: queue.Queue[str] = queue.Queue()
        threading.Thread(
            target=lambda: [lines_queue.put(line) for line in proc.stdout], daemon=True
        ).start()
        lines = [
            lines_queue.get(timeout=15),
            lines_queue.get(timeout=5),
            lines_queue.get(timeout=5),
        ]
        paths = dict(line.strip().split(": ") for line in lines)
        assert list(paths) == ["opencr", "sensors", "laser"]
        assert all(os.path.exists(p) for p in paths.values())
        port = open_port(paths["opencr"])
        try:
            assert DxlMaster(port).ping(opencr.OPENCR_ID) == (opencr.MODEL_NUMBER, 5)
        finally:
            port.close()
        port = open_port(paths["sensors"], baud=115200)
        try:
            SensorBoardLink(port).wait_hello(3.0)  # raises on a wrong fingerprint or silence
        finally:
            port.close()
        port = open_port(paths["laser"], baud=115200)
        try:
            laser = LaserLink(port)
            laser.wait_first_scan(3.0)  # raises LaserSilent when no revolution comes
            assert len(laser.latest.ranges_m) == 460 and laser.decoder.bad_packets == 0
        finally:
            port.close()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0, proc.stderr.read()
        time.sleep(0.2)  # the reader thread takes the last line
        rest = []
        while not lines_queue.empty():
            rest.append(lines_queue.get())
        assert any("emulator stopped after" in line for line in rest)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)
        proc.stdout.close()
        proc.stderr.close()


def test_stop_motors_zeroes_the_velocity_and_turns_torque_off():
    with running_emulator() as emulator:
        port = open_port(emulator.paths[0])
        try:
            master = DxlMaster(port)
            master.send(opencr.torque_packet(True), opencr.OPENCR_ID)
            master.send(opencr.velocity_packet(Command(0.1, 0.5)), opencr.OPENCR_ID)
        finally:
            port.close()
        assert emulator.torque_enabled() and emulator.velocity_command() == (10, 50)
        result = subprocess.run(
            OSL_LITE + ["stop-motors", "--opencr", emulator.paths[0]],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=20,
        )
        assert result.returncode == 0, result.stderr
        assert motors_stopped(emulator)


def test_a_board_with_another_schema_is_refused_before_torque_is_enabled(tmp_path):
    with running_emulator(fingerprint=0x12345678) as emulator:
        with pytest.raises(StartError, match="speaks protocol schema 0x12345678"):
            search(emulator, tmp_path, time_limit_s=5.0, start_pose=NEAR_SOURCE)
        assert not emulator.torque_enabled()


def test_a_silent_opencr_is_a_one_line_start_error(tmp_path):
    with running_emulator() as emulator:
        # the OpenCR answers nothing when the master asks for another id
        params = RobotIoParams(opencr=OpenCrParams(dxl_id=7, reply_timeout_s=0.02, retries=1))
        with pytest.raises(StartError, match="OpenCR: no status packet from id 7"):
            search(emulator, tmp_path, io_params=params)


@pytest.mark.parametrize(
    "argv, code, text",
    [
        (
            ["run", "--opencr", "/dev/null", "--sensors", "/dev/null", "--camera", "0"]
            + ["--detector", "/nonexistent/m.onnx"],
            2,
            "--detector /nonexistent/m.onnx: /nonexistent/m.onnx: no such detector model",
        ),
        (
            ["run", "--opencr", "/dev/null", "--sensors", "/dev/null", "--detector", "m.onnx"],
            2,
            "--detector needs --camera SOURCE",
        ),
        (
            ["run", "--opencr", "/nonexistent/tty", "--sensors", "/dev/null"],
            1,
            "cannot open serial port '/nonexistent/tty'",
        ),
        (["stop-motors", "--opencr", "/nonexistent/tty"], 1, "cannot open serial port"),
        (  # --out is checked before any port is opened (this one does not exist)
            ["run", "--opencr", "/nonexistent/tty", "--sensors", "y", "--out", "/dev/null/run"],
            2,
            "--out: cannot write under /dev/null: it is not a directory (a character device)",
        ),
        (["emulate", "--start", "9"], 2, "--start must be in 0..4"),
        (
            ["run", "--opencr", "x", "--sensors", "y", "--start-pose", "1,2"],
            2,
            "pose must be 'x,y,yaw'",
        ),
    ],
)
def test_robot_commands_fail_with_one_line(argv, code, text):
    result = subprocess.run(OSL_LITE + argv, cwd=ROOT, capture_output=True, text=True, timeout=30)
    assert result.returncode == code
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("osl-lite: error:") and text in lines[0]
