"""The rendered Pi camera: what the Waffle Pi's camera sees from the robot's pose, as a
BGR image (`CameraRenderer`, for the detector and `osl-lite emulate --camera`), and the
simulator's camera that puts those frames through the real detector (`RenderedCamera`,
`--camera rendered`).

Pinhole camera at the camera joint (CameraParams offsets, height camera_height_m), level,
looking along the robot's heading; the Pi camera v2's 62.2 x 48.8 deg field of view at
W x H pixels, square pixels:

    f = (W / 2) / tan(hfov / 2)          (529.6 px at 640 wide; vfov = 2 atan(H / 2f) = 48.8)
    a point at forward depth z, left offset l, height Z:
    u = W/2 - f l / z,   v = H/2 - f (Z - h_cam) / z

Per image column u, one ray at bearing atan((W/2 - u - 1/2) / f) is cast through the
arena (Arena.cast_rays): the wall or box it meets fills the column between its floor
line and its top (wall_height_m, box_height_m), shaded by distance; below is the floor
(tiles of floor_tile_m, so the floor moves with the robot), above a dark room. Fans are
upright dark squares of their diameter, the source a small humidifier box. The vapour:
every live puff of the plume model younger than vapour_visible_s, at its own position,
is a translucent disc of its radius (at least min_vapour_radius_m), alpha falling with
age, blurred and broken up by noise, hidden where the column's wall or box is nearer.
Lighting: an exposure gain and a colour tint per episode (`new_lighting`), a slow drift
of the gain, vignetting, and Gaussian sensor noise; all randomness from the rng passed in.

The simulator's camera when `camera.mode = "rendered"` (`--camera rendered`): every
processed frame is drawn from the robot's pose and put through the
real detector (perception/detector.py), instead of the oracle's box from geometry.

Timing is the oracle's (sensors.CameraOracle): one processed frame every frame_stride /
frame_rate_hz s, delivered latency_s later. The detector is loaded once per process and
model file (a trial builds a new env; onnxruntime sessions are reused, detection is
stateless). The rendering's randomness (lighting per episode, sensor noise, vapour
texture) comes from the env's rng, so a seed gives the same frames.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from osl_lite.onnx.models import detector_model
from osl_lite.params import ConfigError, Params, param
from osl_lite.perception.detector import (
    Detection,
    FrameRefused,
    ModelRefused,
    PlumeDetector,
    plume_box,
    sidecar_options,
)
from osl_lite.sim.arena import Arena
from osl_lite.sim.plume import PuffPlume
from osl_lite.sim.sensors import CameraOracle, CameraParams, body_to_world, focal_length_px
from osl_lite.sim.wind import FanSpec
from osl_lite.types import PlumeBox, Pose, VisionSample


@dataclass(frozen=True)
class RenderParams(Params):
    image_height_px: int = param(480, "px", 16, 8192, "[001] 640x480 frames")
    camera_height_m: float = param(0.094, "m", 0.0, 2.0, "[V] Waffle Pi URDF camera joint z")
    wall_height_m: float = param(1.0, "m", 0.1, 10.0, "[G] lab walls, top out of view near")
    box_height_m: float = param(0.5, "m", 0.05, 5.0, "[G] 001's cardboard obstacles")
    floor_tile_m: float = param(0.5, "m", 0.05, 5.0, "[G] floor tiles")
    vapour_visible_s: float = param(1.0, "s", 0.1, 60.0, "[G] mist evaporates within ~0.5 m")
    min_vapour_radius_m: float = param(0.05, "m", 0.0, 1.0, "[G] a puff's visible mist")
    vapour_alpha: float = param(0.5, "", 0.0, 1.0, "[G] a young puff's opacity")
    exposure_min: float = param(0.6, "", 0.05, 5.0, "[001] lighting conditions vary")
    exposure_max: float = param(1.3, "", 0.05, 5.0, "[001] lighting conditions vary")
    noise_dn: float = param(3.0, "DN", 0.0, 50.0, "[G] sensor noise, 8-bit numbers")
    max_range_m: float = param(30.0, "m", 1.0, 1e3, "[G] beyond the arena")


@dataclass(frozen=True, slots=True)
class Lighting:
    """One episode's light: exposure gain, BGR tint, drift amplitude and phase."""

    gain: float
    tint_bgr: tuple[float, float, float]
    drift: float
    phase_rad: float


