"""Sensor models: MQ-3 gas sensor, WindSonic anemometer, LDS-02 laser, camera detector oracle.

Each model turns ground truth into what the real driver delivers, in the real units and
conventions (types.py), at the sensor's own rate. All noise comes from the rng passed in.
Tags: [V] verified value (reference/algorithms.md), [001] the fusion paper, [G] our estimate.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from osl_lite.angles import wrap_pi
from osl_lite.params import ConfigError, Params, param
from osl_lite.sim.arena import Arena
from osl_lite.types import LaserScan, PlumeBox, Pose, VisionSample, WindSample
from osl_lite.wind_convention import reading_from_downwind

_EPS_S = 1e-9  # tolerance when comparing simulated times [s]


class RateSchedule:
    """Outputs at t = k period, k = 0, 1, ...; `due(t)` is True at the first step at or
    after each output instant (several missed instants collapse into one output)."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self._next_index = 0

    def reset(self) -> None:
        self._next_index = 0

    def due(self, t_s: float) -> bool:
        if t_s + _EPS_S < self._next_index * self.period_s:
            return False
        self._next_index = int(math.floor((t_s + _EPS_S) / self.period_s)) + 1
        return True


def body_to_world(pose: Pose, offset_x_m: float, offset_y_m: float) -> tuple[float, float]:
    """World position of a point mounted at (offset_x, offset_y) in the body frame."""
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    return pose.x_m + c * offset_x_m - s * offset_y_m, pose.y_m + s * offset_x_m + c * offset_y_m


# =================================================================== MQ-3
@dataclass(frozen=True)
class Mq3Params(Params):
    curve_a_mg_per_l: float = param(0.3934, "mg/L", 0.0, 100.0, "[V] MQSensorsLib MQ-3 fit")
    curve_b: float = param(-1.504, "", -10.0, 0.0, "[V] MQSensorsLib MQ-3 fit")
    clean_air_ratio: float = param(60.0, "Rs/R0", 1.0, 1e3, "[V] MQSensorsLib clean-air ratio")
    tau_rise_s: float = param(3.0, "s", 0.01, 600.0, "[G] TGS2620 proxy, GADEN 2.96 s")
    tau_decay_s: float = param(15.0, "s", 0.01, 600.0, "[G] TGS2620 proxy, GADEN 15.71 s")
    circuit_v: float = param(5.0, "V", 0.1, 24.0, "[V] datasheet V_c = 5 V")
    load_kohm: float = param(10.0, "kOhm", 0.01, 1e4, "[G] module load resistor")
    r0_kohm: float = param(10.0, "kOhm", 0.01, 1e4, "[G] datasheet Rs 2-20 kOhm at 0.4 mg/L")
    divider: float = param(3.3 / 5.0, "", 0.0, 1.0, "[G] 5 V output to the 3.3 V ADC")
    adc_ref_v: float = param(3.3, "V", 0.1, 10.0, "[V] OpenCR analog reference")
    adc_full_scale: int = param(1023, "counts", 1, 65535, "[V] OpenCR analogRead 10-bit")
    # Reference 3.3 guesses 1 % of full scale for both; a 10-bit ADC on a 10 kOhm divider
    # reads within a few LSB, and MOX baselines drift over hours, not minutes: 0.2 % [G].
    noise_fraction: float = param(0.002, "of full scale", 0.0, 1.0, "[G] ~2 LSB read noise")
    drift_fraction_per_sqrt_min: float = param(
        0.002, "of full scale/sqrt(min)", 0.0, 1.0, "[G] slow baseline random walk"
    )
    inlet_height_m: float = param(0.2, "m", 0.0, 5.0, "[G] MQ-3 inlet above the floor")


def ratio_from_concentration(c_mg_per_l: float, p: Mq3Params) -> float:
    """Static curve Rs/R0 for a concentration [mg/L], capped at the clean-air ratio."""
    if c_mg_per_l <= 0.0:
        return p.clean_air_ratio
    # C = a (Rs/R0)^b  =>  Rs/R0 = (C / a)^(1/b)
    return min(p.clean_air_ratio, (c_mg_per_l / p.curve_a_mg_per_l) ** (1.0 / p.curve_b))


def ideal_adc_counts(conductance: float, p: Mq3Params) -> float:
    """Noise-free ADC reading [counts, unrounded] for a normalised conductance g = R0/Rs."""
    rs_kohm = p.r0_kohm / conductance
    # V_out = V_c R_L / (Rs + R_L), then the divider to the ADC
    v_adc = p.circuit_v * p.load_kohm / (rs_kohm + p.load_kohm) * p.divider
    # ADC = V / V_ref (2^n - 1)
    return v_adc / p.adc_ref_v * p.adc_full_scale


