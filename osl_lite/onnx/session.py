"""The one way an onnxruntime session is made, set for a Raspberry Pi.

Sequential execution, full graph optimisation, `threads` intra-op threads (1 for a
policy: a few hundred microseconds at 10 Hz beside the loop, and one thread keeps its
time from depending on what else the Pi runs), one inter-op thread, no spinning (a
spinning pool burns 3x the CPU for a 1.7x speed-up, shared/reference/runtime.md section
2, and the control loop shares the cores), onnxruntime's warnings not printed.

A model without external data is handed over as the bytes already checked; one with
external data by its path, so that onnxruntime reads the data from the model's own
folder (model_file.py confined it there), never from the working directory.
"""

from __future__ import annotations

from typing import Any

from osl_lite.onnx.model_file import ModelFile, OnnxRefused


def session_options(threads: int = 1) -> Any:
    """The SessionOptions of every session this package makes."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    options.add_session_config_entry("session.intra_op.allow_spinning", "0")
    options.log_severity_level = 3  # errors only: a warning per unused initializer is noise
    return options


def new_session(model: ModelFile, threads: int = 1) -> Any:
    """An onnxruntime InferenceSession of a checked model; OnnxRefused (one line) when
    onnxruntime cannot load it."""
    import onnxruntime as ort

    source = str(model.path) if model.info.external_data else model.data
    try:
        return ort.InferenceSession(
            source, sess_options=session_options(threads), providers=["CPUExecutionProvider"]
        )
    except Exception as exc:  # onnxruntime raises its own types for a bad graph
        message = " ".join(str(exc).split())[:300]
        raise OnnxRefused(f"{model.path}: onnxruntime cannot load it: {message}") from None
