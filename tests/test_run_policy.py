"""A learned method (fnn-moth, lstm-moth) on the robot path.

- `osl-lite run --method ...` against `osl-lite emulate`, each in its own process and both
  started from a folder that is not the checkout, as on the robot: the model loads, the
  imitate row (id 12) steers on the expert senses computed from the serial devices, the
  robot drives, the run ends at its time limit with run.json written, and the emulated
  OpenCR's control table holds velocity zero and torque off afterwards.
- In this process, on the emulator's simulated clock: the experts' collision guard
  (clear-path, id 11) from the serial laser, and its control without the laser.
- A missing model is refused before any port is opened.
"""

from __future__ import annotations

import json
import math
import re
import signal
import subprocess

import pytest
from emulator_harness import CONFIG, OSL_LITE, motors_stopped, running_emulator, search

from osl_lite.controller import Controller
from osl_lite.hw.opencr import control_table as opencr
from osl_lite.hw.opencr.master import DxlMaster
from osl_lite.hw.transport import open_port
from osl_lite.sim.scenarios import get_scenario
from osl_lite.steplog import read_log
from osl_lite.types import STOP, Pose

SCENARIO = get_scenario("trace-train-a-v1")  # one of the arenas the networks were trained on
START = 0  # (-0.13, 3.81), facing away from the source at (-0.4, 1)
RUN_S = 3.0  # [s] the run's time limit (the emulator runs at the real 10 Hz)
IMITATE_ID = 12  # the behaviour table's permanent id of `imitate`
CLEAR_PATH_ID = 11  # ... and of `clear-path`, the experts' collision guard
# 0.3 m from the fusion arena's east wall (x = 3.8), facing it: the disc (r = 0.22 m)
# driven 0.15 m ahead would meet it, so the path guard is up from the first scan on.
NEAR_WALL = Pose(3.5, -0.3, 0.0)


