"""Laser ranges by beam angle, never by array index.

Beam i of a scan points at alpha_i = angle_min + i * angle_increment (CCW from the front,
body frame), whatever the beam count (the LDS-02 gives a speed-dependent count: 360, 460,
...). The range "at" an angle is the smallest valid return among the beams within
+-halfwidth of it, plus the nearest beam, so that a halfwidth narrower than the beam
spacing still reads one beam. A beam further than half a spacing from the angle does not
count, so an angle the scan does not cover reads +inf. Valid = finite and inside
[range_min, range_max]; NaN (no return) never counts. No valid return reads +inf: nothing
seen, which is "nothing happening" for the obstacle flag.

The five beams of 001 (section 3.3, figure 3): front 0, slightly left 45, slightly right
315, left 90, right 270 degrees. The front one is read over its own, wider sector
(`obstacle.front_halfwidth_deg`): with a pencil beam ahead, Algorithm 1's "front clear, drive
on" branch runs a 0.22 m disc into any wall it approaches at less than asin(0.22 / thr), about
17 deg. Setting it equal to `beam_halfwidth_deg` reads all five beams alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from osl_lite.types import LaserScan

FRONT_DEG = 0.0  # laser[0]  [deg, CCW]
SLIGHT_LEFT_DEG = 45.0  # laser[45]  [deg]
SLIGHT_RIGHT_DEG = 315.0  # laser[315]  [deg]
LEFT_DEG = 90.0  # laser[90]  [deg]
RIGHT_DEG = 270.0  # laser[270]  [deg]
FIVE_BEAMS_DEG = (FRONT_DEG, SLIGHT_LEFT_DEG, SLIGHT_RIGHT_DEG, LEFT_DEG, RIGHT_DEG)

_ANGLE_EPS_DEG = 1e-9  # beams exactly at +-halfwidth count, despite float rounding [deg]


@dataclass(frozen=True, slots=True)
class Beams:
    """The five ranges of 001's Algorithm 1 [m]; +inf = no return in that direction."""

    front_m: float = math.inf
    slight_left_m: float = math.inf
    slight_right_m: float = math.inf
    left_m: float = math.inf
    right_m: float = math.inf
    # the lab's controller's beams (docs/lab.md): +-obstacle.guard_narrow_deg for the flag,
    # +-obstacle.turn_beam_deg for the turn on the spot
    narrow_left_m: float = math.inf
    narrow_right_m: float = math.inf
    turn_left_m: float = math.inf
    turn_right_m: float = math.inf


NO_RETURNS = Beams()


def beam_indices(
    count: int,
    angle_min_rad: float,
    angle_increment_rad: float,
    angle_deg: float,
    halfwidth_deg: float,
) -> np.ndarray:
    """Indices of the beams that read the range at `angle_deg` (see the module docstring)."""
    if count <= 0:
        return np.empty(0, dtype=np.intp)
    # alpha_i = angle_min + i * increment
    alpha_deg = np.degrees(angle_min_rad + np.arange(count) * angle_increment_rad)
    # offset_i = wrap_180(alpha_i - angle), in [-180, 180)
    offset_deg = np.abs((alpha_deg - angle_deg + 180.0) % 360.0 - 180.0)
    within = offset_deg <= halfwidth_deg + _ANGLE_EPS_DEG
    nearest = int(np.argmin(offset_deg))
    half_spacing_deg = abs(math.degrees(angle_increment_rad)) / 2.0
    if offset_deg[nearest] <= max(halfwidth_deg, half_spacing_deg) + _ANGLE_EPS_DEG:
        within[nearest] = True
    return np.flatnonzero(within)


def min_valid_range_m(scan: LaserScan, indices: np.ndarray, no_return_m: float = math.inf) -> float:
    """Smallest valid range among `indices`; +inf when none is valid. With `no_return_m` 0,
    a beam without a valid return reads 0 m (as the LDS driver reports it)."""
    ranges_m = scan.ranges_m[indices]
    if (
        no_return_m == 0.0
        and not ((ranges_m >= scan.range_min_m) & (ranges_m <= scan.range_max_m)).all()
    ):
        return 0.0
    # NaN compares False both ways, so it drops out here.
    valid_m = ranges_m[(ranges_m >= scan.range_min_m) & (ranges_m <= scan.range_max_m)]
    return float(valid_m.min()) if valid_m.size else math.inf


def beam_range_m(scan: LaserScan, angle_deg: float, halfwidth_deg: float) -> float:
    """Range at `angle_deg` (CCW from the front): min valid return within +-halfwidth [m]."""
    indices = beam_indices(
        len(scan.ranges_m), scan.angle_min_rad, scan.angle_increment_rad, angle_deg, halfwidth_deg
    )
    return min_valid_range_m(scan, indices)


class BeamReader:
    """Reads the beams of a scan, reusing the index sets while the geometry holds.

    The five beams of 001, then the lab's pairs at +-narrow_deg and +-turn_deg."""

    def __init__(
        self,
        halfwidth_deg: float,
        front_halfwidth_deg: float | None = None,
        narrow_deg: float = 22.5,
        turn_deg: float = 37.5,
        no_return_reads_zero: bool = False,
    ) -> None:
        front_deg = halfwidth_deg if front_halfwidth_deg is None else front_halfwidth_deg
        self._angles_deg = FIVE_BEAMS_DEG + (narrow_deg, -narrow_deg, turn_deg, -turn_deg)
        # halfwidth per beam [deg]
        self._halfwidths_deg = (front_deg,) + (halfwidth_deg,) * (len(self._angles_deg) - 1)
        self._no_return_m = 0.0 if no_return_reads_zero else math.inf
        self._geometry: tuple[int, float, float] | None = None
        self._indices: tuple[np.ndarray, ...] = ()

    def read(self, scan: LaserScan) -> Beams:
        geometry = (len(scan.ranges_m), scan.angle_min_rad, scan.angle_increment_rad)
        if geometry != self._geometry:
            self._indices = tuple(
                beam_indices(*geometry, angle_deg % 360.0, halfwidth_deg)
                for angle_deg, halfwidth_deg in zip(
                    self._angles_deg, self._halfwidths_deg, strict=True
                )
            )
            self._geometry = geometry
        return Beams(
            *(min_valid_range_m(scan, indices, self._no_return_m) for indices in self._indices)
        )
