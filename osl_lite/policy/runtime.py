"""A policy model at run time: onnxruntime alone, its contract checked at load.

`PolicyModel.load(path)` reads NAME.onnx and its sidecar NAME.json, checks the contract
(policy/contract.py), and opens an onnxruntime session with one intra-op thread, one
inter-op thread, sequential execution and no spinning: the policy is a few hundred
microseconds of work at 10 Hz beside the rest of the loop, and a single thread keeps its
query time from depending on what else the Pi runs. `command(window)` z-scores S with
the sidecar's statistics, runs the network, and returns C in m/s.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from osl_lite.perception.memory import MemoryParams
from osl_lite.policy.contract import (
    ContractError,
    check_ops,
    check_session,
    check_sidecar,
    memory_params,
    read_sidecar,
)
from osl_lite.shipped_models import shipped_models_dir

MODELS_DIR_ENV = "OSL_LITE_MODELS_DIR"  # where a robot keeps models_onnx/, if not the checkout


def models_dir() -> Path:
    """`$OSL_LITE_MODELS_DIR`, else the shipped models: models_onnx/ of the checkout, or
    the copy `pip install .` installed (osl_lite/shipped_models.py)."""
    chosen = os.environ.get(MODELS_DIR_ENV)
    if chosen:
        return Path(chosen)
    return shipped_models_dir()


def session_options() -> Any:
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    options.add_session_config_entry("session.intra_op.allow_spinning", "0")
    options.log_severity_level = 3  # warnings of onnxruntime are not ours to print
    return options


@dataclass
class PolicyModel:
    """A loaded, checked model: `command(window)` -> C."""

    path: Path
    sidecar: dict[str, Any]
    session: Any
    window_length: int
    memory: MemoryParams | None  # the rule of M for a model that reads it (perception/memory.py)

    @classmethod
    def load(cls, path: Path) -> PolicyModel:
        """Load and check; ContractError (one line) if the model or sidecar is wrong."""
        import onnxruntime as ort

        path = Path(path)
        try:
            model = path.read_bytes()
        except FileNotFoundError:
            raise ContractError(f"{path}: no such model file") from None
        except OSError as exc:
            raise ContractError(f"{path}: cannot read the model: {exc}") from None
        sidecar_path = path.with_suffix(".json")
        sidecar = read_sidecar(sidecar_path)
        check_sidecar(sidecar_path, sidecar)
        check_ops(path, model)
        try:
            session = ort.InferenceSession(
                model, sess_options=session_options(), providers=["CPUExecutionProvider"]
            )
        except Exception as exc:  # onnxruntime raises its own types for a bad graph
            message = " ".join(str(exc).split())
            raise ContractError(f"{path}: onnxruntime cannot load it: {message}") from None
        check_session(path, session, sidecar)
        memory = memory_params(sidecar_path, sidecar)
        model = cls(path, sidecar, session, int(sidecar["window_length"]), memory)
        model._prepare()
        return model

    def _prepare(self) -> None:
        norm = self.sidecar["normalisation"]
        self._s_mean = np.asarray(norm["state_mean"], dtype=np.float32)
        self._s_inv_std = (1.0 / np.asarray(norm["state_std"], dtype=np.float64)).astype(np.float32)
        self._c_mean = np.asarray(norm["command_mean"], dtype=np.float64)
        self._c_std = np.asarray(norm["command_std"], dtype=np.float64)
        self._input_name = self.sidecar["input"]["name"]
        self._output_names = [self.sidecar["output"]["name"]]
        self._input_shape = tuple(self.sidecar["input"]["shape"])
        self.state_size = int(self._input_shape[-1])  # 8 (S) or 14 (S and M)

    def command(self, window: np.ndarray) -> tuple[float, float]:
        """C [m/s] for a (window_length, state_size) window of raw S (and M, if the model
        reads it); an FNN's window is one state."""
        # z = (S - mean) / std
        z = ((window - self._s_mean) * self._s_inv_std).reshape(self._input_shape)
        (out,) = self.session.run(self._output_names, {self._input_name: z})
        # C = z_C std + mean
        c = out[0].astype(np.float64) * self._c_std + self._c_mean
        return (float(c[0]), float(c[1]))
