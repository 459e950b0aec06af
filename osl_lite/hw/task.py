"""What a robot run needs to know about its search, and nothing else of the site.

A run's search comes from its site file (osl_lite/site.py: `Site.search_task()`) or, as a
shortcut in the emulator, from a simulator scenario (`SearchTask.from_scenario`); the
robot code reads only these four things, so `osl_lite.hw` never imports the simulator:

| field            | meaning                                                          |
|------------------|------------------------------------------------------------------|
| walls            | the arena's walls, a polygon in the map frame [m] (OutsideArena) |
| source_xy_m      | the known source (x, y) [m]; None: the controller declares it    |
|                  | from the sensors (the site's `[end] rule = "sensors"`)           |
| success_radius_m | "found" when the pose estimate is this close to the source [m]   |
| time_limit_s     | "timeout" at this search time [s]                                |
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from osl_lite.geometry import Polygon


class _ArenaLike(Protocol):
    def wall_polygon(self) -> Polygon: ...


class _ScenarioLike(Protocol):
    """What `from_scenario` reads (osl_lite.sim.scenarios.Scenario has it)."""

    @property
    def arena(self) -> _ArenaLike: ...

    @property
    def source_xy_m(self) -> tuple[float, float]: ...

    @property
    def success_radius_m(self) -> float: ...

    @property
    def time_limit_s(self) -> float: ...


@dataclass(frozen=True)
class SearchTask:
    """The search as the robot run sees it (see the module docstring)."""

    walls: Polygon
    source_xy_m: tuple[float, float] | None
    success_radius_m: float
    time_limit_s: float

    @classmethod
    def from_scenario(
        cls, scenario: _ScenarioLike, time_limit_s: float | None = None
    ) -> SearchTask:
        """The scenario's walls, source, radius and limit (`time_limit_s` overrides it)."""
        return cls(
            scenario.arena.wall_polygon(),
            (float(scenario.source_xy_m[0]), float(scenario.source_xy_m[1])),
            scenario.success_radius_m,
            scenario.time_limit_s if time_limit_s is None else time_limit_s,
        )
