"""The five behaviours of the vision-and-olfaction fusion paper (001, section 3).

Each is a pure function (percept, motion) -> intent. An intent says what to do, not how:
`HeadingIntent` asks the one heading controller (`osl_lite.heading`) to hold a world
heading at a speed; `VelocityIntent` is a body-frame (v, omega) to send as is. Neither has
passed the robot limits yet.

phi is the world downwind angle (types.py). Before the first wind sample (phi unknown)
the heading behaviours hold the current heading. 001 drives at 0.5-0.6 m/s, above the
Waffle Pi's 0.26 m/s: every "v_c" here is `motion.cruise_mps` (the lab's 0.08 m/s), and
Algorithm 1's reverse is `motion.avoid_reverse_mps`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from osl_lite.config import Motion
from osl_lite.perception.percept import Percept
from osl_lite.wind_convention import wrap_pi


@dataclass(frozen=True, slots=True)
class HeadingIntent:
    """Drive at `speed_mps` while turning toward the world heading `heading_rad`."""

    speed_mps: float
    heading_rad: float


@dataclass(frozen=True, slots=True)
class VelocityIntent:
    """Send this body-frame velocity: forward [m/s], CCW turn rate [rad/s]."""

    linear_mps: float
    angular_radps: float


Intent = HeadingIntent | VelocityIntent

HALF_PI_RAD = math.pi / 2.0  # 90 deg [rad]


def crosswind(percept: Percept, motion: Motion) -> HeadingIntent:
    """Crosswind maneuver, 001 section 3.2: the default, to meet the plume."""
    if percept.downwind_rad is None:
        return HeadingIntent(motion.cruise_mps, percept.pose.yaw_rad)
    # psi_c = phi + 90 deg   (001 eq. 1)
    return HeadingIntent(motion.cruise_mps, wrap_pi(percept.downwind_rad + HALF_PI_RAD))


def obstacle_avoid(percept: Percept, motion: Motion) -> VelocityIntent:
    """Obstacle-avoid navigation, 001 Algorithm 1, line by line; thr = obstacle.threshold_m."""
    thr_m = percept.obstacle_threshold_m
    turn_radps = motion.avoid_turn_radps
    # 1-2: v_c = cruise, omega_c = 0
    v_mps = motion.cruise_mps
    w_radps = 0.0
    if percept.beams_m.front_m > thr_m:  # 3
        w_radps = 0.0  # 4
    else:
        beams = percept.turn_beams_m  # the scene when the front became blocked
        v_mps, w_radps = 0.0, 0.0  # 6
        if beams.slight_left_m > thr_m or beams.slight_right_m > thr_m:  # 7
            # 8-12: face the greater clearance of laser[45], laser[315]
            w_radps = turn_radps if beams.slight_left_m > beams.slight_right_m else -turn_radps
        elif beams.left_m > thr_m or beams.right_m > thr_m:  # 13
            # 14-18: face the greater clearance of laser[90], laser[270]
            w_radps = turn_radps if beams.left_m > beams.right_m else -turn_radps
        else:
            v_mps = -motion.avoid_reverse_mps  # 20: dead end, back out
    return VelocityIntent(v_mps, w_radps)


def vision(percept: Percept, motion: Motion) -> VelocityIntent:
    """Vision-based navigation, 001 section 3.4: forward, turning toward the plume box."""
    box = percept.plume_box
    if box is None:  # only reachable outside the guard: go straight
        return VelocityIntent(motion.cruise_mps, 0.0)
    # omega_c = +turn if c < w/2 else -turn   (001 eq. 2; c = w/2 turns right, as the lab)
    if box.x_centre_px < box.image_width_px / 2.0:
        return VelocityIntent(motion.cruise_mps, motion.vision_turn_radps)
    return VelocityIntent(motion.cruise_mps, -motion.vision_turn_radps)


def olfaction(percept: Percept, motion: Motion) -> HeadingIntent:
    """Olfaction-based navigation, 001 section 3.5: surge upwind."""
    if percept.downwind_rad is None:
        return HeadingIntent(motion.cruise_mps, percept.pose.yaw_rad)
    # psi_c = phi + 180 deg   (001 eq. 3)
    return HeadingIntent(motion.cruise_mps, wrap_pi(percept.downwind_rad + math.pi))


def declare(percept: Percept, motion: Motion) -> VelocityIntent:
    """Source declaration, 001 section 3.6: the search ends; stop."""
    return VelocityIntent(0.0, 0.0)
