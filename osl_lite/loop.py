"""The fixed-rate control loop: the same controller against any backend.

One iteration: read a SensorFrame from the backend, run the controller step, log it,
send the command. When the search ends, the final frame is stepped and logged too (not
sent), so the log's last row shows how it ended (declare and at_source when found). The
loop keeps a deadline every 1/rate_hz seconds. Against a real robot (`realtime=True`) it
sleeps until the next tick; a step whose controller time exceeds the period, or that
wakes after its deadline, is counted as an overrun and the schedule skips ahead rather
than bursting to catch up. Against the simulator the loop
runs as fast as the CPU allows (simulated time advances one period per step) and an
overrun is a controller step longer than the period.

A backend is anything with `read() -> SensorFrame`, `send(Command)`, `stop()` and an
`outcome` (None while the search goes on, else a word such as "found" or "timeout").
A backend may also have `declare()`: called, before the step's command is sent, on every
step where the controller declares the source (its `at_source` flag), so that a robot
whose site ends the search by the sensors' rule ends it there (osl_lite/site.py).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol

from osl_lite.controller import Controller
from osl_lite.steplog import StepLog
from osl_lite.types import STOP, Command, SensorFrame


class Backend(Protocol):
    outcome: str | None

    def read(self) -> SensorFrame: ...

    def send(self, command: Command) -> None: ...

    def stop(self) -> None: ...


@dataclass
class LoopReport:
    """What one run of the loop did."""

    outcome: str
    time_s: float
    steps: int
    overruns: int
    step_ns: list[int] = field(default_factory=list, repr=False)
    behaviour_steps: dict[str, int] = field(default_factory=dict)


class SimBackend:
    """The simulator as a backend: `send` advances the physics by one control period."""

    def __init__(self, env, seed: int, start_index: int) -> None:
        self.env = env
        self._frame = env.reset(seed=seed, start_index=start_index)
        self.outcome: str | None = None

    def read(self) -> SensorFrame:
        return self._frame

    def send(self, command: Command) -> None:
        result = self.env.step(command)
        self._frame = result.frame
        if result.terminated or result.truncated:
            self.outcome = result.outcome

    def stop(self) -> None:
        """Nothing to stop in the simulator: the episode ends with the loop."""


def run_loop(
    controller: Controller,
    backend: Backend,
    log: StepLog | None = None,
    realtime: bool = False,
    keep_timings: bool = False,
    max_steps: int | None = None,
) -> LoopReport:
    """Run until the backend reports an outcome (or max_steps); always stops the robot."""
    period_s = 1.0 / controller.config.loop.rate_hz
    period_ns = int(period_s * 1e9)
    report = LoopReport(outcome="running", time_s=0.0, steps=0, overruns=0)
    next_tick_ns = time.perf_counter_ns()
    declare = getattr(backend, "declare", None)  # optional: see the module docstring
    try:
        while backend.outcome is None and (max_steps is None or report.steps < max_steps):
            frame = backend.read()
            start_ns = time.perf_counter_ns()
            decision = controller.step(frame)
            step_ns = time.perf_counter_ns() - start_ns
            if declare is not None and decision.flags.at_source:
                declare()
            backend.send(decision.command)
            late = realtime and time.perf_counter_ns() > next_tick_ns + period_ns
            if step_ns > period_ns or late:
                report.overruns += 1
            if keep_timings:
                report.step_ns.append(step_ns)
            if log is not None:
                log.write(decision, step_ns / 1000.0)
            name = decision.behaviour_name
            report.behaviour_steps[name] = report.behaviour_steps.get(name, 0) + 1
            report.steps += 1
            if realtime:
                next_tick_ns += period_ns
                now_ns = time.perf_counter_ns()
                if now_ns < next_tick_ns:
                    time.sleep((next_tick_ns - now_ns) / 1e9)
                else:  # behind schedule: skip ahead, never burst
                    next_tick_ns = now_ns
        report.outcome = backend.outcome or "stopped"
        final_frame = backend.read()
        report.time_s = final_frame.t_s
        if log is not None:  # the frame the search ended on, as the controller sees it
            log.write(controller.step(final_frame), 0.0)
    finally:
        if backend.outcome is None:  # ended early or by an exception: leave the robot still
            backend.send(STOP)
        backend.stop()
        if log is not None:
            log.close()
    return report
