"""Repeated trials of one method on one scenario, their metrics, and the paper's tables.

Trial i starts from the scenario's start pose i mod n_starts with seed base_seed + i, so
100 trials over 5 starts are 20 seeds per start. As in 001 Table 3, the mean search time
counts every failure at the time limit; the mean over successes alone is given too. The
standard deviation of 000 Table II (sample, n - 1) is given both ways as well.

A run holds at most MAX_TRIALS trials; their (seed, start) pairs are generated one by one
as workers ask for them, never as a list. Each trial's step log (`logs_dir`) is written
under a temporary name and renamed when the trial ends, so a reader never sees half a
log. Ctrl-C terminates the worker pool at once (the workers ignore SIGINT: the parent
decides) and re-raises KeyboardInterrupt.

Where the trials run is a `TrialExecutor`: `LocalExecutor` is this machine's own worker
pool (the default), `osl_lite.cluster.RayExecutor` runs the same jobs as Ray tasks. Every
trial is deterministic given its scenario, method, configuration, seed and start, so the
results are the same wherever it ran.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import multiprocessing
import multiprocessing.connection
import os
import signal
import statistics
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from osl_lite import behaviours, signals
from osl_lite.arbiter import BEHAVIOURS
from osl_lite.config import ControllerConfig, Motion
from osl_lite.controller import Controller
from osl_lite.loop import SimBackend, run_loop
from osl_lite.methods import METHOD_TABLES
from osl_lite.outputs import check_destination
from osl_lite.params import ConfigError, override
from osl_lite.sim.env import OUTCOMES, OslEnv
from osl_lite.sim.scenarios import Scenario, get_scenario
from osl_lite.sim.sensors import clean_air_adc_counts
from osl_lite.sim.shortest_path import shortest_path_m
from osl_lite.sim_options import MAX_TRIALS
from osl_lite.steplog import StepLog

# 001's navigation rows, which drive at motion.cruise_mps
FUSION_NAVIGATION_ACTS = (behaviours.vision, behaviours.olfaction, behaviours.crosswind)

# 100,000 searches of at most 200 s are at most 19 core-hours at the bench's 293x real
# time (README, Benchmarks) and 15 MB of per-trial rows in the JSON (151 bytes a trial);
# a larger study is several runs with other --seed values.
WAIT_CHECK_S = 0.25  # [s] the worker pool looks for a pending signal this often


class TrialFailed(RuntimeError):
    """A trial raised; one line names the trial and the error (no remote traceback)."""


@dataclass(frozen=True)
class TrialResult:
    seed: int
    start: int
    outcome: str
    time_s: float
    distance_m: float
    overruns: int


def controller_config_for(
    scenario: Scenario, controller_overrides: dict[str, Any]
) -> ControllerConfig:
    """The default controller as it would be commissioned for the scenario's robot and
    arena: told the source and radius (to declare the source, as 001 scores a run), the
    control rate, the MQ-3's clean-air reading, and the arena as the planners' search
    area; then the user's overrides."""
    base = ControllerConfig()
    area = scenario.arena
    base = dataclasses.replace(
        base,
        threshold=_derived(
            "scenario.sensors.mq3",
            lambda: dataclasses.replace(
                base.threshold, clean_air_adc=round(clean_air_adc_counts(scenario.sensors.mq3), 1)
            ),
        ),
        declare=_derived(
            "scenario.plume / scenario.success_radius_m",
            lambda: dataclasses.replace(
                base.declare,
                source_x_m=scenario.source_xy_m[0],
                source_y_m=scenario.source_xy_m[1],
                radius_m=scenario.success_radius_m,
            ),
        ),
        loop=_derived(
            "scenario.control_period_s",
            lambda: dataclasses.replace(base.loop, rate_hz=1.0 / scenario.control_period_s),
        ),
        area=_derived(
            "scenario.arena",
            lambda: dataclasses.replace(
                base.area,
                x_min_m=area.x_min_m,
                x_max_m=area.x_max_m,
                y_min_m=area.y_min_m,
                y_max_m=area.y_max_m,
            ),
        ),
    )
    return override(base, controller_overrides, "controller.")


def _derived(scenario_key: str, make: Callable[[], Any]) -> Any:
    """A controller section made from the scenario; its error names the scenario's key."""
    try:
        return make()
    except ConfigError as exc:
        raise ConfigError(f"{scenario_key}: the controller cannot take it: {exc}") from None


def resolve_scenario(scenario_id: str, scenario_overrides: dict[str, Any]) -> Scenario:
    return override(get_scenario(scenario_id), scenario_overrides, "scenario.")


