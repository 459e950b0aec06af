"""The Bayesian planner as timelines: the map updates once per period, goes confident
after hits, and its waypoint is the most probable cell.

The robot stands at (-1, 3) facing +y in 000's arena; the air moves to -y at 0.3 m/s,
so the source of a hit lies upwind, at larger y.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from percepts import quiet_percept

from osl_lite.arbiter import select
from osl_lite.config import Bayes, ControllerConfig
from osl_lite.methods import method_rows
from osl_lite.perception.percept import Plan, flags_of
from osl_lite.planners.bayes import BayesPlanner
from osl_lite.planners.source_grid import FixedSourceGrid, FloatSourceGrid
from osl_lite.types import Pose

RATE_HZ = 10
PHI_RAD = -0.5 * math.pi
POSE = Pose(-1.0, 3.0, 0.5 * math.pi)
AIR_XY_MPS = (0.3 * math.cos(PHI_RAD), 0.3 * math.sin(PHI_RAD))
# The timelines drive the planner by the percept's odour_hit (the level detector's
# output); the bout detector that makes the experts' events is tested on readings in
# test_controller_expert_senses.py.
CONFIG = ControllerConfig(bayes=Bayes(bout_events=False))


class Timeline:
    def __init__(self, grid_class=FixedSourceGrid) -> None:
        self.planner = BayesPlanner(CONFIG, grid_class)
        self.k = 0

    def step(self, hit: bool = False) -> Plan:
        """One step with a new wind sample: air to -y at 0.3 m/s (Perception's estimate)."""
        percept = quiet_percept(
            self.k / RATE_HZ,
            POSE,
            odour_hit=hit,
            odour_detected=hit,
            wind_new=True,
            air_velocity_xy_mps=AIR_XY_MPS,
            air_downwind_rad=PHI_RAD,
        )
        self.k += 1
        return self.planner.update(percept)

    def run(self, seconds: float, hit: bool = False) -> list[Plan]:
        return [self.step(hit) for _ in range(int(round(seconds * RATE_HZ)))]


def test_no_estimate_before_a_hit_and_find_plume_sweeps():
    line = Timeline()
    for p in line.run(20.0):
        assert not p.source_estimated
    assert p.sweep_heading_rad is not None
    assert not line.planner.ever_hit
    # misses alone move the map (so it is not the lack of updates that keeps it silent)
    assert line.planner.grid.updates == 19  # at t = 1, 2, .. 19 s
    assert line.planner.grid.max_probability() > 1.0 / CONFIG.bayes.confident_factor / 3600


def test_the_map_updates_once_per_period():
    line = Timeline()
    counts = []
    for _ in range(5 * RATE_HZ):
        line.step()
        counts.append(line.planner.grid.updates)
    # the first update is at t = dt_w (1 s), then one every dt_w: at the steps 10, 20, ..
    changes = [k for k in range(1, len(counts)) if counts[k] != counts[k - 1]]
    assert changes == [10, 20, 30, 40] and counts[-1] == 4


def test_source_estimated_after_hits_and_the_waypoint_is_the_argmax():
    line = Timeline()
    line.run(10.0)
    estimated_at = None
    for k, p in enumerate(line.run(10.0, hit=True)):
        if p.source_estimated and estimated_at is None:
            estimated_at = k
    assert estimated_at is not None
    grid = line.planner.grid
    assert grid.max_probability() * grid.spec.cells >= CONFIG.bayes.confident_factor
    # the waypoint is the centre of the most probable cell ...
    posterior = grid.posterior()
    iy, ix = np.unravel_index(int(np.argmax(posterior)), posterior.shape)
    assert p.estimate_xy_m == pytest.approx((grid.x_centres_m[ix], grid.y_centres_m[iy]))
    assert p.estimate_xy_m == grid.argmax_xy()
    # ... upwind of the robot, near the upwind line through it
    gx, gy = p.estimate_xy_m
    assert gy > POSE.y_m and abs(gx - POSE.x_m) <= 0.25
    # the sweep is still published; the table prefers the estimate
    assert p.sweep_heading_rad is not None
    assert select(method_rows("bayes"), flags_of(quiet_percept(), p)).name == "go-to-estimate"


def test_the_float_reference_grid_chooses_the_same_waypoint():
    fixed, ref = Timeline(FixedSourceGrid), Timeline(FloatSourceGrid)
    for line in (fixed, ref):
        line.run(5.0)
        last = line.run(8.0, hit=True)[-1]
        assert last.source_estimated
        line.waypoint = last.estimate_xy_m
    assert fixed.waypoint is not None
    assert fixed.waypoint == pytest.approx(ref.waypoint, abs=CONFIG.bayes.cell_m + 1e-9)


def test_a_hit_anywhere_in_a_period_counts_for_the_period():
    line = Timeline()
    line.run(3.0)
    line.step(hit=True)  # one hit step at t = 3.0 s, then clean air
    line.run(0.9)
    assert line.planner.ever_hit
    # the period's update saw the hit: the map's maximum is upwind of the robot
    _gx, gy = line.planner.grid.argmax_xy()
    assert gy > POSE.y_m


def test_reset_forgets_the_hits():
    line = Timeline()
    line.run(10.0, hit=True)
    line.planner.reset()
    assert not line.planner.ever_hit and line.planner.grid.updates == 0
    assert not line.step().source_estimated
