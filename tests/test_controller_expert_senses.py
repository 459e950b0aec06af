"""What the 000 experts read, sensed by Perception: the rising-bout detector, the collision
guard, the air's velocity, the clear-path row, and all of it wired into the moth and bayes
controllers (and left out of the fusion methods)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from percepts import quiet_percept

from osl_lite import behaviours
from osl_lite.config import ControllerConfig, Moth, Motion, Threshold
from osl_lite.controller import Controller
from osl_lite.perception.bout import BoutDetector, slope_noise_cps
from osl_lite.perception.path_guard import PathGuard
from osl_lite.perception.percept import NO_PLAN, Perception
from osl_lite.types import LaserScan, Pose, SensorFrame, WindSample
from osl_lite.wind_convention import reading_from_downwind

PERIOD_S = 0.1
MOTH = Moth()
G_TH = MOTH.bout_kappa * slope_noise_cps(MOTH.bout_noise_adc, MOTH.bout_window_s, PERIOD_S)


def feed(detector: BoutDetector, readings) -> list[bool]:
    return [detector.update(k * PERIOD_S, c) for k, c in enumerate(readings)]


# ------------------------------------------------------------------ bout detector
def test_slope_noise_of_six_samples_at_ten_hertz():
    # sigma_slope = sigma_n / sqrt(sum (t - tbar)^2), sum = 0.175 s^2 for t = 0 .. 0.5 s
    assert slope_noise_cps(2.0, 0.5, 0.1) == pytest.approx(2.0 / math.sqrt(0.175))
    assert G_TH == pytest.approx(3.0 * 4.781, rel=1e-3)


def test_slope_is_the_least_squares_line_of_the_last_half_second():
    rng = np.random.default_rng(0)
    readings = np.round(100 + 20 * rng.standard_normal(40))
    detector = BoutDetector(0.5, G_TH)
    for k, c in enumerate(readings):
        detector.update(k * PERIOD_S, c)
        if k >= 5:
            t = np.arange(k - 5, k + 1) * PERIOD_S
            assert detector.slope_cps == pytest.approx(np.polyfit(t, readings[k - 5 : k + 1], 1)[0])


def test_a_rise_is_a_bout_and_a_decay_or_a_plateau_is_not():
    detector = BoutDetector(0.5, G_TH)
    # plateau 2 s, rise at 30 counts/s for 2 s, MOX-like decay (tau 15 s) from 160
    plateau = [100.0] * 20
    rise = [100.0 + 3.0 * (k + 1) for k in range(20)]
    decay = [160.0 * math.exp(-0.1 * (k + 1) / 15.0) for k in range(50)]
    hits = feed(detector, plateau + rise + decay)
    assert not any(hits[:20])
    assert all(hits[26:40])  # the window holds only rising samples
    assert not any(hits[45:])  # the window holds only decaying samples


def test_the_first_window_never_detects_and_reset_forgets():
    detector = BoutDetector(0.5, G_TH)
    steep = [100.0 + 50.0 * k for k in range(10)]
    hits = feed(detector, steep)
    assert not any(hits[:5]) and all(hits[5:])
    detector.reset()
    assert detector.update(0.0, 600.0) is False


def test_read_noise_alone_rarely_makes_a_bout():
    rng = np.random.default_rng(1)
    readings = np.round(17 + 2.0 * rng.standard_normal(6000))  # 10 min of clean air
    hits = np.array(feed(BoutDetector(0.5, G_TH), readings))
    onsets = int(np.sum(hits[1:] & ~hits[:-1]))
    # 3 sigma one-sided: about 0.1 % of the samples, far below the plume's 0.2-0.5 /s
    assert onsets / 600.0 < 0.02


# ------------------------------------------------------------------ collision guard
def wall_scan(distance_m: float, bearing_deg: float) -> LaserScan:
    """A straight wall `distance_m` from the laser whose normal points at `bearing_deg`."""
    angles = np.radians(np.arange(360.0))
    cos_incidence = np.cos(angles - math.radians(bearing_deg))
    with np.errstate(divide="ignore"):
        ranges = np.where(cos_incidence > 1e-6, distance_m / cos_incidence, np.nan)
    ranges = np.where(ranges <= 8.0, ranges, np.nan)
    return LaserScan(ranges, 0.0, math.radians(1.0), 0.16, 8.0)


def guard() -> PathGuard:
    return PathGuard(MOTH.guard_radius_m, MOTH.guard_ahead_m, MOTH.guard_laser_x_m)


@pytest.mark.parametrize(
    ("distance_m", "bearing_deg", "blocked"),
    [
        (0.40, 0.0, True),  # wall ahead: the disc would reach it within 0.15 m
        (0.50, 0.0, False),  # 0.50 - 0.064 - 0.22 = 0.216 m to go: more than `ahead`
        (0.30, 90.0, False),  # wall beside, parallel: driving on never touches it
        (0.27, 70.0, True),  # 20 deg into a wall 0.25 m from the centre: 0.20 m after 0.15 m
        (0.30, 70.0, False),  # the same from 0.28 m: 0.227 m after 0.15 m, clear
        (0.30, 180.0, False),  # wall behind
    ],
)
def test_the_guard_sees_only_the_robots_own_path(distance_m, bearing_deg, blocked):
    assert guard().update(wall_scan(distance_m, bearing_deg)) is blocked


def test_the_guard_holds_between_scans_and_resets():
    g = guard()
    assert g.update(wall_scan(0.3, 0.0)) is True
    assert g.update(None) is True
    assert g.update(wall_scan(3.0, 0.0)) is False
    g.update(wall_scan(0.3, 0.0))
    g.reset()
    assert g.update(None) is False


def test_the_guard_follows_a_change_of_scan_geometry():
    """The beam angles are cached per geometry: a scan of another beam count or start
    angle is read with its own angles."""
    g = guard()
    assert g.update(wall_scan(0.4, 0.0)) is True
    # 460 beams starting behind the robot: the wall ahead is still ahead
    angles = -math.pi + np.arange(460) * (2.0 * math.pi / 460)
    with np.errstate(divide="ignore"):
        ranges = np.where(np.cos(angles) > 1e-6, 0.4 / np.cos(angles), np.nan)
    ranges = np.where(ranges <= 8.0, ranges, np.nan)
    shifted = LaserScan(ranges, -math.pi, 2.0 * math.pi / 460, 0.16, 8.0)
    assert g.update(shifted) is True
    # the same ranges read as if they started at 0: the wall would be behind
    assert g.update(LaserScan(ranges, 0.0, 2.0 * math.pi / 460, 0.16, 8.0)) is False


def point_scan(points_xy_m: list[tuple[float, float]]) -> LaserScan:
    """Returns at these body-frame points (from the laser at x_l behind the centre)."""
    ranges = np.full(360, np.nan)
    for x_m, y_m in points_xy_m:
        lx = x_m - MOTH.guard_laser_x_m
        ranges[round(math.degrees(math.atan2(y_m, lx))) % 360] = math.hypot(lx, y_m)
    return LaserScan(ranges, 0.0, math.radians(1.0), 0.16, 8.0)


def test_the_guard_turns_away_from_what_blocks_the_path_and_holds_the_side():
    g = guard()
    # a corner ahead on the right (returns at y < 0): turn left
    assert g.update(point_scan([(0.25, -0.1), (0.3, -0.15)])) is True and g.turn_left
    # still blocked, now by returns on the left as the robot turns: the side is kept
    assert g.update(point_scan([(0.25, 0.1)])) is True and g.turn_left
    assert g.update(point_scan([])) is False
    # a new blockage on the left: turn right
    assert g.update(point_scan([(0.25, 0.12)])) is True and not g.turn_left
    g.reset()
    assert not g.blocked and not g.turn_left


@pytest.mark.parametrize("left", [True, False])
def test_clear_path_turns_on_the_spot_the_guards_way(left):
    motion = Motion()
    intent = behaviours.clear_path(
        quiet_percept(path_blocked=True, path_turn_left=left), NO_PLAN, motion
    )
    assert intent.linear_mps == 0.0
    assert intent.angular_radps == (1.0 if left else -1.0) * motion.avoid_turn_radps


# ------------------------------------------------------------------ wired into the experts
@pytest.mark.parametrize("method", ["moth", "bayes"])
def test_the_experts_turn_at_a_wall_and_ignore_one_beside_them(method):
    controller = Controller(ControllerConfig(), method)
    pose = Pose(0.0, 0.0, 0.0)
    ahead = controller.step(SensorFrame(0.0, pose, 20, laser=wall_scan(0.35, 0.0)))
    assert ahead.flags.path_blocked
    assert ahead.behaviour_name == "clear-path"
    assert ahead.command.linear_mps == 0.0 and ahead.command.angular_radps != 0.0
    beside = controller.step(SensorFrame(0.1, pose, 20, laser=wall_scan(0.4, 90.0)))
    assert not beside.flags.path_blocked
    assert beside.flags.obstacle_near  # 001's side beam fires (< 0.5 m); unread here
    assert beside.behaviour_name == "find-plume"


@pytest.mark.parametrize("method", ["moth", "bayes"])
def test_the_experts_events_are_bouts_not_the_level(method):
    """A reading far above clean air that only decays is no event; a rise is. The level
    detector (commissioned at 20 counts) calls every one of them a hit, in its own field."""
    controller = Controller(ControllerConfig(threshold=Threshold(clean_air_adc=20.0)), method)
    pose = Pose(0.0, 0.0, 0.0)
    k = 0

    def step(adc: float):
        nonlocal k
        decision = controller.step(SensorFrame(k * PERIOD_S, pose, int(round(adc))))
        k += 1
        return decision.percept

    decaying = [step(400.0 * math.exp(-0.1 * i / 15.0)) for i in range(30)]
    assert not any(p.odour_bout for p in decaying)
    assert all(p.odour_hit for p in decaying)
    rising = [step(380.0 + 5.0 * i) for i in range(1, 11)]
    assert any(p.odour_bout for p in rising)


@pytest.mark.parametrize("method", ["fusion", "olfaction", "vision"])
def test_the_fusion_methods_sense_no_bouts_no_guard_and_no_air(method):
    controller = Controller(ControllerConfig(), method)
    pose = Pose(0.0, 0.0, 0.0)
    wind = WindSample(0.5, 90)
    for k in range(20):
        scan = wall_scan(0.35, 0.0)
        decision = controller.step(SensorFrame(k * PERIOD_S, pose, 100 + 40 * k, wind, scan))
        p = decision.percept
        assert not p.odour_bout and p.odour_slope_cps == 0.0
        assert not p.path_blocked and not decision.flags.path_blocked
        assert p.air_velocity_xy_mps is None and p.air_downwind_rad is None
        assert decision.plan == NO_PLAN


def test_the_air_is_the_reading_plus_the_robots_own_velocity():
    """u_air = u_rel + v_robot: a robot driving +x at 0.2 m/s in air moving +y at 0.3 m/s
    reads (-0.2, 0.3) m/s; Perception gives the air back."""
    perception = Perception(ControllerConfig(), expert_senses=True)
    phi_rel = math.atan2(0.3, -0.2)
    reading = round(reading_from_downwind(phi_rel, 0.0)) % 360
    speed = math.hypot(0.2, 0.3)
    for k in range(5):
        pose = Pose(0.2 * k * PERIOD_S, 0.0, 0.0)
        p = perception.update(SensorFrame(k * PERIOD_S, pose, 20, WindSample(speed, reading)))
    assert p.wind_new
    ux, uy = p.air_velocity_xy_mps
    assert (ux, uy) == pytest.approx((0.0, 0.3), abs=0.01)  # 1 deg of reading: 6 mm/s
    assert p.air_downwind_rad == pytest.approx(math.pi / 2, abs=math.radians(2.0))
    assert p.downwind_rad == pytest.approx(phi_rel, abs=math.radians(0.6))  # the raw reading
    held = perception.update(SensorFrame(5 * PERIOD_S, Pose(0.1, 0.0, 0.0), 20))
    assert not held.wind_new and held.air_velocity_xy_mps == p.air_velocity_xy_mps
