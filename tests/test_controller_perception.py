"""Perception pieces: wind convention, headings, heading controller, thresholds, lidar, flags."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from percepts import quiet_percept

from osl_lite.angles import wrap_pi
from osl_lite.behaviours import HeadingIntent, VelocityIntent, crosswind, olfaction
from osl_lite.config import (
    ConfigError,
    ControllerConfig,
    Declare,
    Detection,
    Motion,
    Obstacle,
    Threshold,
    load_controller_config,
)
from osl_lite.controller import Controller
from osl_lite.heading import heading_rate_radps, resolve
from osl_lite.perception.lidar import BeamReader, Beams, beam_indices, beam_range_m
from osl_lite.perception.percept import NO_PLAN, Flags, Percept, Perception, flags_of
from osl_lite.perception.threshold import AdaptiveThreshold, EmaThreshold, make_detector
from osl_lite.types import (
    Command,
    LaserScan,
    PlumeBox,
    Pose,
    SensorFrame,
    VisionSample,
    WindSample,
)
from osl_lite.wind_convention import downwind_from_reading, reading_from_downwind

ANGLE_TOL_RAD = 1e-12


def angle_gap_rad(a: float, b: float) -> float:
    return abs(wrap_pi(a - b))


# --- wind convention --------------------------------------------------------------------


def test_wind_round_trip_over_a_grid():
    for phi_deg in range(-180, 180, 5):
        for yaw_deg in range(-180, 181, 15):
            phi, yaw = math.radians(phi_deg), math.radians(yaw_deg)
            reading_deg = reading_from_downwind(phi, yaw)
            assert 0.0 <= reading_deg < 360.0
            assert angle_gap_rad(downwind_from_reading(reading_deg, yaw), phi) < ANGLE_TOL_RAD


@pytest.mark.parametrize(
    "yaw_rad, phi_rad, reading_deg",
    [
        (0.0, 0.0, 180.0),  # facing +x, wind blowing to +x: it comes from behind
        (math.pi / 2, 0.0, 270.0),  # facing +y, wind to +x: it comes from the left (CW 270)
        (0.0, math.pi / 2, 90.0),  # facing +x, wind to +y: from the right
        (0.0, math.pi, 0.0),  # facing +x, wind to -x: head-on
    ],
)
def test_wind_known_cases(yaw_rad, phi_rad, reading_deg):
    assert reading_from_downwind(phi_rad, yaw_rad) == pytest.approx(reading_deg, abs=1e-9)
    assert angle_gap_rad(downwind_from_reading(reading_deg, yaw_rad), phi_rad) < ANGLE_TOL_RAD


def frame(t_s: float, adc: int = 150, yaw_rad: float = 0.0, xy=(0.0, 0.0), **outputs):
    return SensorFrame(t_s, Pose(xy[0], xy[1], yaw_rad), adc, **outputs)


def test_perception_converts_wind_with_the_yaw_at_the_sample_and_keeps_it():
    perception = Perception(ControllerConfig())
    assert perception.update(frame(0.0)).downwind_rad is None
    p = perception.update(frame(0.1, yaw_rad=math.pi / 2, wind=WindSample(0.6, 270)))
    assert angle_gap_rad(p.downwind_rad, 0.0) < ANGLE_TOL_RAD
    assert p.wind_speed_mps == 0.6
    # the robot turns; no new sample: the world direction stays
    p = perception.update(frame(0.2, yaw_rad=1.0))
    assert angle_gap_rad(p.downwind_rad, 0.0) < ANGLE_TOL_RAD
    # a calm sample without a direction updates the speed only
    p = perception.update(frame(0.3, yaw_rad=1.0, wind=WindSample(0.03, None)))
    assert angle_gap_rad(p.downwind_rad, 0.0) < ANGLE_TOL_RAD
    assert p.wind_speed_mps == 0.03


# --- behaviour headings -----------------------------------------------------------------


def percept_at(downwind_rad: float | None, yaw_rad: float = 0.3) -> Percept:
    return quiet_percept(
        pose=Pose(0.0, 0.0, yaw_rad), downwind_rad=downwind_rad, wind_speed_mps=0.5
    )


@pytest.mark.parametrize("phi_deg", [0.0, 30.0, 90.0, -90.0, 135.0, 179.0, -179.0])
def test_crosswind_is_phi_plus_90_and_surge_phi_plus_180(phi_deg):
    motion = Motion()
    phi = math.radians(phi_deg)
    cross = crosswind(percept_at(phi), NO_PLAN, motion)
    surge = olfaction(percept_at(phi), NO_PLAN, motion)
    assert angle_gap_rad(cross.heading_rad, math.radians(phi_deg + 90.0)) < ANGLE_TOL_RAD
    assert angle_gap_rad(surge.heading_rad, math.radians(phi_deg + 180.0)) < ANGLE_TOL_RAD
    assert -math.pi <= cross.heading_rad < math.pi and -math.pi <= surge.heading_rad < math.pi
    assert cross.speed_mps == surge.speed_mps == motion.cruise_mps


def test_known_headings():
    motion = Motion()
    # wind to +x: crosswind heads +y, surge heads -x
    assert crosswind(percept_at(0.0), NO_PLAN, motion).heading_rad == pytest.approx(math.pi / 2)
    assert abs(olfaction(percept_at(0.0), NO_PLAN, motion).heading_rad) == pytest.approx(math.pi)


def test_without_wind_the_heading_behaviours_hold_the_current_heading():
    motion = Motion()
    for behaviour in (crosswind, olfaction):
        assert behaviour(percept_at(None, yaw_rad=0.3), NO_PLAN, motion) == HeadingIntent(0.08, 0.3)
    command = resolve(
        crosswind(percept_at(None, yaw_rad=0.3), NO_PLAN, motion), Pose(0, 0, 0.3), motion
    )
    assert command == Command(0.08, 0.0)


# --- heading controller -----------------------------------------------------------------


@pytest.mark.parametrize(
    "target_deg, yaw_deg, expected_radps",
    [
        (5.0, 0.0, 0.15),  # 0.03 rad/s/deg x 5 deg, CCW toward a target on the left
        (-5.0, 0.0, -0.15),  # target on the right: turn CW
        (10.0, 0.0, 0.3),  # exactly at the cap
        (20.0, 0.0, 0.3),  # saturated
        (-90.0, 0.0, -0.3),
        (-179.0, 179.0, 0.06),  # across the wrap: 2 deg to the left, not 358 to the right
        (179.0, -179.0, -0.06),
        (0.0, 0.0, 0.0),
    ],
)
def test_heading_controller_sign_and_saturation(target_deg, yaw_deg, expected_radps):
    rate = heading_rate_radps(math.radians(target_deg), math.radians(yaw_deg), Motion())
    assert rate == pytest.approx(expected_radps, abs=1e-12)


def test_resolve_passes_velocity_intents_and_steers_heading_intents():
    motion = Motion()
    pose = Pose(1.0, 2.0, 0.0)
    assert resolve(VelocityIntent(-0.05, 0.4), pose, motion) == Command(-0.05, 0.4)
    command = resolve(HeadingIntent(0.08, math.radians(5.0)), pose, motion)
    assert command.linear_mps == 0.08
    assert command.angular_radps == pytest.approx(0.15, abs=1e-12)


# --- adaptive threshold -----------------------------------------------------------------


def clean_air(
    rng: np.random.Generator,
    seconds: float,
    mean_adc: float = 150.0,
    sigma_adc: float = 3.0,
    rate_hz: float = 10.0,
):
    """(t, adc) pairs: Gaussian read noise, quantised like the 10-bit ADC."""
    steps = int(round(seconds * rate_hz))
    noise = rng.normal(0.0, sigma_adc, steps)
    return [(k / rate_hz, int(round(mean_adc + n))) for k, n in enumerate(noise)]


def test_no_detection_on_noisy_clean_air():
    rng = np.random.default_rng(20240601)
    detector = AdaptiveThreshold(Threshold())
    hits = [detector.update(t, adc) for t, adc in clean_air(rng, 600.0)]
    assert not any(hits)
    assert detector.baseline_adc == pytest.approx(150.0, abs=1.0)
    # theta = b + max(kappa s, margin): s about 0.8 sigma, below the 20-count floor here
    assert detector.threshold_adc == pytest.approx(detector.baseline_adc + 20.0)


def test_noise_scale_sets_the_threshold_when_above_the_floor():
    rng = np.random.default_rng(7)
    detector = AdaptiveThreshold(Threshold(min_margin_adc=0.0))
    for t, adc in clean_air(rng, 300.0, sigma_adc=10.0):
        detector.update(t, adc)
    # E|c - b| = sigma sqrt(2/pi) for Gaussian noise
    assert detector.noise_adc == pytest.approx(10.0 * math.sqrt(2.0 / math.pi), rel=0.15)
    assert detector.threshold_adc == pytest.approx(detector.baseline_adc + 3.0 * detector.noise_adc)


def test_step_is_detected_on_its_first_sample_and_the_baseline_is_frozen():
    rng = np.random.default_rng(1)
    detector = AdaptiveThreshold(Threshold())
    for t, adc in clean_air(rng, 30.0):
        assert not detector.update(t, adc)
    baseline = detector.baseline_adc
    assert detector.update(30.0, 250)
    for k in range(1, 600):  # a minute inside the plume
        assert detector.update(30.0 + k / 10.0, 250)
    assert detector.baseline_adc == baseline


def test_hysteresis_holds_then_releases():
    detector = AdaptiveThreshold(Threshold())
    for k in range(50):
        detector.update(k / 10.0, 150)  # noiseless: b = 150, s = 0, theta = 150 + 20
    assert detector.baseline_adc == 150.0 and detector.threshold_adc == 170.0
    assert detector.update(5.0, 171)  # rising edge
    assert detector.update(5.1, 165)  # held: above the release level b + 0.5 (theta - b) = 160
    assert detector.update(5.2, 160)  # the release level itself still holds
    assert not detector.update(5.3, 159)  # released
    assert not detector.update(5.4, 165)  # below theta, no longer held


def test_a_reading_at_theta_is_not_a_hit():
    detector = AdaptiveThreshold(Threshold())
    for k in range(50):
        detector.update(k / 10.0, 150)
    assert not detector.update(5.0, detector.threshold_adc)
    assert detector.update(5.1, detector.threshold_adc + 0.5)


def test_nothing_is_detected_during_warm_up():
    detector = AdaptiveThreshold(Threshold(warmup_s=2.0))
    assert not detector.update(0.0, 150)
    assert not detector.update(0.1, 400)  # inside warm-up: learnt, not detected
    assert detector.baseline_adc > 150.0
    detector.reset()
    for k in range(20):
        detector.update(k / 10.0, 150)
    assert detector.update(2.0, 400)


def test_ema_threshold_follows_chen_and_huang():
    detector = EmaThreshold(Threshold(kind="ema", warmup_s=0.0))
    assert not detector.update(0.0, 100)  # Cbar = 100
    assert not detector.update(0.1, 100)  # not above: Cbar = 100
    assert detector.update(0.2, 110)  # 110 > 100; Cbar = 0.5 100 + 0.5 110 = 105
    assert detector.baseline_adc == 105.0
    assert not detector.update(0.3, 104)  # 104 < 105; Cbar = 104.5
    assert detector.update(0.4, 105)  # 105 > 104.5
    assert detector.threshold_adc == pytest.approx(104.75)


def test_ema_weight_and_warm_up():
    detector = EmaThreshold(Threshold(kind="ema", ema_weight=0.9, warmup_s=1.0))
    assert not detector.update(0.0, 100)
    assert not detector.update(0.5, 200)  # warm-up; Cbar = 0.9 100 + 0.1 200 = 110
    assert detector.baseline_adc == pytest.approx(110.0)
    assert detector.update(1.0, 111)


def test_threshold_kind_selects_the_detector():
    assert isinstance(make_detector(Threshold()), AdaptiveThreshold)
    assert isinstance(make_detector(Threshold(kind="ema")), EmaThreshold)
    config = load_controller_config({"threshold": {"kind": "ema"}})
    perception = Perception(config)
    perception.update(frame(0.0, adc=100))
    percepts = [perception.update(frame(t, adc=100)) for t in (0.5, 1.0, 1.5, 2.0)]
    assert [p.odour_hit for p in percepts] == [False] * 4
    assert perception.update(frame(2.1, adc=101)).odour_hit  # one count above the average


def test_unknown_threshold_kind_names_the_key_and_the_valid_values():
    with pytest.raises(ConfigError) as error:
        load_controller_config({"threshold": {"kind": "fixd"}})
    message = str(error.value)
    assert "threshold.kind" in message and "baseline-noise" in message and "fixed" in message
    with pytest.raises(ConfigError, match="kind"):
        Threshold(kind="")


# --- lidar ------------------------------------------------------------------------------


def scan(
    ranges,
    angle_min_deg: float = 0.0,
    increment_deg: float | None = None,
    range_min_m: float = 0.12,
    range_max_m: float = 8.0,
) -> LaserScan:
    ranges = np.asarray(ranges, dtype=float)
    if increment_deg is None:
        increment_deg = 360.0 / len(ranges)
    return LaserScan(
        ranges, math.radians(angle_min_deg), math.radians(increment_deg), range_min_m, range_max_m
    )


def test_beam_lookup_by_angle_in_a_360_beam_scan():
    ranges = np.full(360, np.nan)
    ranges[45] = 1.2
    ranges[90] = 0.9
    ranges[270] = 2.5
    s = scan(ranges)
    assert beam_range_m(s, 45.0, 2.0) == 1.2
    assert beam_range_m(s, 90.0, 2.0) == 0.9
    assert beam_range_m(s, 270.0, 2.0) == 2.5
    assert beam_range_m(s, 0.0, 2.0) == math.inf  # no return anywhere near the front
    assert beam_range_m(s, 315.0, 2.0) == math.inf


def test_beam_window_wraps_around_zero():
    ranges = np.full(360, 3.0)
    ranges[359] = 0.5
    ranges[1] = 0.7
    assert beam_range_m(scan(ranges), 0.0, 2.0) == 0.5
    assert beam_range_m(scan(ranges), 360.0, 2.0) == 0.5
    # the same scan given from -180 deg: index 179 is the -1 deg beam
    shifted = np.roll(ranges, 180)
    assert beam_range_m(scan(shifted, angle_min_deg=-180.0), 0.0, 2.0) == 0.5
    assert beam_range_m(scan(shifted, angle_min_deg=-180.0), 358.5, 1.0) == 0.5


def test_nan_and_out_of_range_returns_are_ignored():
    ranges = np.full(360, 3.0)
    ranges[44:47] = [np.nan, 0.05, 1.0]  # 0.05 is below range_min
    ranges[43] = np.inf
    assert beam_range_m(scan(ranges), 45.0, 2.0) == 1.0
    ranges[43:48] = np.nan
    assert beam_range_m(scan(ranges), 45.0, 2.0) == math.inf
    ranges[47] = 9.0  # beyond range_max: not a return
    assert beam_range_m(scan(ranges), 45.0, 2.0) == math.inf


def test_window_edges_are_inclusive():
    ranges = np.full(360, 3.0)
    ranges[48] = 0.3  # 3 deg from 45: outside +-2
    assert beam_range_m(scan(ranges), 45.0, 2.0) == 3.0
    ranges[47] = 0.4  # 2 deg from 45: inside
    assert beam_range_m(scan(ranges), 45.0, 2.0) == 0.4


def slow_beam_indices(count, step_deg, angle_deg, halfwidth_deg):
    """Reference: beams whose angular distance to `angle_deg` is within the halfwidth."""
    chosen = []
    for i in range(count):
        gap_deg = abs((i * step_deg - angle_deg + 180.0) % 360.0 - 180.0)
        if gap_deg <= halfwidth_deg + 1e-9:
            chosen.append(i)
    return chosen


@pytest.mark.parametrize("count", [360, 460, 240, 720])
@pytest.mark.parametrize("angle_deg", [0.0, 45.0, 90.0, 270.0, 315.0, 359.9])
def test_beam_indices_match_a_slow_reference(count, angle_deg):
    step_deg = 360.0 / count
    fast = beam_indices(count, 0.0, math.radians(step_deg), angle_deg, 2.0)
    assert fast.tolist() == slow_beam_indices(count, step_deg, angle_deg, 2.0)


def test_460_beam_scan_and_zero_halfwidth_reads_the_nearest_beam():
    count = 460
    step_deg = 360.0 / count
    ranges = np.full(count, 3.0)
    nearest_300 = 383  # 300 / 0.7826 = 383.3
    ranges[nearest_300] = 0.6
    ranges[nearest_300 + 2] = 0.5  # 1.3 deg away
    s = scan(ranges)
    assert beam_range_m(s, 300.0, 2.0) == 0.5
    assert beam_range_m(s, 300.0, 0.0) == 0.6
    assert beam_indices(count, 0.0, math.radians(step_deg), 300.0, 0.0).tolist() == [383]


def test_clockwise_scan_and_a_partial_scan():
    ranges = np.full(360, 3.0)
    ranges[45] = 0.5  # with a -1 deg increment, index 45 points at -45 = 315 deg
    s = scan(ranges, increment_deg=-1.0)
    assert beam_range_m(s, 315.0, 2.0) == 0.5 and beam_range_m(s, 45.0, 2.0) == 3.0
    front_half = scan(np.full(181, 1.0), angle_min_deg=-90.0, increment_deg=1.0)
    assert beam_range_m(front_half, 270.0, 2.0) == 1.0
    assert beam_range_m(front_half, 180.0, 2.0) == math.inf  # not covered


def test_beam_reader_follows_a_change_of_beam_count():
    reader = BeamReader(2.0)
    ranges = np.full(360, 3.0)
    ranges[0] = 0.5
    assert reader.read(scan(ranges)) == Beams(0.5, *[3.0] * 8)
    ranges = np.full(460, 3.0)
    ranges[round(90.0 / (360.0 / 460))] = 0.8
    assert reader.read(scan(ranges)) == Beams(3.0, 3.0, 3.0, 0.8, *[3.0] * 5)


# --- flags ------------------------------------------------------------------------------


def full_scan(front_m: float) -> LaserScan:
    ranges = np.full(360, np.nan)
    ranges[0] = front_m
    return scan(ranges)


def test_flags_start_false_and_each_sets_from_its_sensor():
    config = ControllerConfig(declare=Declare(source_x_m=3.0, source_y_m=1.5))
    perception = Perception(config)
    assert flags_of(perception.update(frame(0.0)), NO_PLAN) == Flags()
    p = perception.update(frame(0.1, laser=full_scan(0.74)))
    # the front < thr raises both: the wide guard of 001 and fusion-bayes's close one
    assert flags_of(p, NO_PLAN) == Flags(obstacle_near=True, obstacle_close=True)
    p = perception.update(frame(0.2, laser=full_scan(0.75)))  # < thr, not <=
    assert flags_of(p, NO_PLAN) == Flags()
    p = perception.update(frame(0.3, vision=VisionSample(0.25, PlumeBox(100.0, 40.0))))
    assert flags_of(p, NO_PLAN) == Flags(plume_visible=True) and p.plume_age_s == pytest.approx(
        0.05
    )
    p = perception.update(frame(0.4, xy=(3.0 + 0.9, 1.5)))
    assert p.at_source


def test_plume_hold_counts_from_the_capture_time():
    config = ControllerConfig(detection=Detection(vision_hold_s=1.0))
    perception = Perception(config)
    box = PlumeBox(500.0, 30.0)
    assert perception.update(frame(2.0, vision=VisionSample(1.5, box))).plume_visible
    assert perception.update(frame(2.5, vision=VisionSample(2.4, None))).plume_visible
    p = perception.update(frame(2.6))
    assert not p.plume_visible and p.plume_box == box
    assert p.plume_age_s == pytest.approx(1.1)
    # a late result for an older frame does not replace the newer box
    newer = PlumeBox(100.0, 30.0)
    perception.update(frame(3.0, vision=VisionSample(2.9, newer)))
    assert perception.update(frame(3.1, vision=VisionSample(2.0, box))).plume_box == newer


def test_odour_hold_includes_the_hit_step():
    perception = Perception(ControllerConfig())
    for k in range(30):
        perception.update(frame(k / 10.0, adc=150))
    p = perception.update(frame(3.0, adc=300))
    assert p.odour_hit and p.odour_detected
    p = perception.update(frame(3.5, adc=150))
    assert not p.odour_hit and p.odour_detected
    assert perception.update(frame(4.0, adc=150)).odour_detected  # exactly 1 s
    assert not perception.update(frame(4.1, adc=150)).odour_detected


def test_no_source_configured_never_declares():
    perception = Perception(ControllerConfig())
    assert not perception.update(frame(0.0, xy=(3.0, 1.5))).at_source


def test_reset_forgets_everything():
    config = ControllerConfig(declare=Declare(source_x_m=0.0, source_y_m=0.0))
    perception = Perception(config)
    fresh = perception.update(frame(0.0, xy=(5.0, 5.0)))
    perception.update(
        frame(
            0.1,
            xy=(5.0, 5.0),
            wind=WindSample(1.0, 90),
            laser=full_scan(0.2),
            vision=VisionSample(0.1, PlumeBox(1.0, 1.0)),
        )
    )
    perception.reset()
    assert perception.update(frame(0.0, xy=(5.0, 5.0))) == fresh


def test_percept_is_frozen():
    p = Perception(ControllerConfig()).update(frame(0.0))
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.t_s = 1.0  # type: ignore[misc]


def test_the_front_beam_reads_its_own_wider_sector():
    reader = BeamReader(2.0, front_halfwidth_deg=30.0)
    ranges = np.full(360, 3.0)
    ranges[330] = 0.5  # 30 deg right of the front: in the front sector
    ranges[31] = 0.4  # 31 deg left: outside it, and 14 deg from the 45 beam: outside that too
    assert reader.read(scan(ranges)) == Beams(0.5, *[3.0] * 8)


def wall_scan(distance_m: float, yaw_deg: float, count: int = 360) -> LaserScan:
    """A straight wall along y = -distance, seen from the origin at heading `yaw_deg`."""
    alpha_rad = np.radians(yaw_deg) + np.arange(count) * (2.0 * math.pi / count)
    down = -np.sin(alpha_rad)  # how much each ray points toward the wall
    with np.errstate(divide="ignore"):
        ranges = np.where(down > 1e-9, distance_m / down, np.nan)
    ranges[ranges > 8.0] = np.nan
    return LaserScan(ranges, 0.0, 2.0 * math.pi / count, 0.12, 8.0)


def test_a_shallow_approach_to_a_wall_is_not_driven_on():
    """0.25 m off a wall, heading 15 deg into it: a 0.22 m disc must not keep going."""
    frame_ = SensorFrame(
        0.0, Pose(0.0, 0.0, math.radians(-15.0)), 150, laser=wall_scan(0.25, -15.0)
    )
    default = Controller(ControllerConfig(), "fusion").step(frame_)
    assert default.behaviour_name == "obstacle-avoid"
    assert default.command.linear_mps == 0.0 and default.command.angular_radps == 0.5
    # a pencil beam ahead (the front read like the others) sees 0.97 m and drives on
    pencil = ControllerConfig(obstacle=Obstacle(front_halfwidth_deg=2.0))
    driven = Controller(pencil, "fusion").step(frame_)
    assert driven.percept.beams_m.front_m > 0.75
    assert driven.command == Command(0.08, 0.0)


def test_obstacle_close_reads_the_nearer_side_distances():
    """obstacle_near: diagonals < 0.75 m, sides < 0.5 m; obstacle_close: 0.5 m, 0.3 m."""
    config = ControllerConfig()
    assert (config.obstacle.close_diagonal_m, config.obstacle.close_side_m) == (0.5, 0.3)
    for side_m, near, close in ((0.45, True, False), (0.29, True, True), (0.6, False, False)):
        perception = Perception(config)
        ranges = np.full(360, 5.0)
        ranges[85:96] = side_m  # laser[90] only: the left side
        p = perception.update(frame(0.0, laser=scan(ranges)))
        assert (p.obstacle_near, p.obstacle_close) == (near, close), side_m
