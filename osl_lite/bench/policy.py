"""The learned policies' query time: onnxruntime against a plain numpy forward pass.

`policy.fnn_us`, `policy.lstm_us`: one `session.run` of the shipped fnn-moth and
lstm-moth (policy/runtime.py: 1 intra-op thread, sequential), batch 1, on z-scored
windows from a seeded generator; `numpy_fnn_us`, `numpy_lstm_us`: the same networks,
weights read from the same files, as a numpy forward pass (training/numpy_forward.py), in
the same run. The network call alone is timed (the z-scoring is the same for both).
`memory_us`: one step of the detection memory M (perception/memory.py `DetectionMemory.update`,
the moth's bout rule at 10 Hz), which a model that reads M adds to each query, on a seeded
sequence of states whose reading rises in puffs and decays.
"""

from __future__ import annotations

import time

import numpy as np

from osl_lite.bench.stats import figures_text, percentiles_us
from osl_lite.config import ControllerConfig
from osl_lite.perception.memory import DetectionMemory, MemoryParams
from osl_lite.policy.memory import memory_inputs
from osl_lite.policy.runtime import PolicyModel, models_dir
from osl_lite.training.numpy_forward import NumpyPolicy

POLICY_QUERIES = 5_000  # per network and runner; the first 100 warm up and are not kept
WARM_UP = 100


def _time_calls(call, inputs) -> list[int]:
    samples = []
    for index, z in enumerate(inputs):
        began = time.perf_counter_ns()
        call(z)
        elapsed = time.perf_counter_ns() - began
        if index >= WARM_UP:
            samples.append(elapsed)
    return samples


def _session_call(model: PolicyModel):
    """One bare `session.run` of the model on a z-scored input."""
    session, feed = model.session, model.sidecar["input"]["name"]
    outputs = [model.sidecar["output"]["name"]]
    return lambda z: session.run(outputs, {feed: z})


def bench_policy(queries: int = POLICY_QUERIES) -> dict:
    results: dict = {"queries": queries - WARM_UP}
    rng = np.random.default_rng(0)
    for arch, name in (("fnn", "fnn-moth"), ("lstm", "lstm-moth")):
        path = models_dir() / f"{name}.onnx"
        model = PolicyModel.load(path)
        numpy_policy = NumpyPolicy(path)
        shape = tuple(model.sidecar["input"]["shape"])
        inputs = rng.standard_normal((queries, *shape)).astype(np.float32)
        ort_ns = _time_calls(_session_call(model), inputs)
        numpy_ns = _time_calls(numpy_policy.forward, inputs)
        results[f"{arch}_us"] = percentiles_us(ort_ns)
        results[f"numpy_{arch}_us"] = percentiles_us(numpy_ns)
    memory = DetectionMemory(MemoryParams.from_config(ControllerConfig()))
    inputs = [memory_inputs(state) for state in _puff_states(queries, rng)]
    results["memory_us"] = percentiles_us(_time_calls(lambda m: memory.update(*m), inputs))
    return results


def _puff_states(n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, 8) S at 10 Hz: rho decays to 300 counts (15 s) and jumps on puffs 1 s in 10."""
    states = np.zeros((n, 8), dtype=np.float32)
    states[:, 0] = 0.1 * np.arange(n)
    states[:, 4:6] = np.cumsum(rng.normal(0.0, 0.01, (n, 2)), axis=0)
    rho = 300.0
    for i in range(n):
        rho = 300.0 + (rho - 300.0) * np.exp(-0.1 / 15.0) + (30.0 if rng.random() < 0.1 else 0.0)
        states[i, 3] = rho + rng.normal(0.0, 2.0)
    return states


POLICY_TARGETS = {"fnn_us": "p99 <= 50 us", "lstm_us": "p99 <= 100 us"}


def markdown_table(bench: dict) -> str:
    """The learned policies' query times of a bench JSON, for docs/benchmarks.md (a key an
    older bench did not measure, memory_us say, is left out)."""
    policy = bench["policy"]
    rows = ["| figure | target | measured |", "|---|---|---|"]
    for key in ("fnn_us", "lstm_us", "numpy_fnn_us", "numpy_lstm_us", "memory_us"):
        if key not in policy:
            continue
        rows.append(
            f"| `{key}` p50 / p99 / max ({policy[key]['samples']:,} queries) | "
            f"{POLICY_TARGETS.get(key, '-')} "
            f"| {figures_text(policy[key], ('p50', 'p99', 'max'), 'us', 1)} |"
        )
    return "\n".join(rows)