def run_trial(
    scenario: Scenario,
    method: str,
    config: ControllerConfig,
    seed: int,
    start_index: int,
    log_path: str | None = None,
    log_factory: Callable[[str], Any] = StepLog,
    watch: Callable[[OslEnv, Controller], Any] | None = None,
) -> tuple[TrialResult, Any]:
    """One search; returns its result and the loop report. `log_factory(path)` makes the
    step log (anything with write(decision, step_us) and close(): the StepLog CSV, or the
    demonstration recorder of training/demos.py). `watch(env, controller)`, when given,
    returns the controller the loop steps (the recorder's, osl_lite/record/sim.py)."""
    env = OslEnv(scenario)
    controller = Controller(config, method)
    if watch is not None:  # before the reset: it sees the episode's first camera frame
        controller = watch(env, controller)
    backend = SimBackend(env, seed=seed, start_index=start_index)
    log = log_factory(log_path) if log_path else None
    report = run_loop(controller, backend, log=log)
    result = TrialResult(
        seed=seed,
        start=start_index,
        outcome=report.outcome,
        time_s=round(report.time_s, 3),
        distance_m=round(env.truth()["distance_m"], 3),
        overruns=report.overruns,
    )
    return result, report


def trial_jobs(trials: int, base_seed: int, n_starts: int) -> Iterator[tuple[int, int, int]]:
    """(index, seed, start) of each trial, generated one at a time."""
    for i in range(trials):
        yield i, base_seed + i, i % n_starts


def log_name(seed: int, start: int) -> str:
    """The file name of one trial's step log in `logs_dir`."""
    return f"seed{seed:04d}-start{start}.csv"


def run_trial_logged(
    scenario: Scenario,
    method: str,
    config: ControllerConfig,
    seed: int,
    start: int,
    log_path: Path | None,
    log_factory: Callable[[str], Any] = StepLog,
    watch: Callable[[OslEnv, Controller], Any] | None = None,
) -> tuple[TrialResult, Any]:
    """`run_trial`, its step log (if any) written under a temporary name in the same
    folder and renamed to `log_path` when whole."""
    if log_path is None:
        return run_trial(scenario, method, config, seed, start, watch=watch)
    partial = log_path.with_name(f".{log_path.name}.{os.getpid()}.tmp")
    try:
        outcome = run_trial(scenario, method, config, seed, start, str(partial), log_factory, watch)
        check_destination(log_path, "--logs")  # never renamed over a device or a FIFO
        os.replace(partial, log_path)
    finally:
        partial.unlink(missing_ok=True)
    return outcome


def _checked_trial(
    scenario: Scenario,
    method: str,
    config: ControllerConfig,
    seed: int,
    start: int,
    logs_dir: str | None,
    log_factory: Callable[[str], Any] = StepLog,
) -> TrialResult:
    try:
        log_path = None if logs_dir is None else Path(logs_dir) / log_name(seed, start)
        return run_trial_logged(scenario, method, config, seed, start, log_path, log_factory)[0]
    except Exception as exc:
        # Sent back as one line: a pool re-raises with the worker's traceback attached.
        raise TrialFailed(
            f"trial seed {seed} start {start} failed: {type(exc).__name__}: {exc}"
        ) from None


# What every trial of a run shares: (scenario, method, config, logs_dir, log_factory).
TrialSetup = tuple[Scenario, str, ControllerConfig, str | None, Callable[[str], Any]]


class TrialExecutor(Protocol):
    """Where a run's trials execute.

    `run` yields (index, result) of every job, in completion order, and takes jobs from
    `jobs` only as fast as it starts them; a failed trial raises TrialFailed with its one
    line. Closing the iterator (an exception in the caller: Ctrl-C, a failed trial) stops
    every trial still running at once. `close` gives back what `run` started."""

    def run(
        self, setup: TrialSetup, jobs: Iterator[tuple[int, int, int]], trials: int
    ) -> Iterator[tuple[int, TrialResult]]: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class LocalExecutor:
    """This machine: `workers` processes (None: one per core, never more than the
    trials), or the trials in this process when one is all there is."""

    workers: int | None = None

    def run(
        self, setup: TrialSetup, jobs: Iterator[tuple[int, int, int]], trials: int
    ) -> Iterator[tuple[int, TrialResult]]:
        workers = min(self.workers or os.cpu_count() or 1, trials)
        if workers > 1:
            yield from _run_in_workers(setup, jobs, workers)
            return
        scenario, method, config, logs_dir, log_factory = setup
        for index, seed, start in jobs:
            yield (
                index,
                _checked_trial(scenario, method, config, seed, start, logs_dir, log_factory),
            )

    def close(self) -> None:
        """Nothing outlives `run` here: its worker processes end with it."""


