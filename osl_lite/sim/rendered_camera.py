"""The simulator's camera when `camera.mode = "rendered"` (`--camera rendered`): every
processed frame is drawn from the robot's pose (camera_render.py) and put through the
real detector (perception/detector.py), instead of the oracle's box from geometry.

Timing is the oracle's (sensors.CameraOracle): one processed frame every frame_stride /
frame_rate_hz s, delivered latency_s later. The detector is loaded once per process and
model file (a trial builds a new env; onnxruntime sessions are reused, detection is
stateless). The rendering's randomness (lighting per episode, sensor noise, vapour
texture) comes from the env's rng, so a seed gives the same frames.

`on_detected(t_s, image, detections)`, when set (`osl-lite sim --record`: the recorder's),
is called with every processed frame, at its capture time [s, search time].
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path

import numpy as np

from osl_lite.onnx.models import detector_model
from osl_lite.params import ConfigError
from osl_lite.perception.detector import (
    Detection,
    FrameRefused,
    ModelRefused,
    PlumeDetector,
    plume_box,
    sidecar_options,
)
from osl_lite.sim.arena import Arena
from osl_lite.sim.camera_render import CameraRenderer, Lighting, new_lighting
from osl_lite.sim.plume import PuffPlume
from osl_lite.sim.sensors import CameraOracle, CameraParams
from osl_lite.types import PlumeBox, Pose, VisionSample


def model_path(params: CameraParams) -> Path:
    """The detector_model setting, or the shipped model (onnx/models.py, which honours
    OSL_LITE_MODELS_DIR); ConfigError when neither exists."""
    path = Path(params.detector_model) if params.detector_model else detector_model()
    if not path.is_file():
        raise ConfigError(
            f"camera.detector_model: no ONNX model at {path}; give a YOLO export "
            f"(--detector MODEL.onnx) or use --camera oracle"
        )
    return path


@functools.lru_cache(maxsize=4)
def load_detector(path: str, mtime_ns: int) -> PlumeDetector:
    """One detector per model file and version in this process."""
    del mtime_ns  # part of the cache key: a retrained file is loaded again
    try:
        return PlumeDetector(path, **sidecar_options(path))
    except ModelRefused as exc:
        raise ConfigError(f"camera.detector_model: {exc}") from None


class RenderedCamera(CameraOracle):
    """CameraOracle's schedule and latency; the box from pixels and the detector."""

    def __init__(
        self,
        params: CameraParams,
        renderer: CameraRenderer,
        plume: PuffPlume,
        detector: PlumeDetector,
    ) -> None:
        super().__init__(params)
        self.renderer, self.plume, self.detector = renderer, plume, detector
        self.lighting: Lighting | None = None
        self.frames_rendered = 0
        self.on_detected: Callable[[float, np.ndarray, list[Detection]], None] | None = None
        self._capture_s = 0.0
        self.frames_refused = 0  # frames whose detector outputs were not readable rows

    def reset(self) -> None:
        super().reset()
        self.lighting = None  # a new episode gets new light at its first frame

    def update(
        self,
        t_s: float,
        pose: Pose,
        source_xy_m: tuple[float, float],
        arena: Arena,
        rng: np.random.Generator,
    ) -> VisionSample | None:
        self._capture_s = t_s  # a frame processed in this update is captured now
        return super().update(t_s, pose, source_xy_m, arena, rng)

    def detect(
        self, pose: Pose, source_xy_m: tuple[float, float], arena: Arena, rng: np.random.Generator
    ) -> PlumeBox | None:
        if self.lighting is None:
            self.lighting = new_lighting(self.renderer.p, rng)
        image = self.renderer.render(self.plume.time_s, pose, self.plume, self.lighting, rng)
        self.frames_rendered += 1
        try:
            detections = self.detector.detect(image)
        except FrameRefused:  # outputs the layout cannot read: counted, no box this frame
            self.frames_refused += 1
            return None
        if self.on_detected is not None:
            self.on_detected(self._capture_s, image, detections)
        return plume_box(detections, 0, image.shape[1])


def rendered_camera(scenario, plume: PuffPlume) -> RenderedCamera:
    """The rendered camera of the scenario, drawing this plume."""
    params = scenario.sensors.camera
    path = model_path(params)
    detector = load_detector(str(path), path.stat().st_mtime_ns)
    renderer = CameraRenderer(scenario.arena, scenario.fans, scenario.source_xy_m, params)
    return RenderedCamera(params, renderer, plume, detector)
