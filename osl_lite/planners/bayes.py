"""The Bayesian expert's planner state (Pang & Farrell 2006; reference 2.4 navigation).

Every bayes.period_s (dt_w) the planner pushes the mean air velocity of the period
(Percept.air_velocity_xy_mps, perception/ground_wind.py) into the map's wind window and
updates the map at the robot's position with d_k = 1 when a detection event came at least
once in the period. Then it publishes:

    source_estimated = (a hit was ever seen) and max P >= confident_factor / N
    estimate_xy_m    = centre of the most probable cell, re-targeted every update

and, whenever the wind is known, find-plume's sweep across the flow (sweep.py), which the
table runs before the first hit or while the map is not confident, as reference 2.4
proposes. d_k is the experts' detection event, a rising bout (Percept.odour_bout; "a
filament at the sensor" in the model's terms, where the MQ-3's slowly recovering level
would report a hit in every period for half a minute after one puff); bayes.bout_events =
false takes the level detector's hit instead. path_blocked, the collision guard, is
Perception's (perception/path_guard.py). The estimate is clipped to the search area less
its margin, as moth's waypoints are (search_area.py: the robot's disc cannot reach a cell
within its radius of a wall, and the guard would turn it away before). The map is the
fixed-point grid of source_grid.py; `grid_class` can name the float64 reference instead
(tests, bench).

`map_sweep` (fusion-bayes's planner, `map_guided`) steers find-plume's sweep by the map
instead of by the walls alone: map_sweep.py chooses its side and tilt at each update from
the probability of the cells not yet explored.
"""

from __future__ import annotations

from osl_lite.config import ControllerConfig
from osl_lite.perception.percept import Percept, Plan
from osl_lite.planners.find_plume import Sweep
from osl_lite.planners.map_sweep import MapSweep
from osl_lite.planners.search_area import clip_to_area
from osl_lite.planners.source_grid import FixedSourceGrid, FloatSourceGrid, GridSpec

_EPS_S = 1e-9


class BayesPlanner:
    """Detection events and the air -> the source map's facts and Plan, once per step."""

    def __init__(
        self,
        config: ControllerConfig,
        grid_class: type[FixedSourceGrid | FloatSourceGrid] = FixedSourceGrid,
        map_sweep: bool = False,
    ) -> None:
        self._period_s = config.bayes.period_s
        self._confident = config.bayes.confident_factor
        self._use_bouts = config.bayes.bout_events
        self._area = config.area
        self.grid = grid_class(GridSpec.from_config(config.bayes, config.area))
        self._sweep: Sweep | MapSweep = (
            MapSweep(
                self.grid,
                config.area,
                config.bayes.sweep_upwind_deg,
                config.bayes.explored_radius_m,
            )
            if map_sweep
            else Sweep(config.area, config.bayes.sweep_upwind_deg)
        )
        self.reset()

    def reset(self) -> None:
        self.grid.reset()
        self._sweep.reset()
        self._next_update_s = self._period_s
        self._sum_ux = self._sum_uy = 0.0
        self._samples = 0
        self._hit_in_period = False
        self.ever_hit = False
        self._estimated = False
        self._estimate_xy_m: tuple[float, float] | None = None

    def update(self, percept: Percept) -> Plan:
        air = percept.air_velocity_xy_mps
        if percept.wind_new and air is not None:
            self._sum_ux += air[0]
            self._sum_uy += air[1]
            self._samples += 1
        if percept.odour_bout if self._use_bouts else percept.odour_hit:
            self._hit_in_period = True
            self.ever_hit = True
        pose = percept.pose
        if percept.t_s + _EPS_S >= self._next_update_s:
            self._next_update_s += self._period_s
            if self._samples:
                # u_k = mean air velocity over the period
                self.grid.push_wind(self._sum_ux / self._samples, self._sum_uy / self._samples)
            elif air is not None:
                self.grid.push_wind(*air)
            else:
                self.grid.push_wind(0.0, 0.0)
            self.grid.update(pose.x_m, pose.y_m, self._hit_in_period)
            self._sum_ux = self._sum_uy = 0.0
            self._samples = 0
            self._hit_in_period = False
            # go when max P >= factor / N (reference 2.4)
            self._estimated = self.ever_hit and (
                self.grid.max_probability() * self.grid.spec.cells >= self._confident
            )
            self._estimate_xy_m = clip_to_area(*self.grid.argmax_xy(), self._area)
            if isinstance(self._sweep, MapSweep):
                self._sweep.mark_explored(pose)
                if percept.air_downwind_rad is not None:
                    self._sweep.choose(pose, percept.air_downwind_rad)
        phi = percept.air_downwind_rad
        return Plan(
            source_estimated=self._estimated,
            sweep_heading_rad=None if phi is None else self._sweep.heading(pose, phi),
            estimate_xy_m=self._estimate_xy_m,
        )


def map_guided(config: ControllerConfig) -> BayesPlanner:
    """fusion-bayes's planner: the Bayesian map, with find-plume's sweep steered by it."""
    return BayesPlanner(config, map_sweep=True)
