"""A closed room's circulation: the lowest cellular mode of a rectangular room.

A fan in a closed room drives no net flow through it: what its jet carries down the room
comes back. The simplest steady flow that does this, incompressible and with no flow
through the walls, is the first mode of the rectangle, one gyre filling the room. In the
room's own frame (u along its long axis from the centre, v across it, length L, width W)
its stream function is

    psi(u, v) = -s Psi_0 cos(pi u / L) cos(pi v / W)

and its velocity u_u = d psi / d v, u_v = -d psi / d u, i.e. with U_g = Psi_0 pi / W
(the speed at the middle of the long walls)

    u_u =  s U_g cos(pi u / L) sin(pi v / W)
    u_v = -s U_g (W / L) sin(pi u / L) cos(pi v / W)

s = +1 turns it clockwise seen from above (the +v wall flows toward +u, the -v wall
toward -u), s = -1 counter-clockwise. It is zero at the room's centre, fastest along the
long walls, and parallel to every wall on it. The fans' jets and Farrell's meander add to
it (sim/wind.py, sim/meander.py); where a room's gyre turns, and how fast, is the
scenario's (the lab's: docs/lab.md). [G] a steady mode, not a flow solution: the jets'
own entrainment and the gyre do not interact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from osl_lite.params import Params, param


@dataclass(frozen=True)
class RoomGyre(Params):
    """One gyre filling a rectangular room, in the world frame."""

    centre_x_m: float = param(0.0, "m", -1e3, 1e3, "scenario: the room's centre")
    centre_y_m: float = param(0.0, "m", -1e3, 1e3, "scenario")
    axis_deg: float = param(0.0, "deg", -360.0, 360.0, "scenario: the room's long axis (+u)")
    length_m: float = param(8.0, "m", 0.1, 1e3, "scenario: wall to wall along the axis")
    width_m: float = param(3.0, "m", 0.1, 1e3, "scenario: wall to wall across it")
    peak_mps: float = param(0.1, "m/s", 0.0, 5.0, "scenario: U_g, along the long walls")
    clockwise: bool = True  # seen from above: the +v wall flows toward +u

    def velocity_array(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The gyre's (ux, uy) [m/s] at points (x, y) [m], as one (2, ...) array."""
        c, s = math.cos(math.radians(self.axis_deg)), math.sin(math.radians(self.axis_deg))
        dx = np.asarray(x, dtype=float) - self.centre_x_m
        dy = np.asarray(y, dtype=float) - self.centre_y_m
        ku = math.pi / self.length_m
        kv = math.pi / self.width_m
        pu = (dx * c + dy * s) * ku  # pi u / L
        pv = (dy * c - dx * s) * kv  # pi v / W
        sense = self.peak_mps if self.clockwise else -self.peak_mps
        # u_u = s U_g cos(pi u / L) sin(pi v / W);  u_v = -s U_g (W / L) sin cos
        along = sense * np.cos(pu) * np.sin(pv)
        across = -sense * (self.width_m / self.length_m) * np.sin(pu) * np.cos(pv)
        return np.stack((along * c - across * s, along * s + across * c))

    def velocity_at(self, x: float, y: float) -> tuple[float, float]:
        """The gyre at one point [m/s], in scalar math."""
        c, s = math.cos(math.radians(self.axis_deg)), math.sin(math.radians(self.axis_deg))
        dx, dy = x - self.centre_x_m, y - self.centre_y_m
        pu = (dx * c + dy * s) * math.pi / self.length_m
        pv = (dy * c - dx * s) * math.pi / self.width_m
        sense = self.peak_mps if self.clockwise else -self.peak_mps
        along = sense * math.cos(pu) * math.sin(pv)
        across = -sense * (self.width_m / self.length_m) * math.sin(pu) * math.cos(pv)
        return (along * c - across * s, along * s + across * c)
