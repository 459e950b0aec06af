"""Site files and simulator scenarios, both ways: `osl-lite site --from-scenario` and
`osl-lite sim --site` (and `run --scenario`, the emulator's shortcut to a scenario's site).

A scenario's site: its walls and obstacles as polygons (Arena.wall_polygon,
obstacle_polygons), the chosen start pose, its source and success radius as the
known-source end, its time limit.

A site's scenario, kept simple so that a user sees their own arena before the robot
drives in it; the air is not the room's, and `docs/configuration.md` says so:
- the walls and obstacles as they are (Arena.from_polygons);
- the source at the site's known source (or `source_xy_m` for a site whose search ends
  by the sensors' rule), with the fusion arena's plume (fusion-laminar-v1: 20 puffs/s);
- one 16-inch box fan FAN_GAP_M upwind of the source, blowing at it from the side away
  from the start pose (so the robot starts downwind), the fusion arena's fan settings,
  its body not drawn as an obstacle; a drift of DRIFT_MPS along the fan's heading;
- the -v1 wind (each jet meandering rigidly), the site's start pose and time limit, and
  the known-source radius as the success radius (0.9 m for a sensors site, 001's).
"""

from __future__ import annotations

import dataclasses
import math

from osl_lite.hw.commissioned import Commissioned, CommissionedDevices
from osl_lite.sim.arena import Arena
from osl_lite.sim.scenarios import Scenario, get_scenario
from osl_lite.sim.sensors import clean_air_adc_counts
from osl_lite.site import KnownSource, Site
from osl_lite.types import Pose

BASE_SCENARIO = "fusion-laminar-v1"  # the plume, the fan's settings, the sensors
FAN_GAP_M = 0.6  # [G] the fan's centre upwind of the source, as fusion's fan 1 (3.6 vs 3.0)
DRIFT_MPS = 0.05  # [G] as the trace arenas' drift along the wind
DEFAULT_RADIUS_M = 0.9  # [001] a sensors site's success radius in the simulator


def site_from_scenario(scenario: Scenario, start_index: int = 0) -> Site:
    """The site file of a simulated arena, from its start `start_index`."""
    arena = scenario.arena
    return Site(
        walls=arena.wall_polygon(),
        start_pose=scenario.starts[start_index],
        end=KnownSource(source_xy_m=scenario.source_xy_m, radius_m=scenario.success_radius_m),
        obstacles=arena.obstacle_polygons(),
        time_limit_s=scenario.time_limit_s,
    )


def emulator_site(scenario: Scenario, start_pose: Pose) -> Site:
    """`run --scenario ID`'s site: the scenario's, from `start_pose`, commissioned now with
    the simulated MQ-3's clean-air reading (what the emulated sensor reads in clean air)."""
    import datetime as dt

    site = dataclasses.replace(site_from_scenario(scenario), start_pose=start_pose)
    simulated = "simulated (the emulator's shortcut, --scenario)"
    return dataclasses.replace(
        site,
        commissioned=Commissioned(
            time_utc=dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
            clean_air_adc=round(clean_air_adc_counts(scenario.sensors.mq3), 1),
            devices=CommissionedDevices(opencr=simulated, sensor_board=simulated),
        ),
    )


def scenario_from_site(
    site: Site, source_xy_m: tuple[float, float] | None = None, scenario_id: str = "site"
) -> Scenario:
    """The simulated setup of a site (module docstring); `source_xy_m` [m] is needed for
    a site whose search ends by the sensors' rule and replaces a known source otherwise."""
    if source_xy_m is None:
        if not isinstance(site.end, KnownSource):
            raise ValueError("a sensors-rule site has no known source: give the simulated one")
        source_xy_m = site.end.source_xy_m
    radius_m = site.end.radius_m if isinstance(site.end, KnownSource) else DEFAULT_RADIUS_M
    base = get_scenario(BASE_SCENARIO)
    sx, sy = source_xy_m
    start = site.start_pose
    heading_rad = math.atan2(start.y_m - sy, start.x_m - sx)  # from the source to the start
    fan = dataclasses.replace(
        base.fans[0],
        x_m=round(sx - FAN_GAP_M * math.cos(heading_rad), 6),
        y_m=round(sy - FAN_GAP_M * math.sin(heading_rad), 6),
        heading_rad=round(heading_rad, 9),
    )
    return dataclasses.replace(
        base,
        id=scenario_id,
        description=f"a site file's arena, source at ({sx:g}, {sy:g}) m, one fan behind it",
        arena=Arena.from_polygons(site.walls, site.obstacles),
        fans=(fan,),
        background_mps=(
            round(DRIFT_MPS * math.cos(heading_rad), 9),
            round(DRIFT_MPS * math.sin(heading_rad), 9),
        ),
        starts=(start,),
        plume=dataclasses.replace(base.plume, source_x_m=sx, source_y_m=sy),
        success_radius_m=radius_m,
        time_limit_s=site.time_limit_s,
    )