def start_emulator(cwd) -> tuple[subprocess.Popen, dict[str, str]]:
    argv = ["emulate", "--scenario", SCENARIO.id, "--start", str(START), "--seed", "0"]
    proc = subprocess.Popen(
        OSL_LITE + argv, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    paths = dict(proc.stdout.readline().strip().split(": ") for _ in range(3))
    assert list(paths) == ["opencr", "sensors", "laser"], paths
    return proc, paths


def motor_registers(opencr_path: str) -> tuple[bool, tuple[float, float]]:
    """(torque enabled, commanded (v, w)) read from the emulated OpenCR's control table."""
    port = open_port(opencr_path, device="OpenCR")
    try:
        data = DxlMaster(port).read(
            opencr.OPENCR_ID, opencr.ADDR_TORQUE_ENABLE, 1 + opencr.VELOCITY_BYTES
        )
    finally:
        port.close()
    command = opencr.command_from_velocity_bytes(data[1:])
    return bool(data[0]), (command.linear_mps, command.angular_radps)


@pytest.mark.realtime
@pytest.mark.parametrize("method", ["fnn-moth", "lstm-moth"])
def test_a_learned_method_runs_on_the_emulated_robot(tmp_path, method):
    config = tmp_path / "run.toml"
    config.write_text(f"[scenario]\ntime_limit_s = {RUN_S}\n")
    emulator, paths = start_emulator(tmp_path)
    try:
        argv = ["run", "--scenario", SCENARIO.id, "--start", str(START), "--method", method]
        argv += ["--opencr", paths["opencr"], "--sensors", paths["sensors"]]
        argv += ["--laser", paths["laser"], "--config", str(config), "--out", "runs"]
        run = subprocess.run(
            OSL_LITE + argv, cwd=tmp_path, capture_output=True, text=True, timeout=60
        )
        torque_on, velocity = motor_registers(paths["opencr"])
        emulator.send_signal(signal.SIGTERM)
        emulator_out, _ = emulator.communicate(timeout=15)
    finally:
        if emulator.poll() is None:
            emulator.kill()
            emulator.communicate()

    # a clean stop: the time limit, status 0, the motors stopped as the OpenCR's table says
    assert run.returncode == 0, run.stderr
    assert "Traceback" not in run.stderr
    assert run.stdout.startswith("timeout (search ended: timeout)"), run.stdout
    assert (torque_on, velocity) == (False, (STOP.linear_mps, STOP.angular_radps))
    record = json.loads((tmp_path / "runs" / "latest" / "run.json").read_text())
    assert (record["outcome"], record["exit_code"], record["motors_stopped"]) == (
        "timeout",
        0,
        True,
    )
    assert record["bad_frames"] == 0 and record["laser_scans"] > 0
    assert record["steps"] >= 0.7 * RUN_S * 10  # about 10 Hz, on a loaded machine too

    rows = read_log(tmp_path / "runs" / "latest" / "steps.csv")
    # imitate steers (clear-path may cut in near a wall; declare never, the source is far)
    chosen = [int(r["behaviour_id"]) for r in rows[:-1]]
    assert chosen.count(IMITATE_ID) >= 0.9 * len(chosen)
    assert all(r["policy_command_x_mps"] != "" for r in rows[:-1])
    # the expert senses came from the serial devices: the air's velocity from the board's
    # wind and the odometry, once a wind sample arrived
    air = [r["air_velocity_x_mps"] != "" for r in rows]
    assert sum(air) >= len(rows) - 5
    assert max(float(r["cmd_linear_mps"]) for r in rows) > 0.0

    # the robot drove: its true pose (the emulator's physics) and its odometry moved
    match = re.search(r"true pose \((-?\d+\.\d+), (-?\d+\.\d+)\) m", emulator_out)
    assert match, emulator_out
    start = SCENARIO.starts[START]
    moved_m = math.hypot(float(match[1]) - start.x_m, float(match[2]) - start.y_m)
    assert moved_m > 0.1
    x, y, _ = record["final_pose"]
    assert math.hypot(x - float(match[1]), y - float(match[2])) < 0.05


class TowardsTheWall:
    """fnn-moth's planner stand-in: C towards +x, at the east wall, whatever it sees (the
    shipped network's heading this far outside its arenas is no fact to rely on)."""

    def reset(self) -> None:
        pass

    def update(self, percept):
        from osl_lite.perception.percept import Plan

        return Plan(policy_command_xy_mps=(0.15, 0.0))


def test_near_the_wall_without_the_laser_the_learned_method_hits_it(tmp_path):
    """The control for the test below: the same start with no --laser, so no guard; the
    learned method's rows with a policy that heads at the wall."""
    controller = Controller(CONFIG, "fnn-moth")
    controller._planner = TowardsTheWall()
    with running_emulator(start_pose=NEAR_WALL) as emulator:
        search(
            emulator,
            tmp_path / "run",
            time_limit_s=RUN_S,
            controller=controller,
            start_pose=NEAR_WALL,
        )
        collisions = emulator.env.robot.collisions
    rows = read_log(tmp_path / "run" / "latest" / "steps.csv")
    assert collisions > 0 and all(r["path_blocked"] == "0" for r in rows)


def test_the_collision_guard_of_a_learned_method_reads_the_serial_laser(tmp_path):
    """In this process, on the emulator's simulated clock: the LDS-02's packets through
    the serial decoder raise path_blocked, and clear-path turns the robot before the wall."""
    with running_emulator(start_pose=NEAR_WALL) as emulator:
        summary = search(
            emulator,
            tmp_path / "run",
            time_limit_s=RUN_S,
            controller=Controller(CONFIG, "fnn-moth"),
            start_pose=NEAR_WALL,
            laser=True,
        )
        collisions = emulator.env.robot.collisions
        assert motors_stopped(emulator)
    assert (summary.outcome, summary.exit_code) == ("timeout", 0)
    rows = read_log(tmp_path / "run" / "latest" / "steps.csv")
    assert rows[0]["path_blocked"] == "1" and int(rows[0]["behaviour_id"]) == CLEAR_PATH_ID
    chosen = {int(r["behaviour_id"]) for r in rows}
    assert chosen <= {CLEAR_PATH_ID, IMITATE_ID}
    assert collisions == 0


def test_a_missing_model_is_refused_before_any_port_is_opened(monkeypatch, tmp_path, capsys):
    """Not the ports' error (status 1): the model's, one line, status 2 (the service does
    not restart on it)."""
    from osl_lite.cli import main

    monkeypatch.setenv("OSL_LITE_MODELS_DIR", str(tmp_path))
    argv = ["run", "--method", "fnn-moth", "--opencr", "/nonexistent/tty", "--sensors", "x"]
    assert main([*argv, "--out", str(tmp_path / "runs")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "fnn-moth.onnx: no such model file" in err
    assert not (tmp_path / "runs").exists()
