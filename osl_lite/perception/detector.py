"""The plume detector: a YOLO export in ONNX, run by onnxruntime on a BGR frame.

    frame (H x W x 3 BGR uint8)
    -> letterbox to the network's S_h x S_w (grey 114 padding) or a plain stretch
    -> RGB, CHW, float32 / 255, batch of one
    -> session.run -> decode the layout's rows into (x0, y0, x1, y1, score, cls)
       in the network's input pixels, the family's score rule
    -> non-maximum suppression per class in that frame (cv2.dnn.NMSBoxesBatched)
    -> boxes mapped back to the frame's pixels and clipped

Layouts (shared/reference/runtime.md section 1), told apart by the outputs' count and
shapes and the stride sum N = sum over s in (8, 16, 32) of (S_h / s)(S_w / s):

| layout           | outputs                 | rows                               | score          |
|------------------|-------------------------|------------------------------------|----------------|
| yolov5           | (1, 3N, 5 + nc)         | cx, cy, w, h, obj, cls...          | obj cls        |
| yolov7-grid      | (1, 3N, 5 + nc)         | the same (export.py --grid)        | obj if nc == 1, else obj cls |
| yolov7-raw       | 3 x (1, 3, H, W, 5 + nc)| logits; decoded with `anchors`     | as yolov7-grid |
| yolov7-end2end   | (n, 7)                  | batch, x0, y0, x1, y1, cls, score  | as exported, no NMS here |
| yolov8           | (1, 4 + nc, N)          | cx, cy, w, h, cls... (transposed)  | max cls        |
| yolov8-nms       | (1, 300, 6)             | x0, y0, x1, y1, score, cls         | as exported, no NMS here |

yolov5 and yolov7-grid share a shape; "auto" takes yolov5 when the file carries the
`stride` metadata yolov5's exporter writes, else yolov7-grid (yolov7 writes none). The
candidate rule and suppression follow each exporter's own `non_max_suppression`: a row
is a candidate when obj > conf (v5 / v7) or max cls > conf (v8), then score > conf,
best class only, suppression per class at `iou`, at most MAX_DETECTIONS kept.

Refused at load, one line each (ModelRefused): a file onnxruntime cannot read, a
TensorRT plugin (EfficientNMS_TRT and its kin run only in TensorRT), a random-number
op (a dynamo export of yolov7's TRT NMS traces it and returns random boxes), an op of a
domain onnxruntime does not own, an input that is not a fixed-size 3-channel image, a
layout that cannot be identified. A frame of the wrong size is letterboxed like any
other; one that is not an image is refused (FrameRefused), never a crash.

onnxruntime is set for a Raspberry Pi: sequential execution, full graph optimisation,
`threads` intra-op threads and no spinning (a spinning pool burns 3x the CPU for a 1.7x
speed-up, runtime.md section 2, and the control loop shares the cores).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from osl_lite.inputs import SIDECAR_MAX_BYTES, InputError, read_json
from osl_lite.onnx.model_file import DETECTOR, OnnxRefused, read_model_file
from osl_lite.onnx.models import detector_model
from osl_lite.onnx.session import new_session, session_options
from osl_lite.types import PlumeBox

__all__ = ["SHIPPED_MODEL", "PlumeDetector", "session_options"]

# The detector this project ships (trained on rendered frames, tools/train_detector.py),
# as the models folder was when this module was imported (onnx/models.py
# `detector_model()` asks again).
SHIPPED_MODEL = detector_model()
LAYOUTS: tuple[str, ...] = (
    "auto",
    "yolov5",
    "yolov7-grid",
    "yolov7-raw",
    "yolov7-end2end",
    "yolov8",
    "yolov8-nms",
)
RESIZE_MODES: tuple[str, ...] = ("letterbox", "stretch")
STRIDES_PX: tuple[int, ...] = (8, 16, 32)  # P3, P4, P5 of every YOLO export here
PAD_GREY = 114  # the letterbox padding of yolov5 / v7 / ultralytics
MAX_DETECTIONS = 300  # max_det of the exporters' predictors
MAX_WH_PX = 7680.0  # ultralytics' class offset; NMSBoxesBatched does the same per class
MAX_INPUT_PX = 2048  # a YOLO export's input side is 320 .. 1280; 8192^2 is 1.9 GB a frame
FLOAT_INPUTS: dict[str, type] = {"tensor(float)": np.float32, "tensor(float16)": np.float16}


class ModelRefused(ValueError):
    """The model cannot be used; the message says why and what would work."""


class FrameRefused(ValueError):
    """The frame is not an image the detector can read; the message says what it is."""


@dataclass(frozen=True, slots=True)
class Detection:
    """One box in pixels of the original frame (x right, y down), its score and class."""

    x0: float
    y0: float
    x1: float
    y1: float
    score: float
    cls: int


@dataclass(frozen=True, slots=True)
class Resized:
    """How a frame was fitted to the network: x_net = x_frame * scale_x + pad_x."""

    image: np.ndarray  # S_h x S_w x 3 BGR uint8
    scale_x: float
    scale_y: float
    pad_x_px: float
    pad_y_px: float


SIDECAR_OPTIONS = ("layout", "conf", "iou", "resize")  # what a sidecar's "detector" may set


def sidecar_options(model_path: str | Path) -> dict:
    """The detector settings a model's sidecar (MODEL.json beside MODEL.onnx) gives in its
    "detector" table (layout, conf, iou, resize), each of its type; {} without a sidecar.
    ModelRefused (one line) for a sidecar that cannot be read or a value of a wrong type;
    PlumeDetector checks the values' ranges."""
    sidecar = Path(model_path).with_suffix(".json")
    if not sidecar.exists() and not sidecar.is_symlink():
        return {}
    try:
        data = read_json(sidecar, "sidecar", SIDECAR_MAX_BYTES)
    except InputError as exc:
        raise ModelRefused(f"not a readable sidecar ({exc})") from None
    table = data.get("detector", {}) if isinstance(data, dict) else None
    if not isinstance(table, dict):
        raise ModelRefused(f'{sidecar}: "detector" must be a table of {list(SIDECAR_OPTIONS)}')
    options = {key: table[key] for key in SIDECAR_OPTIONS if key in table}
    for key, value in options.items():
        numeric = key in ("conf", "iou")
        if numeric and (isinstance(value, bool) or not isinstance(value, int | float)):
            raise ModelRefused(f"{sidecar}: detector.{key} must be a number, got {value!r}")
        if not numeric and not isinstance(value, str):
            raise ModelRefused(f"{sidecar}: detector.{key} must be a string, got {value!r}")
    return options


