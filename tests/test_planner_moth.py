"""The moth planner as timelines: feed percepts, assert its facts and waypoints; and the
behaviour table, not the planner, deciding between facts that hold together.

The robot stands at LDP = (-1, 3) facing +y in 000's arena; the air moves to -y
(phi = -pi/2), so upwind is +y and crosswind c = (cos, sin)(phi + pi/2) = +x.
"""

from __future__ import annotations

import dataclasses
import math

import pytest
from percepts import quiet_percept

from osl_lite.arbiter import select
from osl_lite.config import ControllerConfig, Moth
from osl_lite.methods import method_rows
from osl_lite.perception.percept import Plan, flags_of
from osl_lite.planners.moth import MothPlanner, bowtie_waypoints, cast_waypoints
from osl_lite.planners.search_area import clip_to_area
from osl_lite.types import Pose

RATE_HZ = 10
PHI_RAD = -0.5 * math.pi  # the air moves to -y
START = Pose(-1.0, 3.0, 0.5 * math.pi)
# The timelines drive the planner by the percept's odour_hit (the level detector's
# output); the bout detector that makes the experts' events is tested on readings in
# test_controller_expert_senses.py.
CONFIG = ControllerConfig(moth=Moth(bout_events=False))
MOTH = CONFIG.moth


class Timeline:
    """Steps a moth planner at 10 Hz in air that moves to PHI_RAD (Perception's air
    estimate, given as is)."""

    def __init__(self, config: ControllerConfig = CONFIG) -> None:
        self.planner = MothPlanner(config)
        self.k = 0
        self.pose = START

    @property
    def t_s(self) -> float:
        return self.k / RATE_HZ

    def move_to(self, x_m: float, y_m: float) -> None:
        self.pose = Pose(x_m, y_m, self.pose.yaw_rad)

    def step(self, hit: bool = False) -> Plan:
        percept = quiet_percept(
            self.t_s, self.pose, odour_hit=hit, odour_detected=hit, air_downwind_rad=PHI_RAD
        )
        self.k += 1
        return self.planner.update(percept)

    def run(self, seconds: float, hit: bool = False) -> list[Plan]:
        return [self.step(hit) for _ in range(int(round(seconds * RATE_HZ)))]


def moth_flags(p: Plan) -> tuple[bool, bool, bool]:
    return p.plume_contact, p.plume_lost, p.plume_reacquire


def waypoint(p: Plan) -> tuple[float, float] | None:
    """The leg the table drives: the cast's while it has legs, else the bow-tie's."""
    return p.cast_waypoint_xy_m if p.plume_lost else p.bowtie_waypoint_xy_m


MOTH_ROWS = method_rows("moth")


def chosen(p: Plan) -> str:
    return select(MOTH_ROWS, flags_of(quiet_percept(), p)).name


def test_find_plume_before_any_detection():
    line = Timeline()
    for p in line.run(3.0):
        assert moth_flags(p) == (False, False, False)
        assert chosen(p) == "find-plume"
        assert waypoint(p) is None
    # the sweep crosses the flow, tilted upwind: psi = phi + s (pi/2 + alpha)
    psi = p.sweep_heading_rad
    alpha = math.radians(MOTH.sweep_upwind_deg)
    assert math.cos(psi - (PHI_RAD + 0.5 * math.pi + alpha)) == pytest.approx(1.0)


def test_track_in_holds_for_the_lost_plume_time_then_track_out_casts():
    line = Timeline()
    line.run(1.0)
    hit_t_s = line.t_s
    p = line.step(hit=True)
    assert moth_flags(p) == (True, False, False) and chosen(p) == "track-in"
    assert p.surge_downwind_rad == PHI_RAD
    # contact holds while t - t_last <= lambda ...
    while line.t_s - hit_t_s <= MOTH.lost_plume_s + 1e-9:
        assert moth_flags(line.step()) == (True, False, False), line.t_s
    # ... and is lost on the first step beyond it: cast to the first leg's waypoint
    p = line.step()
    assert moth_flags(p) == (False, True, False) and chosen(p) == "track-out"
    first = cast_waypoints((START.x_m, START.y_m), PHI_RAD, line.planner._sign, CONFIG)[0]
    assert p.cast_waypoint_xy_m == pytest.approx(first)