def run_trials(
    scenario: Scenario,
    method: str,
    config: ControllerConfig,
    trials: int,
    base_seed: int = 0,
    workers: int | None = None,
    logs_dir: str | None = None,
    on_result: Callable[[TrialResult], None] | None = None,
    log_factory: Callable[[str], Any] = StepLog,
    executor: TrialExecutor | None = None,
) -> list[TrialResult]:
    """Run `trials` searches over the scenario's starts, on `executor` (default: this
    machine's `workers` processes), in trial order; with `logs_dir`, each trial's step log
    is kept there as seedNNNN-startK.csv. `on_result` is called with each result as it
    arrives (in completion order); `log_factory` (picklable) makes each trial's log in
    place of the StepLog CSV."""
    if not 1 <= trials <= MAX_TRIALS:
        raise ValueError(f"trials must be in 1..{MAX_TRIALS}, got {trials}")
    if base_seed < 0:
        raise ValueError(f"the seed must be a non-negative integer, got {base_seed}")
    if executor is not None and workers is not None:
        raise ValueError("workers is the local executor's: give LocalExecutor(workers)")
    jobs = trial_jobs(trials, base_seed, len(scenario.starts))
    results: list[TrialResult | None] = [None] * trials
    setup = (scenario, method, config, logs_dir, log_factory)
    running = (executor or LocalExecutor(workers)).run(setup, jobs, trials)
    # closing(): an exception here (Ctrl-C in on_result) reaches the running trials at once
    with contextlib.closing(running) as done:
        for index, result in done:
            results[index] = result
            if on_result is not None:
                on_result(result)
    return results  # type: ignore[return-value]


def _run_in_workers(
    setup: tuple, jobs: Iterator[tuple[int, int, int]], workers: int
) -> Iterator[tuple[int, TrialResult]]:
    """(index, result) of every job, run on `workers` processes, in completion order.

    Each worker has its own pipe and takes one job at a time, so the job generator is read
    only as fast as the workers take jobs. On any exception in the parent (Ctrl-C, a failed
    trial) every worker is killed at once and the partial step logs removed: the workers
    share no queue or lock with the parent (multiprocessing.Pool's terminate() can wait
    forever on the lock an idle worker holds while it waits for a job).
    """
    logs_dir = setup[3]
    procs, conns = [], []
    try:
        for _ in range(workers):
            parent_end, child_end = multiprocessing.Pipe()
            proc = multiprocessing.Process(
                target=_worker_main, args=(child_end, setup), daemon=True
            )
            proc.start()
            child_end.close()
            procs.append(proc)
            conns.append(parent_end)
        idle = list(conns)
        busy: set = set()
        while True:
            while idle:
                job = next(jobs, None)
                if job is None:
                    break
                conn = idle.pop()
                conn.send(job)
                busy.add(conn)
            if not busy:
                break
            ready = multiprocessing.connection.wait(list(busy), timeout=WAIT_CHECK_S)
            signals.raise_pending()  # a signal whose first raise was dropped (at a fork)
            for conn in ready:
                try:
                    index, result, error = conn.recv()
                except EOFError:
                    raise TrialFailed("a trial worker process died") from None
                if error is not None:
                    raise TrialFailed(error)
                busy.discard(conn)
                idle.append(conn)
                yield index, result
        for conn in conns:
            conn.send(None)
        for proc in procs:
            proc.join()
    except BaseException:
        for proc in procs:
            proc.kill()
        for proc in procs:
            proc.join()
        if logs_dir is not None:  # the logs of the trials cut short
            for partial in Path(logs_dir).glob(".seed*-start*.csv.*.tmp"):
                partial.unlink(missing_ok=True)
        raise
    finally:
        for conn in conns:
            conn.close()