def clean_air_adc_counts(p: Mq3Params) -> float:
    """What commissioning would read in clean air: g = 1 / clean-air ratio, noise-free."""
    return ideal_adc_counts(1.0 / p.clean_air_ratio, p)


class Mq3Sensor:
    """MQ-3 on the OpenCR ADC: static curve, asymmetric first-order dynamics, electrics.

    Static curve: C[mg/L] = a (Rs/R0)^b (a = 0.3934, b = -1.504), Rs/R0 capped at the
    clean-air 60; the plume's mg/m^3 are divided by 1000. Dynamics, per step dt:

        g* = R0/Rs from the static curve      (normalised conductance, rises with gas)
        tau = tau_rise if g* > g else tau_decay
        alpha = dt / (tau + dt);  g <- alpha g* + (1 - alpha) g

    GADEN filters the resistance ratio Rs/R0 instead (reference 3.3). We filter the
    conductance because the ratio starts at 60 in clean air: a linear filter on it needs
    the ratio to fall most of the way to ~1 before the output moves, which hides short
    puffs almost completely; the adsorption kinetics of SnO2 are first order in surface
    coverage, i.e. roughly in conductance.

    Electrics: V = V_c R_L/(Rs + R_L) x 3.3/5 divider, ADC = round(V / 3.3 V x 1023),
    clipped to 0..1023, plus Gaussian read noise (1 % of full scale) and a random-walk
    baseline drift (1 % of full scale per sqrt(minute)). With the defaults clean air reads
    ~17 counts and the datasheet's 0.4 mg/L reference point ~514 counts, so the lab's fixed
    threshold of 500 counts sits at about the datasheet's 0.4 mg/L.
    """

    def __init__(self, params: Mq3Params) -> None:
        self.params = params
        self.conductance = 1.0 / params.clean_air_ratio
        self.drift_counts = 0.0

    def reset(self, concentration_mg_per_m3: float) -> None:
        """Settle at the static value of the concentration (a pre-heated, settled sensor)."""
        ratio = ratio_from_concentration(concentration_mg_per_m3 / 1000.0, self.params)
        self.conductance = 1.0 / ratio
        self.drift_counts = 0.0

    def update(self, concentration_mg_per_m3: float, dt_s: float) -> None:
        """Advance the conductance filter by dt_s towards the static value."""
        p = self.params
        target = 1.0 / ratio_from_concentration(concentration_mg_per_m3 / 1000.0, p)
        tau = p.tau_rise_s if target > self.conductance else p.tau_decay_s
        # alpha = dt / (tau + dt);  g = alpha g* + (1 - alpha) g
        alpha = dt_s / (tau + dt_s)
        self.conductance += alpha * (target - self.conductance)

    def read(self, dt_s: float, rng: np.random.Generator) -> int:
        """One ADC sample: drift advanced by dt_s, read noise, rounding, clipping."""
        p = self.params
        noise = rng.standard_normal(2)
        # random walk: sigma_step = sigma_drift sqrt(dt / 60 s)
        self.drift_counts += (
            p.drift_fraction_per_sqrt_min * p.adc_full_scale * math.sqrt(dt_s / 60.0) * noise[0]
        )
        counts = (
            ideal_adc_counts(self.conductance, p)
            + self.drift_counts
            + p.noise_fraction * p.adc_full_scale * noise[1]
        )
        return int(min(max(round(counts), 0), p.adc_full_scale))

    def step(self, concentration_mg_per_m3: float, dt_s: float, rng: np.random.Generator) -> int:
        self.update(concentration_mg_per_m3, dt_s)
        return self.read(dt_s, rng)


# =================================================================== WindSonic
@dataclass(frozen=True)
class WindSonicParams(Params):
    rate_hz: float = param(4.0, "Hz", 0.25, 40.0, "[V] Gill: 0.25-4 Hz outputs")
    speed_resolution_mps: float = param(0.01, "m/s", 0.0, 1.0, "[V] Gill")
    speed_noise_fraction: float = param(0.01, "", 0.0, 1.0, "[G] ±2 % [V] taken as 2 sigma")
    direction_noise_deg: float = param(1.0, "deg", 0.0, 180.0, "[G] ±2 deg [V] taken as 2 sigma")
    min_direction_speed_mps: float = param(0.05, "m/s", 0.0, 1.0, "[V] Gill K50 default")


