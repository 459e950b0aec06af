"""Perception: one SensorFrame in, one Percept out, with the state that spans frames.

All sensing lives here: the planners (osl_lite/planners/) and the behaviours read the
Percept, never the SensorFrame. Each sensor runs at its own rate, so a frame carries only
what is new. Perception keeps the latest wind direction, scan beams and plume box, and the
time of the last odour hit, and states the facts the arbiter's guards read. Every fact
False is "nothing happening": no source near, no obstacle, no plume seen, no odour.

| fact (Percept) | True when                                                          |
|----------------|--------------------------------------------------------------------|
| at_source      | declare.source is set and |pose - source| <= declare.radius_m;     |
|                | with declare.rule "sensors" instead: for declare.hold_s without a  |
|                | break, mq3 >= clean_air_adc + odour_margin_adc and a plume box     |
|                | (within vision_hold_s) at least box_width_fraction of the image    |
| obstacle_near  | any of the five beams of the latest scan < obstacle.threshold_m    |
|                | (front read over ±front_halfwidth_deg, the others ±beam_halfwidth) |
|                | or the ±guard_narrow_deg pair < guard_narrow_m; with avoid         |
|                | turn-in-place (the lab's controller) it is raised by those and     |
|                | held until the front > clear_front_m and the ±turn_beam_deg pair   |
|                | > clear_turn_m, and never while they are clear; with turn-or-cross |
|                | (the lab's code as written) exactly while one of them fires        |
| obstacle_close | the front < obstacle.threshold_m, or the diagonals or sides closer |
|                | than obstacle.close_diagonal_m / close_side_m (fusion-bayes's row) |
| plume_visible  | a box was seen and now - its capture time <= vision_hold_s (or at  |
|                | all, with detection.vision_hold_run: the lab keeps its last box)   |
| odour_detected | now - last odour hit <= odour_hold_s (a hit this step counts)      |
| path_blocked   | (expert senses) the robot's own path ahead meets a laser return    |
|                | (path_guard.py; the experts' clear-path row)                       |

A method whose Method row asks for the expert senses (000's moth and bayes) also gets what
they read, computed here and nowhere else; for the other methods these fields keep their
"nothing sensed" values (False, 0, None) and cost nothing:

| field               | what                                                           |
|---------------------|----------------------------------------------------------------|
| odour_bout          | a rising bout of the reading this step (bout.py): the experts' |
|                     | detection event d_k                                            |
| odour_slope_cps     | the bout detector's 0.5 s least-squares slope [counts/s]       |
| path_blocked        | the collision guard (path_guard.py), held between scans        |
| path_turn_left      | which way clear-path turns: away from the returns that blocked |
|                     | the path, chosen when the blockage began, held while it lasts  |
| air_velocity_xy_mps | the AIR's velocity [m/s]: the reading plus the robot's own     |
|                     | ground velocity (ground_wind.py); None before a sample         |
| air_downwind_rad    | its direction atan2(u_y, u_x); None before a sample, still air |

A method whose model reads the detection memory M (the learned moth methods; the rule in
the model's sidecar, `Perception(memory=...)`) also gets `detection_memory`: this step's M
(memory.py: the time since the last bout, the offset from and the wind at the last
detection point, the counter-turning side), computed from S's components as S holds them
(float32; t since the first step after reset), so it equals M of the same trial's
recorded S in training. None for every other method.

`odour_hit` is always the level detector's output (threshold.py), `odour_bout` always the
bout detector's: one meaning per field, whatever the method. The planners of the experts
add four facts of their own in their Plan (plume_contact, plume_lost, plume_reacquire,
source_estimated), and `flags_of(percept, plan)` builds the Flags record the guards read,
once per step, from the facts of both.

While the front stays blocked, `turn_beams_m` keeps the five beams of the scan on which
it became blocked (with `obstacle.latch_turn`), so that Algorithm 1 turns one way until
the front clears, as the lab's controller does. Read afresh on every scan, Algorithm 1
flip-flops in front of a box face: each turn opens the other diagonal beam.

A processed camera frame with no box does not clear the latest box: the hold alone
expires it. A wind sample without a direction (below the sensor's minimum speed) updates
the speed and keeps the last direction. The downwind angle of a reading is computed once
per sample, here, by the conversion controller.wind.world_from_reading names
(wind_convention); "at the source" once per step, here.

Cost: this runs at 10 Hz on a Raspberry Pi; per step it is plain float arithmetic. numpy
is touched only when a new scan arrives (the five beams; with the expert senses, the
collision guard too) and, with the detection memory, for M's six float32 values a step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from osl_lite.config import ControllerConfig
from osl_lite.params import ConfigError
from osl_lite.perception.bout import BoutDetector, slope_noise_cps
from osl_lite.perception.ground_wind import GroundWind
from osl_lite.perception.lidar import NO_RETURNS, BeamReader, Beams
from osl_lite.perception.memory import DetectionMemory, MemoryParams, MemoryValue
from osl_lite.perception.path_guard import PathGuard
from osl_lite.perception.threshold import make_detector
from osl_lite.types import PlumeBox, Pose, SensorFrame
from osl_lite.wind_convention import downwind_converter


@dataclass(frozen=True, slots=True)
class Flags:
    """What the guards read, built once per step by `flags_of`. Every field False =
    nothing happening. Each field is a fact of the same name in the Percept (sensed) or
    in the Plan (a planner's)."""

    at_source: bool = False
    obstacle_near: bool = False
    obstacle_close: bool = False
    plume_visible: bool = False
    odour_detected: bool = False
    plume_contact: bool = False
    plume_lost: bool = False
    plume_reacquire: bool = False
    source_estimated: bool = False
    path_blocked: bool = False


@dataclass(frozen=True, slots=True)
class Plan:
    """What a planner (osl_lite/planners/) publishes from the Percept and its own state:
    facts for the guards, and the geometry its rows steer by, in the world frame.

    The facts need not exclude one another: the behaviour table's order decides between
    them. The geometry fields are None until the planner has them.

    | field               | meaning                                                   |
    |---------------------|-----------------------------------------------------------|
    | plume_contact       | moth: a detection within the lost-plume time (track-in)   |
    | plume_lost          | moth: cast legs about the LDP remain (track-out)          |
    | plume_reacquire     | moth: bow-tie legs about the LDP remain (reacquire)       |
    | source_estimated    | bayes: a hit was seen and max P >= confident_factor / N   |
    | surge_downwind_rad  | the air's downwind angle the surge heads against          |
    | surge_offset_rad    | the moth's signed offset s beta                           |
    | sweep_heading_rad   | find-plume's heading; None before any wind                |
    | cast_waypoint_xy_m  | the current track-out leg's end                           |
    | bowtie_waypoint_xy_m| the current reacquire leg's end                           |
    | estimate_xy_m       | bayes: the centre of the most probable cell               |
    | policy_command_xy_mps | a learned policy's C [m/s, world] (planners/learned.py) |
    """

    plume_contact: bool = False
    plume_lost: bool = False
    plume_reacquire: bool = False
    source_estimated: bool = False
    surge_downwind_rad: float | None = None
    surge_offset_rad: float = 0.0
    sweep_heading_rad: float | None = None
    cast_waypoint_xy_m: tuple[float, float] | None = None
    bowtie_waypoint_xy_m: tuple[float, float] | None = None
    estimate_xy_m: tuple[float, float] | None = None
    policy_command_xy_mps: tuple[float, float] | None = None


NO_PLAN = Plan()  # a method without a planner: no planner facts, nothing to steer by


@dataclass(frozen=True, slots=True)
class Percept:
    """Everything sensed at time `t_s` [s], built once per step by Perception."""

    t_s: float
    pose: Pose
    at_source: bool
    obstacle_near: bool
    plume_visible: bool
    odour_detected: bool
    downwind_rad: float | None  # world downwind angle phi of the last valid wind; None = none yet
    wind_speed_mps: float  # last reported wind speed; 0 before any sample
    wind_new: bool  # a wind sample arrived this step
    mq3_adc: int
    threshold_adc: float  # the level detector's threshold after this sample
    odour_hit: bool  # this step's level detector output (threshold.py)
    beams_m: Beams  # the five ranges of the latest scan; all +inf before any
    plume_box: PlumeBox | None  # the latest box seen, however old
    plume_age_s: float  # now - capture time of that box; +inf when none
    obstacle_threshold_m: float  # the thr that made obstacle_near, for Algorithm 1
    turn_beams_m: Beams  # the beams Algorithm 1 chooses its turn from (see module doc)
    obstacle_close: bool = False  # nearer than obstacle_near's side distances (module doc)
    # obstacle.avoid turn-in-place: the way the lab's avoid turns (None: Algorithm 1 decides)
    avoid_turn_left: bool | None = None
    # obstacle.avoid turn-or-cross, front clear: head across the wind on the side whose turn
    # beam is clearer (True = the left); None: not that case
    avoid_cross_left: bool | None = None
    # the expert senses (module docstring); "nothing sensed" for the other methods
    path_blocked: bool = False
    path_turn_left: bool = False
    odour_bout: bool = False
    odour_slope_cps: float = 0.0
    air_velocity_xy_mps: tuple[float, float] | None = None
    air_downwind_rad: float | None = None
    detection_memory: MemoryValue | None = None  # M (module docstring)


def flags_of(percept: Percept, plan: Plan) -> Flags:
    """The step's Flags: the sensed facts of the percept and the planner's of its plan."""
    return Flags(
        at_source=percept.at_source,
        obstacle_near=percept.obstacle_near,
        obstacle_close=percept.obstacle_close,
        plume_visible=percept.plume_visible,
        odour_detected=percept.odour_detected,
        plume_contact=plan.plume_contact,
        plume_lost=plan.plume_lost,
        plume_reacquire=plan.plume_reacquire,
        source_estimated=plan.source_estimated,
        path_blocked=percept.path_blocked,
    )


class ExpertSenses:
    """What 000's experts read besides the 001 senses: bouts, the air, the path guard.

    bout_k uses g_th = kappa_g sigma_slope (moth.bout_kappa, moth.bout_noise_adc,
    moth.bout_window_s at the control period); the guard uses moth.guard_*.
    """

    def __init__(self, config: ControllerConfig) -> None:
        moth = config.moth
        period_s = 1.0 / config.loop.rate_hz
        # g_th = kappa_g sigma_slope
        threshold_cps = moth.bout_kappa * slope_noise_cps(
            moth.bout_noise_adc, moth.bout_window_s, period_s
        )
        capacity = math.ceil(moth.bout_window_s / period_s) + 2
        self.bouts = BoutDetector(moth.bout_window_s, threshold_cps, capacity)
        self.guard = PathGuard(moth.guard_radius_m, moth.guard_ahead_m, moth.guard_laser_x_m)
        self.air = GroundWind()

    def reset(self) -> None:
        self.bouts.reset()
        self.guard.reset()
        self.air.reset()


class Perception:
    """Holds the state between frames; `update(frame)` gives this step's Percept.

    `expert_senses` adds the fields 000's experts read, `memory` the detection memory M
    computed by that rule (module docstring)."""

    def __init__(
        self,
        config: ControllerConfig,
        expert_senses: bool = False,
        memory: MemoryParams | None = None,
    ) -> None:
        self._detector = make_detector(config.threshold)
        self._downwind_of = downwind_converter(config.wind.world_from_reading)
        obstacle = config.obstacle
        self._beam_reader = BeamReader(
            obstacle.beam_halfwidth_deg,
            obstacle.front_halfwidth_deg,
            obstacle.guard_narrow_deg,
            obstacle.turn_beam_deg,
            obstacle.no_return_reads_zero,
        )
        self._guard_narrow_m = obstacle.guard_narrow_m
        self._turn_in_place = obstacle.avoid == "turn-in-place"
        self._turn_or_cross = obstacle.avoid == "turn-or-cross"
        self._avoid_turn_left: bool | None = None
        self._avoid_cross_left: bool | None = None
        self._clear_front_m = obstacle.clear_front_m
        self._clear_turn_m = obstacle.clear_turn_m
        self._vision_hold_run = config.detection.vision_hold_run
        self._obstacle_m = config.obstacle.threshold_m
        self._guard_diagonal_m = config.obstacle.guard_diagonal_m
        self._guard_side_m = config.obstacle.guard_side_m
        self._close_diagonal_m = config.obstacle.close_diagonal_m
        self._close_side_m = config.obstacle.close_side_m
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
        self._sensor_rule = declare.rule == "sensors"
        if self._sensor_rule:
            if config.threshold.clean_air_adc is None:
                raise ConfigError(
                    "controller.declare.rule = 'sensors' needs controller.threshold."
                    "clean_air_adc: the MQ-3's commissioned clean-air baseline"
                )
            self._declare_adc = config.threshold.clean_air_adc + declare.odour_margin_adc
        self._box_fraction = declare.box_width_fraction
        self._hold_s = declare.hold_s
        self._expert = ExpertSenses(config) if expert_senses else None
        self._memory = None if memory is None else DetectionMemory(memory)
        self.reset()

    def reset(self) -> None:
        self._detector.reset()
        self._downwind_rad: float | None = None
        self._wind_speed_mps = 0.0
        self._beams = NO_RETURNS
        self._turn_beams = NO_RETURNS
        self._obstacle_near = False
        self._obstacle_close = False
        self._box: PlumeBox | None = None
        self._box_t_s = -math.inf
        self._last_hit_t_s = -math.inf
        self._declaring_since_s: float | None = None  # the sensors rule's both-true start
        if self._expert is not None:
            self._expert.reset()
        if self._memory is not None:
            self._memory.reset()
        self._first_t_s: float | None = None  # S's t counts from the first step after reset

    def _sensors_declare(self, t_s: float, mq3_adc: float) -> bool:
        """declare.rule "sensors": strong odour and a wide, fresh plume box, both for
        hold_s without a break (module docstring)."""
        box = self._box
        wide = (
            box is not None
            and t_s - self._box_t_s <= self._vision_hold_s
            and box.width_px >= self._box_fraction * box.image_width_px
        )
        if not (wide and mq3_adc >= self._declare_adc):
            self._declaring_since_s = None
            return False
        if self._declaring_since_s is None:
            self._declaring_since_s = t_s
        return t_s - self._declaring_since_s >= self._hold_s

    def _turn_or_cross_way(self, b: Beams, near: bool) -> tuple[bool | None, bool | None]:
        """(turn left?, cross left?) of the lab's avoid as its code reads, this scan."""
        if not near:
            return None, None
        left_m, right_m = b.turn_left_m, b.turn_right_m
        if b.front_m > self._clear_front_m and min(left_m, right_m) > self._clear_turn_m:
            return None, left_m > right_m
        if left_m > self._clear_front_m:
            return True, None
        if right_m > self._clear_front_m:
            return False, None
        return left_m > right_m, None

    def update(self, frame: SensorFrame) -> Percept:
        t_s = frame.t_s
        pose = frame.pose

        wind = frame.wind
        sample_downwind_rad: float | None = None  # this sample's phi; None = no direction
        if wind is not None:
            self._wind_speed_mps = wind.speed_mps
            if wind.from_body_deg is not None:
                sample_downwind_rad = self._downwind_of(wind.from_body_deg, pose.yaw_rad)
                self._downwind_rad = sample_downwind_rad

        if frame.laser is not None:
            self._beams = self._beam_reader.read(frame.laser)
            b = self._beams
            near = (
                b.front_m < self._obstacle_m
                or min(b.slight_left_m, b.slight_right_m) < self._guard_diagonal_m
                or min(b.left_m, b.right_m) < self._guard_side_m
                or min(b.narrow_left_m, b.narrow_right_m) < self._guard_narrow_m
            )
            if self._turn_or_cross:
                self._avoid_turn_left, self._avoid_cross_left = self._turn_or_cross_way(b, near)
            elif self._turn_in_place:
                # the lab's avoid: raised by any guard beam, it lasts until the front and both
                # turn beams are clear (at once, when they already are: the navigation row
                # drives on); it turns the way that was clearer when it began
                cleared = b.front_m > self._clear_front_m and (
                    min(b.turn_left_m, b.turn_right_m) > self._clear_turn_m
                )
                if near and not self._obstacle_near:
                    self._turn_beams = b
                near = (near or self._obstacle_near) and not cleared
            else:
                front_was_blocked = self._turn_beams.front_m <= self._obstacle_m
                if not (self._latch_turn and front_was_blocked and b.front_m <= self._obstacle_m):
                    self._turn_beams = b
            self._obstacle_near = near
            self._obstacle_close = (
                b.front_m < self._obstacle_m
                or min(b.slight_left_m, b.slight_right_m) < self._close_diagonal_m
                or min(b.left_m, b.right_m) < self._close_side_m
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
        elif self._sensor_rule:
            at_source = self._sensors_declare(t_s, frame.mq3_adc)
        path_blocked = odour_bout = path_turn_left = False
        odour_slope_cps = 0.0
        air_velocity_xy_mps: tuple[float, float] | None = None
        air_downwind_rad: float | None = None
        expert = self._expert
        if expert is not None:
            odour_bout = expert.bouts.update(t_s, frame.mq3_adc)
            odour_slope_cps = expert.bouts.slope_cps
            path_blocked = expert.guard.update(frame.laser)
            path_turn_left = expert.guard.turn_left
            speed_mps = None if wind is None else wind.speed_mps
            expert.air.update(t_s, pose, speed_mps, sample_downwind_rad)
            air_velocity_xy_mps = expert.air.velocity_mps
            air_downwind_rad = expert.air.downwind_rad

        detection_memory: MemoryValue | None = None
        if self._memory is not None:
            if self._first_t_s is None:
                self._first_t_s = t_s
            ux_mps, uy_mps = (0.0, 0.0) if air_velocity_xy_mps is None else air_velocity_xy_mps
            f32 = np.float32  # S's components as S holds them (policy/state.py)
            m = self._memory.update(
                f32(t_s - self._first_t_s),
                f32(float(frame.mq3_adc)),
                f32(pose.x_m),
                f32(pose.y_m),
                f32(ux_mps),
                f32(uy_mps),
            )
            detection_memory = MemoryValue(*(float(value) for value in m))

        plume_age_s = t_s - self._box_t_s
        return Percept(
            t_s=t_s,
            pose=pose,
            at_source=at_source,
            obstacle_near=self._obstacle_near,
            obstacle_close=self._obstacle_close,
            plume_visible=self._box is not None
            and (self._vision_hold_run or plume_age_s <= self._vision_hold_s),
            odour_detected=t_s - self._last_hit_t_s <= self._odour_hold_s,
            downwind_rad=self._downwind_rad,
            wind_speed_mps=self._wind_speed_mps,
            wind_new=wind is not None,
            mq3_adc=frame.mq3_adc,
            threshold_adc=self._detector.threshold_adc,
            odour_hit=hit,
            beams_m=self._beams,
            plume_box=self._box,
            plume_age_s=plume_age_s,
            obstacle_threshold_m=self._obstacle_m,
            turn_beams_m=self._turn_beams,
            avoid_turn_left=(
                self._turn_beams.turn_left_m > self._turn_beams.turn_right_m
                if self._turn_in_place
                else self._avoid_turn_left
            ),
            avoid_cross_left=self._avoid_cross_left,
            path_blocked=path_blocked,
            path_turn_left=path_turn_left,
            odour_bout=odour_bout,
            odour_slope_cps=odour_slope_cps,
            air_velocity_xy_mps=air_velocity_xy_mps,
            air_downwind_rad=air_downwind_rad,
            detection_memory=detection_memory,
        )
