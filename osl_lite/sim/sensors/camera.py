"""Camera and plume detector: the settings of both modes and the oracle that stands in for
camera + YOLO in the fast mode (the rendered mode is sim/camera_render.py).

Tags: [V] verified value (reference/algorithms.md), [001] the fusion paper, [G] our estimate.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from osl_lite.angles import wrap_pi
from osl_lite.params import ConfigError, Params, param
from osl_lite.sim.arena import Arena
from osl_lite.sim.sensors.shared import EPS_S, RateSchedule, body_to_world
from osl_lite.types import PlumeBox, Pose, VisionSample

CAMERA_MODES: tuple[str, ...] = ("oracle", "rendered")


@dataclass(frozen=True)
class CameraParams(Params):
    hfov_deg: float = param(62.2, "deg", 1.0, 179.0, "[V] Pi camera v2, Gazebo 1.085595 rad")
    image_width_px: int = param(640, "px", 16, 8192, "[001] 640x480 frames")
    frame_rate_hz: float = param(30.0, "Hz", 1.0, 240.0, "[001] 30 frames per second")
    frame_stride: int = param(30, "frames", 1, 1000, "[001] every 30th frame processed")
    latency_s: float = param(0.3, "s", 0.0, 10.0, "[G] 001: inference < 1 s")
    # 001 4.5: "because of the obstacle placement, the robot had no visual of the plume from
    # the starting position": unoccluded, the detector reached the starts (4.9-6.2 m away).
    detection_range_m: float = param(6.5, "m", 0.0, 100.0, "[G] from 001 4.5; results depend on it")
    vapour_width_m: float = param(0.3, "m", 0.01, 10.0, "[G] visible mist column width")
    miss_rate: float = param(0.07, "", 0.0, 1.0, "[G] 001: 93 % test accuracy")
    false_positive_rate: float = param(0.01, "", 0.0, 1.0, "[G]")
    offset_x_m: float = param(0.073, "m", -1.0, 1.0, "[V] camera joint, Waffle Pi URDF")
    offset_y_m: float = param(-0.011, "m", -1.0, 1.0, "[V] camera joint, Waffle Pi URDF")
    # oracle: the box from geometry and the rates above (fast); rendered: every processed
    # frame drawn (sim/camera_render.py) and put through the detector (sim/camera_render.py)
    mode: str = param("oracle", "", None, None, "oracle or rendered (--camera)")
    detector_model: str = param("", "", None, None, "rendered: ONNX model, '' = the shipped one")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.mode not in CAMERA_MODES:
            raise ConfigError(f"mode = {self.mode!r}: valid are {', '.join(CAMERA_MODES)}")


def focal_length_px(p: CameraParams) -> float:
    """Pinhole focal length: f = (w / 2) / tan(hfov / 2)."""
    return 0.5 * p.image_width_px / math.tan(math.radians(0.5 * p.hfov_deg))


def true_plume_box(
    pose: Pose, source_xy_m: tuple[float, float], arena: Arena, p: CameraParams
) -> PlumeBox | None:
    """The box a perfect detector would report for the vapour at the source, or None.

    Visible when the bearing from the camera is within the half FOV, the range is within
    detection_range_m and the line of sight crosses no box. Pinhole projection, bearing
    positive to the left: x_c = w/2 - f tan(bearing), width = f vapour_width / range.
    """
    cx, cy = body_to_world(pose, p.offset_x_m, p.offset_y_m)
    dx, dy = source_xy_m[0] - cx, source_xy_m[1] - cy
    range_m = math.hypot(dx, dy)
    bearing = wrap_pi(math.atan2(dy, dx) - pose.yaw_rad)
    if range_m > p.detection_range_m or range_m <= 1e-6:
        return None
    if abs(bearing) > math.radians(0.5 * p.hfov_deg):
        return None
    if not arena.segment_clear(cx, cy, source_xy_m[0], source_xy_m[1]):
        return None
    f = focal_length_px(p)
    return PlumeBox(
        0.5 * p.image_width_px - f * math.tan(bearing),
        f * p.vapour_width_m / range_m,
        p.image_width_px,
    )


class CameraOracle:
    """Stands in for camera + YOLO: one processed frame every frame_stride / frame_rate s.

    A processed frame captured at t is delivered at t + latency_s as VisionSample(t, box).
    A true detection is missed with probability miss_rate; a frame without a true
    detection reports a false positive with probability false_positive_rate, at a uniform
    x and the width of a vapour column at the detection range. When several results fall
    due in one control step, only the newest is delivered (the frame has one slot).
    """

    def __init__(self, params: CameraParams) -> None:
        self.params = params
        self.schedule = RateSchedule(params.frame_stride / params.frame_rate_hz)
        self._pending: deque[tuple[float, VisionSample]] = deque()

    def reset(self) -> None:
        self.schedule.reset()
        self._pending.clear()

    def detect(
        self, pose: Pose, source_xy_m: tuple[float, float], arena: Arena, rng: np.random.Generator
    ) -> PlumeBox | None:
        p = self.params
        box = true_plume_box(pose, source_xy_m, arena, p)
        if box is not None:
            return None if rng.random() < p.miss_rate else box
        if rng.random() < p.false_positive_rate:
            width = focal_length_px(p) * p.vapour_width_m / max(p.detection_range_m, 1e-3)
            return PlumeBox(float(rng.uniform(0.0, p.image_width_px)), width, p.image_width_px)
        return None

    def update(
        self,
        t_s: float,
        pose: Pose,
        source_xy_m: tuple[float, float],
        arena: Arena,
        rng: np.random.Generator,
    ) -> VisionSample | None:
        """Capture if a processed frame is due at t_s; return the newest result now due."""
        if self.schedule.due(t_s):
            box = self.detect(pose, source_xy_m, arena, rng)
            self._pending.append((t_s + self.params.latency_s, VisionSample(t_s, box)))
        delivered = None
        while self._pending and self._pending[0][0] <= t_s + EPS_S:
            delivered = self._pending.popleft()[1]
        return delivered
