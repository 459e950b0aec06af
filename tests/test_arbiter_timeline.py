"""Timelines through Controller.step: advance time, change a sensor, assert the behaviour."""

from __future__ import annotations

import math

import numpy as np
import pytest

from osl_lite.config import ControllerConfig, Declare
from osl_lite.controller import Controller, Decision
from osl_lite.types import (
    STOP,
    Command,
    LaserScan,
    PlumeBox,
    Pose,
    SensorFrame,
    VisionSample,
    WindSample,
)

SOURCE_XY_M = (3.0, 1.5)  # 001's humidifier
START = Pose(-2.9, 1.5, 0.0)  # 001 table 2, start 1
RATE_HZ = 10
CLEAN_ADC = 150
PLUME_ADC = 320
# Facing +x, wind from behind (reading 180): it blows to +x, phi = 0. Crosswind then heads
# +90 deg and the surge 180 deg: both saturate the heading controller from a heading of 0.
WIND_TO_PLUS_X = WindSample(0.5, 180)
CAPTURE_LAG_S = 0.05  # a box's frame was captured this long before the step that gets it


def clear_scan() -> LaserScan:
    return LaserScan(np.full(360, 3.0), 0.0, math.radians(1.0), 0.12, 8.0)


def blocked_front_scan() -> LaserScan:
    ranges = np.full(360, 3.0)
    ranges[[358, 359, 0, 1, 2]] = 0.4  # a box 0.4 m ahead; 45 deg left/right is clear
    ranges[40:50] = 2.0
    ranges[310:320] = 1.0
    return LaserScan(ranges, 0.0, math.radians(1.0), 0.12, 8.0)


class Timeline:
    """Steps a controller at 10 Hz; sensor outputs are given for the step they arrive on."""

    def __init__(self, method: str) -> None:
        config = ControllerConfig(
            declare=Declare(source_x_m=SOURCE_XY_M[0], source_y_m=SOURCE_XY_M[1])
        )
        self.controller = Controller(config, method)
        self.k = 0
        self.pose = START
        self.adc = CLEAN_ADC

    @property
    def t_s(self) -> float:
        return self.k / RATE_HZ

    def step(self, **outputs) -> Decision:
        frame = SensorFrame(self.t_s, self.pose, self.adc, **outputs)
        self.k += 1
        return self.controller.step(frame)

    def run(self, seconds: float, **first_outputs) -> list[Decision]:
        """Step for `seconds`; `first_outputs` arrive on the first step only."""
        decisions = [self.step(**first_outputs)]
        decisions += [self.step() for _ in range(int(round(seconds * RATE_HZ)) - 1)]
        return decisions

    def plume_box(self, x_centre_px: float = 200.0) -> VisionSample:
        return VisionSample(self.t_s - CAPTURE_LAG_S, PlumeBox(x_centre_px, 60.0))


def names(decisions: list[Decision]) -> set[str]:
    return {d.behaviour_name for d in decisions}


def warmed_up(method: str) -> Timeline:
    """3 s of clean air with wind and a clear scan: the threshold has learnt its baseline."""
    timeline = Timeline(method)
    decisions = timeline.run(3.0, wind=WIND_TO_PLUS_X, laser=clear_scan())
    assert names(decisions) == {"crosswind"}
    return timeline


def test_nothing_sensed_is_crosswind_holding_the_heading_until_wind_arrives():
    timeline = Timeline("fusion")
    first = timeline.step()
    assert first.behaviour_name == "crosswind" and first.behaviour_id == 5
    assert first.percept.downwind_rad is None
    assert first.command == Command(0.08, 0.0)  # no wind yet: straight on
    with_wind = timeline.step(wind=WIND_TO_PLUS_X)
    assert with_wind.behaviour_name == "crosswind"
    # psi_c = phi + 90 = +90 deg from a heading of 0: saturated left turn at the cap
    assert with_wind.command == Command(0.08, 0.3)


