"""Serial benchmarks (`osl-lite bench`, JSON key "serial").

- decode_frames_per_s: sensor-board Sample frames decoded per second by
  SensorFrameDecoder (COBS, CRC, codec), from one in-memory stream fed in 4096-byte
  reads; the median of DECODE_REPEATS runs.
- loop_latency_ms (p50, p99, max): for each sample the emulated sensor board writes,
  the time until the next velocity command arrives at the emulated OpenCR: the host
  reads the sample, reads the OpenCR state (one 172-byte READ), runs the fusion
  controller step and writes the velocity. Measured by the emulator's own monotonic
  clock; the emulator runs in its own process (on the robot they are other chips).

Measurements of this machine, never asserted in a test.
"""

from __future__ import annotations

import multiprocessing
import statistics
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from osl_lite.bench.stats import figures_text
from osl_lite.hw.sensor_board import protocol as proto

DECODE_FRAMES = 20_000
DECODE_REPEATS = 5
READ_BYTES = 4096  # one serial read under load [bytes]
LATENCY_SCENARIO = "fusion-turbulent-v1"
LATENCY_START = 0
LATENCY_SEARCH_S = 30.0  # [s] of real time: ~300 samples at 10 Hz


def bench_decode() -> float:
    """Sample frames per second through SensorFrameDecoder."""
    rng = np.random.default_rng(0)
    stream = b"".join(
        proto.encode_message(
            proto.Sample(
                board_time_ms=100 * i,
                mq3_adc=int(rng.integers(0, 1024)),
                wind_speed_cmps=int(rng.integers(0, 500)),
                wind_from_deg=int(rng.integers(0, 360)),
                wind_seq=i & 0xFF,
                windsonic_status=0,
                status_bits=0,
            )
        )
        for i in range(DECODE_FRAMES)
    )
    chunks = [stream[i : i + READ_BYTES] for i in range(0, len(stream), READ_BYTES)]
    rates = []
    for _ in range(DECODE_REPEATS):
        decoder = proto.SensorFrameDecoder()
        began = time.perf_counter()
        decoded = 0
        for chunk in chunks:
            decoded += len(decoder.feed(chunk))
        elapsed = time.perf_counter() - began
        assert decoded == DECODE_FRAMES and decoder.bad_frames == 0
        rates.append(decoded / elapsed)
    return statistics.median(rates)


def _emulator_process(conn, scenario_id: str, start_index: int) -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the bench's: it ends this
    from osl_lite.emulator.robot import RobotEmulator
    from osl_lite.sim.scenarios import get_scenario

    emulator = RobotEmulator(get_scenario(scenario_id), seed=0, start_index=start_index)
    conn.send(emulator.open())
    stop = threading.Event()
    threading.Thread(target=lambda: (conn.recv(), stop.set()), daemon=True).start()
    emulator.serve(stop)
    conn.send(emulator.latencies_s)
    emulator.close()


def bench_loop_latency(search_s: float = LATENCY_SEARCH_S, hook=None) -> dict:
    """Sample-to-velocity-command latency over a real-time search against the emulator
    (`hook`: a run_robot hook, the recorder of bench/record.py)."""
    from osl_lite import signals
    from osl_lite.hw.robot_run import run_robot
    from osl_lite.hw.task import SearchTask
    from osl_lite.sim.scenarios import get_scenario
    from osl_lite.trials import controller_config_for

    scenario = get_scenario(LATENCY_SCENARIO)
    context = multiprocessing.get_context("spawn")
    parent, child = context.Pipe()
    process = context.Process(
        target=_emulator_process, args=(child, LATENCY_SCENARIO, LATENCY_START), daemon=True
    )
    process.start()
    finished = False
    try:
        opencr_path, sensors_path = parent.recv()
        with tempfile.TemporaryDirectory() as out:
            summary = run_robot(
                opencr_path,
                sensors_path,
                SearchTask.from_scenario(scenario),
                "fusion",
                controller_config_for(scenario, {}),
                scenario.starts[LATENCY_START],
                Path(out),
                time_limit_s=search_s,
                hook=hook,
            )
        signals.resume_after_stop(summary.exit_code)  # a signal ends the bench, not the search
        parent.send("stop")
        latencies_ms = np.asarray(parent.recv(), dtype=np.float64) * 1000.0
        finished = True
    finally:
        process.join(timeout=5 if finished else 0)
        if process.is_alive():
            process.terminate()
            process.join(timeout=2)
    return {
        "p50": round(float(np.percentile(latencies_ms, 50)), 3),
        "p99": round(float(np.percentile(latencies_ms, 99)), 3),
        "max": round(float(latencies_ms.max()), 3),
        "samples": int(latencies_ms.size),
        "search": {
            "scenario": LATENCY_SCENARIO,
            "start": LATENCY_START,
            "method": "fusion",
            "outcome": summary.outcome,
            "steps": summary.steps,
            "overruns": summary.overruns,
            "bad_frames": summary.bad_frames,
        },
    }


def bench_serial() -> dict:
    return {
        "serial": {
            "decode_frames_per_s": round(bench_decode()),
            "loop_latency_ms": bench_loop_latency(),
        }
    }


def markdown_table(bench: dict) -> str:
    """The serial figures of a bench JSON, for docs/benchmarks.md."""
    serial = bench["serial"]
    latency = serial["loop_latency_ms"]
    search = latency["search"]
    return "\n".join(
        [
            "| figure | target | measured |",
            "|---|---|---|",
            "| `decode_frames_per_s`: Sample frames through the board decoder (COBS, CRC, "
            f"codec), 4096-byte reads | >= 50,000 | {serial['decode_frames_per_s']:,} |",
            "| `loop_latency_ms` p50 / p99 / max: sample written by the emulated board to the "
            f"velocity command arriving at the emulated OpenCR ({latency['samples']} samples, "
            f"a {search['method']} search on {search['scenario']}, emulator in its own process) "
            f"| p99 <= 5 ms | {figures_text(latency, ('p50', 'p99', 'max'), 'ms', 2)} |",
        ]
    )


if __name__ == "__main__":
    import json

    print(json.dumps(bench_serial(), indent=2))
