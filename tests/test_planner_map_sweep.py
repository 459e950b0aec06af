"""fusion-bayes's find-plume: the sweep's side and tilt chosen by the map's unexplored mass."""

from __future__ import annotations

import math

import numpy as np
from percepts import quiet_percept

from osl_lite.config import Bayes, ControllerConfig, SearchArea
from osl_lite.planners.bayes import BayesPlanner, map_guided
from osl_lite.planners.map_sweep import MapSweep
from osl_lite.planners.source_grid import FloatSourceGrid, GridSpec
from osl_lite.types import Pose

AREA = SearchArea(x_min_m=-2.0, x_max_m=2.0, y_min_m=-2.0, y_max_m=2.0, margin_m=0.3)
ALPHA_RAD = math.radians(20.0)


class PlacedMass:
    """A grid stand-in: the real geometry of a 0.1 m grid over AREA, and a posterior that
    puts all its mass on the cells of one box."""

    def __init__(self, x0_m: float, x1_m: float, y0_m: float, y1_m: float) -> None:
        grid = FloatSourceGrid(GridSpec.from_config(Bayes(), AREA))
        self.spec = grid.spec
        self.x_centres_m, self.y_centres_m = grid.x_centres_m, grid.y_centres_m
        inside = ((self.y_centres_m >= y0_m) & (self.y_centres_m <= y1_m))[:, None] & (
            (self.x_centres_m >= x0_m) & (self.x_centres_m <= x1_m)
        )[None, :]
        self._p = inside / inside.sum()

    def posterior(self) -> np.ndarray:
        return self._p.copy()


def test_explored_cells_are_those_within_the_radius_of_the_path():
    grid = FloatSourceGrid(GridSpec.from_config(Bayes(), AREA))
    sweep = MapSweep(grid, AREA, 20.0, explored_radius_m=0.5)
    path = [Pose(-1.0, 0.0, 0.0), Pose(-0.9, 0.05, 0.0), Pose(0.7, 1.2, 0.0)]
    for pose in path:
        sweep.mark_explored(pose)
    xx, yy = np.meshgrid(grid.x_centres_m, grid.y_centres_m)
    expected = np.zeros_like(sweep.explored)
    for pose in path:
        expected |= (xx - pose.x_m) ** 2 + (yy - pose.y_m) ** 2 <= 0.25
    assert expected.sum() > 0
    np.testing.assert_array_equal(sweep.explored, expected)
    sweep.reset()
    assert not sweep.explored.any()


# The air moves to +x (phi = 0): s = +1 crosses to +y, t = +1 tilts up the flow (to -x).
def test_side_and_tilt_follow_the_unexplored_mass():
    robot = Pose(0.0, 0.0, 0.0)
    cases = [
        # (mass box x0, x1, y0, y1) -> (side, tilt)
        ((-1.5, -0.5, 0.5, 1.5), (1, 1)),  # upwind, +y side
        ((-1.5, -0.5, -1.5, -0.5), (-1, 1)),  # upwind, -y side
        ((0.5, 1.5, 0.5, 1.5), (1, -1)),  # downwind, +y side
        ((0.5, 1.5, -1.5, -0.5), (-1, -1)),  # downwind, -y side
    ]
    for box, (side, tilt) in cases:
        sweep = MapSweep(PlacedMass(*box), AREA, 20.0, explored_radius_m=0.5)
        sweep.choose(robot, 0.0)
        assert (sweep.side, sweep.tilt) == (side, tilt), box
        # psi = phi + s (pi/2 + t alpha), away from every wall here
        assert math.isclose(
            sweep.heading(robot, 0.0), side * (0.5 * math.pi + tilt * ALPHA_RAD), abs_tol=1e-12
        )


def test_explored_cells_no_longer_pull_the_sweep():
    # mass on both sides of the flow, more on +y; once +y's cells are explored, -y wins
    grid = PlacedMass(-1.5, -0.5, -1.0, 1.5)
    sweep = MapSweep(grid, AREA, 20.0, explored_radius_m=0.5)
    robot = Pose(0.0, 0.0, 0.0)
    sweep.choose(robot, 0.0)
    assert sweep.side == 1
    for y_m in np.arange(0.1, 1.6, 0.2):
        for x_m in np.arange(-1.5, -0.4, 0.2):
            sweep.mark_explored(Pose(float(x_m), float(y_m), 0.0))
    sweep.choose(robot, 0.0)
    assert sweep.side == -1


def test_walls_still_turn_the_map_sweep():
    # the map wants +y, but the robot is at the +y wall: the sweep flips to -y
    sweep = MapSweep(PlacedMass(-1.5, -0.5, 0.5, 1.5), AREA, 20.0, explored_radius_m=0.5)
    at_wall = Pose(0.0, AREA.y_max_m - 0.1, 0.0)
    sweep.choose(at_wall, 0.0)
    heading = sweep.heading(at_wall, 0.0)
    assert math.sin(heading) < 0.0


def test_map_guided_planner_marks_and_chooses_at_each_update():
    config = ControllerConfig(bayes=Bayes(bout_events=False), area=AREA)
    planner = map_guided(config)
    assert isinstance(planner, BayesPlanner)
    phi = 0.0
    pose = Pose(0.0, 0.0, 0.0)
    for k in range(30):  # 3 s at 10 Hz: three map updates
        plan = planner.update(
            quiet_percept(
                k / 10.0,
                pose,
                wind_new=True,
                air_velocity_xy_mps=(0.3, 0.0),
                air_downwind_rad=phi,
            )
        )
    sweep = planner._sweep
    assert isinstance(sweep, MapSweep)
    assert sweep.explored.any()
    assert plan.sweep_heading_rad is not None
    # misses lowered the cells upwind (-x) of the robot: the unexplored mass lies downwind
    assert sweep.tilt == -1
    # the walls-only sweep of the bayes expert, unchanged, keeps heading up the flow
    expert = BayesPlanner(config)
    for k in range(30):
        expert_plan = expert.update(
            quiet_percept(
                k / 10.0, pose, wind_new=True, air_velocity_xy_mps=(0.3, 0.0), air_downwind_rad=phi
            )
        )
    assert math.cos(expert_plan.sweep_heading_rad) < 0.0
