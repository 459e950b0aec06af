"""LDS-02 laser scanner: ray-cast ranges with range-proportional noise and optional dropouts.

Tags: [V] verified value (reference/algorithms.md), [G] our estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from osl_lite.params import Params, param
from osl_lite.sim.arena import Arena
from osl_lite.sim.sensors.shared import RateSchedule, body_to_world
from osl_lite.types import LaserScan, Pose


@dataclass(frozen=True)
class LaserParams(Params):
    n_beams: int = param(360, "beams", 1, 4096, "[G] 1 deg bins as the project addresses them")
    range_min_m: float = param(0.16, "m", 0.0, 10.0, "[V] LDS-02 160 mm")
    range_max_m: float = param(8.0, "m", 0.1, 100.0, "[V] LDS-02 8000 mm")
    noise_fraction: float = param(0.015, "of range", 0.0, 1.0, "[G] ±3 % [V] as 2 sigma")
    noise_floor_m: float = param(0.01, "m", 0.0, 1.0, "[V] ±10 mm below 0.3 m")
    rate_hz: float = param(5.0, "Hz", 0.1, 50.0, "[V] LDS-02 >= 5 Hz")
    offset_x_m: float = param(-0.064, "m", -1.0, 1.0, "[V] base_scan in the Waffle Pi URDF")
    offset_y_m: float = param(0.0, "m", -1.0, 1.0, "[V] base_scan in the Waffle Pi URDF")
    # Beams that come back without a return on a surface the laser should see (dark or
    # glancing); the LDS-02 reports them as no return. 0 in the papers' arenas.
    dropout_rate: float = param(0.0, "per beam per scan", 0.0, 1.0, "[G] docs/lab.md")


class Laser:
    """LDS-02 scan: beam i at i x 360/n_beams deg CCW from the front, NaN = no return."""

    def __init__(self, params: LaserParams) -> None:
        self.params = params
        self.schedule = RateSchedule(1.0 / params.rate_hz)
        self._increment_rad = 2.0 * math.pi / params.n_beams
        self._body_angles_rad = np.arange(params.n_beams) * self._increment_rad

    def reset(self) -> None:
        self.schedule.reset()

    def scan(self, pose: Pose, arena: Arena, rng: np.random.Generator) -> LaserScan:
        p = self.params
        lx, ly = body_to_world(pose, p.offset_x_m, p.offset_y_m)
        # cast a little beyond range_max so that noise can push a true return out of range
        true_m = arena.cast_rays(lx, ly, self._body_angles_rad + pose.yaw_rad, 1.5 * p.range_max_m)
        with np.errstate(invalid="ignore"):
            # sigma = max(frac r, floor)
            sigma = np.maximum(p.noise_fraction * true_m, p.noise_floor_m)
            ranges = true_m + sigma * rng.standard_normal(p.n_beams)
            returned = ranges >= p.range_min_m
            returned &= ranges <= p.range_max_m
        if p.dropout_rate > 0.0:  # drawn only then: the papers' arenas keep their streams
            returned &= rng.random(p.n_beams) >= p.dropout_rate
        ranges[~returned] = np.nan
        return LaserScan(ranges, 0.0, self._increment_rad, p.range_min_m, p.range_max_m)
