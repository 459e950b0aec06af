"""001 Algorithm 1 (obstacle-avoid) as a truth table over the beam cases, and its boundary."""

from __future__ import annotations

import math

import numpy as np
import pytest
from percepts import quiet_percept

from osl_lite.behaviours import VelocityIntent, obstacle_avoid
from osl_lite.config import ControllerConfig, Motion
from osl_lite.controller import Controller
from osl_lite.perception.lidar import Beams
from osl_lite.perception.percept import NO_PLAN, Percept
from osl_lite.types import Command, LaserScan, Pose, SensorFrame

THR_M = 0.75  # 001's thr [m]
MOTION = Motion()  # cruise 0.08 m/s, turn 0.5 rad/s, reverse 0.08 m/s
V = MOTION.cruise_mps
W = MOTION.avoid_turn_radps
R = MOTION.avoid_reverse_mps
FAR, NEAR = 2.0, 0.4  # a clear and a blocked range [m]


def percept_with(beams: Beams, thr_m: float = THR_M) -> Percept:
    return quiet_percept(
        obstacle_near=True,
        downwind_rad=0.0,
        wind_speed_mps=0.5,
        mq3_adc=150,
        threshold_adc=170.0,
        beams_m=beams,
        obstacle_threshold_m=thr_m,
        turn_beams_m=beams,
    )


# (front, slight_left 45, slight_right 315, left 90, right 270) -> (v, omega); line numbers of
# the pseudo-code in the last column.
CASES = [
    # line 3-4: front clear -> forward, whatever the sides say
    ((FAR, NEAR, NEAR, NEAR, NEAR), (V, 0.0), "3-4"),
    ((FAR, FAR, FAR, FAR, FAR), (V, 0.0), "3-4"),
    ((math.inf, NEAR, NEAR, NEAR, NEAR), (V, 0.0), "3-4 no return ahead"),
    # line 7-9: front blocked, a slight side clear, 45 > 315 -> rotate left in place
    ((NEAR, FAR, NEAR, NEAR, NEAR), (0.0, W), "7-9"),
    ((NEAR, 3.0, 1.0, NEAR, NEAR), (0.0, W), "7-9 both clear"),
    # line 10-11: 45 <= 315 -> rotate right
    ((NEAR, NEAR, FAR, NEAR, NEAR), (0.0, -W), "10-11"),
    ((NEAR, 1.0, 3.0, FAR, NEAR), (0.0, -W), "10-11 both clear, 90/270 not consulted"),
    ((NEAR, FAR, FAR, NEAR, NEAR), (0.0, -W), "10-11 equal clearance"),
    ((NEAR, 0.5, FAR, FAR, NEAR), (0.0, -W), "10-11"),
    # line 13-15: slight sides blocked, 90 or 270 clear, 90 > 270 -> left
    ((NEAR, NEAR, NEAR, FAR, NEAR), (0.0, W), "13-15"),
    ((NEAR, 0.5, 0.6, 3.0, 1.0), (0.0, W), "13-15 both clear"),
    # line 16-17: 90 <= 270 -> right
    ((NEAR, NEAR, NEAR, NEAR, FAR), (0.0, -W), "16-17"),
    ((NEAR, NEAR, NEAR, FAR, FAR), (0.0, -W), "16-17 equal clearance"),
    # line 19-20: dead end -> reverse, no turn
    ((NEAR, NEAR, NEAR, NEAR, NEAR), (-R, 0.0), "19-20"),
    ((0.15, 0.2, 0.3, 0.5, 0.6), (-R, 0.0), "19-20 close everywhere"),
]


@pytest.mark.parametrize("ranges, expected, line", CASES, ids=[c[2] for c in CASES])
def test_algorithm1_truth_table(ranges, expected, line):
    intent = obstacle_avoid(percept_with(Beams(*ranges)), NO_PLAN, MOTION)
    assert intent == VelocityIntent(*expected)