class WindSonic:
    """Gill WindSonic: speed [m/s, 0.01 resolution] and FROM direction [deg, body, CW].

    The sensor rides on the robot, so it measures the air velocity relative to itself:
    u_rel = u_air - v_robot (the robot's ground velocity; the mast is taken to be at the
    robot centre, so turning adds nothing [G]). At the lab's 0.08 m/s cruise in a weak
    drift this relative wind dominates the reading, as it would on the real robot.
    Direction: reading_from_downwind(atan2(u_rel)) rounded to whole degrees 0..359;
    blank (None) when the reported speed is below 0.05 m/s, as the Gill does.
    """

    def __init__(self, params: WindSonicParams) -> None:
        self.params = params
        self.schedule = RateSchedule(1.0 / params.rate_hz)

    def reset(self) -> None:
        self.schedule.reset()

    def measure(
        self,
        air_ux: float,
        air_uy: float,
        robot_vx: float,
        robot_vy: float,
        yaw_rad: float,
        rng: np.random.Generator,
    ) -> WindSample:
        p = self.params
        noise = rng.standard_normal(2)
        # u_rel = u_air - v_robot
        rel_x, rel_y = air_ux - robot_vx, air_uy - robot_vy
        speed = math.hypot(rel_x, rel_y) * max(0.0, 1.0 + p.speed_noise_fraction * noise[0])
        if p.speed_resolution_mps > 0.0:
            speed = round(speed / p.speed_resolution_mps) * p.speed_resolution_mps
            speed = round(speed, 6)  # drop binary noise from the multiply
        if speed < p.min_direction_speed_mps:
            return WindSample(speed, None)
        from_deg = reading_from_downwind(math.atan2(rel_y, rel_x), yaw_rad)
        from_deg += p.direction_noise_deg * noise[1]
        return WindSample(speed, int(round(from_deg)) % 360)


# =================================================================== LDS-02 laser
@dataclass(frozen=True)
class LaserParams(Params):
    n_beams: int = param(360, "beams", 1, 4096, "[G] 1 deg bins as the project addresses them")
    range_min_m: float = param(0.16, "m", 0.0, 10.0, "[V] LDS-02 160 mm")
    range_max_m: float = param(8.0, "m", 0.1, 100.0, "[V] LDS-02 8000 mm")
    noise_fraction: float = param(0.015, "of range", 0.0, 1.0, "[G] ±3 % [V] as 2 sigma")
    noise_floor_m: float = param(0.01, "m", 0.0, 1.0, "[V] ±10 mm below 0.3 m")
    rate_hz: float = param(5.0, "Hz", 0.1, 50.0, "[V] LDS-02 >= 5 Hz")
    offset_x_m: float = param(-0.064, "m", -1.0, 1.0, "[V] base_scan in the Waffle Pi URDF")
    offset_y_m: float = param(0.0, "m", -1.0, 1.0, "[V] base_scan in the Waffle Pi URDF")
    # Beams that come back without a return on a surface the laser should see (dark or
    # glancing); the LDS-02 reports them as no return. 0 in the papers' arenas.
    dropout_rate: float = param(0.0, "per beam per scan", 0.0, 1.0, "[G] docs/lab.md")


class Laser:
    """LDS-02 scan: beam i at i x 360/n_beams deg CCW from the front, NaN = no return."""

    def __init__(self, params: LaserParams) -> None:
        self.params = params
        self.schedule = RateSchedule(1.0 / params.rate_hz)
        self._increment_rad = 2.0 * math.pi / params.n_beams
        self._body_angles_rad = np.arange(params.n_beams) * self._increment_rad

    def reset(self) -> None:
        self.schedule.reset()

    def scan(self, pose: Pose, arena: Arena, rng: np.random.Generator) -> LaserScan:
        p = self.params
        lx, ly = body_to_world(pose, p.offset_x_m, p.offset_y_m)
        # cast a little beyond range_max so that noise can push a true return out of range
        true_m = arena.cast_rays(lx, ly, self._body_angles_rad + pose.yaw_rad, 1.5 * p.range_max_m)
        with np.errstate(invalid="ignore"):
            # sigma = max(frac r, floor)
            sigma = np.maximum(p.noise_fraction * true_m, p.noise_floor_m)
            ranges = true_m + sigma * rng.standard_normal(p.n_beams)
            ranges[~((ranges >= p.range_min_m) & (ranges <= p.range_max_m))] = np.nan
        if p.dropout_rate > 0.0:  # drawn only then: the papers' arenas keep their streams
            ranges[rng.random(p.n_beams) < p.dropout_rate] = np.nan
        return LaserScan(ranges, 0.0, self._increment_rad, p.range_min_m, p.range_max_m)


# =================================================================== camera oracle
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
        while self._pending and self._pending[0][0] <= t_s + _EPS_S:
            delivered = self._pending.popleft()[1]
        return delivered


@dataclass(frozen=True)
class SensorParams:
    """All sensor models of the robot."""

    mq3: Mq3Params = field(default_factory=Mq3Params)
    anemometer: WindSonicParams = field(default_factory=WindSonicParams)
    laser: LaserParams = field(default_factory=LaserParams)
    camera: CameraParams = field(default_factory=CameraParams)
