"""The plume detector's latency (`osl-lite bench`, key `detector`): one entry per model,
input size and thread count, `detect_ms` the wall time of PlumeDetector.detect on a
rendered 640 x 480 frame, pre- and post-processing included (letterbox, blob, session,
decode, suppression, mapping back).

Entries, each `{model, input_size: [h, w], threads, detect_ms: {p50, p99}}`:

| model                            | input (h x w)        | threads | present           |
|----------------------------------|----------------------|---------|-------------------|
| plume_detector.onnx, the shipped | its own, 192 x 256   | 1, 2    | when it is there  |
| YOLOV8N_MODEL (yolov8n_graph.py) | 320 x 320, 640 x 640 | 1, 2    | always (below)    |

The second is a YOLOv8n-architecture graph (3.15 M parameters, 8.7 GFLOPs at 640) with
seeded random weights, written to a temporary folder at bench time: what a user who
brings their own `yolo export` of yolov8n costs per frame, at the two sizes it is
exported at. Without the onnx package (the test extra has it; the robot's install does
not) those entries carry `skipped` (the reason) instead of `detect_ms`. The rendered
frame faces the source from 2 m, so the shipped model's decode has a plume to find.
"""

from __future__ import annotations

import importlib.util
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from osl_lite.bench.stats import figures_text, percentiles_us
from osl_lite.perception.detector import SHIPPED_MODEL, PlumeDetector, sidecar_options

WARMUP_RUNS = 5  # session start-up and first allocations: not what a robot sees
TIMED_RUNS = 100
THREADS = (1, 2)  # intra-op threads of each entry
YOLOV8N_MODEL = "yolov8n-sized (random weights)"  # the entries' `model`
YOLOV8N_SIZES_PX = (320, 640)  # square inputs, as `yolo export imgsz=...` writes them


def bench_frame() -> np.ndarray:
    """A rendered frame of the fusion arena, the plume 2 m ahead."""
    from osl_lite.sim.camera_render import CameraRenderer, new_lighting
    from osl_lite.sim.env import OslEnv
    from osl_lite.sim.scenarios import get_scenario
    from osl_lite.types import Pose

    scenario = get_scenario("fusion-laminar-v1")
    env = OslEnv(scenario)
    env.reset(seed=0)
    sx, sy = scenario.source_xy_m
    renderer = CameraRenderer(
        scenario.arena, scenario.fans, scenario.source_xy_m, scenario.sensors.camera
    )
    rng = np.random.default_rng(0)
    pose = Pose(sx - 2.0, sy, math.atan2(0.0, 2.0))
    return renderer.render(0.0, pose, env.plume, new_lighting(renderer.p, rng), rng)


def time_detector(path: Path, threads: int, frame: np.ndarray, model: str | None = None) -> dict:
    """One entry: `detect` on `frame`, TIMED_RUNS times after WARMUP_RUNS; `model` names
    it (default the file's name)."""
    detector = PlumeDetector(path, threads=threads, **sidecar_options(path))
    for _ in range(WARMUP_RUNS):
        detector.detect(frame)
    samples_ns = []
    for _ in range(TIMED_RUNS):
        began = time.perf_counter_ns()
        detector.detect(frame)
        samples_ns.append(time.perf_counter_ns() - began)
    us = percentiles_us(samples_ns)
    return {
        "model": model or path.name,
        "input_size": list(detector.size_hw),
        "threads": threads,
        "detect_ms": {"p50": round(us["p50"] / 1000, 2), "p99": round(us["p99"] / 1000, 2)},
    }


def onnx_available() -> bool:
    """The onnx package can be imported (it is needed only to build the graph)."""
    return importlib.util.find_spec("onnx") is not None


def bench_yolov8n(frame: np.ndarray) -> list[dict]:
    """The YOLOv8n-sized entries, or the same entries `skipped` without the onnx package."""
    if not onnx_available():
        reason = "the onnx package is not installed (it builds the graph; pip install onnx)"
        return [
            {
                "model": YOLOV8N_MODEL,
                "input_size": [size, size],
                "threads": threads,
                "skipped": reason,
            }
            for size in YOLOV8N_SIZES_PX
            for threads in THREADS
        ]
    from osl_lite.bench.yolov8n_graph import write_yolov8n

    entries = []
    with tempfile.TemporaryDirectory(prefix="osl-lite-bench-") as folder:
        for size in YOLOV8N_SIZES_PX:
            path = write_yolov8n(Path(folder) / f"yolov8n-{size}.onnx", (size, size))
            entries += [time_detector(path, t, frame, YOLOV8N_MODEL) for t in THREADS]
    return entries


def bench_detector() -> list[dict]:
    """The entries of the `detector` key (module docstring)."""
    frame = bench_frame()
    entries = []
    if SHIPPED_MODEL.is_file():
        entries += [time_detector(SHIPPED_MODEL, threads, frame) for threads in THREADS]
    return entries + bench_yolov8n(frame)


def markdown_table(bench: dict) -> str:
    """The plume detector's latency in a bench JSON, for docs/benchmarks.md."""
    rows = [
        "| model | input (h x w) | threads | detect_ms p50 / p99 | target |",
        "|---|---|---|---|---|",
    ]
    for entry in bench["detector"]:
        h, w = entry["input_size"]
        shipped = entry["model"].endswith(".onnx")  # the YOLOv8n-sized entries have no target
        target = "p99 <= 15 ms" if shipped and entry["threads"] == 1 else "-"
        measured = (
            f"skipped: {entry['skipped']}"
            if "skipped" in entry
            else figures_text(entry["detect_ms"], ("p50", "p99"), "ms", 2)
        )
        rows.append(
            f"| `{entry['model']}` | {h} x {w} | {entry['threads']} | {measured} | {target} |"
        )
    return "\n".join(rows)
