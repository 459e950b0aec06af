"""Find-plume: crosswind sweeps across the search area (reference 1.1 FIND; the lab's zigzag).

The sweep heading crosses the flow, tilted a little upwind, and bounces off the area:

    psi = phi + s (pi/2 + t alpha)     s = +-1 side of the flow, t = +-1 up/down the flow

alpha = moth.sweep_upwind_deg or bayes.sweep_upwind_deg, each method its own (the lab's
unreachable Find heads +-70 / +-110 deg across a 90 deg flow: alpha = 20 deg). While the robot is within area.margin_m of a wall and the
heading points into it, the sweep flips its side first, then its tilt (a sweep that
reaches the upwind wall comes back down the flow), keeping the flip until the next wall.
"""

from __future__ import annotations

import math

from osl_lite.config import SearchArea
from osl_lite.types import Pose

HALF_PI_RAD = 0.5 * math.pi


class Sweep:
    def __init__(self, area: SearchArea, upwind_deg: float) -> None:
        self._area = area
        self._alpha_rad = math.radians(upwind_deg)
        self.reset()

    def reset(self) -> None:
        self.side = 1
        self.tilt = 1

    def _psi(self, downwind_rad: float, side: int, tilt: int) -> float:
        # psi = phi + s (pi/2 + t alpha)
        return downwind_rad + side * (HALF_PI_RAD + tilt * self._alpha_rad)

    def _blocked(self, pose: Pose, heading_rad: float) -> bool:
        a, m = self._area, self._area.margin_m
        hx, hy = math.cos(heading_rad), math.sin(heading_rad)
        return (
            (pose.x_m < a.x_min_m + m and hx < 0.0)
            or (pose.x_m > a.x_max_m - m and hx > 0.0)
            or (pose.y_m < a.y_min_m + m and hy < 0.0)
            or (pose.y_m > a.y_max_m - m and hy > 0.0)
        )

    def heading(self, pose: Pose, downwind_rad: float) -> float:
        """The sweep heading [rad] at this pose; flips side or tilt at the walls."""
        for side, tilt in (
            (self.side, self.tilt),
            (-self.side, self.tilt),
            (self.side, -self.tilt),
            (-self.side, -self.tilt),
        ):
            psi = self._psi(downwind_rad, side, tilt)
            if not self._blocked(pose, psi):
                self.side, self.tilt = side, tilt
                return psi
        return self._psi(downwind_rad, self.side, self.tilt)