def new_lighting(p: RenderParams, rng: np.random.Generator) -> Lighting:
    tint = tuple(float(v) for v in rng.uniform(0.9, 1.1, size=3))
    return Lighting(
        float(rng.uniform(p.exposure_min, p.exposure_max)),
        (tint[0], tint[1], tint[2]),
        float(rng.uniform(0.0, 0.1)),
        float(rng.uniform(0.0, 2 * math.pi)),
    )


@dataclass(frozen=True)
class PlumeSnapshot:
    """The live puffs at one instant, copied (a renderer in another thread than the
    physics draws from this, never from the moving PuffPlume)."""

    x_m: np.ndarray
    y_m: np.ndarray
    z_m: np.ndarray
    ages: np.ndarray
    radii: np.ndarray

    @classmethod
    def of(cls, plume: PuffPlume) -> PlumeSnapshot:
        x, y, z = plume.positions()
        return cls(x, y, z, plume.ages_s(), plume.radii_m())

    def positions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.x_m, self.y_m, self.z_m

    def ages_s(self) -> np.ndarray:
        return self.ages

    def radii_m(self) -> np.ndarray:
        return self.radii


WALL_BGR = np.array([170.0, 180.0, 190.0], dtype=np.float32)
BOX_BGR = np.array([60.0, 130.0, 210.0], dtype=np.float32)  # 001 figure 10: orange boxes
FLOOR_BGR = np.array([110.0, 105.0, 100.0], dtype=np.float32)
ROOM_BGR = np.array([45.0, 45.0, 50.0], dtype=np.float32)
FAN_BGR = np.array([35.0, 35.0, 35.0], dtype=np.float32)
HUMIDIFIER_BGR = np.array([225.0, 225.0, 220.0], dtype=np.float32)
VAPOUR_BGR = np.array([245.0, 245.0, 245.0], dtype=np.float32)


