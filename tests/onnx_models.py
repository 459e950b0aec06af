"""Small ONNX models built with onnx.helper for the detector tests: an image input, and
outputs that hold known rows whatever the image (Constant nodes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

onnx = pytest.importorskip("onnx")
from onnx import TensorProto, helper, numpy_helper

OPSET = 17


def constant_model(
    path: Path,
    outputs: dict[str, np.ndarray],
    *,
    input_shape: tuple = (1, 3, 320, 320),
    input_type: int = TensorProto.FLOAT,
    extra_nodes: tuple = (),
    metadata: dict[str, str] | None = None,
    domains: tuple[tuple[str, int], ...] = (),
    output_shapes: dict[str, tuple] | None = None,
) -> Path:
    """A model whose outputs are these arrays (float32), with an input `images`; an
    output's declared shape is its array's unless `output_shapes` names another (with
    symbolic dimensions, say)."""
    nodes = [
        helper.make_node(
            "Constant", [], [name], value=numpy_helper.from_array(value.astype(np.float32))
        )
        for name, value in outputs.items()
    ]
    nodes += list(extra_nodes)
    graph = helper.make_graph(
        nodes,
        "yolo",
        [helper.make_tensor_value_info("images", input_type, list(input_shape))],
        [
            helper.make_tensor_value_info(
                name, TensorProto.FLOAT, list((output_shapes or {}).get(name, value.shape))
            )
            for name, value in outputs.items()
        ],
    )
    opsets = [helper.make_opsetid("", OPSET)] + [helper.make_opsetid(d, v) for d, v in domains]
    model = helper.make_model(graph, opset_imports=opsets)
    model.ir_version = 8
    for key, value in (metadata or {}).items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.save(model, str(path))
    return path
