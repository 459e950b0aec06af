"""Latency and throughput benchmarks (`osl-lite bench`).

- controller_step_us: wall time of `Controller.step` (perception, arbitration, behaviour,
  heading control, robot limits; vision inference excluded, it runs in its own thread
  on the robot) over every step of simulated fusion searches: p50, p99, max.
- sim_realtime_factor: simulated seconds per wall second for fusion trials on one core,
  the whole loop included (simulator physics, sensors, controller); sim_realtime_factor_v3
  the same trials on the lab's polygon arena (fusion-turbulent-v3), in the same run, the
  two scenarios' trials taking turns and each trial's wall time the least of BENCH_PASSES.

- policy: the learned policies' query time through onnxruntime (fnn_us, lstm_us) and as
  a plain numpy forward pass (numpy_fnn_us, numpy_lstm_us), batch 1, and one step of
  the detection memory M (memory_us) (bench/policy.py).

- plume: the plume step at 100, 1,000 and 3,000 live puffs in the meandering wind, and a
  10,000-point concentration query (bench/plume.py).
- detector: detect_ms (p50, p99) of the shipped plume detector, and of a YOLOv8n-sized
  graph with random weights at 320 and 640, each at 1 and 2 threads, pre- and
  post-processing included (bench/detector.py).
- record: record_step_us (p50, p99: one step's recording, no camera), the MCAP bytes per
  minute of a simulated run with and without camera frames, and the steps and overruns
  of a recorded real-time emulator search (bench/record.py; the foxglove extra).

These are measurements of this machine, never asserted in a test. `run_benchmarks`
names each group of figures (`BENCH_GROUPS`, in order) as it starts measuring it.
"""

from __future__ import annotations

import math
import os
import platform
import time
from collections.abc import Callable, Iterator
from typing import Any

from osl_lite.bench.stats import percentiles_us
from osl_lite.controller import Controller
from osl_lite.loop import LoopReport, SimBackend, run_loop
from osl_lite.sim.env import OslEnv
from osl_lite.sim.scenarios import get_scenario
from osl_lite.trials import controller_config_for

BENCH_SCENARIO = "fusion-turbulent-v2"  # the meandering wind (factor >= 100)
BENCH_SCENARIO_V3 = "fusion-turbulent-v3"  # the lab's polygon arena (docs/lab.md)
BENCH_SEEDS = (0, 1, 2, 3, 4)  # one trial from each start pose
# Each trial's least wall time of three passes: one pass of the five trials on a shared
# 2-core machine scatters by +-15 % (the -v3 / -v2 ratio of single passes read 0.80-1.14
# on one day), which hides what the two scenarios' figures are there to compare.
BENCH_PASSES = 3


def bench_fusion_trials() -> dict:
    """The figures of `_fusion_figures` on BENCH_SCENARIO, and the factor on -v3 beside it:
    the two scenarios' trials taking turns, seed by seed, in each of BENCH_PASSES passes;
    the controller's step times from the first pass."""
    scenarios = (BENCH_SCENARIO, BENCH_SCENARIO_V3)
    fastest_s: dict[tuple[str, int], float] = {}
    simulated_s: dict[tuple[str, int], float] = {}
    step_ns: dict[str, list[int]] = {s: [] for s in scenarios}
    for done in range(BENCH_PASSES):
        for seed in BENCH_SEEDS:
            for scenario_id in scenarios:
                wall_s, report = _fusion_trial(scenario_id, seed, keep_timings=done == 0)
                key = (scenario_id, seed)
                fastest_s[key] = min(fastest_s.get(key, math.inf), wall_s)
                simulated_s[key] = report.time_s
                step_ns[scenario_id].extend(report.step_ns)
    figures = {
        s: _fusion_figures(
            s, [simulated_s[s, k] for k in BENCH_SEEDS], [fastest_s[s, k] for k in BENCH_SEEDS]
        )
        for s in scenarios
    }
    results = figures[BENCH_SCENARIO]
    results["controller_step_us"] = percentiles_us(step_ns[BENCH_SCENARIO])
    results["sim_realtime_factor_v3"] = figures[BENCH_SCENARIO_V3]["sim_realtime_factor"]
    results["sim_trials_v3"] = figures[BENCH_SCENARIO_V3]["sim_trials"]
    return results


def _fusion_trial(scenario_id: str, seed: int, keep_timings: bool) -> tuple[float, LoopReport]:
    """One fusion search from start `seed`: (its loop's wall time [s], its report)."""
    scenario = get_scenario(scenario_id)
    env = OslEnv(scenario)
    # reset (plume spin-up) is set-up, not search time: keep it out of the factor
    backend = SimBackend(env, seed=seed, start_index=seed % len(scenario.starts))
    controller = Controller(controller_config_for(scenario, {}), "fusion")
    began = time.perf_counter()
    report = run_loop(controller, backend, keep_timings=keep_timings)
    return time.perf_counter() - began, report


