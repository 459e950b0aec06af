"""The shipped networks as a plain numpy forward pass, for the benchmark's comparison.

The weights are read from the ONNX file itself (onnx/wire.py `read_layers`), so
this runs exactly the network onnxruntime runs; the tests check the two agree. Input and
output are z-scored, as the session's are (policy/runtime.py does the scaling).

FNN (torch nn.Linear exported as Gemm, transB = 1):  h = relu(h W^T + b), last layer linear.
LSTM (ONNX LSTM, gates in ONNX order i, o, f, c; W (1, 4H, I), R (1, 4H, H), B (1, 8H)):

    i = sigma(x W_i^T + h R_i^T + Wb_i + Rb_i)      o = sigma(x W_o^T + h R_o^T + Wb_o + Rb_o)
    f = sigma(x W_f^T + h R_f^T + Wb_f + Rb_f)      c~ = tanh(x W_c^T + h R_c^T + Wb_c + Rb_c)
    c = f * c + i * c~                              h = o * tanh(c)

each layer over the k steps from h = c = 0, the next layer reading its h sequence, and
C = h_k W^T + b from the head.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from osl_lite.onnx.wire import read_layers


class NumpyPolicy:
    """`forward(z)`: z-scored window (k, 8) -> z-scored C (2,)."""

    def __init__(self, onnx_path: Path) -> None:
        layers = read_layers(Path(onnx_path).read_bytes())
        self.dense: list[tuple[np.ndarray, np.ndarray]] = []
        self.lstm: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        for layer in layers:
            if layer.op_type == "Gemm":
                if layer.int_attributes.get("transB", 0) != 1:
                    raise ValueError(f"{onnx_path}: a Gemm without transB = 1")
                weight, bias = layer.weights[1], layer.weights[2]
                self.dense.append((np.ascontiguousarray(weight.T), bias))
            elif layer.op_type == "LSTM":
                w, r, b = layer.weights[1], layer.weights[2], layer.weights[3]
                hidden = r.shape[2]
                bias = b[0, : 4 * hidden] + b[0, 4 * hidden :]  # Wb + Rb
                self.lstm.append((np.ascontiguousarray(w[0].T), np.ascontiguousarray(r[0].T), bias))

    def forward(self, z: np.ndarray) -> np.ndarray:
        x = z.reshape(-1, z.shape[-1]).astype(np.float32)
        if self.lstm:
            sequence = x
            for w_t, r_t, bias in self.lstm:
                hidden = r_t.shape[0]
                h = np.zeros(hidden, dtype=np.float32)
                c = np.zeros(hidden, dtype=np.float32)
                outputs = np.empty((len(sequence), hidden), dtype=np.float32)
                inputs = sequence @ w_t + bias  # x W^T + Wb + Rb for every step at once
                for step in range(len(sequence)):
                    gates = inputs[step] + h @ r_t
                    i = _sigmoid(gates[:hidden])
                    o = _sigmoid(gates[hidden : 2 * hidden])
                    f = _sigmoid(gates[2 * hidden : 3 * hidden])
                    candidate = np.tanh(gates[3 * hidden :])
                    c = f * c + i * candidate
                    h = o * np.tanh(c)
                    outputs[step] = h
                sequence = outputs
            x = sequence[-1:]
        for index, (w_t, bias) in enumerate(self.dense):
            x = x @ w_t + bias
            if index < len(self.dense) - 1:
                x = np.maximum(x, 0.0)
        return x[0]


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-x))
