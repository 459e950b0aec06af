"""The lab controller's parameters (examples/lab-2024.toml, docs/lab.md), each as a timeline:
advance time, change a sensor, assert what the controller chose."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from osl_lite.angles import wrap_pi
from osl_lite.config import load_controller_config, read_config
from osl_lite.controller import Controller
from osl_lite.params import ConfigError
from osl_lite.types import LaserScan, PlumeBox, Pose, SensorFrame, VisionSample, WindSample
from osl_lite.wind_convention import (
    downwind_converter,
    downwind_from_reading,
    downwind_reading_minus_yaw,
)

ROOT = Path(__file__).resolve().parents[1]
CLEAR_M = 3.0  # every beam not named below [m]


def scan(**ranges_at_deg: float) -> LaserScan:
    """A 360-beam scan, CLEAR_M everywhere but the named angles (`a22` = 22 deg, `m22` = -22)."""
    ranges = np.full(360, CLEAR_M)
    for name, value in ranges_at_deg.items():
        angle = float(name[1:].replace("_", ".")) * (-1.0 if name[0] == "m" else 1.0)
        ranges[round(angle % 360.0) % 360] = value
    return LaserScan(ranges, 0.0, math.radians(1.0), 0.12, 8.0)


def lab_controller(method: str = "fusion", **sections: dict) -> Controller:
    data = {
        "obstacle": {
            "threshold_m": 1.0,
            "guard_narrow_deg": 22.0,  # a whole beam of the 1-degree scan above
            "guard_narrow_m": 1.0,
            "beam_halfwidth_deg": 0.0,
            "front_halfwidth_deg": 0.0,
            "avoid": "turn-in-place",
            "turn_beam_deg": 37.0,
        },
    }
    for name, values in sections.items():
        data.setdefault(name, {}).update(values)
    return Controller(load_controller_config(data), method)


def frame(t_s: float, adc: int = 100, **kwargs) -> SensorFrame:
    # the wind blows towards -x (phi = 180 deg): from the front of a robot facing +x
    kwargs.setdefault("wind", WindSample(0.5, 0))
    return SensorFrame(t_s, Pose(0.0, 0.0, 0.0), adc, **kwargs)


def test_the_fixed_threshold_detects_at_and_above_its_counts_from_the_first_sample():
    c = Controller(load_controller_config({"threshold": {"kind": "fixed"}}), "olfaction")
    assert c.step(frame(0.0, adc=500)).percept.odour_hit  # no warm-up, >= 500
    assert not c.step(frame(0.1, adc=499)).percept.odour_hit
    assert c.step(frame(0.2, adc=900)).percept.odour_hit
    assert c.step(frame(0.3, adc=900)).percept.threshold_adc == 500.0
    low = Controller(
        load_controller_config({"threshold": {"kind": "fixed", "fixed_adc": 950}}), "olfaction"
    )
    assert not low.step(frame(0.0, adc=900)).percept.odour_hit


@pytest.mark.parametrize(("hold_run", "visible_at_100_s"), [(True, True), (False, False)])
def test_a_sighting_is_kept_for_the_whole_run_only_with_vision_hold_run(hold_run, visible_at_100_s):
    c = Controller(load_controller_config({"detection": {"vision_hold_run": hold_run}}), "vision")
    seen = c.step(frame(0.0, vision=VisionSample(0.0, PlumeBox(100.0, 30.0))))
    assert seen.behaviour_name == "vision"
    later = c.step(frame(100.0))
    assert later.percept.plume_visible == visible_at_100_s
    assert (later.behaviour_name == "vision") == visible_at_100_s


@pytest.mark.parametrize(("narrow_m", "near"), [(1.0, True), (0.0, False)])
def test_the_narrow_pair_raises_the_guard_only_when_given_a_distance(narrow_m, near):
    c = lab_controller(obstacle={"guard_narrow_m": narrow_m, "turn_beam_deg": 37.0})
    # 0.9 m at +22 deg: under 1.0 m; the front and the turn beams stay clear, so the lab's
    # avoid is clear at once, but the guard is read: a front of 0.7 m shows it holds
    decision = c.step(frame(0.0, laser=scan(a22=0.9, a0=0.7)))
    assert decision.percept.beams_m.narrow_left_m == 0.9
    assert decision.percept.obstacle_near  # the front alone raises it
    c2 = lab_controller(obstacle={"guard_narrow_m": narrow_m, "clear_front_m": 0.0})
    d2 = c2.step(frame(0.0, laser=scan(a22=0.9, a37=0.5)))  # turn beam not clear
    assert d2.percept.obstacle_near == near


@pytest.mark.parametrize(("zero", "near"), [(True, True), (False, False)])
def test_a_beam_without_a_return_reads_zero_only_when_told(zero, near):
    c = lab_controller(obstacle={"no_return_reads_zero": zero})
    decision = c.step(frame(0.0, laser=scan(a0=math.nan)))
    assert decision.percept.beams_m.front_m == (0.0 if zero else math.inf)
    assert decision.percept.obstacle_near == near


def test_the_labs_avoid_turns_on_the_spot_one_way_until_clear_then_navigation_drives_on():
    c = lab_controller("olfaction", threshold={"kind": "fixed"})
    # t = 0: the front at 0.7 m; +37 deg (2.0 m) clearer than -37 deg (1.0 m): turn left
    d = c.step(frame(0.0, adc=600, laser=scan(a0=0.7, a37=2.0, m37=1.0)))
    assert d.behaviour_name == "obstacle-avoid"
    assert (d.command.linear_mps, d.command.angular_radps) == (0.0, 0.5)
    # t = 0.2: the front 0.75 m (not past clear_front_m 0.8), the turn beams swapped: the
    # turn keeps the way it began
    d = c.step(frame(0.2, adc=600, laser=scan(a0=0.75, a37=1.0, m37=2.0)))
    assert d.behaviour_name == "obstacle-avoid" and d.command.angular_radps == 0.5
    # t = 0.3: no new scan: still avoiding
    assert c.step(frame(0.3, adc=600)).behaviour_name == "obstacle-avoid"
    # t = 0.4: the front 0.9 m is past 0.8 and both turn beams past 0.6 m: clear, although
    # 0.9 m is under the 1.0 m that raises the guard: olfaction drives on
    d = c.step(frame(0.4, adc=600, laser=scan(a0=0.9, a37=0.7, m37=0.7)))
    assert d.behaviour_name == "olfaction" and d.command.linear_mps > 0.0
    # t = 0.6: the front 0.5 m: the guard again, now the right is clearer: turn right
    d = c.step(frame(0.6, adc=600, laser=scan(a0=0.5, a37=0.7, m37=2.5)))
    assert d.behaviour_name == "obstacle-avoid" and d.command.angular_radps == -0.5


def test_the_labs_code_avoid_turns_by_each_scan_and_crosses_the_wind_while_flagged():
    c = lab_controller(
        "olfaction",
        threshold={"kind": "fixed"},
        obstacle={"avoid": "turn-or-cross"},
        motion={"crosswind_offset_deg": -90.0},
    )

    def step(t_s: float, **beams: float):
        d = c.step(frame(t_s, adc=600, laser=scan(**beams)))
        return d.behaviour_name, d.command.linear_mps, d.command.angular_radps

    # the front 0.7 m: blocked; +37 deg past clear_front_m (0.8 m): turn left on the spot
    assert step(0.0, a0=0.7, a37=2.0, m37=1.0) == ("obstacle-avoid", 0.0, 0.5)
    # the next scan: +37 deg 0.7 m, -37 deg 2.0 m: turn right (each scan decides anew)
    assert step(0.2, a0=0.75, a37=0.7, m37=2.0) == ("obstacle-avoid", 0.0, -0.5)
    # the front 0.9 m, still under the 1.0 m guard, both turn beams past 0.6 m: cross the wind
    # on the clearer side. The wind blows toward -x (phi 180 deg): the left clearer heads
    # phi - 90 = 90 deg (a left turn), the right clearer phi + 90 = 270 deg (a right turn)
    name, v_mps, w_radps = step(0.4, a0=0.9, a37=0.7, m37=0.65)
    assert name == "obstacle-avoid" and v_mps > 0.0 and w_radps > 0.0
    name, v_mps, w_radps = step(0.6, a0=0.9, a37=0.65, m37=0.7)
    assert name == "obstacle-avoid" and v_mps > 0.0 and w_radps < 0.0
    # no guard beam under its distance: olfaction drives on
    assert step(0.8)[0] == "olfaction"
    # blocked with neither turn beam past 0.8 m: toward the clearer, here the right
    assert step(1.0, a0=0.5, a37=0.5, m37=0.7) == ("obstacle-avoid", 0.0, -0.5)


@pytest.mark.parametrize(("offset_deg", "heading_deg"), [(90.0, -90.0), (-90.0, 90.0)])
def test_the_crosswind_side_follows_its_offset(offset_deg, heading_deg):
    c = Controller(
        load_controller_config({"motion": {"crosswind_offset_deg": offset_deg}}), "fusion"
    )
    # the wind towards -x: phi = 180 deg; psi = phi + offset
    d = c.step(frame(0.0))
    assert d.behaviour_name == "crosswind"
    # turning toward psi: left (+) for +90 deg of heading, right (-) for -90
    assert math.copysign(1.0, d.command.angular_radps) == math.copysign(1.0, heading_deg)


def test_the_labs_wind_conversion_mirrors_the_world_angle_about_x():
    # reading r clockwise from the front, yaw psi: the rotation's from = psi - r, the lab's
    # globalWindDir = r - psi; so phi_lab = -phi for every reading and heading
    for reading_deg in range(0, 360, 15):
        for yaw_deg in range(-180, 180, 20):
            yaw_rad = math.radians(yaw_deg)
            phi = downwind_from_reading(reading_deg, yaw_rad)
            phi_lab = downwind_reading_minus_yaw(reading_deg, yaw_rad)
            assert abs(wrap_pi(phi_lab + phi)) < 1e-12
    assert downwind_converter("reading-minus-yaw") is downwind_reading_minus_yaw
    assert downwind_converter("yaw-minus-reading") is downwind_from_reading


@pytest.mark.parametrize(
    ("conversion", "turn_sign"), [("yaw-minus-reading", 1.0), ("reading-minus-yaw", -1.0)]
)
def test_the_surge_heads_up_the_wind_the_conversion_gives(conversion, turn_sign):
    c = lab_controller(
        "olfaction", threshold={"kind": "fixed"}, wind={"world_from_reading": conversion}
    )
    # facing +x, the air from +y (from the left: 270 deg clockwise), blowing toward -y: the
    # rotation surges to +y (a left turn), the lab's mirrored angle to -y (a right turn)
    d = c.step(frame(0.0, adc=600, wind=WindSample(0.5, 270)))
    assert d.behaviour_name == "olfaction"
    assert math.copysign(1.0, d.command.angular_radps) == turn_sign


@pytest.mark.parametrize(("yaw_deg", "turn"), [(0.0, 1.0), (45.0, 0.0), (90.0, -1.0)])
def test_in_still_air_the_labs_conversion_holds_its_crosswind_at_45_deg(yaw_deg, turn):
    # still air: the reading is the robot's own motion, air from the front (0 deg). The lab's
    # globalWindDir = 0 - psi, so psi_c = -psi + 90 deg: 45 deg holds, below it turns left,
    # above it right (with the rotation psi_c = psi + 90 deg: a left turn at every heading)
    c = lab_controller(
        "fusion",
        threshold={"kind": "fixed"},
        motion={"crosswind_offset_deg": -90.0},
        wind={"world_from_reading": "reading-minus-yaw"},
    )
    pose = Pose(0.0, 0.0, math.radians(yaw_deg))
    d = c.step(SensorFrame(0.0, pose, 100, wind=WindSample(0.08, 0)))
    assert d.behaviour_name == "crosswind"
    assert d.command.angular_radps == pytest.approx(turn * 0.3 if turn else 0.0, abs=1e-9)


def test_bad_lab_parameters_name_the_key():
    with pytest.raises(ConfigError, match="obstacle.avoid") as err:
        load_controller_config({"obstacle": {"avoid": "spin"}})
    assert "turn-in-place" in str(err.value)
    with pytest.raises(ConfigError, match="fixed_adc"):
        load_controller_config({"threshold": {"fixed_adc": 2000}})
    with pytest.raises(ConfigError, match="world_from_reading") as err:
        load_controller_config({"wind": {"world_from_reading": "reading-plus-yaw"}})
    assert "reading-minus-yaw" in str(err.value)


def test_the_lab_profile_reads_and_sets_every_constant_of_the_labs_controller():
    config = read_config(ROOT / "examples" / "lab-2024.toml")
    c = load_controller_config(config.controller)
    assert (c.threshold.kind, c.threshold.fixed_adc) == ("fixed", 500.0)
    o = c.obstacle
    assert (o.threshold_m, o.guard_narrow_deg, o.guard_narrow_m) == (1.0, 22.5, 1.0)
    assert (o.guard_diagonal_m, o.guard_side_m, o.avoid) == (0.75, 0.5, "turn-or-cross")
    assert (o.turn_beam_deg, o.clear_front_m, o.clear_turn_m) == (37.5, 0.8, 0.6)
    m = c.motion
    assert (m.cruise_mps, m.avoid_turn_radps, m.vision_turn_radps) == (0.08, 0.5, 0.03)
    assert (m.heading_gain_radps_per_deg, m.heading_rate_cap_radps) == (0.03, 0.3)
    assert c.detection.vision_hold_run
    assert c.wind.world_from_reading == "reading-minus-yaw"
    assert config.scenario["success_radius_m"] == 0.7
    assert config.scenario["sensors"]["camera"]["frame_stride"] == 180