def _fusion_figures(scenario_id: str, simulated_s: list[float], wall_s: list[float]) -> dict:
    return {
        "sim_realtime_factor": round(sum(simulated_s) / sum(wall_s), 1),
        "sim_trials": {
            "scenario": scenario_id,
            "method": "fusion",
            "seeds": list(BENCH_SEEDS),
            "passes": BENCH_PASSES,
            "simulated_s": round(sum(simulated_s), 1),
            "wall_s": round(sum(wall_s), 2),
        },
    }


def cpu_name() -> str:
    """The CPU model as the kernel names it, else the architecture."""
    try:
        with open("/proc/cpuinfo") as handle:
            for line in handle:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


# What `run_benchmarks` announces, in order: one entry per call of its `announce`.
BENCH_GROUPS: tuple[str, ...] = (
    "controller_step_us, sim_realtime_factor",
    "source_grid.default",
    "source_grid.x4",
    "source_grid.default.memory",
    "moth_step_us",
    "bayes_step_us",
    "serial.decode_frames_per_s, serial.loop_latency_ms",
    "plume.step_us, plume.field_ms",
    "policy.fnn_us, policy.lstm_us, policy.numpy_fnn_us, policy.numpy_lstm_us, policy.memory_us",
    "detector",
    "record",
)


def run_benchmarks(announce: Callable[[str], None] = lambda name: None) -> dict:
    """Every figure of `osl-lite bench`; `announce(name)` as each group starts."""
    from osl_lite.bench.detector import bench_detector
    from osl_lite.bench.planners import bench_planners
    from osl_lite.bench.plume import bench_plume
    from osl_lite.bench.policy import POLICY_QUERIES, bench_policy
    from osl_lite.bench.record import bench_record
    from osl_lite.bench.serial import LATENCY_SEARCH_S, bench_serial

    results: dict[str, Any] = {
        "machine": {
            "python": platform.python_version(),
            "cpu": cpu_name(),
            "cores": os.cpu_count(),
        },
    }
    announce(
        f"controller_step_us, sim_realtime_factor ({len(BENCH_SEEDS)} fusion trials a "
        f"scenario, the fastest of {BENCH_PASSES} passes)"
    )
    results.update(bench_fusion_trials())
    results.update(bench_planners(announce))
    announce(
        "serial.decode_frames_per_s, serial.loop_latency_ms "
        f"(a {LATENCY_SEARCH_S:.0f} s search against the emulator)"
    )
    results.update(bench_serial())
    announce("plume.step_us, plume.field_ms (100, 1000, 3000 live puffs, meandering wind)")
    results["plume"] = bench_plume()
    announce(
        "policy.fnn_us, policy.lstm_us, policy.numpy_fnn_us, policy.numpy_lstm_us, "
        "policy.memory_us "
        f"({POLICY_QUERIES} queries each, onnxruntime and numpy)"
    )
    results["policy"] = bench_policy()
    announce("detector (the shipped plume detector, a YOLOv8n-sized graph at 320 and 640)")
    results["detector"] = bench_detector()
    announce(
        "record (record_step_us, run.mcap bytes per minute, a recorded emulator search's overruns)"
    )
    results["record"] = bench_record()
    return results


def flat_figures(results: dict, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """(dotted key, value) for every leaf of the results, in order: what bench prints."""
    for key, value in results.items():
        if isinstance(value, dict):
            yield from flat_figures(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def markdown_table(bench: dict) -> str:
    """The controller and simulator figures of a bench JSON, for docs/benchmarks.md."""
    step = bench["controller_step_us"]
    trials = bench["sim_trials"]
    machine = bench["machine"]
    # a bench JSON from before BENCH_PASSES timed each trial once
    passes = f", each trial's fastest of {trials['passes']} passes" if "passes" in trials else ""
    return "\n".join(
        [
            f"Measured on {machine['cpu']}, {machine['cores']} cores, Python {machine['python']}:",
            "",
            "| figure | target | measured |",
            "|---|---|---|",
            f"| `controller_step_us` p50 / p99 / max (whole {trials['method']} step without "
            f"vision inference, {step['samples']:,} steps) | p99 <= 200 us "
            f"| {step['p50']:.1f} / {step['p99']:.1f} / {step['max']:.0f} us |",
            f"| `sim_realtime_factor` ({len(trials['seeds'])} {trials['method']} trials "
            "on one core, "
            f"{trials['scenario']}: simulated s "
            f"per wall s; {trials['simulated_s']} simulated s in {trials['wall_s']} s"
            f"{passes}) | >= 100 "
            f"| {bench['sim_realtime_factor']:.0f} |",
        ]
    )
