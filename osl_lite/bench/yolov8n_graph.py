"""A YOLOv8n-architecture ONNX graph with seeded random weights, laid out as
`yolo export format=onnx` writes it: the bench's stand-in for a user's own YOLOv8n
(bench/detector.py). Built with onnx.helper from numpy arrays; no ultralytics, no torch.

ultralytics' yolov8.yaml at scale n (depth 0.33, width 0.25, max channels 1024: channels
64/128/256/512/1024 become 16/32/64/128/256, C2f repeats 3/6 become 1/2), every Conv
fused as a fused model exports it (Conv2d with BN folded into its bias, then SiLU as
Sigmoid and Mul):

| #  | module             | from     | channels in -> out | stride |
|----|--------------------|----------|--------------------|--------|
| 0  | Conv k3 s2         | image    | 3 -> 16            | 2      |
| 1  | Conv k3 s2         | 0        | 16 -> 32           | 4      |
| 2  | C2f n1, shortcut   | 1        | 32 -> 32           | 4      |
| 3  | Conv k3 s2         | 2        | 32 -> 64           | 8      |
| 4  | C2f n2, shortcut   | 3        | 64 -> 64           | 8      |
| 5  | Conv k3 s2         | 4        | 64 -> 128          | 16     |
| 6  | C2f n2, shortcut   | 5        | 128 -> 128         | 16     |
| 7  | Conv k3 s2         | 6        | 128 -> 256         | 32     |
| 8  | C2f n1, shortcut   | 7        | 256 -> 256         | 32     |
| 9  | SPPF k5            | 8        | 256 -> 256         | 32     |
| 10 | Upsample x2, Concat| 9, 6     | 256 + 128 -> 384   | 16     |
| 12 | C2f n1             | 11       | 384 -> 128         | 16     |
| 13 | Upsample x2, Concat| 12, 4    | 128 + 64 -> 192    | 8      |
| 15 | C2f n1 (P3)        | 14       | 192 -> 64          | 8      |
| 16 | Conv k3 s2, Concat | 15, 12   | 64 + 128 -> 192    | 16     |
| 18 | C2f n1 (P4)        | 17       | 192 -> 128         | 16     |
| 19 | Conv k3 s2, Concat | 18, 9    | 128 + 256 -> 384   | 32     |
| 21 | C2f n1 (P5)        | 20       | 384 -> 256         | 32     |
| 22 | Detect             | 15,18,21 | box 64, cls nc     | 8,16,32|

C2f(c1, c2, n): c = c2 / 2; Conv 1x1 c1 -> 2c, split in two halves, n Bottlenecks (Conv
k3, Conv k3; + input with shortcut) each on the last piece, all (2 + n) pieces
concatenated, Conv 1x1 -> c2. SPPF: Conv 1x1 c1 -> c1 / 2, three MaxPool k5 s1 in a row,
the four concatenated, Conv 1x1 -> c2. Detect (reg_max 16): per level, box branch Conv k3
-> 64, Conv k3 -> 64, Conv2d 1x1 -> 64; class branch Conv k3 -> c3, Conv k3 -> c3, Conv2d
1x1 -> nc, c3 = max(64, min(nc, 100)); the levels flattened and concatenated to
(1, 64 + nc, N), N = sum over s of (H / s)(W / s). DFL: the 64 box rows as 4 sides x 16
bins, softmax over the bins, expectation sum_i i p_i (a fixed 1x1 Conv of weights
0..15) = distances (l, t, r, b) in stride units; then, with a the cell centre (x + 0.5,
y + 0.5) and s its stride:

    x1y1 = a - (l, t),  x2y2 = a + (r, b)
    (cx, cy, w, h) = ((x1y1 + x2y2) / 2, x2y2 - x1y1) * s     [input px]
    output0 = concat((cx, cy, w, h), sigmoid(cls))            (1, 4 + nc, N)

The parameters are ultralytics' own count for the fused YOLOv8n, 3,151,904 at nc = 80
("YOLOv8n summary (fused): ... 3,151,904 parameters ... 8.7 GFLOPs");
tests/test_yolov8n_graph.py counts them in the written file. Weights: seeded normal,
std 1 / sqrt(fan_in); biases 0, except the heads' last convs, set as ultralytics'
`Detect.bias_init` sets a fresh model's (box 1.0, class log(5 / nc / (640 / s)^2)), so
that, as from a model that sees nothing it knows, almost no box passes a 0.25 threshold.
The metadata is what ultralytics writes that the runtime could read (stride, task,
imgsz, names). The latency is the architecture's, not a trained model's accuracy.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

OPSET = 17  # an opset ultralytics' exporter writes and every onnxruntime >= 1.17 runs
REG_MAX = 16  # DFL bins per box side
STRIDES_PX = (8, 16, 32)  # P3, P4, P5
WIDTH = 0.25  # scale n: width multiple
DEPTH = 0.33  # scale n: depth multiple
MAX_CHANNELS = 1024
PARAMETERS_NC80 = 3_151_904  # ultralytics' fused YOLOv8n, nc = 80 (its model summary)
GFLOPS_640_NC80 = 8.7  # the same summary, at 640 x 640


def channels(c: int) -> int:
    """make_divisible(min(c, max_channels) * width, 8)."""
    return int(math.ceil(min(c, MAX_CHANNELS) * WIDTH / 8) * 8)


def repeats(n: int) -> int:
    """max(round(n * depth), 1)."""
    return max(round(n * DEPTH), 1)


class _Graph:
    """Nodes and initializers as they are added; names made unique by a counter."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.nodes: list[onnx.NodeProto] = []
        self.initializers: list[onnx.TensorProto] = []
        self._count = 0

    def name(self, stem: str) -> str:
        self._count += 1
        return f"/{stem}_{self._count}"

    def constant(self, name: str, value: np.ndarray) -> str:
        self.initializers.append(numpy_helper.from_array(value, name))
        return name

    def op(self, op_type: str, inputs: list[str], n_out: int = 1, **attrs) -> list[str]:
        outs = [self.name(op_type) for _ in range(n_out)]
        self.nodes.append(helper.make_node(op_type, inputs, outs, **attrs))
        return outs

    def conv(
        self,
        x: str,
        c1: int,
        c2: int,
        k: int,
        prefix: str,
        s: int = 1,
        act: bool = True,
        bias: float | np.ndarray = 0.0,
    ) -> str:
        """Conv2d (BN folded into the bias), then SiLU = x sigmoid(x) when `act`."""
        fan_in = c1 * k * k
        weight = self.rng.normal(0.0, 1.0 / math.sqrt(fan_in), (c2, c1, k, k))
        w = self.constant(f"{prefix}.weight", weight.astype(np.float32))
        b = self.constant(f"{prefix}.bias", np.broadcast_to(bias, (c2,)).astype(np.float32))
        pad = k // 2
        (y,) = self.op("Conv", [x, w, b], kernel_shape=[k, k], strides=[s, s], pads=[pad] * 4)
        if not act:
            return y
        (gate,) = self.op("Sigmoid", [y])
        return self.op("Mul", [y, gate])[0]

    def split(self, x: str, sizes: tuple[int, ...], axis: int = 1) -> list[str]:
        sizes_name = self.constant(self.name("split_sizes"), np.asarray(sizes, dtype=np.int64))
        return self.op("Split", [x, sizes_name], n_out=len(sizes), axis=axis)

    def concat(self, xs: list[str], axis: int = 1) -> str:
        return self.op("Concat", xs, axis=axis)[0]

    def reshape(self, x: str, shape: tuple[int, ...]) -> str:
        shape_name = self.constant(self.name("shape"), np.asarray(shape, dtype=np.int64))
        return self.op("Reshape", [x, shape_name])[0]

    def c2f(self, x: str, c1: int, c2: int, n: int, shortcut: bool, prefix: str) -> str:
        c = c2 // 2
        pieces = self.split(self.conv(x, c1, 2 * c, 1, f"{prefix}.cv1.conv"), (c, c))
        for i in range(n):
            y = self.conv(pieces[-1], c, c, 3, f"{prefix}.m.{i}.cv1.conv")
            y = self.conv(y, c, c, 3, f"{prefix}.m.{i}.cv2.conv")
            if shortcut:
                y = self.op("Add", [pieces[-1], y])[0]
            pieces.append(y)
        return self.conv(self.concat(pieces), (2 + n) * c, c2, 1, f"{prefix}.cv2.conv")

    def sppf(self, x: str, c1: int, c2: int, prefix: str) -> str:
        c_ = c1 // 2
        pieces = [self.conv(x, c1, c_, 1, f"{prefix}.cv1.conv")]
        for _ in range(3):
            pool = self.op(
                "MaxPool", [pieces[-1]], kernel_shape=[5, 5], strides=[1, 1], pads=[2] * 4
            )
            pieces.append(pool[0])
        return self.conv(self.concat(pieces), 4 * c_, c2, 1, f"{prefix}.cv2.conv")

    def upsample(self, x: str) -> str:
        scales = self.constant(self.name("scales"), np.asarray((1, 1, 2, 2), dtype=np.float32))
        return self.op(
            "Resize",
            [x, "", scales],
            mode="nearest",
            coordinate_transformation_mode="asymmetric",
            nearest_mode="floor",
        )[0]


