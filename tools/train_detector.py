"""Train the shipped plume detector on rendered frames and export it as a YOLOv8-layout
ONNX (what `yolo export format=onnx` writes, so the runtime takes no path of its own).

    python tools/train_detector.py --seed 0            # data, training, export, metrics

Data (automatic labels): frames of the rendered camera (osl_lite/sim/camera_render.py)
from random free poses in the fusion and trace arenas, with the plume model's puffs after
its spin-up. 60 % face the source within the half field of view (the plume somewhere in
the frame, near or far, partly hidden behind boxes or not), 25 % look anywhere (most
without a plume), 15 % face the humidifier with the plume switched off (hard negatives:
the source box without vapour). Each frame gets new lighting. The label is the box of
the pixels whose vapour opacity exceeds 0.1 (camera_render.vapour_box); boxes under
4 px either way count as no plume. Held-out set: other seeds (seed + 1000), and the
trace-unseen arenas, which training never sees.

Network: five stride-2 conv blocks (BN, SiLU) from 3 x 192 x 256 (640 x 480 letterboxed
exactly, r = 0.4) to strides 8, 16, 32, a top-down neck (FPN: stride 32 upsampled into
16, 16 into 8, so a small plume's cell sees the scene around it), a 1 x 1 head per level
of (t_x, t_y, t_w, t_h, t_c), decoded in the graph as yolov5 / v8 do:

    c_x = (g_x + 2 sigmoid(t_x) - 0.5) s,   w = (2 sigmoid(t_w))^2 4 s,   score = sigmoid(t_c)

and written (1, 5, N) with N = 32 x 24 + 16 x 12 + 8 x 6 = 1008 cells (yolov8, nc = 1).
A box is assigned to one level, the one its longer side suits (<= 48, <= 128, larger
px), at its centre cell and the two nearest neighbours. Loss (detection_loss): 1 - CIoU
on the assigned cells; the score a BCE whose target is the assigned cell's own predicted
IoU with the label (yolov5's objectness, yolov8's IoU-aware target) and 0 on every
other cell of every level, so the score ranks how well a box fits and a loose or nested
box on a neighbour or another level scores low. Needs the `train` extra (torch == 2.13.0).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from osl_lite.perception.detector import SHIPPED_MODEL, PlumeDetector, letterbox
from osl_lite.sim.camera_render import (
    CameraRenderer,
    PlumeSnapshot,
    new_lighting,
    vapour_box,
)
from osl_lite.sim.env import OslEnv
from osl_lite.sim.scenarios import get_scenario
from osl_lite.types import STOP, Pose

NET_HW = (192, 256)
STRIDES = (8, 16, 32)
TRAIN_SCENARIOS = (
    "fusion-laminar-v1",
    "fusion-turbulent-v1",
    "trace-train-a-v1",
    "trace-train-b-v1",
)
HELD_OUT_SCENARIOS = ("fusion-turbulent-v1", "trace-unseen-a-v1", "trace-unseen-b-v1")
MIN_BOX_PX = 4  # [px at 640 x 480] smaller vapour is no label
EVAL_CONF = 0.25  # [] the exporters' default: every detection down to it ranks for AP
RUNTIME_CONF = 0.35  # [] the robot and the simulator (sidecar); chosen on a validation set
NMS_IOU = 0.45  # [] the exporters' default suppression IoU
TORCH_THREADS = 2  # the development VM's two cores
BOX_GAIN = 5.0  # [] weight of the box loss against the score loss
EMPTY = PlumeSnapshot(*(np.zeros(0) for _ in range(5)))


def free_pose(scenario, rng: np.random.Generator) -> tuple[float, float]:
    arena = scenario.arena
    while True:
        x = rng.uniform(arena.x_min_m + 0.3, arena.x_max_m - 0.3)
        y = rng.uniform(arena.y_min_m + 0.3, arena.y_max_m - 0.3)
        if not arena.disc_collides(x, y, 0.25):
            return x, y


def render_set(n: int, seed: int, scenario_ids: tuple[str, ...]):
    """n frames (H x W x 3 BGR at 640 x 480) with their labels (x0 y0 x1 y1 or None),
    one at a time."""
    rng = np.random.default_rng(seed)
    per = math.ceil(n / len(scenario_ids))
    made = 0
    for k, scenario_id in enumerate(scenario_ids):
        scenario = get_scenario(scenario_id)
        env = OslEnv(scenario)
        renderer = CameraRenderer(
            scenario.arena, scenario.fans, scenario.source_xy_m, scenario.sensors.camera
        )
        half_fov = math.radians(scenario.sensors.camera.hfov_deg / 2)
        sx, sy = scenario.source_xy_m
        for i in range(per):
            if made == n:
                return
            if i % 40 == 0:  # a new plume every 40 frames
                env.reset(seed=seed * 10000 + k * 1000 + i // 40)
            for _ in range(int(rng.integers(1, 6))):  # the plume moves on between frames
                result = env.step(STOP)
                if result.terminated or result.truncated:
                    env.reset(seed=seed * 10000 + k * 1000 + 500 + i)
            x, y = free_pose(scenario, rng)
            kind = rng.random()
            to_source = math.atan2(sy - y, sx - x)
            if kind < 0.6:
                yaw, plume = to_source + rng.uniform(-0.9, 0.9) * half_fov, env.plume
            elif kind < 0.85:
                yaw, plume = rng.uniform(-math.pi, math.pi), env.plume
            else:
                yaw, plume = to_source + rng.uniform(-0.9, 0.9) * half_fov, EMPTY
            light = new_lighting(renderer.p, rng)
            image = renderer.render(float(rng.uniform(0, 100)), Pose(x, y, yaw), plume, light, rng)
            box = vapour_box(renderer.last_vapour_alpha)
            if box is not None and min(box[2] - box[0], box[3] - box[1]) < MIN_BOX_PX:
                box = None
            made += 1
            yield image, box


# ------------------------------------------------------------------- the network
def build_model():
    import torch
    from torch import nn

    def conv(c_in, c_out, stride, k=3):
        return [
            nn.Conv2d(c_in, c_out, k, stride, k // 2, bias=False),
            nn.BatchNorm2d(c_out),
            nn.SiLU(),
        ]

    def block(c_in, c_out, depth=2):
        layers = conv(c_in, c_out, 2)
        for _ in range(depth - 1):
            layers += conv(c_out, c_out, 1)
        return nn.Sequential(*layers)

    class TinyPlumeYolo(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.stem = nn.Sequential(block(3, 16, depth=1), block(16, 24))  # stride 4
            self.c3, self.c4, self.c5 = block(24, 48), block(48, 64), block(64, 96)
            # top-down neck (FPN): each finer level sees the coarser one's context
            self.up = nn.Upsample(scale_factor=2, mode="nearest")
            self.lat5 = nn.Sequential(*conv(96, 48, 1, k=1))
            self.p4 = nn.Sequential(*conv(64 + 48, 64, 1))
            self.lat4 = nn.Sequential(*conv(64, 32, 1, k=1))
            self.p3 = nn.Sequential(*conv(48 + 32, 48, 1))
            self.heads = nn.ModuleList(nn.Conv2d(c, 5, 1) for c in (48, 64, 96))
            grids = []
            for s in STRIDES:
                gy, gx = torch.meshgrid(
                    torch.arange(NET_HW[0] // s), torch.arange(NET_HW[1] // s), indexing="ij"
                )
                grids.append(torch.stack((gx, gy)).float().reshape(2, -1))
            self.register_buffer("grid", torch.cat(grids, 1), persistent=False)
            self.register_buffer(
                "stride",
                torch.cat(
                    [
                        torch.full((1, (NET_HW[0] // s) * (NET_HW[1] // s)), float(s))
                        for s in STRIDES
                    ],
                    1,
                ),
                persistent=False,
            )
            for head, s in zip(self.heads, STRIDES, strict=True):
                # yolov5's prior: about one object in (640 / s)^2 cells starts the score low
                nn.init.constant_(head.bias[4:5], math.log(8 / (640 / s) ** 2))

        def raw(self, x):
            f3 = self.c3(self.stem(x))
            f4 = self.c4(f3)
            f5 = self.c5(f4)
            p4 = self.p4(torch.cat((self.up(self.lat5(f5)), f4), 1))
            p3 = self.p3(torch.cat((self.up(self.lat4(p4)), f3), 1))
            return torch.cat(
                [h(f).flatten(2) for h, f in zip(self.heads, (p3, p4, f5), strict=True)], 2
            )  # (B, 5, N) logits

        def decode(self, t):
            xy = (self.grid + 2 * torch.sigmoid(t[:, 0:2]) - 0.5) * self.stride
            wh = (2 * torch.sigmoid(t[:, 2:4])) ** 2 * 4 * self.stride
            return torch.cat((xy, wh, torch.sigmoid(t[:, 4:5])), 1)

        def forward(self, x):
            return self.decode(self.raw(x))

    return TinyPlumeYolo()


def level_of(box_net: np.ndarray) -> int:
    """The pyramid level (index into STRIDES) a box (x0 y0 x1 y1 in net px) belongs to,
    by its longer side: <= 48 px at stride 8, <= 128 px at 16, larger at 32."""
    side = max(box_net[2] - box_net[0], box_net[3] - box_net[1])
    return 0 if side <= 48 else 1 if side <= 128 else 2


def level_cells(box_net: np.ndarray) -> list[int]:
    """The flat indices of the cells a box (x0 y0 x1 y1 in net px) is assigned to: on its
    one level, the centre cell and the two nearest neighbours (yolov5; their offsets reach
    the centre since 2 sigmoid - 0.5 spans -0.5..1.5)."""
    x0, y0, x1, y1 = box_net
    level = level_of(box_net)
    offset = sum((NET_HW[0] // s) * (NET_HW[1] // s) for s in STRIDES[:level])
    s = STRIDES[level]
    ny, nx = NET_HW[0] // s, NET_HW[1] // s
    cx, cy = (x0 + x1) / 2 / s, (y0 + y1) / 2 / s
    gx, gy = min(int(cx), nx - 1), min(int(cy), ny - 1)
    cells = [(gx, gy)]
    cells.append((gx - 1 if cx - gx < 0.5 else gx + 1, gy))
    cells.append((gx, gy - 1 if cy - gy < 0.5 else gy + 1))
    return [offset + y * nx + x for x, y in cells if 0 <= x < nx and 0 <= y < ny]


def box_iou_terms(a, b):
    """IoU and CIoU of boxes a, b (..., 4: x0 y0 x1 y1), elementwise (Zheng et al. 2020):

    CIoU = IoU - rho^2 / c^2 - alpha v,   v = 4 / pi^2 (atan(w_b / h_b) - atan(w_a / h_a))^2,
    alpha = v / (1 - IoU + v)

    rho: the distance of the centres, c: the diagonal of the enclosing box."""
    import torch

    ax0, ay0, ax1, ay1 = a.unbind(-1)
    bx0, by0, bx1, by1 = b.unbind(-1)
    inter = (torch.min(ax1, bx1) - torch.max(ax0, bx0)).clamp(min=0) * (
        torch.min(ay1, by1) - torch.max(ay0, by0)
    ).clamp(min=0)
    wa, ha, wb, hb = ax1 - ax0, ay1 - ay0, bx1 - bx0, by1 - by0
    union = wa * ha + wb * hb - inter
    iou = inter / union.clamp(min=1e-6)
    c2 = (torch.max(ax1, bx1) - torch.min(ax0, bx0)) ** 2 + (
        torch.max(ay1, by1) - torch.min(ay0, by0)
    ) ** 2
    rho2 = ((ax0 + ax1 - bx0 - bx1) ** 2 + (ay0 + ay1 - by0 - by1) ** 2) / 4
    v = (4 / math.pi**2) * (
        torch.atan(wb / hb.clamp(min=1e-6)) - torch.atan(wa / ha.clamp(min=1e-6))
    ) ** 2
    with torch.no_grad():
        alpha = v / (1 - iou + v).clamp(min=1e-6)
    return iou, iou - rho2 / c2.clamp(min=1e-6) - alpha * v


def to_net(samples, n: int):
    """Letterboxed (exact 0.4 scale) RGB CHW uint8 and boxes in net px (NaN: none)."""
    images = np.zeros((n, 3, *NET_HW), dtype=np.uint8)
    boxes = np.full((n, 4), np.nan, dtype=np.float32)
    for i, (frame, box) in enumerate(samples):
        images[i] = letterbox(frame, NET_HW).image[:, :, ::-1].transpose(2, 0, 1)
        if box is not None:
            boxes[i] = np.asarray(box, dtype=np.float32) * 0.4
    return images, boxes


def augment(images, boxes, rng: np.random.Generator):
    """A batch as float tensors: mirrored at random (the plume's side is arbitrary) and
    its exposure scaled by 0.7-1.3."""
    import torch

    width = NET_HW[1]
    x = torch.from_numpy(images).float() / 255.0
    b = boxes.copy()
    flip = rng.random(len(images)) < 0.5
    x[flip] = x[flip].flip(-1)
    b[flip] = np.stack((width - b[flip, 2], b[flip, 1], width - b[flip, 0], b[flip, 3]), 1)
    x = x * torch.from_numpy(rng.uniform(0.7, 1.3, (len(images), 1, 1, 1))).float()
    return x.clamp(0, 1), b


def detection_loss(raw, decoded, boxes):
    """The batch's loss from the logits `raw` and decoded rows (B, 5, N), labels (B, 4)
    in net px (NaN: no plume).

    Box: 1 - CIoU on the assigned cells (level_cells). Score: BCE with the predicted
    box's IoU (detached, >= 0) as the target on the assigned cells and 0 everywhere else
    (yolov5's objectness, yolov8's IoU-aware class target), so a cell's score ranks how
    well its box fits, and a neighbour or another level whose box is loose scores low;
    summed over all cells and divided by the sum of targets (yolov8's normalisation)."""
    import torch

    target = torch.zeros(raw.shape[0], raw.shape[2])
    box_terms, batch_rows, batch_cells = [], [], []
    for j in range(len(boxes)):
        if np.isnan(boxes[j, 0]):
            continue
        cells = level_cells(boxes[j])
        batch_rows += [j] * len(cells)
        batch_cells += cells
        box_terms.append(np.repeat(boxes[j][None], len(cells), 0))
    box_loss = torch.zeros(())
    if batch_cells:
        rows, cols = torch.tensor(batch_rows), torch.tensor(batch_cells)
        pred = decoded[rows, :4, cols]  # (k, 4) cx cy w h
        pred_xyxy = torch.cat((pred[:, :2] - pred[:, 2:] / 2, pred[:, :2] + pred[:, 2:] / 2), 1)
        gt = torch.from_numpy(np.concatenate(box_terms))
        iou, ciou = box_iou_terms(pred_xyxy, gt)
        box_loss = (1 - ciou).mean()
        target[rows, cols] = iou.detach().clamp(min=0)
    bce = torch.nn.functional.binary_cross_entropy_with_logits(raw[:, 4], target, reduction="sum")
    score_loss = bce / max(float(target.sum()), 1.0)
    return score_loss, box_loss


def train(images, boxes, epochs: int, seed: int, log=print):
    import torch

    torch.manual_seed(seed)
    torch.set_num_threads(TORCH_THREADS)
    rng = np.random.default_rng(seed)
    model = build_model()
    optimiser = torch.optim.AdamW(model.parameters(), lr=3e-3, weight_decay=1e-4)
    n, batch = len(images), 32
    steps = epochs * math.ceil(n / batch)
    scheduler = torch.optim.lr_scheduler.OneCycleLR(optimiser, 3e-3, total_steps=steps)
    for epoch in range(epochs):
        model.train()
        order = rng.permutation(n)
        total = total_box = 0.0
        for start in range(0, n, batch):
            idx = np.sort(order[start : start + batch])
            x, b = augment(images[idx], boxes[idx], rng)
            raw = model.raw(x)
            score_loss, box_loss = detection_loss(raw, model.decode(raw), b)
            loss = score_loss + BOX_GAIN * box_loss
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            scheduler.step()
            total += float(loss.detach()) * len(idx)
            total_box += float(box_loss.detach()) * len(idx)
        log(f"epoch {epoch + 1}/{epochs}: loss {total / n:.4f} (box {total_box / n:.4f})")
    model.eval()
    return model


def export(model, path: Path) -> None:
    import torch

    dummy = torch.zeros(1, 3, *NET_HW)
    torch.onnx.export(
        model,
        dummy,
        str(path),
        input_names=["images"],
        output_names=["output0"],
        opset_version=17,
        dynamo=False,
    )


# ------------------------------------------------------------------- evaluation
def iou(a, b) -> float:
    w = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    h = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = w * h
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def evaluate(detector, samples, threshold: float = 0.5) -> dict:
    """Precision and recall at the detector's conf, and AP at IoU `threshold` (VOC 2010+
    all-point interpolation) over every detection down to conf, ranked by score.

    One ground-truth box per frame at most, matched once: in a frame the detections go
    best first, the first with IoU >= threshold is the true positive and every other one
    a false positive (a second box on a matched plume, a loose box, a box on an empty
    frame). `detector.detect(frame)` gives objects with x0 y0 x1 y1 score."""
    scored = []  # (score, true positive)
    positives = frames = 0
    for frame, label in samples:
        frames += 1
        positives += label is not None
        matched = False
        for d in sorted(detector.detect(frame), key=lambda d: -d.score):
            hit = (
                label is not None
                and not matched
                and iou((d.x0, d.y0, d.x1, d.y1), label) >= threshold
            )
            matched = matched or hit
            scored.append((d.score, hit))
    scored.sort(key=lambda s: -s[0])
    tp = np.cumsum([hit for _, hit in scored])
    fp = np.cumsum([not hit for _, hit in scored])
    recall = tp / max(positives, 1)
    precision = tp / np.maximum(tp + fp, 1)
    # AP = sum over recall steps of the precision envelope (VOC 2010+)
    envelope = np.maximum.accumulate(np.concatenate(([0.0], precision, [0.0]))[::-1])[::-1]
    r = np.concatenate(([0.0], recall, [1.0]))
    ap = float(np.sum((r[1:] - r[:-1]) * envelope[1:]))
    return {
        "frames": frames,
        "frames_with_plume": positives,
        "precision": round(float(precision[-1]) if len(scored) else 0.0, 4),
        "recall": round(float(recall[-1]) if len(scored) else 0.0, 4),
        "map50": round(ap, 4),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--train-frames", type=int, default=1600)
    parser.add_argument("--test-frames", type=int, default=400)
    parser.add_argument("--epochs", type=int, default=20)
    parser.add_argument("--out", type=Path, default=SHIPPED_MODEL)
    args = parser.parse_args()
    t0 = time.perf_counter()
    cache = args.out.with_name(f".train-data-seed{args.seed}-{args.train_frames}.npz")
    if cache.is_file():  # the same seed renders the same frames: reuse them
        data = np.load(cache)
        images, boxes = data["images"], data["boxes"]
    else:
        images, boxes = to_net(
            render_set(args.train_frames, args.seed, TRAIN_SCENARIOS), args.train_frames
        )
        np.savez(cache, images=images, boxes=boxes)
    with_plume = int((~np.isnan(boxes[:, 0])).sum())
    print(
        f"rendered {len(images)} training frames ({with_plume} with plume) in "
        f"{time.perf_counter() - t0:.0f} s",
        flush=True,
    )
    model = train(images, boxes, args.epochs, args.seed, log=lambda m: print(m, flush=True))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    export(model, args.out)
    detector = PlumeDetector(args.out, conf=EVAL_CONF, iou=NMS_IOU)
    held_out = render_set(args.test_frames, args.seed + 1000, HELD_OUT_SCENARIOS)
    metrics = evaluate(detector, held_out)
    print(json.dumps(metrics), flush=True)
    sidecar = {
        "model": args.out.name,
        "task": "plume detection, one class (0 = vapour plume)",
        "input": {
            "name": "images",
            "shape": [1, 3, *NET_HW],
            "dtype": "float32",
            "normalisation": "RGB / 255, letterbox grey 114 (640x480 -> 256x192 exactly)",
        },
        "output": {
            "name": "output0",
            "shape": [1, 5, 1008],
            "layout": "yolov8",
            "rows": "cx, cy, w, h [input px], score",
        },
        "classes": ["plume"],
        "trained": {
            "command": f"python tools/train_detector.py --seed {args.seed} --train-frames {args.train_frames} --epochs {args.epochs}",
            "data": f"{args.train_frames} rendered frames, seed {args.seed}, scenarios {list(TRAIN_SCENARIOS)}",
            "torch": "2.13.0",
        },
        "held_out": {
            "seed": args.seed + 1000,
            "scenarios": list(HELD_OUT_SCENARIOS),
            **metrics,
            "note": (
                f"precision, recall and mAP@0.5 at conf {EVAL_CONF} (every detection down to "
                f"{EVAL_CONF} ranks for AP); the robot and the simulator use conf "
                f"{RUNTIME_CONF} (detector.conf)"
            ),
        },
        "detector": {
            "layout": "yolov8",
            "conf": RUNTIME_CONF,
            "iou": NMS_IOU,
            "resize": "letterbox",
        },
    }
    args.out.with_suffix(".json").write_text(json.dumps(sidecar, indent=2) + "\n")
    print(f"wrote {args.out} and its sidecar in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
