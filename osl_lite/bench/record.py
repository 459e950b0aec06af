"""What recording costs (`osl-lite bench`, JSON key "record"; the foxglove extra).

- record_step_us (p50, p99, max): wall time of one step's recording as on the robot
  (Recorder.record_step: pose, laser, frame and step JSON, logs, trajectory; no camera)
  over a RECORD_SECONDS fusion search, written to a temporary run.mcap.
- mcap_bytes_per_min: the size of `osl-lite sim --record`'s run.mcap per minute of
  simulated search (the plume grid included), with the oracle camera (no frames) and
  with the rendered camera (a JPEG of each processed frame, 1 Hz).
- loop_10hz: a RECORD_LOOP_S real-time search against the emulator with recording on
  (bench/serial.py's loop latency): its steps and its overruns, the steps whose
  controller step and recording together took longer than the 0.1 s period.

Measurements of this machine, never asserted in a test.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
from pathlib import Path
from typing import Any

from osl_lite.bench.stats import percentiles_us
from osl_lite.sim.scenarios import get_scenario
from osl_lite.trials import controller_config_for, run_trial

RECORD_SCENARIO = "fusion-turbulent-v2"
RECORD_SECONDS = 60.0  # [s] of simulated search per measured run
RECORD_LOOP_S = 20.0  # [s] of real time against the emulator


def _recorders():
    from osl_lite.record.recorder import Recorder, RunInfo, Site
    from osl_lite.record.sim import SimRecorder

    class TimedRecorder(Recorder):
        """The robot's recorder, each step's recording timed."""

        step_ns: list[int]

        def record_step(self, *args: Any) -> None:
            began = time.perf_counter_ns()
            super().record_step(*args)
            self.step_ns.append(time.perf_counter_ns() - began)

    return TimedRecorder, SimRecorder, RunInfo, Site


def _scenario(camera: str = "oracle"):
    base = get_scenario(RECORD_SCENARIO)
    sensors = dataclasses.replace(
        base.sensors, camera=dataclasses.replace(base.sensors.camera, mode=camera)
    )
    return dataclasses.replace(base, time_limit_s=RECORD_SECONDS, sensors=sensors)


def bench_record_step() -> dict:
    timed, _, run_info, site = _recorders()
    scenario = _scenario()
    config = controller_config_for(scenario, {})
    recorder = timed(run_info("robot", "fusion", config, scenario.id), site.of(scenario))
    recorder.step_ns = []
    with tempfile.TemporaryDirectory() as folder:
        recorder.open(Path(folder) / "run.mcap")
        run_trial(scenario, "fusion", config, 0, 0, watch=lambda env, c: recorder.wrap(c))
        recorder.close(None, "done", "bench", fault=False)
    return percentiles_us(recorder.step_ns)


def bench_bytes_per_minute(camera: str) -> dict:
    _, sim_recorder, run_info, site = _recorders()
    scenario = _scenario(camera)
    config = controller_config_for(scenario, {})
    recorder = sim_recorder(
        run_info("sim", "fusion", config, scenario.id, seed=0, start=0), site.of(scenario)
    )
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "run.mcap"
        recorder.open(path)
        result, _ = run_trial(scenario, "fusion", config, 0, 0, watch=recorder.watch)
        recorder.close(None, result.outcome, "bench", fault=False)
        size = path.stat().st_size
    return {
        "bytes_per_min": round(size * 60.0 / result.time_s),
        "bytes": size,
        "simulated_s": result.time_s,
        "images": recorder.counts.images,
    }


def bench_record_loop() -> dict:
    from osl_lite.bench.serial import LATENCY_SCENARIO, bench_loop_latency

    _, _, run_info, site = _recorders()
    from osl_lite.record.recorder import Recorder

    scenario = get_scenario(LATENCY_SCENARIO)
    config = controller_config_for(scenario, {})
    recorder = Recorder(run_info("robot", "fusion", config, scenario.id), site.of(scenario))
    latency = bench_loop_latency(RECORD_LOOP_S, hook=recorder)
    search = latency["search"]
    return {
        "steps": search["steps"],
        "overruns": search["overruns"],
        "loop_latency_ms": {k: latency[k] for k in ("p50", "p99", "max")},
        "search_s": RECORD_LOOP_S,
    }


def bench_record() -> dict:
    """Every figure of the group; {"skipped": why} without the foxglove extra."""
    try:
        import osl_lite.record.recorder  # noqa: F401  (foxglove-sdk)
    except ImportError:
        return {"skipped": "foxglove-sdk is not installed (pip install '.[foxglove]')"}
    return {
        "record_step_us": bench_record_step(),
        "mcap_bytes_per_min": {
            "oracle_camera": bench_bytes_per_minute("oracle"),
            "rendered_camera": bench_bytes_per_minute("rendered"),
        },
        "loop_10hz": bench_record_loop(),
    }


if __name__ == "__main__":
    import json

    print(json.dumps(bench_record(), indent=2))
