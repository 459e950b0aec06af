"""A policy model at run time: onnxruntime alone, its contract checked at load.

`PolicyModel.load(path)` reads NAME.onnx and its sidecar NAME.json, checks the contract
(policy/contract.py; the file itself through the ONNX layer, osl_lite/onnx/), and opens
the layer's onnxruntime session with one intra-op thread (onnx/session.py): the policy
is a few hundred microseconds of work at 10 Hz beside the rest of the loop. The mean
state is run once at load: a model whose command is not finite is refused then, and one
that gives a non-finite command later raises ValueError, one line, never a silent stop.
`command(window)` z-scores S with the sidecar's statistics, runs the network, and
returns C in m/s.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from osl_lite.onnx.model_file import POLICY, OnnxRefused, read_model_file
from osl_lite.onnx.models import MODELS_DIR_ENV, models_dir
from osl_lite.onnx.session import new_session, session_options
from osl_lite.perception.memory import MemoryParams
from osl_lite.policy.contract import (
    ContractError,
    check_session,
    check_sidecar,
    memory_params,
    read_sidecar,
)

__all__ = ["MODELS_DIR_ENV", "PolicyModel", "models_dir", "session_options"]


@dataclass
class PolicyModel:
    """A loaded, checked model: `command(window)` -> C."""

    path: Path
    sidecar: dict[str, Any]
    session: Any
    window_length: int
    memory: MemoryParams | None  # the rule of M for a model that reads it (perception/memory.py)
    sha256: str = ""  # of the ONNX file's bytes as loaded

    @classmethod
    def load(cls, path: Path) -> PolicyModel:
        """Load and check; ContractError (one line) if the model or sidecar is wrong."""
        path = Path(path)
        if not path.exists() and not path.is_symlink():
            raise ContractError(f"{path}: no such model file")
        sidecar_path = path.with_suffix(".json")
        sidecar = read_sidecar(sidecar_path)
        check_sidecar(sidecar_path, sidecar)
        try:
            model_file = read_model_file(path, POLICY)  # size cap, ops, external data
            session = new_session(model_file, threads=1)
        except OnnxRefused as exc:
            raise ContractError(str(exc)) from None
        check_session(path, session, sidecar)
        memory = memory_params(sidecar_path, sidecar)
        model = cls(path, sidecar, session, int(sidecar["window_length"]), memory)
        model.sha256 = hashlib.sha256(model_file.data).hexdigest()
        model._prepare()
        model._check_finite()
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
        if not np.all(np.isfinite(c)):
            raise ValueError(f"{self.path}: the model's command {c.tolist()} is not finite")
        return (float(c[0]), float(c[1]))

    def _check_finite(self) -> None:
        """ContractError unless the model's command for the mean state is finite: a model
        that outputs NaN is refused at load, not found out as a robot that stands still."""
        window = np.broadcast_to(self._s_mean, (self.window_length, self.state_size))
        try:
            self.command(np.array(window, dtype=np.float32))
        except ValueError as exc:
            raise ContractError(f"{exc} (for the mean state)") from None
        except Exception as exc:  # onnxruntime's own failure to run the graph
            message = " ".join(str(exc).split())[:300]
            raise ContractError(f"{self.path}: onnxruntime cannot run it: {message}") from None