def test_a_hit_while_casting_goes_back_to_track_in_and_flips_the_offset_sign():
    config = dataclasses.replace(CONFIG, moth=dataclasses.replace(MOTH, offset_deg=20.0))
    line = Timeline(config)
    first = line.step(hit=True).surge_offset_rad
    assert abs(first) == pytest.approx(math.radians(20.0))
    assert chosen(line.run(MOTH.lost_plume_s + 0.5)[-1]) == "track-out"
    p = line.step(hit=True)  # a rising edge: reacquired
    # contact and the cast's remaining legs hold together: the table's order chooses
    assert moth_flags(p) == (True, True, False) and chosen(p) == "track-in"
    assert p.surge_offset_rad == pytest.approx(-first)
    # a hit held over several steps is one edge: the sign stays
    for p in line.run(1.0, hit=True):
        assert p.surge_offset_rad == pytest.approx(-first)


def test_cast_legs_then_bowtie_then_find_plume_as_waypoints_are_reached():
    line = Timeline()
    line.step(hit=True)
    line.run(MOTH.lost_plume_s + 0.2)
    legs = cast_waypoints((START.x_m, START.y_m), PHI_RAD, line.planner._sign, CONFIG)
    bowtie = bowtie_waypoints((START.x_m, START.y_m), PHI_RAD, CONFIG)
    seen = []
    for expected_flags, row, points in (
        ((False, True, False), "track-out", legs),
        ((False, False, True), "reacquire", bowtie),
    ):
        for point in points:
            p = line.step()
            assert moth_flags(p) == expected_flags and chosen(p) == row
            seen.append(waypoint(p))
            assert waypoint(p) == pytest.approx(point)
            line.move_to(*point)  # reached: the next step takes the next leg
    p = line.step()
    assert moth_flags(p) == (False, False, False) and chosen(p) == "find-plume"
    assert p.cast_waypoint_xy_m is None and p.bowtie_waypoint_xy_m is None
    assert len(seen) == MOTH.cast_legs + 6 * MOTH.bowtie_patterns


def test_a_leg_that_cannot_be_reached_times_out():
    """The robot never moves: each leg ends after leg_slack x length / v + 3 s."""
    line = Timeline()
    line.step(hit=True)
    assert line.run(MOTH.lost_plume_s + 0.1)[-1].plume_lost
    first = line.step().cast_waypoint_xy_m
    length_m = math.hypot(first[0] - START.x_m, first[1] - START.y_m)
    limit_s = MOTH.leg_slack * length_m / CONFIG.motion.trace_cruise_mps + 3.0
    waited = [line.step().cast_waypoint_xy_m for _ in range(int(limit_s * RATE_HZ) - 2)]
    assert all(w == first for w in waited)
    after = [line.step().cast_waypoint_xy_m for _ in range(5)]
    assert after[-1] != first


def test_cast_waypoints_grow_alternate_and_are_centred_on_the_ldp():
    ldp = (-0.5, 3.5)  # the middle of the area: no leg is clipped
    wide = dataclasses.replace(CONFIG, moth=dataclasses.replace(MOTH, cast_leg_m=0.3))
    points = cast_waypoints(ldp, PHI_RAD, 1, wide)
    # c = +x here: offsets s (-1)^i L (1 + i) along x, none along the flow
    offsets = [x - ldp[0] for x, _ in points]
    assert offsets == pytest.approx([0.3, -0.6, 0.9, -1.2])
    assert all(y == pytest.approx(ldp[1]) for _, y in points)
    assert [abs(o) for o in offsets] == sorted(abs(o) for o in offsets)
    # centred: the legs' mean offset shrinks to half a leg, on alternating sides
    assert sum(offsets) == pytest.approx(-0.6)
    mirrored = cast_waypoints(ldp, PHI_RAD, -1, wide)
    assert [x - ldp[0] for x, _ in mirrored] == pytest.approx([-o for o in offsets])


def test_cast_waypoints_move_upwind_by_l_u():
    config = dataclasses.replace(CONFIG, moth=dataclasses.replace(MOTH, cast_upwind_m=0.4))
    for _, y in cast_waypoints((-0.5, 3.5), PHI_RAD, 1, config):
        assert y == pytest.approx(3.9)  # upwind is +y