BOUNDARY = [
    # laser[x] > thr is "clear": exactly thr is blocked, on every test of the pseudo-code.
    ((THR_M, FAR, NEAR, NEAR, NEAR), (0.0, W)),  # front at thr: blocked
    ((THR_M + 1e-9, NEAR, NEAR, NEAR, NEAR), (V, 0.0)),  # just above: clear
    ((NEAR, THR_M, NEAR, FAR, NEAR), (0.0, W)),  # 45 at thr: not clear -> line 13 decides
    ((NEAR, THR_M, THR_M, NEAR, FAR), (0.0, -W)),
    ((NEAR, NEAR, NEAR, THR_M, THR_M), (-R, 0.0)),  # 90 and 270 at thr: dead end
    ((THR_M, THR_M, THR_M, THR_M, THR_M), (-R, 0.0)),
]


@pytest.mark.parametrize("ranges, expected", BOUNDARY)
def test_algorithm1_boundary_at_thr(ranges, expected):
    assert obstacle_avoid(percept_with(Beams(*ranges)), NO_PLAN, MOTION) == VelocityIntent(
        *expected
    )


def test_algorithm1_uses_the_percepts_threshold():
    beams = Beams(1.0, NEAR, NEAR, NEAR, NEAR)
    assert obstacle_avoid(percept_with(beams, thr_m=0.75), NO_PLAN, MOTION) == VelocityIntent(
        V, 0.0
    )
    assert obstacle_avoid(percept_with(beams, thr_m=1.5), NO_PLAN, MOTION) == VelocityIntent(
        -R, 0.0
    )


def test_algorithm1_speeds_come_from_the_motion_config():
    motion = Motion(cruise_mps=0.2, avoid_turn_radps=1.0, avoid_reverse_mps=0.1)
    assert obstacle_avoid(percept_with(Beams(FAR, NEAR, NEAR, NEAR, NEAR)), NO_PLAN, motion) == (
        VelocityIntent(0.2, 0.0)
    )
    assert obstacle_avoid(percept_with(Beams(NEAR, FAR, NEAR, NEAR, NEAR)), NO_PLAN, motion) == (
        VelocityIntent(0.0, 1.0)
    )
    assert obstacle_avoid(percept_with(Beams(NEAR, NEAR, NEAR, NEAR, NEAR)), NO_PLAN, motion) == (
        VelocityIntent(-0.1, 0.0)
    )


def scan_with(
    front: float,
    slight_left: float,
    slight_right: float,
    left: float,
    right: float,
    beams: int = 360,
) -> LaserScan:
    """A full scan of `beams` beams, 3 m everywhere except the five directions."""
    ranges = np.full(beams, 3.0)
    step_deg = 360.0 / beams
    for angle_deg, value in (
        (0, front),
        (45, slight_left),
        (315, slight_right),
        (90, left),
        (270, right),
    ):
        for offset_deg in (-2.0, 0.0, 2.0):
            index = int(round(((angle_deg + offset_deg) % 360.0) / step_deg)) % beams
            ranges[index] = value
    return LaserScan(ranges, 0.0, math.radians(step_deg), 0.12, 8.0)


@pytest.mark.parametrize("beams", [360, 460, 240])
@pytest.mark.parametrize("ranges, expected, line", CASES[3:], ids=[c[2] for c in CASES[3:]])
def test_controller_runs_algorithm1_from_a_scan(ranges, expected, line, beams):
    """Through the whole step: scan -> beams by angle -> obstacle-avoid -> limited command."""
    ranges = tuple(3.0 if math.isinf(r) else r for r in ranges)
    controller = Controller(ControllerConfig(), "fusion")
    decision = controller.step(
        SensorFrame(0.0, Pose(0.0, 0.0, 0.0), 150, laser=scan_with(*ranges, beams=beams))
    )
    assert decision.behaviour_name == "obstacle-avoid"
    assert decision.percept.beams_m == Beams(*ranges, 3.0, 3.0, 3.0, 3.0)  # the lab's pairs: 3 m
    assert decision.command == Command(*expected)
