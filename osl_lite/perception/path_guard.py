"""The 000 experts' collision guard: is the robot's own path ahead blocked?

000's robot had no laser and no obstacle behaviour: its arena held only the source and a
fan, and its experts steer by the plume alone. Our robot keeps a safety row, but one that
only prevents collisions, so that it never takes over the search (001's Algorithm 1 row,
guarded by side beams, drives straight along any wall closer than ~0.5 m: docs/departures.md, "The
experts of 000"). The row runs when moving forward for the next `ahead` metres would
bring the robot's disc onto a laser return:

    p_j = (rho_j cos a_j + x_l, rho_j sin a_j)        return j in the body frame [m]
    blocked = any_j  p_jx > 0  and  dist(p_j, segment (0,0)-(ahead,0)) < r

with r the robot radius (a point closer than r to the segment lies on the disc's swept
path), x_l the laser's offset behind the centre, and ahead = v (T_scan + T_step) + c: the
distance driven before the next scan can stop it, plus a clearance. Turning on the spot
sweeps nothing (a disc), so the row turns and the planner's row takes over again once
the path is clear. It turns away from what blocks the path, one way until it is clear:

    turn_left = mean_j p_jy < 0     over the blocking returns, fixed when the blockage begins

(the returns on the right: turn left). Chosen by the clearance of the two diagonal beams
instead, as before, it turned the wrong way round a box corner whose top the right-hand
beam saw past, and re-chosen on every scan it flip-flopped there (docs/fusion-bayes.md). The flag is held between scans (the laser runs at 5 Hz). Perception
computes it for the methods that read it (the experts'); the values are moth.guard_* in
config.py. Cost: a few numpy operations per new scan, the beam angles' cos and sin
computed once per scan geometry.

| value | source |
|---|---|
| r = 0.22 m | [TB3] OpenCR waffle robot radius (sim/robot.py uses the same) |
| x_l = -0.064 m | [V] base_scan in the Waffle Pi URDF |
| ahead = 0.15 m | [G] 0.15 m/s x (0.2 s scan + 0.1 s step) = 0.045 m, plus 0.1 m |
"""

from __future__ import annotations

import numpy as np

from osl_lite.types import LaserScan


class PathGuard:
    """blocked = the disc's path over the next `ahead_m` meets a laser return; held between
    scans. turn_left: the way to turn away from it (module docstring)."""

    def __init__(self, radius_m: float, ahead_m: float, laser_offset_x_m: float) -> None:
        self._radius_m = radius_m
        self._ahead_m = ahead_m
        self._offset_m = laser_offset_x_m
        self._geometry: tuple[int, float, float] | None = None
        self._cos = self._sin = np.empty(0)
        self.reset()

    def reset(self) -> None:
        self.blocked = False
        self.turn_left = False

    def update(self, scan: LaserScan | None) -> bool:
        """Re-evaluate on a new scan; hold the last answer otherwise."""
        if scan is None:
            return self.blocked
        rho = scan.ranges_m
        geometry = (len(rho), scan.angle_min_rad, scan.angle_increment_rad)
        if geometry != self._geometry:
            # a_j = angle_min + j * increment
            angles = scan.angle_min_rad + np.arange(len(rho)) * scan.angle_increment_rad
            self._cos, self._sin = np.cos(angles), np.sin(angles)
            self._geometry = geometry
        valid = (rho >= scan.range_min_m) & (rho <= scan.range_max_m)
        rho = rho[valid]
        # p_j = (rho cos a + x_l, rho sin a)
        px = rho * self._cos[valid] + self._offset_m
        py = rho * self._sin[valid]
        ahead = px > 0.0
        px, py = px[ahead], py[ahead]
        # distance to the segment (0,0)-(ahead,0): clamp px onto [0, ahead]
        dx = px - np.clip(px, 0.0, self._ahead_m)
        blocking = dx * dx + py * py < self._radius_m * self._radius_m
        was_blocked = self.blocked
        self.blocked = bool(np.any(blocking))
        if self.blocked and not was_blocked:
            # turn_left = mean_j p_jy < 0 over the blocking returns
            self.turn_left = bool(py[blocking].mean() < 0.0)
        return self.blocked
