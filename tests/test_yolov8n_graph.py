"""The bench's YOLOv8n-sized graph (osl_lite/bench/yolov8n_graph.py): YOLOv8n's size,
ultralytics' output layout, and the runtime's detector reads it at 320 and 640."""

from __future__ import annotations

import numpy as np
import pytest

onnx = pytest.importorskip("onnx")
import onnxruntime as ort
from onnx import helper, numpy_helper, shape_inference

from osl_lite.bench import detector as bench
from osl_lite.bench.yolov8n_graph import (
    GFLOPS_640_NC80,
    PARAMETERS_NC80,
    build_yolov8n,
    write_yolov8n,
)
from osl_lite.perception.detector import PlumeDetector


def reference_parameters(nc: int) -> int:
    """Fused YOLOv8n's parameters, layer by layer from yolov8.yaml at scale n, written out
    apart from the builder: Conv c1 -> c2 k is c2 c1 k^2 weights + c2 biases (BN folded)."""

    def conv(c1: int, c2: int, k: int) -> int:
        return c2 * c1 * k * k + c2

    def c2f(c1: int, c2: int, n: int) -> int:
        c = c2 // 2
        return conv(c1, 2 * c, 1) + n * 2 * conv(c, c, 3) + conv((2 + n) * c, c2, 1)

    backbone = conv(3, 16, 3) + conv(16, 32, 3) + c2f(32, 32, 1) + conv(32, 64, 3) + c2f(64, 64, 2)
    backbone += conv(64, 128, 3) + c2f(128, 128, 2) + conv(128, 256, 3) + c2f(256, 256, 1)
    backbone += conv(256, 128, 1) + conv(512, 256, 1)  # SPPF
    neck = c2f(384, 128, 1) + c2f(192, 64, 1) + conv(64, 64, 3) + c2f(192, 128, 1)
    neck += conv(128, 128, 3) + c2f(384, 256, 1)
    c3 = max(64, min(nc, 100))
    head = sum(
        conv(ch, 64, 3)
        + conv(64, 64, 3)
        + conv(64, 64, 1)  # box: 4 sides x 16 bins
        + conv(ch, c3, 3)
        + conv(c3, c3, 3)
        + conv(c3, nc, 1)  # classes
        for ch in (64, 128, 256)
    )
    return backbone + neck + head + 16  # the DFL's fixed 1x1 conv, no bias


def conv_parameters(model) -> int:
    """Weights and biases of every Conv node, counted in the graph itself."""
    initializers = {t.name: t for t in model.graph.initializer}
    return sum(
        int(np.prod(initializers[name].dims))
        for node in model.graph.node
        if node.op_type == "Conv"
        for name in node.input[1:]
    )


def test_the_reference_count_is_ultralytics_own():
    assert reference_parameters(80) == PARAMETERS_NC80 == 3_151_904


@pytest.mark.parametrize("nc", [80, 1])
def test_the_graph_has_yolov8n_parameters(nc):
    model = build_yolov8n((320, 320), nc=nc)
    assert conv_parameters(model) == reference_parameters(nc)
    # no weights hide elsewhere: the other float tensors are the decode's constants
    conv_inputs = {name for n in model.graph.node if n.op_type == "Conv" for name in n.input[1:]}
    other_floats = {
        t.name
        for t in model.graph.initializer
        if t.name not in conv_inputs
        and t.data_type == onnx.TensorProto.FLOAT
        and not t.name.startswith("/scales")  # the upsampling's (1, 1, 2, 2)
    }
    assert other_floats == {"anchors", "strides", "two"}


def test_the_graph_costs_8_7_gflops_at_640():
    """2 x the multiply-accumulates of every Conv, from the inferred output shapes, as
    ultralytics' summary counts them (convolutions only)."""
    model = shape_inference.infer_shapes(build_yolov8n((640, 640)))
    shapes = {
        v.name: [d.dim_value for d in v.type.tensor_type.shape.dim]
        for v in [*model.graph.value_info, *model.graph.output]
    }
    weights = {t.name: t.dims for t in model.graph.initializer}
    macs = 0
    for node in model.graph.node:
        if node.op_type == "Conv":
            _, c_in, kh, kw = weights[node.input[1]]
            macs += int(np.prod(shapes[node.output[0]])) * c_in * kh * kw
    assert round(2 * macs / 1e9, 1) == GFLOPS_640_NC80


