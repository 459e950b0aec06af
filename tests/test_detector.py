"""The YOLO detector runtime: each layout decoded to the boxes its model holds, the
letterbox round trip, every refusal (osl_lite/perception/detector.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from onnx_models import TensorProto, constant_model, helper, onnx

from osl_lite.onnx.wire import read_model
from osl_lite.perception.detector import (
    Detection,
    FrameRefused,
    ModelRefused,
    PlumeDetector,
    cells,
    letterbox,
    session_options,
    stretch,
    to_frame,
)

NET = 320  # network input S x S [px]
N = cells((NET, NET))  # 2100
FRAME_HW = (480, 640)  # the Pi camera's VGA frame
# 640x480 into 320x320: r = 0.5, 320x240 resized, 40 px grey above and below
R, PAD_Y = 0.5, 40.0


def frame_box(cx: float, cy: float, w: float, h: float) -> tuple[float, float, float, float]:
    """Where a network box (centre, size in net px) lies in the 640x480 frame, by hand."""
    return ((cx - w / 2) / R, (cy - h / 2 - PAD_Y) / R, (cx + w / 2) / R, (cy + h / 2 - PAD_Y) / R)


def frame() -> np.ndarray:
    return np.full((*FRAME_HW, 3), 60, dtype=np.uint8)


def grid_rows(rows: list[tuple[float, ...]], nc: int) -> np.ndarray:
    """(1, 3N, 5 + nc): zeros, the given rows at scattered places."""
    out = np.zeros((1, 3 * N, 5 + nc), dtype=np.float32)
    for i, row in enumerate(rows):
        out[0, 97 * i + 13] = row
    return out


def close(detections: list[Detection], expected: list[tuple[float, ...]]) -> bool:
    got = [(d.x0, d.y0, d.x1, d.y1, d.score, d.cls) for d in detections]
    return len(got) == len(expected) and all(
        np.allclose(g, e, atol=1e-3) for g, e in zip(got, expected, strict=True)
    )


# ------------------------------------------------------------------- layouts
def test_yolov7_grid_one_class_scores_by_objectness(tmp_path):
    rows = [
        (160, 160, 40, 20, 0.9, 0.3),  # kept: yolov7 with nc = 1 ignores cls
        (162, 161, 40, 20, 0.8, 0.9),  # IoU ~0.9 with the first: suppressed
        (60, 100, 30, 30, 0.6, 0.5),  # kept
        (250, 200, 30, 30, 0.2, 1.0),  # obj below conf: no candidate
    ]
    path = constant_model(tmp_path / "v7.onnx", {"output": grid_rows(rows, nc=1)})
    detector = PlumeDetector(path)
    assert detector.layout == "yolov7-grid"
    found = detector.detect(frame())
    assert close(
        found, [(*frame_box(160, 160, 40, 20), 0.9, 0), (*frame_box(60, 100, 30, 30), 0.6, 0)]
    )


def test_yolov5_scores_obj_times_cls_even_with_one_class(tmp_path):
    rows = [
        (160, 160, 40, 20, 0.9, 0.3),  # 0.27 > 0.25: kept with that score
        (60, 100, 30, 30, 0.8, 0.3),  # 0.24: dropped
    ]
    outputs = {"output0": grid_rows(rows, nc=1)}
    path = constant_model(
        tmp_path / "v5.onnx", outputs, metadata={"stride": "32", "names": "{0: 'plume'}"}
    )
    detector = PlumeDetector(path)
    assert detector.layout == "yolov5"
    assert close(detector.detect(frame()), [(*frame_box(160, 160, 40, 20), 0.27, 0)])


def test_yolov5_several_classes_best_class_and_per_class_suppression(tmp_path):
    rows = [
        (160, 160, 40, 20, 1.0, 0.2, 0.7),  # class 1, 0.7
        (161, 160, 40, 20, 1.0, 0.6, 0.1),  # class 0, 0.6: same place, other class, kept
        (161, 161, 40, 20, 1.0, 0.1, 0.5),  # class 1 again under the first: suppressed
    ]
    path = constant_model(
        tmp_path / "v5.onnx", {"output0": grid_rows(rows, nc=2)}, metadata={"stride": "32"}
    )
    found = PlumeDetector(path).detect(frame())
    assert close(
        found, [(*frame_box(160, 160, 40, 20), 0.7, 1), (*frame_box(161, 160, 40, 20), 0.6, 0)]
    )


def test_yolov8_transposed_rows_score_by_class(tmp_path):
    nc = 2
    out = np.zeros((1, 4 + nc, N), dtype=np.float32)
    out[0, :, 5] = (100, 150, 40, 40, 0.8, 0.1)  # class 0, 0.8
    out[0, :, 900] = (102, 151, 40, 40, 0.7, 0.2)  # class 0 under it: suppressed
    out[0, :, 1500] = (250, 200, 20, 60, 0.1, 0.4)  # class 1, 0.4
    out[0, :, 2000] = (30, 200, 20, 60, 0.2, 0.24)  # 0.24 < conf: dropped
    path = constant_model(tmp_path / "v8.onnx", {"output0": out})
    detector = PlumeDetector(path)
    assert detector.layout == "yolov8"
    assert close(
        detector.detect(frame()),
        [(*frame_box(100, 150, 40, 40), 0.8, 0), (*frame_box(250, 200, 20, 60), 0.4, 1)],
    )


def test_yolov8_nms_form_taken_as_it_is(tmp_path):
    out = np.zeros((1, 300, 6), dtype=np.float32)  # zero-padded past the detections
    out[0, 0] = (80, 100, 120, 140, 0.5, 0)
    out[0, 1] = (82, 100, 120, 140, 0.9, 0)  # overlapping: the exporter's NMS kept both
    path = constant_model(tmp_path / "v8nms.onnx", {"output0": out})
    detector = PlumeDetector(path)
    assert detector.layout == "yolov8-nms"
    assert close(
        detector.detect(frame()),
        [(82 / R, 60 / R, 240, 200, 0.9, 0), (160, 60 / R, 240, 200, 0.5, 0)],
    )


def test_yolov7_end2end_rows_and_clipping(tmp_path):
    out = np.array(
        [
            [0, 10, 50, 60, 90, 0, 0.8],
            [0, -20, 30, 40, 70, 0, 0.6],  # left of the image: clipped to x = 0
            [0, 200, 60, 400, 290, 0, 0.1],  # below conf
        ],
        dtype=np.float32,
    )
    path = constant_model(tmp_path / "e2e.onnx", {"output": out})
    detector = PlumeDetector(path)
    assert detector.layout == "yolov7-end2end"
    assert close(
        detector.detect(frame()),
        [(20, 20, 120, 100, 0.8, 0), (0, 0, 80, 60, 0.6, 0)],  # y: (30 - 40) / 0.5 < 0 -> 0
    )


ANCHORS = [[10, 13, 16, 30, 33, 23], [30, 61, 62, 45, 59, 119], [116, 90, 156, 198, 373, 326]]


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


def test_yolov7_raw_heads_decoded_with_anchors(tmp_path):
    heads = {}
    for i, stride in enumerate((8, 16, 32)):
        g = NET // stride
        heads[f"head{i}"] = np.full((1, 3, g, g, 6), -12.0, dtype=np.float32)  # obj ~ 6e-6
    # one box on P4 (stride 16), anchor 1 (62 x 45 px), cell (gx, gy) = (7, 9):
    # y_xy = 0.6, 0.4 -> centre ((1.2 - 0.5 + 7) 16, (0.8 - 0.5 + 9) 16) = (123.2, 148.8)
    # y_wh = 0.5, 0.6 -> size (1.0^2 62, 1.2^2 45) = (62, 64.8); obj 0.9, cls 0.2
    heads["head1"][0, 1, 9, 7] = [_logit(v) for v in (0.6, 0.4, 0.5, 0.6, 0.9, 0.2)]
    path = constant_model(tmp_path / "raw.onnx", heads)
    with pytest.raises(ModelRefused, match="raw heads and no anchors"):
        PlumeDetector(path)
    detector = PlumeDetector(path, anchors=ANCHORS)
    assert detector.layout == "yolov7-raw"
    assert close(detector.detect(frame()), [(*frame_box(123.2, 148.8, 62, 64.8), 0.9, 0)])
    with pytest.raises(ModelRefused, match="anchors must be 3 rows of 6"):
        PlumeDetector(path, anchors=[[10, 13]])


def test_stretch_maps_each_axis_by_its_own_scale(tmp_path):
    out = np.array([[0, 32, 32, 64, 96, 0, 0.9]], dtype=np.float32)
    path = constant_model(tmp_path / "e2e.onnx", {"output": out})
    (found,) = PlumeDetector(path, resize="stretch").detect(frame())
    # 640 -> 320 in x (x 0.5), 480 -> 320 in y (x 2/3)
    assert np.allclose((found.x0, found.y0, found.x1, found.y1), (64, 48, 128, 144))


def test_float16_input_and_odd_frames(tmp_path):
    out = np.array([[0, 10, 50, 60, 90, 0, 0.8]], dtype=np.float32)
    path = constant_model(tmp_path / "f16.onnx", {"output": out}, input_type=TensorProto.FLOAT16)
    detector = PlumeDetector(path)
    assert detector.prepare(frame())[0].dtype == np.float16
    grey = np.zeros((480, 640), dtype=np.uint8)
    bgra = np.zeros((480, 640, 4), dtype=np.uint8)
    tiny = np.zeros((7, 3, 3), dtype=np.uint8)
    for image in (grey, bgra, tiny):
        assert len(detector.detect(image)) == 1
    for bad, why in (
        (np.zeros((480, 640, 3), dtype=np.float32), "uint8"),
        (np.zeros((480, 640, 2), dtype=np.uint8), "H x W x 3"),
        (np.zeros((0, 640, 3), dtype=np.uint8), "H x W x 3"),
        ([[0, 0, 0]], "numpy image array"),
        (None, "numpy image array"),
    ):
        with pytest.raises(FrameRefused, match=why):
            detector.detect(bad)


# ------------------------------------------------------------------- letterbox
@pytest.mark.parametrize("frame_hw", [(480, 640), (640, 480), (100, 37), (320, 320), (1080, 1920)])
def test_letterbox_round_trip(frame_hw):
    """A white rectangle drawn in the frame lands where the scale and padding say, and
    to_frame maps that back onto the rectangle."""
    h, w = frame_hw
    rect = np.array([[0.2 * w, 0.3 * h, 0.7 * w, 0.8 * h]])
    image = np.zeros((h, w, 3), dtype=np.uint8)
    x0, y0, x1, y1 = (int(round(v)) for v in rect[0])
    image[y0:y1, x0:x1] = 255
    fit = letterbox(image, (NET, NET))
    assert fit.image.shape == (NET, NET, 3)
    net = rect.copy()
    net[:, [0, 2]] = net[:, [0, 2]] * fit.scale_x + fit.pad_x_px
    net[:, [1, 3]] = net[:, [1, 3]] * fit.scale_y + fit.pad_y_px
    ys, xs = np.nonzero(fit.image[:, :, 0] > 127)
    found = np.array([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1], dtype=float)
    assert np.abs(found - net[0]).max() <= 1.0 + 1.0 / min(fit.scale_x, 1.0)
    assert np.allclose(to_frame(net, fit, frame_hw), rect)
    # the padding is the exporters' grey
    if fit.pad_y_px >= 1:
        assert (fit.image[0] == 114).all()
    if fit.pad_x_px >= 1:
        assert (fit.image[:, 0] == 114).all()


def test_stretch_fills_the_input():
    fit = stretch(np.zeros((480, 640, 3), dtype=np.uint8), (320, 256))
    assert fit.image.shape == (320, 256, 3)
    assert (fit.scale_x, fit.scale_y) == (256 / 640, 320 / 480)


# ------------------------------------------------------------------- refusals
def _e2e(tmp_path, name="m.onnx", **kwargs):
    out = np.array([[0, 10, 50, 60, 90, 0, 0.8]], dtype=np.float32)
    return constant_model(tmp_path / name, {"output": out}, **kwargs)


@pytest.mark.parametrize(
    "kwargs, why",
    [
        (
            {
                "extra_nodes": (
                    helper.make_node("EfficientNMS_TRT", ["images"], ["nms"], domain="TRT"),
                ),
                "domains": (("TRT", 1),),
            },
            "TensorRT plugin",
        ),
        (
            {"extra_nodes": (helper.make_node("RandomNormalLike", ["images"], ["noise"]),)},
            "draws random numbers",
        ),
        (
            {
                "extra_nodes": (helper.make_node("Plume", ["images"], ["p"], domain="my.ops"),),
                "domains": (("my.ops", 1),),
            },
            "op domain 'my.ops'",
        ),
        ({"input_shape": (1, 1, 320, 320)}, "not a 3-channel image"),
        ({"input_shape": (1, 320, 320, 3)}, "not a 3-channel image"),
        ({"input_type": TensorProto.UINT8}, "not a 3-channel image"),
        ({"input_shape": (1, 3, "height", "width")}, "dynamic size"),
    ],
)
def test_refused_at_load(tmp_path, kwargs, why):
    with pytest.raises(ModelRefused, match=why):
        PlumeDetector(_e2e(tmp_path, **kwargs))


def test_unidentifiable_layout_refused(tmp_path):
    path = constant_model(tmp_path / "odd.onnx", {"out": np.zeros((1, 10, 10))})
    with pytest.raises(
        ModelRefused, match=r"cannot identify the YOLO layout of outputs \(1, 10, 10\)"
    ):
        PlumeDetector(path)


def test_bad_files_and_arguments_refused(tmp_path):
    garbage = tmp_path / "garbage.onnx"
    garbage.write_bytes(b"\xff\xff\xff\xff not protobuf")
    with pytest.raises(ModelRefused, match="not an ONNX model"):
        PlumeDetector(garbage)
    with pytest.raises(ModelRefused, match="no such detector model"):
        PlumeDetector(tmp_path / "missing.onnx")
    path = _e2e(tmp_path)
    for kwargs, why in (
        ({"layout": "yolov9"}, "valid are auto, yolov5"),
        ({"resize": "crop"}, "valid are letterbox, stretch"),
        ({"threads": 0}, "threads must be"),
        ({"conf": 1.5}, "conf must be in 0..1"),
    ):
        with pytest.raises(ModelRefused, match=why):
            PlumeDetector(path, **kwargs)


def test_session_is_set_for_a_pi(tmp_path):
    options = session_options(3)
    assert options.intra_op_num_threads == 3
    assert options.inter_op_num_threads == 1
    assert options.execution_mode.name == "ORT_SEQUENTIAL"
    assert options.graph_optimization_level.name == "ORT_ENABLE_ALL"
    assert options.get_session_config_entry("session.intra_op.allow_spinning") == "0"
    assert PlumeDetector(_e2e(tmp_path), threads=2).threads == 2


# ------------------------------------------------------------------- the op reader
def test_op_reader_agrees_with_onnx(tmp_path):
    """model_ops against the onnx package's own parse, with a subgraph (If branches)."""
    then_graph = helper.make_graph(
        [helper.make_node("Relu", ["x"], ["t"])],
        "then",
        [],
        [helper.make_tensor_value_info("t", TensorProto.FLOAT, [1])],
    )
    else_graph = helper.make_graph(
        [helper.make_node("Sigmoid", ["x"], ["e"], domain="com.microsoft")],
        "else",
        [],
        [helper.make_tensor_value_info("e", TensorProto.FLOAT, [1])],
    )
    branch = helper.make_node("If", ["c"], ["y"], then_branch=then_graph, else_branch=else_graph)
    path = _e2e(tmp_path, extra_nodes=(branch,), domains=(("com.microsoft", 1),))
    read = read_model(path.read_bytes())
    model = onnx.load(str(path))

    def walk(graph):
        for node in graph.node:
            yield (node.domain, node.op_type)
            for attribute in node.attribute:
                for sub in [attribute.g] if attribute.HasField("g") else list(attribute.graphs):
                    yield from walk(sub)

    assert sorted(read.nodes) == sorted(walk(model.graph))
    assert ("com.microsoft", "Sigmoid") in read.nodes
    assert set(read.opset_domains) == {o.domain for o in model.opset_import}


def test_a_sidecar_sets_the_detector(tmp_path):
    from osl_lite.perception.detector import sidecar_options

    path = _e2e(tmp_path)
    assert sidecar_options(path) == {}
    path.with_suffix(".json").write_text('{"detector": {"conf": 0.85, "other": 1}}')
    assert sidecar_options(path) == {"conf": 0.85}
    assert PlumeDetector(path, **sidecar_options(path)).detect(frame()) == []  # 0.8 < 0.85
    path.with_suffix(".json").write_text("{not json")
    with pytest.raises(ModelRefused, match="not a readable sidecar"):
        sidecar_options(path)