def plume_box(detections: list[Detection], plume_class: int, width_px: int) -> PlumeBox | None:
    """The best-scoring detection of the plume class as the arbiter's PlumeBox: its
    centre column and width [px] in a frame `width_px` wide; None without one."""
    plumes = [d for d in detections if d.cls == plume_class]
    if not plumes:
        return None
    best = max(plumes, key=lambda d: d.score)
    return PlumeBox(0.5 * (best.x0 + best.x1), best.x1 - best.x0, width_px)


def letterbox(bgr: np.ndarray, size_hw: tuple[int, int]) -> Resized:
    """yolov7 `letterbox(auto=False)`: r = min(S_h / h, S_w / w), resized to
    (round(w r), round(h r)), centred with grey 114 borders."""
    h, w = bgr.shape[:2]
    net_h, net_w = size_hw
    r = min(net_h / h, net_w / w)
    new_w, new_h = int(round(w * r)), int(round(h * r))
    dw, dh = (net_w - new_w) / 2.0, (net_h - new_h) / 2.0
    if (new_w, new_h) != (w, h):
        bgr = cv2.resize(bgr, (new_w, new_h), interpolation=cv2.INTER_LINEAR)
    # the exporters' rounding: an odd padding puts the extra pixel bottom / right
    top, bottom = int(round(dh - 0.1)), int(round(dh + 0.1))
    left, right = int(round(dw - 0.1)), int(round(dw + 0.1))
    image = cv2.copyMakeBorder(
        bgr, top, bottom, left, right, cv2.BORDER_CONSTANT, value=(PAD_GREY,) * 3
    )
    return Resized(image, r, r, dw, dh)


