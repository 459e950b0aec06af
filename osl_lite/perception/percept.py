"""Perception: one SensorFrame in, one Percept out, with the state that spans frames.

Each sensor runs at its own rate, so a frame carries only what is new. Perception keeps
the latest wind direction, scan beams and plume box, and the time of the last odour hit,
and turns them into the flags the arbiter's guards read. All flags False is "nothing
happening": no source near, no obstacle, no plume seen, no odour.

| flag           | True when                                                          |
|----------------|--------------------------------------------------------------------|
| at_source      | declare.source is set and |pose - source| <= declare.radius_m      |
| obstacle_near  | any of the five beams of the latest scan < obstacle.threshold_m    |
|                | (front read over ±front_halfwidth_deg, the others ±beam_halfwidth) |
| plume_visible  | a box was seen and now - its capture time <= vision_hold_s         |
| odour_detected | now - last odour hit <= odour_hold_s (a hit this step counts)      |

The planners of the 000 expert methods (osl_lite/planners/) add four flags of their own,
computed by the method's planner after Perception (all False for the fusion methods, which
have no planner), and a `Plan` with the geometry their rows steer by:

| flag             | True when (planner)                                              |
|------------------|------------------------------------------------------------------|
| plume_contact    | moth: now - last odour hit <= moth.lost_plume_s (track-in)       |
| plume_lost       | moth: contact lost, cast legs around the LDP remain (track-out)  |
| plume_reacquire  | moth: cast legs done, bow-tie patterns remain (reacquire)        |
| source_estimated | bayes: a hit was seen and max P >= confident_factor / N          |
| path_blocked     | moth, bayes: the robot's own path ahead meets a laser return     |
|                  | (planners/path_guard.py; their clear-path row)                   |

While the front stays blocked, `turn_beams_m` keeps the five beams of the scan on which
it became blocked (with `obstacle.latch_turn`), so that Algorithm 1 turns one way until
the front clears, as the lab's controller does. Read afresh on every scan, Algorithm 1
flip-flops in front of a box face: each turn opens the other diagonal beam.

A processed camera frame with no box does not clear the latest box: the hold alone
expires it. A wind sample without a direction (below the sensor's minimum speed) updates
the speed and keeps the last direction.

Cost: this runs at 10 Hz on a Raspberry Pi; per step it is plain float arithmetic. numpy
is touched only when a new scan arrives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from osl_lite.config import ControllerConfig
from osl_lite.perception.lidar import NO_RETURNS, BeamReader, Beams
from osl_lite.perception.threshold import make_detector
from osl_lite.types import PlumeBox, Pose, SensorFrame
from osl_lite.wind_convention import downwind_from_reading


@dataclass(frozen=True, slots=True)
class Flags:
    """What the guards read. Every field False = nothing happening."""

    at_source: bool = False
    obstacle_near: bool = False
    plume_visible: bool = False
    odour_detected: bool = False
    plume_contact: bool = False
    plume_lost: bool = False
    plume_reacquire: bool = False
    source_estimated: bool = False
    path_blocked: bool = False


@dataclass(frozen=True, slots=True)
class Plan:
    """What a planner (osl_lite/planners/) gives its rows to steer by, in the world frame.

    `ground_downwind_rad` is the downwind angle of the AIR (the robot's own motion taken
    out of the anemometer reading); None before a usable sample. `surge_offset_rad` is the
    moth's signed offset s beta. `sweep_heading_rad` is find-plume's heading, None before
    any wind. `waypoint_xy_m` is the point track-out, reacquire or bayes drive to."""

    ground_downwind_rad: float | None = None
    surge_downwind_rad: float | None = None
    surge_offset_rad: float = 0.0
    sweep_heading_rad: float | None = None
    waypoint_xy_m: tuple[float, float] | None = None


@dataclass(frozen=True, slots=True)
class Percept:
    """Everything a behaviour may use, at time `t_s` [s]."""

    t_s: float
    pose: Pose
    flags: Flags
    downwind_rad: float | None  # world downwind angle phi of the last valid wind; None = none yet
    wind_speed_mps: float  # last reported wind speed; 0 before any sample
    mq3_adc: int
    threshold_adc: float  # the detector's threshold after this sample
    odour_hit: bool  # this step's detector output
    beams_m: Beams  # the five ranges of the latest scan; all +inf before any
    plume_box: PlumeBox | None  # the latest box seen, however old
    plume_age_s: float  # now - capture time of that box; +inf when none
    obstacle_threshold_m: float  # the thr that made obstacle_near, for Algorithm 1
    turn_beams_m: Beams  # the beams Algorithm 1 chooses its turn from (see module doc)
    plan: Plan | None = None  # the method's planner output; None for a method without one


class Perception:
    """Holds the state between frames; `update(frame)` gives this step's Percept."""

    def __init__(self, config: ControllerConfig) -> None:
        self._detector = make_detector(config.threshold)
        self._beam_reader = BeamReader(
            config.obstacle.beam_halfwidth_deg, config.obstacle.front_halfwidth_deg
        )
        self._obstacle_m = config.obstacle.threshold_m
        self._guard_diagonal_m = config.obstacle.guard_diagonal_m
        self._guard_side_m = config.obstacle.guard_side_m
        self._latch_turn = config.obstacle.latch_turn
        self._vision_hold_s = config.detection.vision_hold_s
        self._odour_hold_s = config.detection.odour_hold_s
        declare = config.declare
        self._source_xy_m: tuple[float, float] | None = (
            None
            if declare.source_x_m is None or declare.source_y_m is None
            else (declare.source_x_m, declare.source_y_m)
        )
        self._radius_sq_m2 = declare.radius_m * declare.radius_m
        self.reset()

    def reset(self) -> None:
        self._detector.reset()
        self._downwind_rad: float | None = None
        self._wind_speed_mps = 0.0
        self._beams = NO_RETURNS
        self._turn_beams = NO_RETURNS
        self._obstacle_near = False
        self._box: PlumeBox | None = None
        self._box_t_s = -math.inf
        self._last_hit_t_s = -math.inf

    def update(self, frame: SensorFrame) -> Percept:
        t_s = frame.t_s
        pose = frame.pose

        wind = frame.wind
        if wind is not None:
            self._wind_speed_mps = wind.speed_mps
            if wind.from_body_deg is not None:
                self._downwind_rad = downwind_from_reading(wind.from_body_deg, pose.yaw_rad)

        if frame.laser is not None:
            self._beams = self._beam_reader.read(frame.laser)
            b = self._beams
            front_was_blocked = self._turn_beams.front_m <= self._obstacle_m
            if not (self._latch_turn and front_was_blocked and b.front_m <= self._obstacle_m):
                self._turn_beams = b
            self._obstacle_near = (
                b.front_m < self._obstacle_m
                or min(b.slight_left_m, b.slight_right_m) < self._guard_diagonal_m
                or min(b.left_m, b.right_m) < self._guard_side_m
            )

        vision = frame.vision
        if vision is not None and vision.box is not None and vision.t_s >= self._box_t_s:
            self._box = vision.box
            self._box_t_s = vision.t_s

        hit = self._detector.update(t_s, frame.mq3_adc)
        if hit:
            self._last_hit_t_s = t_s

        at_source = False
        if self._source_xy_m is not None:
            dx_m = pose.x_m - self._source_xy_m[0]
            dy_m = pose.y_m - self._source_xy_m[1]
            # |p - s|^2 <= r^2
            at_source = dx_m * dx_m + dy_m * dy_m <= self._radius_sq_m2
        plume_age_s = t_s - self._box_t_s
        flags = Flags(
            at_source,
            self._obstacle_near,
            self._box is not None and plume_age_s <= self._vision_hold_s,
            t_s - self._last_hit_t_s <= self._odour_hold_s,
        )
        return Percept(
            t_s,
            pose,
            flags,
            self._downwind_rad,
            self._wind_speed_mps,
            frame.mq3_adc,
            self._detector.threshold_adc,
            hit,
            self._beams,
            self._box,
            plume_age_s,
            self._obstacle_m,
            self._turn_beams,
        )
