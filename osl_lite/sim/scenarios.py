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

What these choices give (seeded runs, robot parked at each start for 60 s): laminar keeps
~400-500 live puffs and a mean 6-40 mg/m^3 at the starts (MQ-3 ~80-210 counts against
~17 in clean air, peaks below the lab's fixed 500); in turbulent, fan 2's jet crosses the
arena at x ~ 0.5 m and carries most puffs into the y = 2.3 m wall (walls absorb, see
plume.py), leaving ~150-250 puffs and a mean 0.7-2.5 mg/m^3 at the starts (~20-40 counts,
peaks ~60-100). The anemometer reads 0.06-0.3 m/s at the starts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from osl_lite.params import ConfigError, Params, param
from osl_lite.sim.arena import Arena, Box
from osl_lite.sim.plume import PlumeParams
from osl_lite.sim.robot import RobotParams
from osl_lite.sim.sensors import SensorParams
from osl_lite.sim.wind import FanSpec
from osl_lite.types import Pose
from osl_lite.wind_convention import wrap_pi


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
    success_radius_m: float = param(0.9, "m", 0.0, 100.0, "[001] within 0.9 m of the source")
    time_limit_s: float = param(200.0, "s", 0.1, 1e5, "[001] 200 s per run")
    control_period_s: float = param(0.1, "s", 0.001, 10.0, "[G] design.md: 10 Hz loop")
    collision_ends_trial: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        # A TOML override gives these as lists of tables / lists of numbers.
        object.__setattr__(self, "fans", tuple(_as_fan(f) for f in self.fans))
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
    x_min_m=-4.4, x_max_m=3.8, y_min_m=-1.0, y_max_m=2.3,  # [001] 8.2 x 3.3 m; design.md
    boxes=_FUSION_BOXES + (_FAN1_BOX,),
)
_FUSION_ARENA_TWO_FANS = Arena(
    x_min_m=-4.4, x_max_m=3.8, y_min_m=-1.0, y_max_m=2.3,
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
    source_x_m=3.0, source_y_m=1.5, source_z_m=0.3,  # (3.0, 1.5) design.md; z [G]
    release_rate_hz=20.0, puff_mass_mg=1.5,  # [G] 30 mg/s ethanol / 20 puff/s
    initial_radius_m=0.03, growth_m2ps=0.001, diffusivity_m2ps=0.01, max_puffs=3000,  # [G] 4.4
)


def _box_fan(x_m: float, y_m: float, heading_rad: float, heading_sigma_deg: float) -> FanSpec:
    """A 16-inch box fan on a low setting [G]."""
    return FanSpec(x_m=x_m, y_m=y_m, heading_rad=heading_rad, exit_speed_mps=1.0,
                   diameter_m=0.4, heading_sigma_deg=heading_sigma_deg, heading_tau_s=5.0,
                   intensity_sigma=0.1, intensity_tau_s=3.0)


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

SCENARIOS: Mapping[str, Scenario] = MappingProxyType(
    {s.id: s for s in (FUSION_LAMINAR_V1, FUSION_TURBULENT_V1)}
)


def get_scenario(scenario_id: str) -> Scenario:
    """The registered scenario with this id; UnknownScenario lists the valid ids."""
    try:
        return SCENARIOS[scenario_id]
    except KeyError:
        raise UnknownScenario(
            f"unknown scenario '{scenario_id}': valid ids are {', '.join(sorted(SCENARIOS))}"
        ) from None
