"""Commissioning against the emulated robot (osl_lite/hw/commission.py): what each device
says, the MQ-3's clean-air baseline and its refusal while the sensor warms, a missing
device, and the table written into the site file that `run` then starts from.

The in-process tests run the emulator on simulated time (a 60 s window in about 5 s);
the command-line ones run `osl-lite emulate` in its own process, on the wall clock, with
5 s windows."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from emulator_harness import ROOT, running_emulator

from osl_lite.hw.commission import commission, mq3_statistics
from osl_lite.sim.scenarios import get_scenario
from osl_lite.sim.sensors import clean_air_adc_counts
from osl_lite.site import read_site, write_commissioned
from osl_lite.types import Pose

OSL_LITE = [sys.executable, "-m", "osl_lite.cli"]
STILL = Pose(-3.0, 0.0, 0.0)  # far downwind in the fusion arena; the source is closed anyway
FAST = {"idle_tick_wall_s": 0.003, "start_pose": STILL}  # the host only listens: tick fast
SITE = ROOT / "examples" / "site.toml"


def test_mq3_statistics_are_the_least_squares_ones():
    times = [0.0, 1.0, 2.0, 3.0]
    mean, spread, slope, error = mq3_statistics(times, [10.0, 12.0, 14.0, 16.0])
    assert (mean, slope, error) == (13.0, 120.0, 0.0)  # 2 counts/s = 120 counts/min, exact
    assert math.isclose(spread, math.sqrt(20 / 3))


def test_a_warm_robot_in_clean_air_is_commissioned(tmp_path):
    with running_emulator(windsonic=True, clean_air=True, **FAST) as emulator:
        report = commission(
            *emulator.paths,
            60.0,
            laser_url=emulator.laser_path,
            windsonic_url=emulator.windsonic_path,
            clock=emulator.clock,
        )
        assert not emulator.torque_enabled() and emulator.velocity_writes == 0  # never moved
    assert report.ok, report.lines()
    found = {d.name: d.found for d in report.devices}
    assert found["opencr"] == "Turtlebot3 OpenCR model 0x5000, firmware 5"
    assert "protocol fingerprint 0x" in found["sensor_board"]
    assert found["laser"] == "LDS-02 at 5.0 revolutions/s"  # the emulated 5 Hz
    rate = float(found["windsonic"].split()[0])  # "3.99 good lines/s, status 00 (OK)"
    # its 4 Hz, counted over the window on simulated time (wide: a loaded machine)
    assert 3.0 <= rate <= 4.5 and found["windsonic"].endswith("status 00 (OK)")
    m = report.mq3
    assert 500 <= m.samples <= 605  # 10 Hz for 60 s (its ends and a late tick included)
    clean = clean_air_adc_counts(get_scenario("fusion-turbulent-v1").sensors.mq3)
    assert abs(m.mean_adc - clean) < 3.0 and 1.0 < m.spread_adc < 4.0  # the model's 2 counts
    assert abs(m.drift_adc_per_min) < 6.0
    assert m.wind_samples >= 150 and 0.0 < m.wind_mean_mps < 0.5  # the room's drift, robot still
    site = tmp_path / "site.toml"
    site.write_text(SITE.read_text())
    write_commissioned(site, report.commissioned())
    table = read_site(site).commissioned
    assert table.clean_air_adc == round(m.mean_adc, 2) and table.samples == m.samples
    assert table.devices.laser == found["laser"] and table.devices.camera == "not connected"


def test_a_warming_mq3_is_refused_with_the_reason():
    with running_emulator(clean_air=True, mq3_warming_adc=150.0, **FAST) as emulator:
        report = commission(*emulator.paths, 30.0, clock=emulator.clock)
    assert not report.ok and all(d.ok for d in report.devices)
    m = report.mq3
    assert m.drift_adc_per_min < -20.0  # 150 counts settling over 5 minutes: -30 a minute
    assert "the MQ-3 is still warming" in m.refused and "max_drift_adc_per_min = 6" in m.refused
    assert any("baseline REFUSED" in line for line in report.lines())


def test_odour_in_the_air_is_refused_too():
    """The source open: near it the reading climbs and swings, no baseline."""
    with running_emulator(idle_tick_wall_s=0.003, start_pose=Pose(1.5, 1.5, 0.0)) as emulator:
        report = commission(*emulator.paths, 30.0, clock=emulator.clock)
    assert not report.ok and report.mq3.refused


def test_a_missing_or_silent_device_fails_and_says_which():
    with running_emulator(windsonic=True, clean_air=True, **FAST) as emulator:
        report = commission(
            "/nonexistent/opencr",
            emulator.paths[1],
            10.0,
            laser_url=emulator.windsonic_path,  # a port that sends no LD08 packet
            windsonic_url="/nonexistent/windsonic",
            clock=emulator.clock,
        )
    status = {d.name: (d.ok, d.found) for d in report.devices}
    assert status["opencr"][0] is False and "/nonexistent/opencr" in status["opencr"][1]
    assert status["windsonic"][0] is False and "cannot open" in status["windsonic"][1]
    assert status["laser"][0] is False and "no LDS-02 revolution" in status["laser"][1]
    assert status["sensor_board"][0] is True and report.mq3.samples >= 90  # still read
    assert not report.ok
    lines = report.lines()
    assert lines[0].startswith("opencr: FAILED: cannot open serial port")


def test_no_sensor_board_no_baseline():
    with running_emulator(clean_air=True, **FAST) as emulator:
        report = commission(emulator.paths[0], emulator.laser_path, 5.0, clock=emulator.clock)
    (board,) = [d for d in report.devices if d.name == "sensor_board"]
    assert not board.ok and "no hello from the sensor board" in board.found
    assert report.mq3.refused == "no sensor board: the MQ-3 was not read"


# ------------------------------------------------------------------ the command line
def start_emulator(*options: str, cwd: Path = ROOT) -> tuple[subprocess.Popen, dict[str, str]]:
    """`osl-lite emulate` in its own process; its printed device paths."""
    emulator = subprocess.Popen(
        [*OSL_LITE, "emulate", *options],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=cwd,
    )
    paths = {}
    for line in emulator.stdout:
        if line.startswith("emulating"):
            break
        name, _, path = line.partition(": ")
        paths[name] = path.strip()
    return emulator, paths


def stop(emulator: subprocess.Popen) -> None:
    os.kill(emulator.pid, signal.SIGINT)
    emulator.communicate(timeout=15)


@pytest.mark.realtime
def test_the_command_refuses_a_warming_sensor_and_a_missing_device_and_writes_nothing(tmp_path):
    """`osl-lite commission` against `osl-lite emulate --mq3-warming 400` (a cold MQ-3,
    80 counts/min of creep at first) with a laser port that does not exist: both said,
    exit status 1, the site file untouched."""
    site = tmp_path / "site.toml"
    site.write_text(SITE.read_text())
    before = site.read_bytes()
    emulator, paths = start_emulator("--site", str(site), "--clean-air", "--mq3-warming", "400")
    try:
        argv = ["commission", "--opencr", paths["opencr"], "--sensors", paths["sensors"]]
        argv += ["--laser", str(tmp_path / "no-laser"), "--site", str(site), "--seconds", "5"]
        result = subprocess.run(
            [*OSL_LITE, *argv], capture_output=True, text=True, cwd=ROOT, timeout=60
        )
    finally:
        stop(emulator)
    assert result.returncode == 1, result.stdout + result.stderr
    out = result.stdout
    assert "opencr: ok: Turtlebot3 OpenCR" in out and "sensor_board: ok:" in out
    assert "laser: FAILED: cannot open serial port" in out
    assert "mq3: baseline REFUSED: the MQ-3 is still warming" in out
    assert (
        result.stderr.strip() == f"osl-lite: error: commissioning failed: nothing written to {site}"
    )
    assert site.read_bytes() == before


def robot_md_commands() -> list[list[str]]:
    """The commands of docs/robot.md's walk-through, in order (its ```sh block after
    "From an empty site file to a run")."""
    text = (ROOT / "docs" / "robot.md").read_text()
    block = text.split("## From an empty site file to a run", 1)[1].split("```sh\n", 1)[1]
    lines = block.split("```", 1)[0].splitlines()
    return [line.split() for line in lines if line.startswith("osl-lite ")]


@pytest.mark.realtime
def test_docs_robot_md_takes_a_new_user_from_an_empty_site_to_a_run(tmp_path):
    """docs/robot.md's commands, run as written in a fresh folder (the device paths and
    the 60 s window replaced by the emulator's paths and 5 s): site, check, emulate with
    the source closed, commission, check --commissioned, emulate with it open, run; the
    run ends found."""
    commands = robot_md_commands()
    assert [c[1] for c in commands] == [
        "site",
        "site",
        "emulate",
        "commission",
        "site",
        "emulate",
        "run",
    ]
    emulator = None
    try:
        for argv in commands:
            argv = argv[1:]
            if argv[0] == "emulate":  # the next emulator: the last one stopped first
                if emulator is not None:
                    stop(emulator)
                emulator, paths = start_emulator(*argv[1:], cwd=tmp_path)
                continue
            for i, word in enumerate(argv):  # the paths the emulator printed
                for name in ("opencr", "sensors", "laser"):
                    if word == f"/dev/pts/{name.upper()}":
                        argv[i] = paths[name]
            if argv[0] == "commission":
                argv[argv.index("--seconds") + 1] = "5"
            result = subprocess.run(
                [*OSL_LITE, *argv], capture_output=True, text=True, cwd=tmp_path, timeout=120
            )
            assert result.returncode == 0, (argv, result.stdout, result.stderr)
    finally:
        if emulator is not None:
            stop(emulator)
    assert result.stdout.startswith("found (search ended: found)")
    assert read_site(tmp_path / "site.toml").commissioned is not None
    assert Path(tmp_path / "runs" / "latest" / "run.json").is_file()


class FrameSource:
    """A camera at about 30 frames/s (the wall clock), or one that cannot open."""

    def __init__(self, source: str, params) -> None:
        if source == "gone":
            raise OSError("no such camera")

    def read(self):
        import time

        import numpy as np

        time.sleep(1 / 30)
        return np.zeros((48, 64, 3), dtype=np.uint8)

    def close(self) -> None:
        pass


class NoPlume:
    def detect(self, bgr_image):
        return []


@pytest.mark.parametrize("source", ["frames", "gone"])
def test_the_camera_says_its_frame_rate_and_detection_passes(source):
    from osl_lite.hw.camera import CameraVision

    camera = CameraVision(source, NoPlume(), opener=FrameSource)
    with running_emulator(clean_air=True, **FAST) as emulator:
        report = commission(*emulator.paths, 20.0, camera=camera, clock=emulator.clock)
    (check,) = [d for d in report.devices if d.name == "camera"]
    if source == "gone":
        assert not check.ok and "cannot open: no such camera" in check.found
        return
    assert check.ok, check.found
    fps = float(check.found.split()[0])  # "29.4 frames/s, 3 detection passes, 0 boxes"
    assert 10.0 < fps <= 31.0 and "detection passes, 0 boxes" in check.found


def test_a_site_without_a_known_source_ends_when_the_controller_declares(tmp_path):
    """A sensors-rule site's task has no source: the run goes on until the controller
    declares (its at_source flag, here forced on the 6th step), then ends "found"."""
    import dataclasses

    from emulator_harness import CONFIG, search

    from osl_lite.controller import Controller
    from osl_lite.hw.task import SearchTask

    class DeclaresAtStep5(Controller):
        steps = 0

        def step(self, frame):
            decision = super().step(frame)
            self.steps += 1
            if self.steps > 5:
                flags = dataclasses.replace(decision.flags, at_source=True)
                decision = dataclasses.replace(decision, flags=flags)
            return decision

    task = SearchTask.from_scenario(get_scenario("fusion-turbulent-v1"))
    task = dataclasses.replace(task, source_xy_m=None, success_radius_m=0.0)
    with running_emulator(start_pose=STILL) as emulator:
        summary = search(
            emulator, tmp_path / "run", controller=DeclaresAtStep5(CONFIG, "fusion"), task=task
        )
    assert (summary.outcome, summary.exit_code) == ("found", 0)
    assert summary.steps == 6 and summary.motors_stopped
