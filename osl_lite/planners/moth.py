"""The moth-inspired planner state (Farrell, Pang, Li 2005; Li et al. 2006; reference 1.1, 8).

The behaviours stay rows of the one behaviour table (arbiter.py): this module only keeps
the state that spans steps and publishes it as facts and geometry (a Plan). It decides no
precedence: the facts may hold together, and the table's order (track-in > track-out >
reacquire > find-plume) chooses the row.

    on a hit (d_k = 1):  t_last <- t_k, LDP <- p_k, phi_last <- phi_k;
                         on a rising edge the offset sign s flips (counter-turning)
    plume_contact   while t_k - t_last <= lambda                      -> row track-in
    plume_lost      while cast legs remain: planned about the LDP when contact lapses
                    (after each detection), legs i = 0 .. n-1 to       -> row track-out
                    LDP + s_i L (1 + i) c + L_u f,  s_i = s (-1)^i
    plume_reacquire while bow-tie legs remain: planned about the LDP   -> row reacquire
                    when the cast runs out; LDP + K (+-cos theta f +- sin theta c)
    (no fact)       crosswind sweeps (sweep.py), heading always given  -> row find-plume

with f = (cos, sin)(phi_last + pi) the upwind unit vector and c = (cos, sin)(phi_last +
pi/2) the crosswind one, at the LDP's wind. A leg ends when the robot is within
moth.reach_m of its waypoint, or after leg_slack x its length / speed + 3 s (an obstacle
or a wall may keep it away). Waypoints are clipped to the search area less its margin
(search_area.py). A detection while casting leaves the cast's legs in place: contact
outranks them in the table, and the cast is planned afresh about the new LDP when contact
lapses. The "declare" row is the ground-truth radius, as 000 scores a run (reference 1.1).

phi is the air's downwind angle (Percept.air_downwind_rad, perception/ground_wind.py),
not the anemometer's relative one.

d_k is a detection EVENT (reference 1.1): the rising bout of perception/bout.py
(Percept.odour_bout), not the level detector's hit (Percept.odour_hit; moth.bout_events
= false chooses it). The MQ-3 recovers over tens of seconds, so its level stays above
threshold across most of the downwind region and a level "hit" would hold contact there
for the whole search: no cast ever follows, and the robot surges up whatever line it
started on. A bout is a filament arriving now; with bouts the lost-plume time lambda (one
plume width at the surge speed) runs out off the plume and the casting of track-out brings
the robot back across it. path_blocked, which the moth table answers with the clear-path
row, is Perception's (perception/path_guard.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from osl_lite.config import ControllerConfig
from osl_lite.perception.percept import Percept, Plan
from osl_lite.planners.find_plume import Sweep
from osl_lite.planners.search_area import clip_to_area
from osl_lite.types import Pose

TURN_ALLOWANCE_S = 3.0  # added to every leg's time limit: turning on the spot [s] [G]


@dataclass(frozen=True, slots=True)
class Legs:
    """Waypoints driven in order: `points[index]` is the current leg's end, until
    `deadline_s`; none left once index reaches len(points)."""

    points: tuple[tuple[float, float], ...] = ()
    index: int = 0
    deadline_s: float = math.inf

    @property
    def current(self) -> tuple[float, float] | None:
        return self.points[self.index] if self.index < len(self.points) else None


NO_LEGS = Legs()


def cast_waypoints(
    ldp: tuple[float, float], downwind_rad: float, first_side: int, config: ControllerConfig
) -> tuple[tuple[float, float], ...]:
    """Track-out legs of growing length centred on the LDP (module docstring)."""
    moth = config.moth
    fx, fy = math.cos(downwind_rad + math.pi), math.sin(downwind_rad + math.pi)
    cx, cy = math.cos(downwind_rad + 0.5 * math.pi), math.sin(downwind_rad + 0.5 * math.pi)
    points = []
    for i in range(moth.cast_legs):
        # LDP + s_i L (1 + i) c + L_u f,   s_i = s (-1)^i
        reach = first_side * (-1) ** i * moth.cast_leg_m * (1 + i)
        points.append(
            clip_to_area(
                ldp[0] + reach * cx + moth.cast_upwind_m * fx,
                ldp[1] + reach * cy + moth.cast_upwind_m * fy,
                config.area,
            )
        )
    return tuple(points)


def bowtie_waypoints(
    ldp: tuple[float, float], downwind_rad: float, config: ControllerConfig
) -> tuple[tuple[float, float], ...]:
    """Reacquire: bow-tie(s) with corners at K, +-theta about the flow axis, via the LDP."""
    moth = config.moth
    k, theta = moth.bowtie_corner_m, math.radians(moth.bowtie_angle_deg)
    fx, fy = math.cos(downwind_rad + math.pi), math.sin(downwind_rad + math.pi)
    cx, cy = math.cos(downwind_rad + 0.5 * math.pi), math.sin(downwind_rad + 0.5 * math.pi)
    along, across = k * math.cos(theta), k * math.sin(theta)
    points = []
    for _ in range(moth.bowtie_patterns):
        # up-flow lobe, back through the LDP, down-flow lobe, back to the LDP
        for a, b in (
            (along, across),
            (along, -across),
            (0.0, 0.0),
            (-along, across),
            (-along, -across),
            (0.0, 0.0),
        ):
            points.append(
                clip_to_area(ldp[0] + a * fx + b * cx, ldp[1] + a * fy + b * cy, config.area)
            )
    return tuple(points)


class MothPlanner:
    """Detection history -> moth facts and Plan; `update(percept)` once per step."""

    def __init__(self, config: ControllerConfig) -> None:
        self._config = config
        self._moth = config.moth
        self._use_bouts = config.moth.bout_events
        self._speed_mps = max(config.motion.trace_cruise_mps, 1e-3)
        self._sweep = Sweep(config.area, config.moth.sweep_upwind_deg)
        self.reset()

    def reset(self) -> None:
        self._sweep.reset()
        self._t_last_s = -math.inf
        self._ldp: tuple[float, float] = (0.0, 0.0)
        self._phi_last: float | None = None
        self._sign = 1
        self._prev_hit = False
        self._cast_due = False  # a detection whose contact has not lapsed into a cast yet
        self.cast = NO_LEGS
        self.bowtie = NO_LEGS

    def _arm(
        self, points: tuple[tuple[float, float], ...], index: int, t_s: float, pose: Pose
    ) -> Legs:
        """Legs from `index` on, the current one timed from here and now."""
        if index >= len(points):
            return Legs(points, index)
        wx, wy = points[index]
        length_m = math.hypot(wx - pose.x_m, wy - pose.y_m)
        deadline_s = t_s + self._moth.leg_slack * length_m / self._speed_mps + TURN_ALLOWANCE_S
        return Legs(points, index, deadline_s)

    def _advance(self, legs: Legs, t_s: float, pose: Pose) -> Legs:
        """The next leg once the current one is reached or timed out."""
        wx, wy = legs.points[legs.index]
        reached = math.hypot(wx - pose.x_m, wy - pose.y_m) <= self._moth.reach_m
        if reached or t_s > legs.deadline_s:
            return self._arm(legs.points, legs.index + 1, t_s, pose)
        return legs

    def update(self, percept: Percept) -> Plan:
        hit = percept.odour_bout if self._use_bouts else percept.odour_hit
        phi = percept.air_downwind_rad
        t_s, pose = percept.t_s, percept.pose
        if hit:
            if not self._prev_hit:
                self._sign = -self._sign
            self._t_last_s = t_s
            self._ldp = (pose.x_m, pose.y_m)
            if phi is not None:
                self._phi_last = phi
            self._cast_due = True
        self._prev_hit = hit

        # t_k - t_last <= lambda
        contact = t_s - self._t_last_s <= self._moth.lost_plume_s
        if self._cast_due and not contact:
            self._cast_due = False
            self.bowtie = NO_LEGS
            self.cast = NO_LEGS
            if self._phi_last is not None:  # a hit before any wind: nothing to cast across
                points = cast_waypoints(self._ldp, self._phi_last, self._sign, self._config)
                self.cast = self._arm(points, 0, t_s, pose)
        elif self.cast.current is not None:
            self.cast = self._advance(self.cast, t_s, pose)
            if self.cast.current is None and self._moth.bowtie_patterns > 0:
                # casting found nothing: the bow-tie about the same LDP (phi_last is set)
                points = bowtie_waypoints(self._ldp, self._phi_last, self._config)
                self.bowtie = self._arm(points, 0, t_s, pose)
        elif self.bowtie.current is not None:
            self.bowtie = self._advance(self.bowtie, t_s, pose)

        return Plan(
            plume_contact=contact,
            plume_lost=self.cast.current is not None,
            plume_reacquire=self.bowtie.current is not None,
            surge_downwind_rad=phi if phi is not None else self._phi_last,
            surge_offset_rad=self._sign * math.radians(self._moth.offset_deg),
            sweep_heading_rad=None if phi is None else self._sweep.heading(pose, phi),
            cast_waypoint_xy_m=self.cast.current,
            bowtie_waypoint_xy_m=self.bowtie.current,
        )