def stretch(bgr: np.ndarray, size_hw: tuple[int, int]) -> Resized:
    """A plain resize to S_h x S_w (Roboflow's "Stretch to"), aspect not kept."""
    h, w = bgr.shape[:2]
    net_h, net_w = size_hw
    image = cv2.resize(bgr, (net_w, net_h), interpolation=cv2.INTER_LINEAR)
    return Resized(image, net_w / w, net_h / h, 0.0, 0.0)


def to_frame(boxes_net: np.ndarray, fit: Resized, frame_hw: tuple[int, int]) -> np.ndarray:
    """Boxes (n x 4, x0 y0 x1 y1) from network pixels to the frame's, clipped:
    x_frame = (x_net - pad_x) / scale_x."""
    out = boxes_net.astype(np.float64).copy()
    out[:, [0, 2]] = (out[:, [0, 2]] - fit.pad_x_px) / fit.scale_x
    out[:, [1, 3]] = (out[:, [1, 3]] - fit.pad_y_px) / fit.scale_y
    h, w = frame_hw
    out[:, [0, 2]] = out[:, [0, 2]].clip(0.0, w)
    out[:, [1, 3]] = out[:, [1, 3]].clip(0.0, h)
    return out


def cells(size_hw: tuple[int, int]) -> int:
    """N = sum over strides s of (S_h / s)(S_w / s): one row per cell (and anchor)."""
    return sum((size_hw[0] // s) * (size_hw[1] // s) for s in STRIDES_PX)


def _dims(shape: Sequence[object]) -> tuple[int | None, ...]:
    """onnxruntime's shape, symbolic dims (strings, None) as None."""
    return tuple(d if isinstance(d, int) else None for d in shape)


def identify_layout(
    outputs: Sequence[tuple[int | None, ...]], size_hw: tuple[int, int], has_stride_meta: bool
) -> str:
    """The layout of these output shapes for an input of size_hw (module table), or
    ModelRefused naming the shapes."""
    n = cells(size_hw)
    if len(outputs) == 3 and all(len(s) == 5 and s[1] == 3 for s in outputs):
        return "yolov7-raw"
    if len(outputs) == 1:
        shape = outputs[0]
        if len(shape) == 2 and shape[1] == 7:
            return "yolov7-end2end"
        if len(shape) == 3:
            _, rows, cols = shape
            if rows == 3 * n and cols is not None and cols >= 6:
                return "yolov5" if has_stride_meta else "yolov7-grid"
            if cols == n and rows is not None and rows >= 5:
                return "yolov8"
            if cols == 6:
                return "yolov8-nms"
    shapes = ", ".join(str(tuple("?" if d is None else d for d in s)) for s in outputs)
    raise ModelRefused(
        f"cannot identify the YOLO layout of outputs {shapes} for a {size_hw[0]}x{size_hw[1]} "
        f"input: expected (1, {3 * n}, 5+nc) yolov5/yolov7 --grid, (n, 7) yolov7 --end2end, "
        f"(1, 4+nc, {n}) yolov8/yolo11, (1, 300, 6) yolov8 nms=True, or three raw heads"
    )


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-x))


def decode_raw_heads(
    heads: Sequence[np.ndarray], anchors_px: Sequence[Sequence[float]], size_hw: tuple[int, int]
) -> np.ndarray:
    """yolov7's Detect head on raw logits t (1, 3, ny, nx, 5 + nc) -> rows (3N, 5 + nc):
    y = sigmoid(t); xy = (2 y_xy - 0.5 + grid) stride; wh = (2 y_wh)^2 anchor."""
    rows = []
    for head, anchors in zip(heads, anchors_px, strict=True):
        _, na, ny, nx, _ = head.shape
        stride = size_hw[0] / ny
        y = _sigmoid(head[0].astype(np.float64))  # (na, ny, nx, no)
        gy, gx = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
        grid = np.stack((gx, gy), axis=-1)  # (ny, nx, 2): x then y
        anchor = np.asarray(anchors, dtype=np.float64).reshape(na, 1, 1, 2)
        y[..., 0:2] = (y[..., 0:2] * 2.0 - 0.5 + grid) * stride
        y[..., 2:4] = (y[..., 2:4] * 2.0) ** 2 * anchor
        rows.append(y.reshape(-1, y.shape[-1]))
    return np.concatenate(rows, axis=0)