def test_waypoints_are_clipped_to_the_area_less_its_margin():
    area = CONFIG.area
    lo_x, hi_x = area.x_min_m + area.margin_m, area.x_max_m - area.margin_m
    lo_y, hi_y = area.y_min_m + area.margin_m, area.y_max_m - area.margin_m
    corner = (area.x_max_m - 0.1, area.y_max_m - 0.1)
    points = cast_waypoints(corner, PHI_RAD, 1, CONFIG) + bowtie_waypoints(corner, PHI_RAD, CONFIG)
    for x, y in points:
        assert lo_x <= x <= hi_x and lo_y <= y <= hi_y
    assert (hi_x, hi_y) in points  # the LDP corner itself is pulled inside
    assert clip_to_area(-10.0, 0.0, area) == (lo_x, 0.0)
    assert clip_to_area(0.0, 100.0, area) == (0.0, hi_y)


def test_bowtie_passes_through_the_ldp_with_corners_at_k_and_theta():
    ldp = (-0.5, 3.5)
    points = bowtie_waypoints(ldp, PHI_RAD, CONFIG)
    assert len(points) == 6 * MOTH.bowtie_patterns
    k, theta = MOTH.bowtie_corner_m, math.radians(MOTH.bowtie_angle_deg)
    corners = [p for p in points if p != pytest.approx(ldp)]
    assert len(corners) == 4 and points.count(ldp) == 2
    for x, y in corners:
        assert math.hypot(x - ldp[0], y - ldp[1]) == pytest.approx(k)
        # theta from the flow axis (y here)
        assert math.atan2(abs(x - ldp[0]), abs(y - ldp[1])) == pytest.approx(theta)
    assert points[0][1] > ldp[1]  # the up-flow lobe first


def test_reset_returns_to_find():
    line = Timeline()
    line.step(hit=True)
    line.planner.reset()
    assert moth_flags(line.step()) == (False, False, False)


def test_no_bowtie_patterns_goes_straight_from_cast_to_find():
    config = dataclasses.replace(
        CONFIG, moth=Moth(bowtie_patterns=0, cast_legs=1, bout_events=False)
    )
    line = Timeline(config)
    line.step(hit=True)
    line.run(config.moth.lost_plume_s + 0.2)
    (leg,) = cast_waypoints((START.x_m, START.y_m), PHI_RAD, line.planner._sign, config)
    assert line.step().cast_waypoint_xy_m == pytest.approx(leg)
    line.move_to(*leg)
    p = line.step()
    assert moth_flags(p) == (False, False, False) and chosen(p) == "find-plume"


def test_a_hit_during_the_bowtie_is_contact_and_a_fresh_cast_follows_about_the_new_ldp():
    line = Timeline()
    line.step(hit=True)
    line.run(MOTH.lost_plume_s + 0.2)
    for point in cast_waypoints((START.x_m, START.y_m), PHI_RAD, line.planner._sign, CONFIG):
        line.step()
        line.move_to(*point)
    assert chosen(line.step()) == "reacquire"
    new_ldp = (-0.5, 3.5)
    line.move_to(*new_ldp)
    p = line.step(hit=True)
    assert moth_flags(p) == (True, False, True) and chosen(p) == "track-in"
    plans = line.run(MOTH.lost_plume_s + 0.2)
    assert plans[-1].plume_lost and not plans[-1].plume_reacquire  # the bow-tie is dropped
    fresh = cast_waypoints(new_ldp, PHI_RAD, line.planner._sign, CONFIG)
    assert plans[-1].cast_waypoint_xy_m == pytest.approx(fresh[0])


def test_the_table_not_the_planner_orders_contact_lost_and_reacquire():
    """The same published facts choose another row when the table's order changes."""
    line = Timeline()
    line.step(hit=True)
    line.run(MOTH.lost_plume_s + 0.5)
    p = line.step(hit=True)  # contact again, the cast's legs still there
    assert p.plume_contact and p.plume_lost
    flags = flags_of(quiet_percept(), p)
    assert select(MOTH_ROWS, flags).name == "track-in"
    cast_first = tuple(sorted(MOTH_ROWS, key=lambda row: row.name != "track-out"))
    assert select(cast_first, flags).name == "track-out"