def test_fusion_timeline_vision_then_olfaction_then_crosswind():
    timeline = warmed_up("fusion")
    # a plume box arrives (left half of the image): vision, turning left
    seen = timeline.run(1.0, vision=timeline.plume_box(200.0))
    assert names(seen) == {"vision"}
    assert seen[0].command == Command(0.08, 0.5)
    # the box is now 1.05 s old, past vision_hold_s = 1 s, and there is no odour: crosswind
    assert timeline.step().behaviour_name == "crosswind"
    # odour arrives: olfaction (upwind surge: heading 180 deg from 0 turns at the cap)
    timeline.adc = PLUME_ADC
    surge = timeline.run(2.0)
    assert names(surge) == {"olfaction"}
    assert abs(surge[0].command.angular_radps) == pytest.approx(0.3)
    assert surge[0].command.linear_mps == 0.08
    # a box on the right while in the odour: vision preempts olfaction
    seen = timeline.run(1.0, vision=timeline.plume_box(500.0))
    assert names(seen) == {"vision"} and seen[0].command == Command(0.08, -0.5)
    # the box ages past its hold while the odour is recent: back to olfaction
    assert names(timeline.run(1.0)) == {"olfaction"}
    # clean air again: olfaction holds odour_hold_s = 1 s after the last hit, then crosswind
    timeline.adc = CLEAN_ADC
    assert names(timeline.run(1.0)) == {"olfaction"}
    assert names(timeline.run(1.0)) == {"crosswind"}


def test_an_obstacle_preempts_vision_and_olfaction():
    timeline = warmed_up("fusion")
    timeline.adc = PLUME_ADC
    assert timeline.step(vision=timeline.plume_box()).behaviour_name == "vision"
    blocked = timeline.step(laser=blocked_front_scan())
    assert blocked.behaviour_name == "obstacle-avoid" and blocked.behaviour_id == 2
    assert blocked.command == Command(0.0, 0.5)  # stop; 45 deg left is clearer than 315
    # the scan persists until the next one: still avoiding
    assert names(timeline.run(0.5)) == {"obstacle-avoid"}
    # a clear scan: vision again (box still within its hold), then olfaction
    assert timeline.step(laser=clear_scan()).behaviour_name == "vision"
    assert names(timeline.run(1.0)) == {"vision", "olfaction"}
    assert timeline.step().behaviour_name == "olfaction"


def test_at_source_declares_and_stops_over_everything():
    timeline = warmed_up("fusion")
    timeline.adc = PLUME_ADC
    timeline.step(vision=timeline.plume_box())
    timeline.pose = Pose(SOURCE_XY_M[0] - 0.85, SOURCE_XY_M[1], 0.0)
    declared = timeline.step(laser=blocked_front_scan())
    assert declared.behaviour_name == "declare" and declared.behaviour_id == 1
    assert declared.command == STOP
    timeline.pose = Pose(SOURCE_XY_M[0] - 0.95, SOURCE_XY_M[1], 0.0)  # outside 0.9 m
    assert timeline.step().behaviour_name == "obstacle-avoid"


def test_olfaction_only_ignores_vision_boxes():
    timeline = warmed_up("olfaction")
    assert names(timeline.run(1.0, vision=timeline.plume_box())) == {"crosswind"}
    timeline.adc = PLUME_ADC
    assert names(timeline.run(1.0, vision=timeline.plume_box())) == {"olfaction"}
    assert timeline.step(laser=blocked_front_scan()).behaviour_name == "obstacle-avoid"


def test_vision_only_ignores_odour():
    timeline = warmed_up("vision")
    timeline.adc = PLUME_ADC
    decisions = timeline.run(2.0)
    assert names(decisions) == {"crosswind"}
    assert all(d.percept.odour_hit for d in decisions)  # the odour is sensed, just unused
    assert names(timeline.run(1.0, vision=timeline.plume_box())) == {"vision"}
    assert timeline.step(laser=blocked_front_scan()).behaviour_name == "obstacle-avoid"


def test_reset_starts_the_timeline_over():
    timeline = warmed_up("fusion")
    timeline.adc = PLUME_ADC
    assert timeline.step().behaviour_name == "olfaction"
    timeline.controller.reset()
    timeline.k = 0
    first = timeline.step()  # warm-up again: the plume level is learnt, not detected
    assert first.behaviour_name == "crosswind" and first.percept.downwind_rad is None
