"""Helpers for tests that drive the real serial code against the pty robot emulator."""

from __future__ import annotations

import contextlib
import dataclasses
import re
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from osl_lite.controller import Controller
from osl_lite.emulator.clock import SimulatedClock
from osl_lite.emulator.robot import RobotEmulator
from osl_lite.hw.robot_run import RunSummary, run_robot
from osl_lite.hw.task import SearchTask
from osl_lite.sim.scenarios import get_scenario
from osl_lite.trials import controller_config_for
from osl_lite.types import Command, Pose

ROOT = Path(__file__).resolve().parent.parent
OSL_LITE = [sys.executable, "-m", "osl_lite.cli"]
SCENARIO = get_scenario("fusion-turbulent-v1")
CONFIG = controller_config_for(SCENARIO, {})
# 1.5 m downwind of the source (3.0, 1.5), facing it: the simulated fusion search finds
# it in about 8 s, so an end-to-end run at the real 10 Hz stays short.
NEAR_SOURCE = Pose(1.5, 1.5, 0.0)


@contextlib.contextmanager
def running_emulator(
    start_pose: Pose = NEAR_SOURCE, realtime: bool = False, **options
) -> Iterator[RobotEmulator]:
    """An emulator serving in a thread; stopped, joined and its ptys closed afterwards.

    On simulated time (osl_lite/emulator/clock.py) unless `realtime`: `emulator.clock`
    is then the clock a host in this process must use (search() passes it)."""
    if not realtime:
        options.setdefault("clock", SimulatedClock())
    emulator = RobotEmulator(SCENARIO, seed=0, start_pose=start_pose, **options)
    emulator.open()
    thread, stop = emulator.start_thread()
    try:
        yield emulator
    finally:
        stop.set()
        thread.join(timeout=5)
        emulator.close()
        assert not thread.is_alive(), "the emulator thread did not stop"


def search(
    emulator: RobotEmulator,
    out_dir: Path,
    time_limit_s: float = 25.0,
    controller: Controller | None = None,
    start_pose: Pose = NEAR_SOURCE,
    laser: bool = False,
    windsonic: bool = False,
    task: SearchTask | None = None,
    **kwargs,
) -> RunSummary:
    """One run_robot search through the emulator's ptys (its laser's too with laser=True,
    its WindSonic's with windsonic=True); `task` instead of the scenario's."""
    opencr_path, sensors_path = emulator.paths
    return run_robot(
        opencr_path,
        sensors_path,
        task or SearchTask.from_scenario(SCENARIO),
        "fusion",
        CONFIG,
        start_pose,
        out_dir,
        controller=controller,
        time_limit_s=time_limit_s,
        laser_url=emulator.laser_path if laser else None,
        windsonic_url=emulator.windsonic_path if windsonic else None,
        clock=emulator.clock,
        **kwargs,
    )


class HookedController(Controller):
    """The fusion controller with a hook called before each step (step number from 0);
    the hook may return a Command that replaces the controller's."""

    def __init__(self, hook: Callable[[int], Command | None]) -> None:
        super().__init__(CONFIG, "fusion")
        self.hook = hook
        self.steps = 0

    def step(self, frame):
        forced = self.hook(self.steps)
        self.steps += 1
        decision = super().step(frame)
        if forced is not None:
            decision = dataclasses.replace(decision, command=forced)
        return decision


def wait_for(condition: Callable[[], bool], timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"timed out after {timeout_s} s waiting for {what}"
        time.sleep(0.01)


def wait_sim_s(emulator: RobotEmulator, duration_s: float) -> None:
    """Wait until the emulator's simulated clock has moved on by duration_s; this thread
    is the one waiting (no host runs meanwhile), so each 10 ms since its last look at the
    clock counts as an empty read (osl_lite/emulator/clock.py) and time moves on."""
    until_s = emulator.clock() + duration_s

    def moved_on() -> bool:
        emulator.clock.host_waited()  # since the last look, 10 ms ago
        return emulator.clock() >= until_s

    wait_for(moved_on, 10.0 + 2 * duration_s, f"{duration_s} s")


def stale_age_s(reason: str) -> float:
    """The age a stale stop names: 'no ... for 0.50 s (limit ...' -> 0.5."""
    match = re.search(r" for (\d+\.\d+) s \(limit", reason)
    assert match, reason
    return float(match.group(1))


def motors_stopped(emulator: RobotEmulator) -> bool:
    """Velocity zero and torque off in the emulated OpenCR's control table."""
    return emulator.velocity_command() == (0, 0) and not emulator.torque_enabled()