def _xywh_to_xyxy(xywh: np.ndarray) -> np.ndarray:
    half = xywh[:, 2:4] / 2.0
    return np.concatenate((xywh[:, 0:2] - half, xywh[:, 0:2] + half), axis=1)


def candidates_v5v7(rows: np.ndarray, conf: float, obj_only: bool) -> np.ndarray:
    """(n, 6) x0 y0 x1 y1 score cls from (N, 5 + nc) rows: obj > conf, score = obj cls
    (obj alone for yolov7 with one class), best class, score > conf."""
    rows = rows[rows[:, 4] > conf]
    obj = rows[:, 4:5]
    scores = np.repeat(obj, rows.shape[1] - 5, axis=1) if obj_only else rows[:, 5:] * obj
    cls = scores.argmax(axis=1)
    best = scores[np.arange(len(rows)), cls]
    keep = best > conf
    return np.column_stack((_xywh_to_xyxy(rows[keep, :4]), best[keep], cls[keep]))


def candidates_v8(rows_t: np.ndarray, conf: float) -> np.ndarray:
    """(n, 6) from ultralytics' (4 + nc, N): transposed, score = max cls > conf."""
    rows = rows_t.T
    scores = rows[:, 4:]
    cls = scores.argmax(axis=1)
    best = scores[np.arange(len(rows)), cls]
    keep = best > conf
    return np.column_stack((_xywh_to_xyxy(rows[keep, :4]), best[keep], cls[keep]))


def suppress(boxes: np.ndarray, iou: float) -> np.ndarray:
    """Non-maximum suppression per class (cv2.dnn.NMSBoxesBatched), best first, at most
    MAX_DETECTIONS rows of (x0 y0 x1 y1 score cls)."""
    if len(boxes) == 0:
        return boxes.reshape(0, 6)
    xywh = np.column_stack((boxes[:, 0:2], boxes[:, 2:4] - boxes[:, 0:2])).astype(np.float64)
    # score_threshold 0: the conf rule above already chose the candidates
    keep = cv2.dnn.NMSBoxesBatched(
        xywh, boxes[:, 4].astype(np.float32), boxes[:, 5].astype(np.int32), 0.0, iou
    )
    keep = np.asarray(keep, dtype=np.int64).reshape(-1)[:MAX_DETECTIONS]
    return boxes[keep]


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:300]


def layout_fits(
    layout: str, outputs: Sequence[tuple[int | None, ...]], size_hw: tuple[int, int]
) -> bool:
    """Whether output shapes can be read as `layout` (module table) for an input of
    size_hw: a dimension the layout reads must be known and right (a symbolic batch or
    box count may stay symbolic)."""
    n = cells(size_hw)
    if layout == "yolov7-raw":
        return len(outputs) == 3 and all(len(s) == 5 and s[1] == 3 and s[4] for s in outputs)
    if len(outputs) != 1:
        return False
    shape = outputs[0]
    if layout == "yolov7-end2end":
        return len(shape) == 2 and shape[1] == 7
    if len(shape) != 3:
        return False
    _, rows, cols = shape
    if layout in ("yolov5", "yolov7-grid"):
        return rows == 3 * n and cols is not None and cols >= 6
    if layout == "yolov8":
        return cols == n and rows is not None and rows >= 5
    return cols == 6  # yolov8-nms


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:300]