def _anchors(size_hw: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """ultralytics' make_anchors(offset 0.5): cell centres (1, 2, N) in stride units,
    row-major per level, and each cell's stride (1, N) [px]."""
    points, strides = [], []
    for s in STRIDES_PX:
        h, w = size_hw[0] // s, size_hw[1] // s
        sy, sx = np.meshgrid(np.arange(h) + 0.5, np.arange(w) + 0.5, indexing="ij")
        points.append(np.stack((sx, sy), axis=0).reshape(2, -1))
        strides.append(np.full(h * w, float(s)))
    anchors = np.concatenate(points, axis=1)[np.newaxis].astype(np.float32)
    return anchors, np.concatenate(strides)[np.newaxis].astype(np.float32)


def build_yolov8n(size_hw: tuple[int, int] = (640, 640), nc: int = 80, seed: int = 0):
    """The model (onnx.ModelProto) for a fixed (1, 3, H, W) input; H, W multiples of 32."""
    if size_hw[0] % 32 or size_hw[1] % 32 or min(size_hw) < 32:
        raise ValueError(f"the input must be a multiple of 32 px, got {size_hw}")
    g = _Graph(np.random.default_rng(seed))
    ch = {c: channels(c) for c in (64, 128, 256, 512, 1024)}
    # backbone
    x = g.conv("images", 3, ch[64], 3, "model.0.conv", s=2)
    x = g.conv(x, ch[64], ch[128], 3, "model.1.conv", s=2)
    x = g.c2f(x, ch[128], ch[128], repeats(3), True, "model.2")
    x = g.conv(x, ch[128], ch[256], 3, "model.3.conv", s=2)
    p3 = g.c2f(x, ch[256], ch[256], repeats(6), True, "model.4")
    x = g.conv(p3, ch[256], ch[512], 3, "model.5.conv", s=2)
    p4 = g.c2f(x, ch[512], ch[512], repeats(6), True, "model.6")
    x = g.conv(p4, ch[512], ch[1024], 3, "model.7.conv", s=2)
    x = g.c2f(x, ch[1024], ch[1024], repeats(3), True, "model.8")
    p5 = g.sppf(x, ch[1024], ch[1024], "model.9")
    # neck: top-down (FPN), then bottom-up (PAN)
    x = g.concat([g.upsample(p5), p4])
    h4 = g.c2f(x, ch[1024] + ch[512], ch[512], repeats(3), False, "model.12")
    x = g.concat([g.upsample(h4), p3])
    out3 = g.c2f(x, ch[512] + ch[256], ch[256], repeats(3), False, "model.15")
    x = g.concat([g.conv(out3, ch[256], ch[256], 3, "model.16.conv", s=2), h4])
    out4 = g.c2f(x, ch[256] + ch[512], ch[512], repeats(3), False, "model.18")
    x = g.concat([g.conv(out4, ch[512], ch[512], 3, "model.19.conv", s=2), p5])
    out5 = g.c2f(x, ch[512] + ch[1024], ch[1024], repeats(3), False, "model.21")
    # Detect
    levels = (out3, out4, out5)
    level_ch = (ch[256], ch[512], ch[1024])
    c2 = max(16, level_ch[0] // 4, REG_MAX * 4)
    c3 = max(level_ch[0], min(nc, 100))
    no = 4 * REG_MAX + nc
    flat = []
    for i, (x, c, s) in enumerate(zip(levels, level_ch, STRIDES_PX, strict=True)):
        box = g.conv(x, c, c2, 3, f"model.22.cv2.{i}.0.conv")
        box = g.conv(box, c2, c2, 3, f"model.22.cv2.{i}.1.conv")
        box = g.conv(box, c2, 4 * REG_MAX, 1, f"model.22.cv2.{i}.2", act=False, bias=1.0)
        cls = g.conv(x, c, c3, 3, f"model.22.cv3.{i}.0.conv")
        cls = g.conv(cls, c3, c3, 3, f"model.22.cv3.{i}.1.conv")
        prior = math.log(5.0 / nc / (640.0 / s) ** 2)  # Detect.bias_init
        cls = g.conv(cls, c3, nc, 1, f"model.22.cv3.{i}.2", act=False, bias=prior)
        flat.append(g.reshape(g.concat([box, cls]), (1, no, -1)))
    box, cls = g.split(g.concat(flat, axis=2), (4 * REG_MAX, nc))
    n = sum((size_hw[0] // s) * (size_hw[1] // s) for s in STRIDES_PX)
    # DFL: softmax over the 16 bins of each side, expectation sum_i i p_i
    bins = g.op("Transpose", [g.reshape(box, (1, 4, REG_MAX, n))], perm=[0, 2, 1, 3])[0]
    (probs,) = g.op("Softmax", [bins], axis=1)
    dfl_w = np.arange(REG_MAX, dtype=np.float32).reshape(1, REG_MAX, 1, 1)
    (dist,) = g.op("Conv", [probs, g.constant("model.22.dfl.conv.weight", dfl_w)])
    left_top, right_bottom = g.split(g.reshape(dist, (1, 4, n)), (2, 2))
    anchors, strides = _anchors(size_hw)
    a = g.constant("anchors", anchors)
    (x1y1,) = g.op("Sub", [a, left_top])
    (x2y2,) = g.op("Add", [a, right_bottom])
    (xy_sum,) = g.op("Add", [x1y1, x2y2])
    (centre,) = g.op("Div", [xy_sum, g.constant("two", np.asarray(2.0, dtype=np.float32))])
    (wh,) = g.op("Sub", [x2y2, x1y1])
    (xywh,) = g.op("Mul", [g.concat([centre, wh]), g.constant("strides", strides)])
    (scores,) = g.op("Sigmoid", [cls])
    g.nodes.append(helper.make_node("Concat", [xywh, scores], ["output0"], axis=1))

    graph = helper.make_graph(
        g.nodes,
        "main_graph",
        [helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 3, *size_hw])],
        [helper.make_tensor_value_info("output0", TensorProto.FLOAT, [1, 4 + nc, n])],
        initializer=g.initializers,
    )
    model = helper.make_model(
        graph, opset_imports=[helper.make_opsetid("", OPSET)], producer_name="osl-lite"
    )
    model.ir_version = 8
    names = {i: f"class{i}" for i in range(nc)}
    for key, value in (
        ("description", "YOLOv8n architecture, seeded random weights (osl-lite bench)"),
        ("stride", str(max(STRIDES_PX))),
        ("task", "detect"),
        ("batch", "1"),
        ("imgsz", str(list(size_hw))),
        ("names", str(names)),
    ):
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    return model


def write_yolov8n(
    path: Path, size_hw: tuple[int, int] = (640, 640), nc: int = 80, seed: int = 0
) -> Path:
    """build_yolov8n, checked by onnx.checker, saved to `path` (about 12.7 MB at nc 80)."""
    model = build_yolov8n(size_hw, nc, seed)
    onnx.checker.check_model(model)
    onnx.save(model, str(path))
    return path