class CameraRenderer:
    """render(t, pose, plume, lighting, rng) -> H x W x 3 uint8 BGR."""

    def __init__(
        self,
        arena: Arena,
        fans: tuple[FanSpec, ...],
        source_xy_m: tuple[float, float],
        camera: CameraParams,
        params: RenderParams | None = None,
    ) -> None:
        self.arena, self.fans, self.source_xy_m = arena, fans, source_xy_m
        self.camera = camera
        self.p = p = params or RenderParams()
        self.width, self.height = camera.image_width_px, p.image_height_px
        self.f = focal_length_px(camera)
        u = np.arange(self.width) + 0.5
        self.bearings = np.arctan((0.5 * self.width - u) / self.f)  # positive left
        self.rows = np.arange(self.height)[:, np.newaxis] + 0.5
        ys, xs = np.mgrid[0 : self.height, 0 : self.width]
        r2 = ((xs - self.width / 2) ** 2 + (ys - self.height / 2) ** 2) / (self.width / 2) ** 2
        self.vignette = (1.0 - 0.25 * r2)[..., np.newaxis].astype(np.float32)
        # each pixel below the horizon sees the floor at depth z = f h_cam / (v - H/2),
        # left offset z tan(bearing); above it, nothing (0: masked by `below`)
        self.below = self.rows > 0.5 * self.height
        z = self.f * p.camera_height_m / np.maximum(self.rows - 0.5 * self.height, 1e-3)
        z = np.where(self.below, z, 0.0)
        self.floor_fwd_m = np.broadcast_to(z, (self.height, self.width)).astype(np.float32)
        self.floor_left_m = (z * np.tan(self.bearings)[np.newaxis, :]).astype(np.float32)
        self.floor_shade = (1.0 / (1.0 + 0.05 * self.floor_fwd_m))[..., np.newaxis]
        self.last_vapour_alpha: np.ndarray | None = None  # the last frame's vapour opacity

    def _row(self, height_m: np.ndarray | float, depth_m: np.ndarray) -> np.ndarray:
        # v = H/2 - f (Z - h_cam) / z
        return 0.5 * self.height - self.f * (height_m - self.p.camera_height_m) / depth_m

    def _billboard(
        self, image, depth_cols, cam, yaw, x, y, half_width_m, height_m, colour, ground_m=0.0
    ):
        """An upright rectangle facing the camera at (x, y), drawn where nothing is nearer."""
        dx, dy = x - cam[0], y - cam[1]
        z = dx * math.cos(yaw) + dy * math.sin(yaw)
        left = -dx * math.sin(yaw) + dy * math.cos(yaw)
        if z < 0.1:
            return
        u0 = int(math.floor(0.5 * self.width - self.f * (left + half_width_m) / z))
        u1 = int(math.ceil(0.5 * self.width - self.f * (left - half_width_m) / z))
        v0 = int(math.floor(self._row(ground_m + height_m, np.array(z))))
        v1 = int(math.ceil(self._row(ground_m, np.array(z))))
        u0, u1 = max(u0, 0), min(u1, self.width)
        v0, v1 = max(v0, 0), min(v1, self.height)
        if u0 >= u1 or v0 >= v1:
            return
        visible = depth_cols[u0:u1] > z
        shade = 1.0 / (1.0 + 0.06 * z)
        region = image[v0:v1, u0:u1]
        region[:, visible] = colour * shade
        depth_cols[u0:u1][visible] = z

    def render(
        self,
        t_s: float,
        pose: Pose,
        plume: PuffPlume | PlumeSnapshot,
        lighting: Lighting,
        rng: np.random.Generator,
    ) -> np.ndarray:
        p, cam_p = self.p, self.camera
        cx, cy = body_to_world(pose, cam_p.offset_x_m, cam_p.offset_y_m)
        yaw = pose.yaw_rad
        angles = yaw + self.bearings
        dist = self.arena.cast_rays(cx, cy, angles, p.max_range_m)
        dist = np.where(np.isfinite(dist), dist, p.max_range_m)
        depth = dist * np.cos(self.bearings)  # perpendicular depth z of each column
        hit_x = cx + (dist + 1e-3) * np.cos(angles)
        hit_y = cy + (dist + 1e-3) * np.sin(angles)
        on_box = (
            self.arena.inside_box(hit_x, hit_y) if self.arena.boxes else np.zeros_like(dist, bool)
        )
        top_m = np.where(on_box, p.box_height_m, p.wall_height_m)
        v_top = self._row(top_m, depth)
        v_floor = self._row(0.0, depth)
        # the floor where no wall is nearer: tiles at the world point each pixel sees
        fx = cx + self.floor_fwd_m * math.cos(yaw) - self.floor_left_m * math.sin(yaw)
        fy = cy + self.floor_fwd_m * math.sin(yaw) + self.floor_left_m * math.cos(yaw)
        tiles = (np.floor(fx / p.floor_tile_m) + np.floor(fy / p.floor_tile_m)) % 2
        floor_bgr = (FLOOR_BGR + 12.0 * tiles[..., np.newaxis]) * self.floor_shade
        floor = self.below & (self.rows >= v_floor[np.newaxis, :])
        wall = (self.rows >= v_top[np.newaxis, :]) & (self.rows < v_floor[np.newaxis, :])
        colour = np.where(on_box[:, np.newaxis], BOX_BGR, WALL_BGR)  # (W, 3)
        surfaces = (colour * (1.0 / (1.0 + 0.06 * dist))[:, np.newaxis]).astype(np.float32)
        image = np.where(
            wall[..., np.newaxis],
            surfaces[np.newaxis, :, :],
            np.where(floor[..., np.newaxis], floor_bgr, ROOM_BGR.astype(np.float32)),
        ).astype(np.float32)
        depth_cols = depth.copy()
        for fan in self.fans:
            self._billboard(
                image,
                depth_cols,
                (cx, cy),
                yaw,
                fan.x_m,
                fan.y_m,
                0.5 * fan.diameter_m,
                fan.diameter_m,
                FAN_BGR,
            )
        sx, sy = self.source_xy_m
        self._billboard(image, depth_cols, (cx, cy), yaw, sx, sy, 0.1, 0.25, HUMIDIFIER_BGR)
        self._draw_vapour(image, depth_cols, (cx, cy), yaw, plume, rng)
        # light: gain with a slow drift, tint, vignetting, sensor noise
        gain = lighting.gain * (1.0 + lighting.drift * math.sin(0.2 * t_s + lighting.phase_rad))
        image *= self.vignette * np.float32(gain) * np.asarray(lighting.tint_bgr, np.float32)
        image += np.float32(p.noise_dn) * rng.standard_normal(image.shape, dtype=np.float32)
        return np.clip(image, 0, 255).astype(np.uint8)

    def _draw_vapour(
        self, image, depth_cols, cam, yaw, plume: PuffPlume | PlumeSnapshot, rng
    ) -> None:
        p = self.p
        self.last_vapour_alpha = None
        x, y, z = plume.positions()
        ages, radii = plume.ages_s(), plume.radii_m()
        young = ages < p.vapour_visible_s
        if not young.any():
            return
        x, y, z, ages, radii = x[young], y[young], z[young], ages[young], radii[young]
        dx, dy = x - cam[0], y - cam[1]
        depth = dx * math.cos(yaw) + dy * math.sin(yaw)
        left = -dx * math.sin(yaw) + dy * math.cos(yaw)
        ahead = depth > 0.15
        if not ahead.any():
            return
        depth, left, z, ages, radii = depth[ahead], left[ahead], z[ahead], ages[ahead], radii[ahead]
        u = 0.5 * self.width - self.f * left / depth
        v = self._row(z, depth)
        r_px = self.f * np.maximum(radii, p.min_vapour_radius_m) / depth
        optical = np.zeros((self.height, self.width), dtype=np.float32)
        for ui, vi, ri, di, ai in zip(u, v, r_px, depth, ages, strict=True):
            col = int(ui)
            if 0 <= col < self.width and depth_cols[col] < di:
                continue  # a wall or box column is nearer at the puff's centre
            u0, u1 = max(int(ui - ri), 0), min(int(ui + ri) + 1, self.width)
            v0, v1 = max(int(vi - ri), 0), min(int(vi + ri) + 1, self.height)
            if u0 >= u1 or v0 >= v1:
                continue
            vv, uu = np.ogrid[v0:v1, u0:u1]
            disc = ((uu + 0.5 - ui) ** 2 + (vv + 0.5 - vi) ** 2) <= ri * ri
            # a puff of opacity a adds -ln(1 - a) of optical depth: puffs compose as "over"
            a = p.vapour_alpha * (1.0 - ai / p.vapour_visible_s)
            optical[v0:v1, u0:u1] += disc * np.float32(-math.log1p(-a))
        self.last_vapour_alpha = None
        if not optical.any():
            return
        optical = cv2.GaussianBlur(optical, (0, 0), 3.0)
        coarse = rng.random((self.height // 8 + 1, self.width // 8 + 1)).astype(np.float32)
        noise = cv2.resize(
            cv2.GaussianBlur(coarse, (0, 0), 1.0),
            (self.width, self.height),
            interpolation=cv2.INTER_LINEAR,
        )
        alpha = 1.0 - np.exp(-optical * (0.5 + noise))
        self.last_vapour_alpha = alpha
        image[:] = image * (1.0 - alpha[..., np.newaxis]) + VAPOUR_BGR * alpha[..., np.newaxis]


def vapour_box(
    alpha: np.ndarray | None, threshold: float = 0.1
) -> tuple[int, int, int, int] | None:
    """The automatic label of a rendered frame: (x0, y0, x1, y1) [px] of the pixels whose
    vapour opacity exceeds threshold, or None when no vapour is visible."""
    if alpha is None:
        return None
    ys, xs = np.nonzero(alpha > threshold)
    if len(xs) == 0:
        return None
    return int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1


# ---------------------------------------------------------------- --camera rendered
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
    """CameraOracle's schedule and latency; the box from pixels and the detector.

    `on_detected(t_s, image, detections)`, when set (`osl-lite sim --record`: the recorder's),
    is called with every processed frame, at its capture time [s, search time]."""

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