def dfl_reference(raw: np.ndarray, size: int) -> np.ndarray:
    """ultralytics' Detect decode in float64 numpy, from the head's concatenated
    (64 + nc, N) rows: softmax over each side's 16 bins, expectation, dist2bbox(xywh)."""
    bins = raw[:64].astype(np.float64).reshape(4, 16, -1)
    p = np.exp(bins - bins.max(axis=1, keepdims=True))
    p /= p.sum(axis=1, keepdims=True)
    left, top, right, bottom = (p * np.arange(16.0)[None, :, None]).sum(axis=1)
    ax, ay, stride = [], [], []
    for s in (8, 16, 32):
        for row in range(size // s):
            for col in range(size // s):
                ax.append(col + 0.5)
                ay.append(row + 0.5)
                stride.append(s)
    ax, ay, stride = np.array(ax), np.array(ay), np.array(stride, dtype=np.float64)
    x1, y1, x2, y2 = ax - left, ay - top, ax + right, ay + bottom
    box = np.stack(((x1 + x2) / 2, (y1 + y2) / 2, x2 - x1, y2 - y1)) * stride
    scores = 1.0 / (1.0 + np.exp(-raw[64:].astype(np.float64)))
    return np.concatenate((box, scores))


def test_the_output_is_the_detect_heads_decode(tmp_path):
    """output0 against a numpy decode of the head's raw rows (exposed as a second output)."""
    size = 320
    model = build_yolov8n((size, size), nc=80)
    (levels,) = [
        n.output[0]
        for n in model.graph.node
        if n.op_type == "Concat" and helper.get_attribute_value(n.attribute[0]) == 2
    ]
    model.graph.output.append(helper.make_tensor_value_info(levels, onnx.TensorProto.FLOAT, None))
    session = ort.InferenceSession(model.SerializeToString(), providers=["CPUExecutionProvider"])
    image = np.random.default_rng(1).random((1, 3, size, size), dtype=np.float32)
    output0, raw = session.run(["output0", levels], {"images": image})
    assert output0.shape == (1, 84, 2100) and raw.shape == (1, 144, 2100)
    assert np.isfinite(raw).all()
    np.testing.assert_allclose(output0[0], dfl_reference(raw[0], size), rtol=1e-4, atol=1e-3)


@pytest.mark.parametrize("size, n", [(320, 2100), (640, 8400)])
def test_the_runtime_reads_it_as_an_ultralytics_export(tmp_path, size, n):
    path = write_yolov8n(tmp_path / f"yolov8n-{size}.onnx", (size, size))
    detector = PlumeDetector(path)
    assert detector.layout == "yolov8" and detector.size_hw == (size, size)
    assert [o.shape for o in detector.session.get_outputs()] == [[1, 84, n]]
    frame = np.random.default_rng(2).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    blob, _ = detector.prepare(frame)
    (out,) = detector.session.run(None, {detector.input_name: blob})
    boxes, scores = out[0, :4], out[0, 4:]
    assert np.isfinite(out).all()
    # centres inside the input, sizes positive; a fresh head's class prior: no box passes
    assert boxes[:2].min() >= 0.0 and boxes[:2].max() <= size and boxes[2:].min() > 0.0
    assert 0.0 < scores.max() < detector.conf
    assert detector.detect(frame) == []


def test_a_seed_gives_the_same_weights():
    first, again, other = (build_yolov8n((320, 320), seed=s) for s in (0, 0, 1))
    name = "model.0.conv.weight"

    def weight(m):
        return next(numpy_helper.to_array(t) for t in m.graph.initializer if t.name == name)

    assert np.array_equal(weight(first), weight(again))
    assert not np.array_equal(weight(first), weight(other))


def test_a_size_that_is_not_a_multiple_of_32_is_refused():
    with pytest.raises(ValueError, match="multiple of 32"):
        build_yolov8n((300, 320))


def test_the_bench_entries_at_320_and_640(monkeypatch):
    monkeypatch.setattr(bench, "WARMUP_RUNS", 1)
    monkeypatch.setattr(bench, "TIMED_RUNS", 2)
    frame = np.zeros((480, 640, 3), dtype=np.uint8)
    entries = bench.bench_yolov8n(frame)
    assert [(e["input_size"], e["threads"]) for e in entries] == [
        ([320, 320], 1),
        ([320, 320], 2),
        ([640, 640], 1),
        ([640, 640], 2),
    ]
    for entry in entries:
        assert entry["model"] == bench.YOLOV8N_MODEL
        assert 0.0 < entry["detect_ms"]["p50"] <= entry["detect_ms"]["p99"]


def test_without_onnx_the_entries_say_why_they_were_skipped(monkeypatch):
    monkeypatch.setattr(bench, "onnx_available", lambda: False)
    entries = bench.bench_yolov8n(np.zeros((480, 640, 3), dtype=np.uint8))
    assert len(entries) == 4
    assert all(
        "detect_ms" not in e and "onnx package is not installed" in e["skipped"] for e in entries
    )
