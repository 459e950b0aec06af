"""Find-plume steered by the source map: sweep towards the probable cells not yet explored.

fusion-bayes's find-plume (arbiter.py) sweeps across the flow as the experts' does
(sweep.py: psi = phi + s (pi/2 + t alpha), bouncing off the walls), but the map chooses
the side s and the tilt t. The rule is the simple one the issue allows in place of an
information measure, a frontier rule weighted by the posterior (Yamauchi 1997's frontier
exploration, with Pang & Farrell 2006's map as the weight):

    explored_i = cell i lies within bayes.explored_radius_m of a point the robot has been
    w_i        = P_i (1 - explored_i)
    s = +1 if sum_{c_i > 0} w_i >= sum_{c_i < 0} w_i else -1,  c_i = (x_i - p) . n_cross
    t = +1 if sum_{a_i < 0} w_i >= sum_{a_i > 0} w_i else -1,  a_i = (x_i - p) . n_down

with n_down = (cos phi, sin phi) the downwind unit vector and n_cross = (-sin phi, cos phi)
the one s = +1 heads along (psi = phi + pi/2). So the robot crosses the flow towards the
side that holds more unexplored probability, tilted up the flow while more of it lies
upwind. A source within the explored radius of the path would have been met (the robot
drives through the plume's narrow start there), and the map's misses already lower the
cells upwind of every miss, so w_i is where the source may still be and nobody has looked.

The choice is made at each map update (bayes.period_s) and kept between updates; a wall
flips the side (then the tilt) as in sweep.py, until the next update chooses again.
Cost per update: two boolean disc masks (separable: nx + ny distances) and four masked
sums over the N cells: O(N), no allocation beyond numpy's temporaries of N floats.
"""

from __future__ import annotations

import math

import numpy as np

from osl_lite.config import SearchArea
from osl_lite.planners.find_plume import Sweep
from osl_lite.planners.source_grid import FixedSourceGrid, FloatSourceGrid
from osl_lite.types import Pose


class MapSweep:
    """The sweep of sweep.py with its side and tilt chosen from the map's unexplored mass."""

    def __init__(
        self,
        grid: FixedSourceGrid | FloatSourceGrid,
        area: SearchArea,
        upwind_deg: float,
        explored_radius_m: float,
    ) -> None:
        self._grid = grid
        self._sweep = Sweep(area, upwind_deg)
        self._radius_sq_m2 = explored_radius_m * explored_radius_m
        self.explored = np.zeros((grid.spec.ny, grid.spec.nx), dtype=bool)
        self.reset()

    def reset(self) -> None:
        self._sweep.reset()
        self.explored[:] = False

    def mark_explored(self, pose: Pose) -> None:
        """Every cell within the explored radius of the robot: explored."""
        dx2 = (self._grid.x_centres_m - pose.x_m) ** 2
        dy2 = (self._grid.y_centres_m - pose.y_m) ** 2
        # |x_i - p|^2 <= r^2
        self.explored |= dy2[:, None] + dx2[None, :] <= self._radius_sq_m2

    def choose(self, pose: Pose, downwind_rad: float) -> None:
        """Set the sweep's side and tilt from the unexplored mass (the module's rule)."""
        w = np.where(self.explored, 0.0, self._grid.posterior())
        rx = (self._grid.x_centres_m - pose.x_m)[None, :]
        ry = (self._grid.y_centres_m - pose.y_m)[:, None]
        cos_phi, sin_phi = math.cos(downwind_rad), math.sin(downwind_rad)
        # c_i = (x_i - p) . (-sin phi, cos phi);  a_i = (x_i - p) . (cos phi, sin phi)
        cross = -sin_phi * rx + cos_phi * ry
        along = cos_phi * rx + sin_phi * ry
        side = 1 if w[cross > 0.0].sum() >= w[cross < 0.0].sum() else -1
        tilt = 1 if w[along < 0.0].sum() >= w[along > 0.0].sum() else -1
        self._sweep.side, self._sweep.tilt = side, tilt

    def heading(self, pose: Pose, downwind_rad: float) -> float:
        """The sweep heading [rad] at this pose (sweep.py's, flipped at the walls)."""
        return self._sweep.heading(pose, downwind_rad)

    @property
    def side(self) -> int:
        return self._sweep.side

    @property
    def tilt(self) -> int:
        return self._sweep.tilt