def _worker_main(conn: Any, setup: tuple) -> None:
    """A trial worker: jobs in, (index, result, error line) out, until None."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's handler: a kill ends it
    scenario, method, config, logs_dir, log_factory = setup
    while (job := conn.recv()) is not None:
        index, seed, start = job
        try:
            result = _checked_trial(scenario, method, config, seed, start, logs_dir, log_factory)
            conn.send((index, result, None))
        except TrialFailed as exc:
            conn.send((index, None, str(exc)))


def cruise_speed_mps(method: str, motion: Motion) -> float:
    """The speed a method drives at (behaviours.py): a method with one of 001's navigation
    rows (vision, olfaction, crosswind: 001's methods and fusion-bayes, whose 001 rows drive
    most of its steps) at `cruise_mps`; 000's experts and their imitators at
    `trace_cruise_mps`."""
    row = next(m for m in METHOD_TABLES if m.name == method)
    fusion_rows = {b.id for b in BEHAVIOURS if b.act in FUSION_NAVIGATION_ACTS}
    return motion.cruise_mps if fusion_rows & set(row.behaviour_ids) else motion.trace_cruise_mps


def path_metrics(scenario: Scenario, result: TrialResult, cruise_mps: float) -> dict[str, Any]:
    """`path_efficiency` = shortest / travelled and `time_lower_bound_s` = shortest /
    cruise speed for one trial (sim/shortest_path.py); shortest_path_m is cached per start."""
    pose = scenario.starts[result.start]
    shortest_m = shortest_path_m(
        scenario.arena,
        (pose.x_m, pose.y_m),
        scenario.source_xy_m,
        scenario.success_radius_m,
        scenario.robot.radius_m,
    )
    efficiency = shortest_m / result.distance_m if result.distance_m > 0.0 else 1.0
    return {
        "shortest_path_m": round(shortest_m, 3),
        "path_efficiency": round(min(efficiency, 1.0), 3),
        "time_lower_bound_s": round(shortest_m / cruise_mps, 2) if cruise_mps > 0 else None,
    }


def summarise(
    scenario: Scenario, method: str, results: list[TrialResult], motion: Motion | None = None
) -> dict[str, Any]:
    """The metrics of 001 Table 3 plus the counts and the per-trial rows, each with its
    path metrics (`median_path_efficiency` is over the trials that found the source)."""
    n = len(results)
    cruise_mps = cruise_speed_mps(method, motion or Motion())
    rows = [dataclasses.asdict(r) | path_metrics(scenario, r, cruise_mps) for r in results]
    found_efficiency = [row["path_efficiency"] for row in rows if row["outcome"] == "found"]
    found = [r for r in results if r.outcome == "found"]
    outcomes = {word: 0 for word in OUTCOMES}
    for r in results:
        outcomes[r.outcome] = outcomes.get(r.outcome, 0) + 1
    limit_s = scenario.time_limit_s
    times_s = [r.time_s if r.outcome == "found" else limit_s for r in results]
    return {
        "scenario": scenario.id,
        "method": method,
        "trials": n,
        "success_rate": len(found) / n if n else 0.0,
        "mean_time_s": _mean(times_s),
        "mean_time_success_s": _mean([r.time_s for r in found]) if found else None,
        "std_time_success_s": _std([r.time_s for r in found]) if found else None,
        "mean_distance_m": _mean([r.distance_m for r in results]),
        "time_limit_s": limit_s,
        # sample standard deviation (n - 1) of the search time, failures at the limit
        # (000 Table II's sigma; there every test succeeded)
        "std_time_s": _std(times_s) if results else None,
        "outcomes": outcomes,
        "overruns": sum(r.overruns for r in results),
        "median_path_efficiency": (
            round(statistics.median(found_efficiency), 3) if found_efficiency else None
        ),
        "per_trial": rows,
    }


def _mean(values: list[float]) -> float:
    return round(statistics.fmean(values), 3) if values else math.nan


def _std(values: list[float]) -> float:
    """Sample standard deviation (n - 1); 0 for a single value."""
    return round(statistics.stdev(values), 3) if len(values) >= 2 else 0.0


def table3_rows(
    summaries: list[dict[str, Any]], columns: dict[str, list[Any]] | None = None
) -> str:
    """Summaries in the layout of 001 Table 3 (a Markdown table); `columns` adds columns
    after Method, each a header and one value per summary (a sweep's grid keys)."""
    columns = columns or {}
    headers = "".join(f" {name} |" for name in columns)
    lines = [
        f"| Scenario | Method |{headers} Success Rate | Avg. Search Time (s) "
        "| Avg. Time of Successes (s) | Avg. Travelled Distance (m) "
        "| Path efficiency, median of successes | Outcomes |",
        "|---|---|" + "---|" * len(columns) + "---|---|---|---|---|---|",
    ]
    for i, s in enumerate(summaries):
        found = s["outcomes"].get("found", 0)
        success_time = s["mean_time_success_s"]
        efficiency = s.get("median_path_efficiency")
        outcome_text = ", ".join(f"{k} {v}" for k, v in s["outcomes"].items() if v)
        extra = "".join(f" {_column_text(values[i])} |" for values in columns.values())
        lines.append(
            f"| {s['scenario']} | {s['method']} |{extra} {found}/{s['trials']} "
            f"({100 * s['success_rate']:.0f} %) | {s['mean_time_s']:.1f} | "
            f"{'-' if success_time is None else f'{success_time:.1f}'} | "
            f"{s['mean_distance_m']:.1f} | {'-' if efficiency is None else f'{efficiency:.2f}'} "
            f"| {outcome_text} |"
        )
    return "\n".join(lines)


def _column_text(value: Any) -> str:
    """A value as its TOML file wrote it: a string bare, anything else as JSON."""
    return value if isinstance(value, str) else json.dumps(value)
