"""The five behaviours of the vision-and-olfaction fusion paper (001, section 3), and the
rows of 000's two expert methods (moth-inspired, Bayesian: reference sections 1 and 2).

Each is a pure function (percept, plan, motion) -> intent: the Percept is what was sensed,
the Plan what the method's planner published (NO_PLAN for a method without one). An
intent says what to do, not how: `HeadingIntent` asks the one heading controller (`osl_lite.heading`) to hold a world
heading at a speed; `VelocityIntent` is a body-frame (v, omega) to send as is. Neither has
passed the robot limits yet.

phi is the world downwind angle (types.py). Before the first wind sample (phi unknown)
the heading behaviours hold the current heading. 001 drives at 0.5-0.6 m/s, above the
Waffle Pi's 0.26 m/s: every "v_c" here is `motion.cruise_mps` (the lab's 0.08 m/s), and
Algorithm 1's reverse is `motion.avoid_reverse_mps`.

The 000 rows (find-plume, track-in, track-out, reacquire, go-to-estimate) drive at
`motion.trace_cruise_mps` (000's lab, 0.15 m/s) and steer by the `Plan` their method's
planner (osl_lite/planners/) published, each row by its own field; a heading error beyond
`motion.trace_turn_in_place_deg` turns on the spot first (speed 0). Before the plan has
what a row needs (NO_PLAN has nothing), they hold the current heading. The experts' safety
row is clear-path (turn on the spot while the experts' collision guard, in perception, says
the path ahead is blocked), not 001's Algorithm 1, which drives straight along a wall.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from osl_lite.angles import wrap_pi
from osl_lite.config import Motion
from osl_lite.perception.percept import Percept, Plan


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


def crosswind(percept: Percept, plan: Plan, motion: Motion) -> HeadingIntent:
    """Crosswind maneuver, 001 section 3.2: the default, to meet the plume."""
    if percept.downwind_rad is None:
        return HeadingIntent(motion.cruise_mps, percept.pose.yaw_rad)
    # psi_c = phi + 90 deg   (001 eq. 1; motion.crosswind_offset_deg)
    offset_rad = math.radians(motion.crosswind_offset_deg)
    return HeadingIntent(motion.cruise_mps, wrap_pi(percept.downwind_rad + offset_rad))


def obstacle_avoid(percept: Percept, plan: Plan, motion: Motion) -> Intent:
    """Obstacle-avoid navigation, 001 Algorithm 1, line by line; thr = obstacle.threshold_m.

    With obstacle.avoid turn-in-place (the lab's controller, docs/lab.md), it turns on the
    spot the way perception chose (percept.avoid_turn_left); perception holds the guard
    until the front and both turn beams are clear, and the navigation rows drive on. With
    turn-or-cross (the lab's code as written) it turns on the spot the way perception chose
    this scan, or, when the front and both turn beams are clear while a guard beam still
    fires, heads across the wind on the clearer side (percept.avoid_cross_left)."""
    turn_radps = motion.avoid_turn_radps
    if percept.avoid_cross_left is not None:  # turn-or-cross with the front clear
        if percept.downwind_rad is None:
            return HeadingIntent(motion.cruise_mps, percept.pose.yaw_rad)
        # the lab: globalWindDir + 90 when the left is clearer, - 90 when the right is
        offset_rad = math.radians(motion.crosswind_offset_deg)
        side_rad = offset_rad if percept.avoid_cross_left else -offset_rad
        return HeadingIntent(motion.cruise_mps, wrap_pi(percept.downwind_rad + side_rad))
    if percept.avoid_turn_left is not None:
        return VelocityIntent(0.0, turn_radps if percept.avoid_turn_left else -turn_radps)
    thr_m = percept.obstacle_threshold_m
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


def vision(percept: Percept, plan: Plan, motion: Motion) -> VelocityIntent:
    """Vision-based navigation, 001 section 3.4: forward, turning toward the plume box."""
    box = percept.plume_box
    if box is None:  # only reachable outside the guard: go straight
        return VelocityIntent(motion.cruise_mps, 0.0)
    # omega_c = +turn if c < w/2 else -turn   (001 eq. 2; c = w/2 turns right, as the lab)
    if box.x_centre_px < box.image_width_px / 2.0:
        return VelocityIntent(motion.cruise_mps, motion.vision_turn_radps)
    return VelocityIntent(motion.cruise_mps, -motion.vision_turn_radps)


def olfaction(percept: Percept, plan: Plan, motion: Motion) -> HeadingIntent:
    """Olfaction-based navigation, 001 section 3.5: surge upwind."""
    if percept.downwind_rad is None:
        return HeadingIntent(motion.cruise_mps, percept.pose.yaw_rad)
    # psi_c = phi + 180 deg   (001 eq. 3)
    return HeadingIntent(motion.cruise_mps, wrap_pi(percept.downwind_rad + math.pi))


def declare(percept: Percept, plan: Plan, motion: Motion) -> VelocityIntent:
    """Source declaration, 001 section 3.6: the search ends; stop."""
    return VelocityIntent(0.0, 0.0)


# ------------------------------------------------------------------ 000's expert methods
def _trace_heading(percept: Percept, motion: Motion, heading_rad: float | None) -> HeadingIntent:
    """Head for `heading_rad` at the 000 speed; on the spot when the error is large."""
    yaw = percept.pose.yaw_rad
    if heading_rad is None:
        return HeadingIntent(motion.trace_cruise_mps, yaw)
    heading_rad = wrap_pi(heading_rad)
    error_deg = abs(math.degrees(wrap_pi(heading_rad - yaw)))
    speed = 0.0 if error_deg > motion.trace_turn_in_place_deg else motion.trace_cruise_mps
    return HeadingIntent(speed, heading_rad)


def _towards(
    percept: Percept, motion: Motion, goal_xy_m: tuple[float, float] | None
) -> HeadingIntent:
    """Head for `goal_xy_m` [m, world]; hold the heading while there is none."""
    if goal_xy_m is None:
        return _trace_heading(percept, motion, None)
    # psi_c = atan2(g_y - y, g_x - x)
    gx, gy = goal_xy_m
    pose = percept.pose
    return _trace_heading(percept, motion, math.atan2(gy - pose.y_m, gx - pose.x_m))


def find_plume(percept: Percept, plan: Plan, motion: Motion) -> HeadingIntent:
    """Find-plume, reference 1.1: sweep across the flow (planners/find_plume.py)."""
    return _trace_heading(percept, motion, plan.sweep_heading_rad)


def track_in(percept: Percept, plan: Plan, motion: Motion) -> HeadingIntent:
    """Track-in, reference 1.1: surge up the air's flow with the alternating offset."""
    if plan.surge_downwind_rad is None:
        return _trace_heading(percept, motion, None)
    # psi_c = phi + pi + s beta
    return _trace_heading(
        percept, motion, plan.surge_downwind_rad + math.pi + plan.surge_offset_rad
    )


def track_out(percept: Percept, plan: Plan, motion: Motion) -> HeadingIntent:
    """Track-out, reference 1.1: the current crosswind leg about the last detection point."""
    return _towards(percept, motion, plan.cast_waypoint_xy_m)


def reacquire(percept: Percept, plan: Plan, motion: Motion) -> HeadingIntent:
    """Reacquire, reference 1.1 / 8: the current corner of the bow-tie about the LDP."""
    return _towards(percept, motion, plan.bowtie_waypoint_xy_m)


def clear_path(percept: Percept, plan: Plan, motion: Motion) -> VelocityIntent:
    """The experts' collision guard (perception/path_guard.py): the path ahead is blocked, so
    turn on the spot, away from the returns that block it, until it is clear."""
    left = percept.path_turn_left
    return VelocityIntent(0.0, motion.avoid_turn_radps if left else -motion.avoid_turn_radps)


def go_to_estimate(percept: Percept, plan: Plan, motion: Motion) -> HeadingIntent:
    """Bayesian navigation, reference 2.4: head for the most probable cell."""
    return _towards(percept, motion, plan.estimate_xy_m)


def imitate(percept: Percept, plan: Plan, motion: Motion) -> HeadingIntent:
    """A learned policy of 000 (planners/learned.py): head for psi_c = atan2(C_y, C_x) as the
    000 rows it imitates do (their speed, on the spot first when the error is large)."""
    command = plan.policy_command_xy_mps
    if command is None or command == (0.0, 0.0):
        return _trace_heading(percept, motion, None)
    # psi_c = atan2(v_c,y, v_c,x)   (000 eq. 2)
    return _trace_heading(percept, motion, math.atan2(command[1], command[0]))