class PlumeDetector:
    """A YOLO export as a plume detector (module docstring). `detect(bgr)` -> Detections.

    `layout` "auto" identifies the layout from the outputs; a layout given must fit them
    (`layout_fits`), else ModelRefused. The model file is read through the ONNX layer
    (onnx/model_file.py: DETECTOR's size cap, `max_bytes` to raise it); an input side
    over `max_input_px` is refused (every frame would be that big)."""

    def __init__(
        self,
        model_path: str | Path,
        *,
        layout: str = "auto",
        conf: float = 0.25,
        iou: float = 0.45,
        anchors: Sequence[Sequence[float]] | None = None,
        resize: str = "letterbox",
        threads: int = 1,
        max_bytes: int = DETECTOR.max_bytes,
        max_input_px: int = MAX_INPUT_PX,
    ) -> None:
        if not isinstance(layout, str) or layout not in LAYOUTS:
            raise ModelRefused(f"layout {layout!r}: valid are {', '.join(LAYOUTS)}")
        if not isinstance(resize, str) or resize not in RESIZE_MODES:
            raise ModelRefused(f"resize {resize!r}: valid are {', '.join(RESIZE_MODES)}")
        if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in (conf, iou)):
            raise ModelRefused(f"conf and iou must be numbers, got {conf!r}, {iou!r}")
        if not (0.0 <= conf < 1.0 and 0.0 < iou <= 1.0):
            raise ModelRefused(f"conf must be in 0..1 and iou in (0, 1], got {conf}, {iou}")
        if not isinstance(threads, int) or threads < 1:
            raise ModelRefused(f"threads must be an integer >= 1, got {threads!r}")
        path = Path(model_path)
        kind = dataclasses.replace(DETECTOR, max_bytes=max_bytes)
        try:
            self.session = new_session(read_model_file(path, kind), threads)
        except OnnxRefused as exc:
            raise ModelRefused(str(exc)) from None
        self.path = path
        self.conf, self.iou, self.resize, self.threads = float(conf), float(iou), resize, threads
        self.input_name, self.input_dtype, self.size_hw = self._check_input(max_input_px)
        outputs = [_dims(o.shape) for o in self.session.get_outputs()]
        meta = self.session.get_modelmeta().custom_metadata_map
        found = (
            identify_layout(outputs, self.size_hw, "stride" in meta) if layout == "auto" else None
        )
        if layout != "auto" and not layout_fits(layout, outputs, self.size_hw):
            shapes = ", ".join(str(tuple("?" if d is None else d for d in o)) for o in outputs)
            raise ModelRefused(
                f"{path}: layout {layout} does not fit the model's outputs {shapes} for a "
                f"{self.size_hw[0]}x{self.size_hw[1]} input; leave the layout to auto"
            )
        self.layout = found or layout
        self._outputs = outputs
        self.anchors = self._check_anchors(anchors, outputs)

    def _check_input(self, max_input_px: int) -> tuple[str, type, tuple[int, int]]:
        inputs = self.session.get_inputs()
        described = ", ".join(f"{i.name} {i.type} {tuple(i.shape)}" for i in inputs)
        expected = "one float image input of fixed shape (1, 3, H, W), as a YOLO export has"
        if len(inputs) != 1:
            raise ModelRefused(f"the model has inputs {described}; expected {expected}")
        (image,) = inputs
        shape = _dims(image.shape)
        if len(shape) != 4 or shape[1] != 3 or image.type not in FLOAT_INPUTS:
            raise ModelRefused(f"input {described} is not a 3-channel image; expected {expected}")
        if shape[2] is None or shape[3] is None or shape[0] not in (1, None):
            raise ModelRefused(
                f"input {described} has a dynamic size; export with a fixed --img-size / imgsz"
            )
        if not (0 < shape[2] <= max_input_px and 0 < shape[3] <= max_input_px):
            raise ModelRefused(
                f"input {described} is over {max_input_px} px a side: every frame would be "
                f"resized to it; export with a smaller --img-size / imgsz"
            )
        return image.name, FLOAT_INPUTS[image.type], (shape[2], shape[3])

    def _check_anchors(
        self, anchors: Sequence[Sequence[float]] | None, outputs: list[tuple[int | None, ...]]
    ) -> np.ndarray | None:
        if self.layout != "yolov7-raw":
            return None
        if anchors is None:
            raise ModelRefused(
                "the model has yolov7's three raw heads and no anchors are in the file: give "
                "anchors (3 rows of 6 px, e.g. yolov7-tiny's [[10,13,16,30,33,23], ...]) or "
                "export with --grid"
            )
        table = np.asarray(anchors, dtype=np.float64)
        if table.shape != (len(outputs), 6) or not np.all(np.isfinite(table) & (table > 0)):
            raise ModelRefused(
                f"anchors must be {len(outputs)} rows of 6 positive px (3 anchors w, h per head), "
                f"got shape {table.shape}"
            )
        return table

    # ---------------------------------------------------------------- per frame
    def prepare(self, bgr: np.ndarray) -> tuple[np.ndarray, Resized]:
        """The network's input (1, 3, S_h, S_w) and how the frame was fitted."""
        frame = as_bgr(bgr)
        fit = (letterbox if self.resize == "letterbox" else stretch)(frame, self.size_hw)
        rgb = fit.image[:, :, ::-1].transpose(2, 0, 1)  # BGR -> RGB, HWC -> CHW
        blob = np.ascontiguousarray(rgb[np.newaxis], dtype=np.float32) / 255.0
        return blob.astype(self.input_dtype, copy=False), fit

    def detect(self, bgr_image: np.ndarray) -> list[Detection]:
        """The plume boxes in a BGR frame, best first; FrameRefused for a non-image."""
        blob, fit = self.prepare(bgr_image)
        outputs = [
            np.asarray(o, dtype=np.float32) for o in self.session.run(None, {self.input_name: blob})
        ]
        shapes = [tuple(o.shape) for o in outputs]
        if not layout_fits(self.layout, shapes, self.size_hw) or not all(
            np.all(np.isfinite(o)) for o in outputs
        ):
            raise FrameRefused(
                f"the model's outputs {shapes} for this frame are not finite {self.layout} rows"
            )
        boxes = self.decode(outputs)
        frame_hw = (int(bgr_image.shape[0]), int(bgr_image.shape[1]))
        xyxy = to_frame(boxes[:, :4], fit, frame_hw)
        return [
            Detection(*(float(v) for v in xyxy[i]), float(boxes[i, 4]), int(boxes[i, 5]))
            for i in range(len(boxes))
        ]

    def decode(self, outputs: list[np.ndarray]) -> np.ndarray:
        """(n, 6) x0 y0 x1 y1 score cls in network pixels, suppressed, best first."""
        layout, conf = self.layout, self.conf
        if layout == "yolov7-end2end":  # [batch, x0, y0, x1, y1, cls, score], NMS done
            rows = outputs[0].reshape(-1, 7)
            rows = rows[(rows[:, 0] == 0) & (rows[:, 6] > conf)]
            boxes = np.column_stack((rows[:, 1:5], rows[:, 6], rows[:, 5]))
            return boxes[np.argsort(-boxes[:, 4], kind="stable")][:MAX_DETECTIONS]
        if layout == "yolov8-nms":  # [x0, y0, x1, y1, score, cls], zero-padded, NMS done
            rows = outputs[0].reshape(-1, 6)
            rows = rows[rows[:, 4] > conf]
            return rows[np.argsort(-rows[:, 4], kind="stable")][:MAX_DETECTIONS]
        if layout == "yolov8":
            return suppress(candidates_v8(outputs[0][0], conf), self.iou)
        if layout == "yolov7-raw":
            assert self.anchors is not None
            rows = decode_raw_heads(outputs, self.anchors, self.size_hw)
        else:
            rows = outputs[0][0]
        nc = rows.shape[1] - 5
        obj_only = layout != "yolov5" and nc == 1  # yolov7: one class, cls_conf ignored
        return suppress(candidates_v5v7(rows, conf, obj_only), self.iou)


def as_bgr(image: object) -> np.ndarray:
    """The frame as H x W x 3 uint8 BGR: grey and BGRA converted; else FrameRefused."""
    if not isinstance(image, np.ndarray):
        raise FrameRefused(f"a frame is a numpy image array, got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise FrameRefused(f"a frame is 8-bit (uint8), got {image.dtype}")
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    if image.ndim == 2:
        image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    elif image.ndim == 3 and image.shape[2] == 4:
        image = cv2.cvtColor(image, cv2.COLOR_BGRA2BGR)
    if image.ndim != 3 or image.shape[2] != 3 or min(image.shape[:2]) < 1:
        raise FrameRefused(f"a frame is H x W x 3 BGR, got shape {image.shape}")
    if not math.prod(image.shape):
        raise FrameRefused("the frame is empty")
    return image
