"""Scenarios: the papers' setups as frozen data, registered under permanent versioned ids.

An id is never reused: a scenario whose values change gets a new version (`-v2`), so a
result labelled with an id always means the same setup.

fusion-laminar-v1 / fusion-turbulent-v1 (the setup of 001, Hassan, Wang, Mahmud, Sensors
2024, "vision and olfaction fusion"). Sources of each value:

| value | source |
|---|---|
| arena x -4.4..3.8, y -1.0..2.3 m (8.2 x 3.3 m) | [001] area size; placement: design.md |
| source (3.0, 1.5) m | design.md reading of 001 Fig. 5/8 |
| source height 0.3 m | [G] humidifier outlet height |
| MQ-3 inlet height 0.2 m | [G] |
| Box A x -1.0..-0.5, y 0.1..0.95 m | [G] 001 gives no positions; blocks starts 1-4 |
| Box B x 0.5..1.0, y 1.3..2.3 m (against the wall) | [G] blocks start 0 (every start-source line: tested) |
| box placement rules | [G] see below |
| fan 1 at (3.6, 1.5), blowing -x; body x 3.6..3.8, y 1.3..1.7 | [001] "placed behind the humidifier"; position [G] |
| fan exit speed 1.0 m/s, diameter 0.4 m | [G] a 16-inch box fan on a low setting |
| laminar meander: heading 5 deg / 5 s, intensity 10 % / 3 s | [G] reference 4.5 |
| fan 2 at (0.5, -0.8), blowing +y; body x 0.3..0.7, y -1.0..-0.8 (turbulent only) | [001] "placed perpendicularly"; position [G] |
| fans are solid boxes: the laser sees them, puffs and robots cannot enter | physical |
| turbulent meander: heading 15 deg / 5 s on both fans | [G] reference 4.5 |
| background drift 0.05 m/s towards -x | [G] room recirculation; direction defined everywhere |
| starts (x, y) | [001] Table 2 |
| start yaw = 2 atan2(z, w) of Table 2's (z, w) | [001] Table 2; (0.0, 35.0) garbled: yaw 0 |
| success radius 0.9 m, time limit 200 s | [001] section 3.6 / 4 |
| release 20 puff/s, r0 0.03 m, gamma 0.001 m^2/s, K_f 0.01 m^2/s, cap 3000 | [G] reference 4.4 |
| puff mass 1.5 mg | [G] see below |

Box placement [G], by three rules from 001's text: (1) every start's line of sight to
the source is blocked ("because of the obstacle placement, the robot had no visual of the
plume from the starting position", 4.5); (2) the view opens once the robot is past the
obstacles (Fig. 9's fusion run sees the plume at t = 22 s, about 1.8 m from its start);
(3) no gap narrower than 1.0 m, so that Algorithm 1 (thr 0.75 m) can pass every gap: a
box is free-standing only where both gaps are wide, otherwise it stands against a wall.

Puff mass [G]: an ultrasonic humidifier makes ~300 mL/h of mist (0.083 mL/s); with a
~45 % v/v ethanol charge and ethanol at 0.789 g/mL, the ethanol rate is
0.083 x 0.45 x 789 = ~30 mg/s. At 20 puff/s that is Q = 30 / 20 = 1.5 mg per puff.
Every [G] value is a guess to calibrate against the lab's data, not a measurement.

trace-train-{a,b,c}-v1, trace-unseen-{a,b,c}-v1, trace-table2-v1 (the setup of 000, Wang,
Pang et al., "Learn to trace odors", and its expert methods). Sources of each value:

| value | source |
|---|---|
| arena x -2.5..1.5, y -1..8 m: 4 m along x by 9 m along y | [000] "9 x 4 m^2"; placement design.md |
| no obstacles but the fan's own body | [000] Fig. 2(a): a source and a fan |
| train a (-0.4, 1) / b (-1.3, 1), wind towards +y | [000] Fig. 3 (a), (b) |
| train c (0, 5), wind towards -y | [000] Fig. 3 (c) |
| unseen a (1, 0) towards -x, b (-1, 5) towards -y, c (-2, 3) towards +x | [000] Fig. 7 |
| table2: source (-1, 5), wind towards -y, starts (-0.7, 2), (-1.2, 1) | [000] IV.C, Table II |
| table2 start yaw pi/2 (facing the source) | [G] Table II's 18-21 s for the 2.5 m to the success circle at 0.15 m/s leave no time to turn round |
| one fan, front face 0.5 m upwind of the source on the wind axis, blowing along the wind; against the wall (0.3 m) where the wall is nearer | [000] "an electrical fan"; position [G] |
| fan body 0.4 m wide, 0.2 m deep behind its front face; exit 1.0 m/s, diameter 0.4 m | [G] as the fusion box fan |
| fan meander: heading 10 deg / 5 s, intensity 10 % / 3 s | [G] reference 4.5, between 001's laminar and turbulent |
| background drift 0.05 m/s along the wind direction | [G] room recirculation; direction defined everywhere |
| plume: the fusion humidifier (20 puff/s, 1.5 mg, r0 0.03 m, K_f 0.01 m^2/s) at z 0.3 m | [G] [000] "ethanol in a humidifier", as 001 |
| random starts: 8 per scenario in the downwind region, written literally below | [000] "randomly selected in the downwind regions"; draw [G] |
| success radius 0.5 m, time limit 200 s | [000] III.B.2 |
| anemometer output every 0.25 s (4 Hz); MQ-3 read at every 0.1 s control step | [000] "response time of all sensors set to 0.25 s"; loop [G] design.md |
| robot speed 0.15 m/s (the moth and bayes methods' Motion.trace_cruise_mps) | [P] reference 8: the same lab's protocol |

Downwind regions of the random starts [G]: a rectangle 2-5 m downwind of the source
(2-3.1 m for unseen a, where the wall is 3.5 m away) and up to 1 m either side of the
wind axis, kept 0.4 m clear of the walls. The poses were drawn once, with
`numpy.random.default_rng(0)`, 8 per scenario in the order train a, b, c, unseen a, b, c,
x, y and yaw uniform (yaw in [-pi, pi)), rounded to 0.01, and are written as literals, so
that no scenario depends on a random draw at import. Trial i starts from start i mod 8.
The 000 lab localises with Vicon: the simulator's true pose is the same assumption.

What these choices give (seeded runs, robot parked at each start for 60 s): laminar keeps
~400-500 live puffs and a mean 6-40 mg/m^3 at the starts (MQ-3 ~80-210 counts against
~17 in clean air, peaks below the lab's fixed 500); in turbulent, fan 2's jet crosses the
arena at x ~ 0.5 m and carries most puffs into the y = 2.3 m wall (walls absorb, see
plume.py), leaving ~150-250 puffs and a mean 0.7-2.5 mg/m^3 at the starts (~20-40 counts,
peaks ~60-100). The anemometer reads 0.06-0.3 m/s at the starts.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from osl_lite.angles import wrap_pi
from osl_lite.geometry import Polygon
from osl_lite.params import ConfigError, Params, param
from osl_lite.sim.arena import Arena, Box
from osl_lite.sim.circulation import RoomGyre
from osl_lite.sim.eddies import EddyingWind, EddyParams
from osl_lite.sim.meander import (
    MeanderingWind,
    MeanderParams,
    arena_meander,
    grid_frame_extents,
    mean_table,
)
from osl_lite.sim.plume import PlumeParams
from osl_lite.sim.robot import RobotParams
from osl_lite.sim.sensors import SensorParams
from osl_lite.sim.wind import FanSpec, WindField
from osl_lite.types import Pose


@dataclass(frozen=True)
class Scenario(Params):
    """A complete simulated setup. `source_xy_m` is read from the plume's source."""

    id: str
    description: str
    arena: Arena
    fans: tuple[FanSpec, ...]
    background_mps: tuple[float, float]
    starts: tuple[Pose, ...]
    plume: PlumeParams = field(default_factory=PlumeParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    robot: RobotParams = field(default_factory=RobotParams)
    # Bounds of the two values the controller is given (config.Declare.radius_m, and
    # config.LoopTiming.rate_hz 0.5-200 Hz as a period), so an override is refused here,
    # under its own name, not later under the controller's.
    success_radius_m: float = param(0.9, "m", 0.0, 10.0, "[001] within 0.9 m of the source")
    time_limit_s: float = param(200.0, "s", 0.1, 1e5, "[001] 200 s per run")
    control_period_s: float = param(0.1, "s", 0.005, 2.0, "[G] design.md: 10 Hz loop")
    collision_ends_trial: bool = True
    # Farrell's meander on top of the fans' steady jets (sim/meander.py); None: the -v1 wind,
    # each jet swinging rigidly by its own heading and intensity OU processes (sim/wind.py)
    meander: MeanderParams | None = None
    # small-scale turbulence on top of the wind (sim/eddies.py); None: none
    eddies: EddyParams | None = None
    # the room's own circulation, a gyre on top of the jets and the drift (sim/circulation.py)
    circulation: RoomGyre | None = None
    # fans' mirror images across the walls their jets meet (the method of images): they
    # blow in the wind model only, with no body; none: the jets pass through the walls
    image_fans: tuple[FanSpec, ...] = ()
    mq3_preroll_s: float = param(
        0.0, "s", 0.0, 600.0, "[G] docs/simulator.md: the MQ-3 integrates the plume at the start"
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        # A TOML override gives these as lists of tables / lists of numbers.
        object.__setattr__(self, "fans", tuple(_as_fan(f) for f in self.fans))
        object.__setattr__(self, "image_fans", tuple(_as_fan(f) for f in self.image_fans))
        object.__setattr__(self, "starts", tuple(_as_pose(s) for s in self.starts))
        if len(self.background_mps) != 2:
            raise ConfigError(f"background_mps: expected [ux, uy], got {self.background_mps!r}")
        object.__setattr__(self, "background_mps", tuple(float(v) for v in self.background_mps))
        if not self.starts:
            raise ConfigError("starts: at least one start pose is needed")
        for i, pose in enumerate(self.starts):
            if self.arena.disc_collides(pose.x_m, pose.y_m, self.robot.radius_m):
                raise ConfigError(f"starts[{i}] = {pose} collides with the arena")
        if self.arena.inside_obstacle(self.plume.source_x_m, self.plume.source_y_m):
            raise ConfigError("plume source is not in free space")
        m = self.meander
        if m is not None:
            x0, x1, y0, y1 = grid_frame_extents(
                self.arena.wall_polygon().vertices_m, m.rotation_deg
            )
            if not (m.x_min_m <= x0 and x1 <= m.x_max_m and m.y_min_m <= y0 and y1 <= m.y_max_m):
                frame = f" (in its frame, turned {m.rotation_deg:g} deg)" if m.rotation_deg else ""
                raise ConfigError(
                    f"meander: its grid x {m.x_min_m:g}..{m.x_max_m:g}, "
                    f"y {m.y_min_m:g}..{m.y_max_m:g} m must cover the arena's walls "
                    f"x {x0:g}..{x1:g}, y {y0:g}..{y1:g} m{frame} "
                    "(set meander.x_min_m .. y_max_m)"
                )
        if self.circulation is not None:
            self._check_gyre_fits_the_walls(self.circulation)

    def _check_gyre_fits_the_walls(self, gyre: RoomGyre) -> None:
        """The gyre is one room's: its rectangle must lie on the walls, each of its four
        sides within GYRE_FIT_M of the walls' extent along and across its axis."""
        u0, u1, v0, v1 = grid_frame_extents(self.arena.wall_polygon().vertices_m, gyre.axis_deg)
        c, s = math.cos(math.radians(gyre.axis_deg)), math.sin(math.radians(gyre.axis_deg))
        uc = c * gyre.centre_x_m + s * gyre.centre_y_m
        vc = c * gyre.centre_y_m - s * gyre.centre_x_m
        half_l, half_w = 0.5 * gyre.length_m, 0.5 * gyre.width_m
        sides = (uc - half_l - u0, uc + half_l - u1, vc - half_w - v0, vc + half_w - v1)
        if max(abs(d) for d in sides) > GYRE_FIT_M:
            raise ConfigError(
                f"circulation: its rectangle (centre {gyre.centre_x_m:g}, {gyre.centre_y_m:g} m, "
                f"{gyre.length_m:g} x {gyre.width_m:g} m along {gyre.axis_deg:g} deg) must lie "
                f"on the arena's walls, which span {u1 - u0:.3g} x {v1 - v0:.3g} m about "
                f"({c * 0.5 * (u0 + u1) - s * 0.5 * (v0 + v1):.3g}, "
                f"{s * 0.5 * (u0 + u1) + c * 0.5 * (v0 + v1):.3g}) m along that axis, each side "
                f"within {GYRE_FIT_M:g} m (set circulation.centre_x_m, centre_y_m, length_m, "
                "width_m)"
            )

    @property
    def source_xy_m(self) -> tuple[float, float]:
        """The true source position [m] (the plume's source; success is measured to it)."""
        return (self.plume.source_x_m, self.plume.source_y_m)


def _as_fan(value: object) -> FanSpec:
    if isinstance(value, FanSpec):
        return value
    if isinstance(value, dict):
        try:
            return FanSpec(**value)
        except TypeError as exc:
            raise ConfigError(f"fans: {exc}") from None
    raise ConfigError(f"fans: expected a table of FanSpec fields, got {value!r}")


def _as_pose(value: object) -> Pose:
    if isinstance(value, Pose):
        return value
    if isinstance(value, (list, tuple)) and len(value) == 3:
        return Pose(*(float(v) for v in value))
    raise ConfigError(f"starts: expected [x_m, y_m, yaw_rad], got {value!r}")


def make_wind(scenario: Scenario) -> WindField | MeanderingWind | EddyingWind:
    """The scenario's wind: the fans' jets, with Farrell's meander on them if it has one,
    and small-scale turbulence on that if it has eddies."""
    wind: WindField | MeanderingWind | EddyingWind = WindField(
        scenario.fans + scenario.image_fans, scenario.background_mps, scenario.circulation
    )
    if scenario.meander is not None:
        # the jets' steady field (nominal headings; a meander variant's fans carry no swing)
        table = None
        if scenario.meander.mean_subcells:
            table = _steady_table(
                scenario.fans + scenario.image_fans,
                scenario.background_mps,
                scenario.circulation,
                scenario.meander,
            )
        wind = MeanderingWind(wind.velocity_array, scenario.meander, wind.velocity_at, table)
    if scenario.eddies is not None:
        wind = EddyingWind(wind, scenario.eddies)
    return wind


@functools.lru_cache(maxsize=8)
def _steady_table(
    fans: tuple[FanSpec, ...],
    background_mps: tuple[float, float],
    circulation: RoomGyre | None,
    meander: MeanderParams,
) -> np.ndarray:
    """`mean_table` of the jets' steady field, once per scenario and process: every trial's
    wind reads the same table (read-only), 5-15 ms to build on -v3."""
    return mean_table(WindField(fans, background_mps, circulation).velocity_array, meander)


class UnknownScenario(KeyError):
    """No scenario has this id; the message lists the valid ids."""

    def __str__(self) -> str:
        return str(self.args[0])


def yaw_from_quaternion_zw(z: float, w: float) -> float:
    """Yaw [rad] of a planar quaternion (0, 0, z, w): yaw = 2 atan2(z, w), wrapped."""
    return wrap_pi(2.0 * math.atan2(z, w))


# ------------------------------------------------------------------- fusion (001)
_FUSION_BOXES = (
    Box(-1.0, -0.5, 0.1, 0.95),  # Box A [G] free-standing, blocks starts 1-4
    Box(0.5, 1.0, 1.3, 2.3),  # Box B [G] against the top wall, blocks start 0
)
_FAN1_BOX = Box(3.6, 3.8, 1.3, 1.7)  # fan 1's body [G] 0.4 m wide, 0.2 m deep, at the wall
_FAN2_BOX = Box(0.3, 0.7, -1.0, -0.8)  # fan 2's body [G], turbulent setup only

_FUSION_ARENA = Arena(
    x_min_m=-4.4,
    x_max_m=3.8,
    y_min_m=-1.0,
    y_max_m=2.3,  # [001] 8.2 x 3.3 m; design.md
    boxes=_FUSION_BOXES + (_FAN1_BOX,),
)
_FUSION_ARENA_TWO_FANS = Arena(
    x_min_m=-4.4,
    x_max_m=3.8,
    y_min_m=-1.0,
    y_max_m=2.3,
    boxes=_FUSION_BOXES + (_FAN1_BOX, _FAN2_BOX),
)

_FUSION_STARTS = tuple(
    Pose(x, y, yaw_from_quaternion_zw(z, w))
    for x, y, z, w in (  # [001] Table 2: (x, y) [m], orientation (z, w)
        (-2.9, 1.5, -0.6, 1.0),
        (-3.1, 0.5, 0.0, 35.0),  # garbled in the text; yaw 0
        (-2.6, -0.4, 0.7, 0.7),
        (-2.0, 0.6, 1.0, -0.1),
        (-1.8, 0.7, 0.0, 0.1),
    )
)

_FUSION_PLUME = PlumeParams(
    source_x_m=3.0,
    source_y_m=1.5,
    source_z_m=0.3,  # (3.0, 1.5) design.md; z [G]
    release_rate_hz=20.0,
    puff_mass_mg=1.5,  # [G] 30 mg/s ethanol / 20 puff/s
    initial_radius_m=0.03,
    growth_m2ps=0.001,
    diffusivity_m2ps=0.01,
    max_puffs=3000,  # [G] 4.4
)


def _box_fan(x_m: float, y_m: float, heading_rad: float, heading_sigma_deg: float) -> FanSpec:
    """A 16-inch box fan on a low setting [G]."""
    return FanSpec(
        x_m=x_m,
        y_m=y_m,
        heading_rad=heading_rad,
        exit_speed_mps=1.0,
        diameter_m=0.4,
        heading_sigma_deg=heading_sigma_deg,
        heading_tau_s=5.0,
        intensity_sigma=0.1,
        intensity_tau_s=3.0,
    )


# a room's gyre fills its room: each side of its rectangle this close to the walls' extent
GYRE_FIT_M = 0.1  # [G] the lab's long walls splay 1 deg: 0.07 m over its length
_FUSION_BACKGROUND_MPS = (-0.05, 0.0)  # [G] room recirculation along -x

FUSION_LAMINAR_V1 = Scenario(
    id="fusion-laminar-v1",
    description="001 fusion arena 8.2 x 3.3 m, two boxes, fan 1 behind the source (laminar)",
    arena=_FUSION_ARENA,
    fans=(_box_fan(3.6, 1.5, math.pi, 5.0),),
    background_mps=_FUSION_BACKGROUND_MPS,
    starts=_FUSION_STARTS,
    plume=_FUSION_PLUME,
)

FUSION_TURBULENT_V1 = Scenario(
    id="fusion-turbulent-v1",
    description="001 fusion arena with fan 2 perpendicular to fan 1 (turbulent)",
    arena=_FUSION_ARENA_TWO_FANS,
    fans=(_box_fan(3.6, 1.5, math.pi, 15.0), _box_fan(0.5, -0.8, 0.5 * math.pi, 15.0)),
    background_mps=_FUSION_BACKGROUND_MPS,
    starts=_FUSION_STARTS,
    plume=_FUSION_PLUME,
)

# ------------------------------------------------------------------- trace (000)
_TRACE_WALLS_M = (-2.5, 1.5, -1.0, 8.0)  # x_min, x_max, y_min, y_max: 4 x 9 m, design.md
_TRACE_FAN_GAP_M = 0.5  # fan front face upwind of the source [m] [G]
_TRACE_FAN_WIDTH_M = 0.4  # fan body across the jet [m] [G]
_TRACE_FAN_DEPTH_M = 0.2  # fan body along the jet [m] [G]
_TRACE_DRIFT_MPS = 0.05  # background drift along the wind [m/s] [G]
_TRACE_HEADING_SIGMA_DEG = 10.0  # fan meander [deg] [G]

_TRACE_PLUME = dataclasses.replace(_FUSION_PLUME, source_x_m=0.0, source_y_m=0.0)

# the wind directions of 000 (the direction the air moves to) [rad]
_TO_PLUS_X, _TO_PLUS_Y, _TO_MINUS_X, _TO_MINUS_Y = 0.0, 0.5 * math.pi, math.pi, -0.5 * math.pi


def _trace_fan(source_xy_m: tuple[float, float], heading_rad: float) -> tuple[FanSpec, Box]:
    """The fan upwind of the source, blowing at it along `heading_rad`, and its body.

    The front face is _TRACE_FAN_GAP_M upwind of the source, or against the wall behind it
    when the wall is nearer; the body extends _TRACE_FAN_DEPTH_M behind the face."""
    x_min, x_max, y_min, y_max = _TRACE_WALLS_M
    dx, dy = round(math.cos(heading_rad)), round(math.sin(heading_rad))  # axis-aligned winds
    sx, sy = source_xy_m
    half = 0.5 * _TRACE_FAN_WIDTH_M
    if dx != 0:  # wind along x: the fan stands at x = sx - dx gap, limited by the wall
        wall = x_min if dx > 0 else x_max
        face = sx - dx * _TRACE_FAN_GAP_M
        face = (
            max(face, wall + _TRACE_FAN_DEPTH_M) if dx > 0 else min(face, wall - _TRACE_FAN_DEPTH_M)
        )
        back = face - dx * _TRACE_FAN_DEPTH_M
        body = Box(min(face, back), max(face, back), sy - half, sy + half)
        fan_xy = (face, sy)
    else:
        wall = y_min if dy > 0 else y_max
        face = sy - dy * _TRACE_FAN_GAP_M
        face = (
            max(face, wall + _TRACE_FAN_DEPTH_M) if dy > 0 else min(face, wall - _TRACE_FAN_DEPTH_M)
        )
        back = face - dy * _TRACE_FAN_DEPTH_M
        body = Box(sx - half, sx + half, min(face, back), max(face, back))
        fan_xy = (sx, face)
    fan = _box_fan(round(fan_xy[0], 6), round(fan_xy[1], 6), heading_rad, _TRACE_HEADING_SIGMA_DEG)
    return fan, Box(
        *(round(v, 6) for v in (body.x_min_m, body.x_max_m, body.y_min_m, body.y_max_m))
    )


def _trace(
    scenario_id: str,
    description: str,
    source_xy_m: tuple[float, float],
    heading_rad: float,
    starts: tuple[tuple[float, float, float], ...],
) -> Scenario:
    fan, body = _trace_fan(source_xy_m, heading_rad)
    x_min, x_max, y_min, y_max = _TRACE_WALLS_M
    return Scenario(
        id=scenario_id,
        description=description,
        arena=Arena(x_min_m=x_min, x_max_m=x_max, y_min_m=y_min, y_max_m=y_max, boxes=(body,)),
        fans=(fan,),
        background_mps=(
            round(_TRACE_DRIFT_MPS * math.cos(heading_rad), 9),
            round(_TRACE_DRIFT_MPS * math.sin(heading_rad), 9),
        ),
        starts=tuple(Pose(x, y, yaw) for x, y, yaw in starts),
        plume=dataclasses.replace(
            _TRACE_PLUME, source_x_m=source_xy_m[0], source_y_m=source_xy_m[1]
        ),
        success_radius_m=0.5,  # [000] within 0.5 m
        time_limit_s=200.0,  # [000] 200 s
    )


# starts (x [m], y [m], yaw [rad]): drawn once, see the module docstring
TRACE_TRAIN_A_V1 = _trace(
    "trace-train-a-v1",
    "000 4 x 9 m arena, source (-0.4, 1), fan blowing towards +y",
    (-0.4, 1.0),
    _TO_PLUS_Y,
    (
        (-0.13, 3.81, -2.88),
        (-1.37, 5.44, 2.59),
        (-0.19, 5.19, 0.27),
        (0.47, 5.45, -3.12),
        (0.31, 3.1, 1.44),
        (-1.05, 5.59, 0.26),
        (-0.8, 4.27, -2.96),
        (-1.15, 5.01, 0.92),
    ),
)
TRACE_TRAIN_B_V1 = _trace(
    "trace-train-b-v1",
    "000 4 x 9 m arena, source (-1.3, 1), fan blowing towards +y",
    (-1.3, 1.0),
    _TO_PLUS_Y,
    (
        (-0.99, 4.15, 3.12),
        (-0.33, 5.06, 0.95),
        (-0.86, 4.17, -2.29),
        (-0.8, 4.58, -1.19),
        (-1.23, 5.67, 2.73),
        (-1.46, 4.71, -1.12),
        (-1.03, 4.01, -0.68),
        (-0.5, 3.68, 0.77),
    ),
)
TRACE_TRAIN_C_V1 = _trace(
    "trace-train-c-v1",
    "000 4 x 9 m arena, source (0, 5), fan blowing towards -y",
    (0.0, 5.0),
    _TO_MINUS_Y,
    (
        (-0.82, 2.5, 1.8),
        (-0.5, 2.63, -2.77),
        (-0.29, 0.45, -0.31),
        (0.67, 0.69, -2.81),
        (-0.15, 0.6, -2.57),
        (0.22, 0.9, 1.08),
        (-0.58, 2.83, -0.85),
        (-0.78, 1.89, 2.68),
    ),
)
TRACE_UNSEEN_A_V1 = _trace(
    "trace-unseen-a-v1",
    "000 4 x 9 m arena, unseen source (1, 0), fan blowing towards -x",
    (1.0, 0.0),
    _TO_MINUS_X,
    (
        (-1.62, 0.93, 0.0),
        (-1.63, 0.39, 3.11),
        (-1.06, 0.14, 1.62),
        (-1.55, 0.25, 1.8),
        (-1.64, 0.58, 1.33),
        (-1.07, -0.42, 1.44),
        (-1.08, 0.95, -3.05),
        (-1.15, 0.97, 2.87),
    ),
)
TRACE_UNSEEN_B_V1 = _trace(
    "trace-unseen-b-v1",
    "000 4 x 9 m arena, unseen source (-1, 5), fan blowing towards -y",
    (-1.0, 5.0),
    _TO_MINUS_Y,
    (
        (-1.7, 2.92, 2.45),
        (-0.36, 1.44, -1.68),
        (-0.4, 2.77, -1.47),
        (-0.92, 1.33, 2.71),
        (-1.92, 2.2, 0.72),
        (-1.94, 2.16, -3.04),
        (-0.48, 1.54, 2.7),
        (-1.87, 2.52, -2.72),
    ),
)
TRACE_UNSEEN_C_V1 = _trace(
    "trace-unseen-c-v1",
    "000 4 x 9 m arena, unseen source (-2, 3), fan blowing towards +x",
    (-2.0, 3.0),
    _TO_PLUS_X,
    (
        (0.38, 2.86, 2.93),
        (0.62, 2.52, -1.62),
        (0.98, 2.45, -2.36),
        (0.32, 3.17, 0.34),
        (0.89, 3.12, -1.33),
        (0.45, 3.64, 0.79),
        (1.05, 2.74, 0.33),
        (0.65, 3.7, -2.23),
    ),
)
TRACE_TABLE2_V1 = _trace(
    "trace-table2-v1",
    "000 Table II: source (-1, 5), wind towards -y, starts (-0.7, 2), (-1.2, 1)",
    (-1.0, 5.0),
    _TO_MINUS_Y,
    ((-0.7, 2.0, 0.5 * math.pi), (-1.2, 1.0, 0.5 * math.pi)),
)

TRACE_IDS: tuple[str, ...] = (
    "trace-train-a-v1",
    "trace-train-b-v1",
    "trace-train-c-v1",
    "trace-unseen-a-v1",
    "trace-unseen-b-v1",
    "trace-unseen-c-v1",
    "trace-table2-v1",
)

# ------------------------------------------------------------------- -v2: Farrell's meander
# meander_variant(base, id, noise) is a -v1 setup with the wind of issue 9: the fans' jets
# steady (no OU swing of their own) under Farrell's meander over the arena (sim/meander.py),
# and the MQ-3 pre-rolled at the start (env.py `_pre_roll`). The -v2 scenarios are these
# variants with the noise gains below and the humidifier's puffs at Farrell's spacing
# (docs/plume.md, "The arenas: -v2").
MQ3_PREROLL_S = 45.0  # 3 x the MQ-3's 15 s decay time constant [G]: e^-3 = 5 % of the start left
# Farrell 2002 releases 10 puff/s into 1 m/s: a puff every 0.1 m along the flow. The fans'
# exit speed is 1 m/s and the source sits in the jet's core, so the same spacing is
# 10 puff/s; the ethanol rate stays 30 mg/s (module docstring), 3 mg a puff. [Farrell 2002]
V2_RELEASE_RATE_HZ = 10.0
V2_PUFF_MASS_MG = 3.0
# Noise gains [m/s^0.5], with Farrell's small-meander damping 0.071 and bandwidth 0.71 rad/s
# (MeanderParams' defaults), chosen by the wind direction's standard deviation at the starts
# (200 s, 2 seeds; docs/plume.md): laminar a few degrees, as one fan gives; turbulent and
# trace within reference 4.4's indoor 10-30 deg at most starts. [G]
V2_LAMINAR_NOISE_GAIN = 0.05
V2_TURBULENT_NOISE_GAIN = 0.15
V2_TRACE_NOISE_GAIN = 0.3


def meander_variant(
    base: Scenario, scenario_id: str, eddies: EddyParams | None = None, **noise: float | bool
) -> Scenario:
    """`base` with steady jets under an arena meander of the given noise (and the given
    small-scale turbulence, if any), and the pre-roll. A `rotation_deg` among the noise
    turns the grid, which then covers the walls in its own frame."""
    x0, x1, y0, y1 = grid_frame_extents(
        base.arena.wall_polygon().vertices_m, float(noise.get("rotation_deg", 0.0))
    )

    def steady(fans: tuple[FanSpec, ...]) -> tuple[FanSpec, ...]:
        return tuple(
            dataclasses.replace(f, heading_sigma_deg=0.0, intensity_sigma=0.0) for f in fans
        )

    return dataclasses.replace(
        base,
        id=scenario_id,
        description=base.description + "; Farrell meander, MQ-3 pre-roll",
        fans=steady(base.fans),
        image_fans=steady(base.image_fans),
        meander=arena_meander(x0, x1, y0, y1, **noise),
        eddies=eddies,
        mq3_preroll_s=MQ3_PREROLL_S,
    )


def version_2(base: Scenario, noise_gain: float, **grid: float | bool) -> Scenario:
    """The -v2 of a -v1 scenario: its meander variant (`grid`: any other MeanderParams,
    the -v3 arenas' turned grid and sub-step rule), puffs at Farrell's spacing."""
    variant = meander_variant(
        base, base.id.removesuffix("-v1") + "-v2", noise_gain=noise_gain, **grid
    )
    plume = dataclasses.replace(
        variant.plume, release_rate_hz=V2_RELEASE_RATE_HZ, puff_mass_mg=V2_PUFF_MASS_MG
    )
    description = base.description + f"; Farrell meander G {noise_gain:g}, 10 puff/s, MQ-3 pre-roll"
    return dataclasses.replace(variant, plume=plume, description=description)


V1_SCENARIOS: tuple[Scenario, ...] = (
    FUSION_LAMINAR_V1,
    FUSION_TURBULENT_V1,
    TRACE_TRAIN_A_V1,
    TRACE_TRAIN_B_V1,
    TRACE_TRAIN_C_V1,
    TRACE_UNSEEN_A_V1,
    TRACE_UNSEEN_B_V1,
    TRACE_UNSEEN_C_V1,
    TRACE_TABLE2_V1,
)
V2_SCENARIOS: tuple[Scenario, ...] = (
    version_2(FUSION_LAMINAR_V1, V2_LAMINAR_NOISE_GAIN),
    version_2(FUSION_TURBULENT_V1, V2_TURBULENT_NOISE_GAIN),
) + tuple(version_2(s, V2_TRACE_NOISE_GAIN) for s in V1_SCENARIOS[2:])

# ------------------------------------------------------------------- the lab's arena (-v3)
# 001's arena as the fusion lab's own one-fan runs show it, in the lab's /map frame
# (shared/data/lab-runs; every figure and why: docs/lab.md). The robot centres of those runs
# lie between two lines, y = tan(slope) x + b; the walls are those lines moved out by half
# the difference between 001's 3.3 m and the 2.76 m strip the centres use.
LAB_CENTRE_LOWER = (10.6, -0.343)  # (slope [deg], b [m]): the lowest centres [data]
LAB_CENTRE_UPPER = (9.6, 2.44)  # the highest centres but one corner excursion [data]
LAB_WALL_OFFSET_M = 0.27  # (3.3 - 2.76) / 2: the centre strip to the walls [001][data]
LAB_AXIS_DEG = 10.1  # the strip's axis: the mean of the two slopes [data]
# the end walls, across the axis, at these positions along it [m]: the extreme centres
# along the axis (-4.10, 3.89), plus the same 0.27 m
LAB_END_WALLS_M = (-4.37, 4.16)
# box A: the empty region the runs leave round it, x -0.97..-0.57, y 0.24..1.11, less the
# robot's 0.22 m on every side, as box B; across x that leaves nothing (0.40 m < 0.44 m), so
# as thin as a board there, 2 cm [data][G]
LAB_BOX_A = Box(-0.78, -0.76, 0.46, 0.89)
LAB_BOX_B = Box(-3.82, -3.36, 0.19, 0.87)  # the largest other empty region less 0.22 m [data][G]
LAB_FAN_BEHIND_M = 0.6  # fan 1's face behind the source along its heading, as -v1 [G]
# fan 1 blows 40 deg off the axis toward the upper wall (negative: away from the lower). Its
# robots' upwind headings cannot size it (docs/lab.md); with the room's drift below, over the
# one-fan comparison's five seeds -40 deg met 45 targets of 50, -30 deg 43, -20 deg 24 of 30
# at three [data][G]
LAB_FAN1_TILT_DEG = -40.0
# the room's drift down its axis, as fast as the robots drive: where the room's air is slower
# than the robot, the lab's upwind surge (globalWindDir = localWindDir - yaw) keeps whatever
# heading it has, and a robot heading down the room drives on to the end wall; the lab's
# olfaction-only robots never went there (0 of 16 runs; 0.0 % of their time beyond x = -3.4 m)
# where 0.05 m/s left 6 of 40 simulated ones, 9.3 % of their time; at 0.08 m/s it is rarer,
# not gone (docs/lab.md) [data][G]
LAB_DRIFT_MPS = 0.08
LAB_FAN2_UPSTREAM_M = 2.5  # fan 2 this far along the axis before the source, as -v1 [G]
LAB_MQ3_CLEAN_AIR_ADC = 480.0  # the lab's MQ-3 reads 480-488 [data: Static/olfactionData]
# an LDS-02 beam without a return, per beam per scan: the lab's avoid flag is up in 17.6 %
# of the steps more than 1.2 m from every surface (fusion and llm runs), where no guard
# beam can see one; 1 - (1 - 0.176)^(1/7) over its seven guard beams [data]
LAB_LASER_DROPOUT = 0.027
# Farrell's meander in the lab's room: the lab's robots' upwind headings spread 29 deg (the
# circular sd of their "In" steps within 3 m of the source); G 0.3 spreads the simulated
# robots' alike (G 0.2: 13 deg, 0.4: 39 deg) [data]. Both arenas: it is the room's.
LAB_NOISE_GAIN = 0.3
LAB_DETECTION_RANGE_M = 5.3  # the farthest first sightings of the fusion runs, 5.2 m [data]
# The jets' steady field read from a table of n x n cells a meander cell: 12 gives 2.1 cm
# cells, wind within 0.010 m/s rms of the jets' formula over the free floor (docs/lab.md),
# for a third of the formula's cost a puff [G]
LAB_MEAN_SUBCELLS = 12


def _line_point(slope_deg: float, b_m: float, offset_m: float) -> tuple[float, float, float]:
    """The line y = tan(slope) x + b moved `offset_m` along its left normal, as (a, c, d):
    the points with a x + c y = d."""
    t = math.radians(slope_deg)
    # normal n = (-sin t, cos t); the line through (0, b) is n . p = b cos t
    return (-math.sin(t), math.cos(t), b_m * math.cos(t) + offset_m)


def _meet(l1: tuple[float, float, float], l2: tuple[float, float, float]) -> tuple[float, float]:
    """Where a1 x + c1 y = d1 meets a2 x + c2 y = d2 (Cramer's rule)."""
    (a1, c1, d1), (a2, c2, d2) = l1, l2
    det = a1 * c2 - a2 * c1
    return ((d1 * c2 - d2 * c1) / det, (a1 * d2 - a2 * d1) / det)


def _lab_walls() -> Polygon:
    lower = _line_point(*LAB_CENTRE_LOWER, -LAB_WALL_OFFSET_M)
    upper = _line_point(*LAB_CENTRE_UPPER, LAB_WALL_OFFSET_M)
    axis = math.radians(LAB_AXIS_DEG)
    # the end walls: u . p = s, u the axis direction
    left = (math.cos(axis), math.sin(axis), LAB_END_WALLS_M[0])
    right = (math.cos(axis), math.sin(axis), LAB_END_WALLS_M[1])
    return Polygon(
        (_meet(lower, left), _meet(lower, right), _meet(upper, right), _meet(upper, left))
    )


def _mirrored_fan(fan: FanSpec, line: tuple[float, float, float]) -> FanSpec:
    """The fan's mirror image across the line a x + c y = d ((a, c) a unit normal)."""
    a, c, d = line
    off = a * fan.x_m + c * fan.y_m - d
    ex, ey = math.cos(fan.heading_rad), math.sin(fan.heading_rad)
    along = ex * a + ey * c
    # p' = p - 2 (n . p - d) n;  e' = e - 2 (e . n) n
    return dataclasses.replace(
        fan,
        x_m=fan.x_m - 2.0 * off * a,
        y_m=fan.y_m - 2.0 * off * c,
        heading_rad=math.atan2(ey - 2.0 * along * c, ex - 2.0 * along * a),
    )


def _rotated_box(
    centre_xy_m: tuple[float, float], along_m: float, across_m: float, yaw_rad: float
) -> Polygon:
    """A rectangle `along_m` x `across_m` about its centre, its long side at `yaw_rad`."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    half = ((-along_m, -across_m), (along_m, -across_m), (along_m, across_m), (-along_m, across_m))
    return Polygon(
        tuple(
            (centre_xy_m[0] + 0.5 * (c * u - s * v), centre_xy_m[1] + 0.5 * (s * u + c * v))
            for u, v in half
        )
    )


def _axis_meets(fan: FanSpec, line: tuple[float, float, float], along_m: tuple[float, float]):
    """Whether the fan's jet axis meets the line a x + c y = d ahead of it, between the end
    walls (`along_m`, positions along the room's axis)."""
    a, c, d = line
    ex, ey = math.cos(fan.heading_rad), math.sin(fan.heading_rad)
    closing = a * ex + c * ey
    if abs(closing) < 1e-12:
        return False
    t = (d - a * fan.x_m - c * fan.y_m) / closing
    axis = math.radians(LAB_AXIS_DEG)
    along = (fan.x_m + t * ex) * math.cos(axis) + (fan.y_m + t * ey) * math.sin(axis)
    return t > 0.0 and along_m[0] < along < along_m[1]


def _lab_scenario(
    scenario_id: str,
    description: str,
    two_fans: bool,
    fan1_tilt_deg: float = LAB_FAN1_TILT_DEG,
) -> Scenario:
    """001's arena in the lab's frame: walls, boxes and fans as docs/lab.md derives them."""
    axis = math.radians(LAB_AXIS_DEG)
    ux, uy = math.cos(axis), math.sin(axis)
    sx, sy = _FUSION_PLUME.source_x_m, _FUSION_PLUME.source_y_m
    # fan 1: its face LAB_FAN_BEHIND_M behind the source, blowing down the room
    # fan1_tilt_deg off the axis (positive toward the lower wall, negative toward the upper)
    blow = wrap_pi(axis + math.pi + math.radians(fan1_tilt_deg))
    bx, by = -math.cos(blow), -math.sin(blow)  # from the source back to the fan
    f1 = (sx + LAB_FAN_BEHIND_M * bx, sy + LAB_FAN_BEHIND_M * by)
    bodies = [_rotated_box((f1[0] + 0.1 * bx, f1[1] + 0.1 * by), 0.2, 0.4, blow - math.pi)]
    fans = [_box_fan(f1[0], f1[1], blow, 0.0)]
    # fan 1's image across a long wall its jet's axis meets inside the room: the two jets'
    # sum has no flow through that wall and turns along it (method of images) [G]. At
    # LAB_FAN1_TILT_DEG the axis meets the upper wall: one image beyond it
    long_walls = (
        _line_point(*LAB_CENTRE_LOWER, -LAB_WALL_OFFSET_M),
        _line_point(*LAB_CENTRE_UPPER, LAB_WALL_OFFSET_M),
    )
    images = tuple(
        _mirrored_fan(fans[0], wall)
        for wall in long_walls
        if _axis_meets(fans[0], wall, LAB_END_WALLS_M)
    )
    walls = _lab_walls()
    if two_fans:
        # fan 2: against the lower wall, LAB_FAN2_UPSTREAM_M before the source, blowing across
        lower = _line_point(*LAB_CENTRE_LOWER, -LAB_WALL_OFFSET_M)
        along = (sx * ux + sy * uy) - LAB_FAN2_UPSTREAM_M
        foot = _meet(lower, (ux, uy, along))
        wall = math.radians(LAB_CENTRE_LOWER[0])  # the body stands along the lower wall
        nx, ny = -math.sin(wall), math.cos(wall)  # across that wall, into the arena
        f2 = (foot[0] + 0.2 * nx, foot[1] + 0.2 * ny)
        bodies.append(_rotated_box((foot[0] + 0.1 * nx, foot[1] + 0.1 * ny), 0.4, 0.2, wall))
        fans.append(_box_fan(f2[0], f2[1], wrap_pi(wall + 0.5 * math.pi), 0.0))
    boxes = tuple(
        Polygon.rectangle(b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m)
        for b in (LAB_BOX_A, LAB_BOX_B)
    )
    arena = Arena.from_polygons(walls, boxes + tuple(bodies))
    sensors = dataclasses.replace(
        SensorParams(),
        mq3=dataclasses.replace(
            SensorParams().mq3, load_kohm=_load_for_clean_air(LAB_MQ3_CLEAN_AIR_ADC)
        ),
        laser=dataclasses.replace(SensorParams().laser, dropout_rate=LAB_LASER_DROPOUT),
        camera=dataclasses.replace(SensorParams().camera, detection_range_m=LAB_DETECTION_RANGE_M),
    )
    base = Scenario(
        id=scenario_id,
        description=description,
        arena=arena,
        fans=tuple(fans),
        image_fans=images,
        background_mps=(-LAB_DRIFT_MPS * ux, -LAB_DRIFT_MPS * uy),  # down the room's axis
        starts=_FUSION_STARTS,
        plume=_FUSION_PLUME,
        sensors=sensors,
        collision_ends_trial=False,  # [data] a bump slides the robot; no lab run ends on one
    )
    # the meander's grid along the room's axis (a third fewer nodes than over its bounding
    # box), its sub-step from the wind now: G 0.3 would otherwise take a gust's step all
    # the time; the jets' steady field from a table of 2.1 cm cells (sim/meander.py,
    # docs/lab.md) [G]
    v3 = version_2(
        base,
        LAB_NOISE_GAIN,
        rotation_deg=LAB_AXIS_DEG,
        adaptive_substep=True,
        mean_subcells=LAB_MEAN_SUBCELLS,
    )
    return dataclasses.replace(v3, id=scenario_id, description=description)


def _load_for_clean_air(adc_counts: float) -> float:
    """The MQ-3 module's load resistor [kOhm] for which clean air reads `adc_counts`.

    ADC = V_c R_L / (Rs + R_L) x divider / V_ref x full scale, with Rs = R0 x the clean-air
    ratio, solved for R_L: R_L = Rs k / (1 - k), k = ADC V_ref / (full scale V_c divider).
    """
    p = SensorParams().mq3
    k = adc_counts * p.adc_ref_v / (p.adc_full_scale * p.circuit_v * p.divider)
    rs_kohm = p.r0_kohm * p.clean_air_ratio
    return round(rs_kohm * k / (1.0 - k), 1)


V3_SCENARIOS: tuple[Scenario, ...] = (
    _lab_scenario(
        "fusion-laminar-v3",
        "001 fusion arena as the lab's runs show it, in the lab's map frame (laminar)",
        two_fans=False,
    ),
    _lab_scenario(
        "fusion-turbulent-v3",
        "001 fusion arena as the lab's runs show it, fan 2 perpendicular (turbulent)",
        two_fans=True,
    ),
)

SCENARIOS: Mapping[str, Scenario] = MappingProxyType(
    {s.id: s for s in V1_SCENARIOS + V2_SCENARIOS + V3_SCENARIOS}
)


def get_scenario(scenario_id: str) -> Scenario:
    """The registered scenario with this id; UnknownScenario lists the valid ids."""
    try:
        return SCENARIOS[scenario_id]
    except KeyError:
        raise UnknownScenario(
            f"unknown scenario '{scenario_id}': valid ids are {', '.join(sorted(SCENARIOS))}"
        ) from None
