"""Gill WindSonic anemometer on the robot: the air relative to the robot, as the Gill reports it.

Tags: [V] verified value (reference/algorithms.md), [G] our estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from osl_lite.params import Params, param
from osl_lite.sim.sensors.shared import RateSchedule
from osl_lite.types import WindSample
from osl_lite.wind_convention import reading_from_downwind


@dataclass(frozen=True)
class WindSonicParams(Params):
    rate_hz: float = param(4.0, "Hz", 0.25, 40.0, "[V] Gill: 0.25-4 Hz outputs")
    speed_resolution_mps: float = param(0.01, "m/s", 0.0, 1.0, "[V] Gill")
    speed_noise_fraction: float = param(0.01, "", 0.0, 1.0, "[G] ±2 % [V] taken as 2 sigma")
    direction_noise_deg: float = param(1.0, "deg", 0.0, 180.0, "[G] ±2 deg [V] taken as 2 sigma")
    min_direction_speed_mps: float = param(0.05, "m/s", 0.0, 1.0, "[V] Gill K50 default")


class WindSonic:
    """Gill WindSonic: speed [m/s, 0.01 resolution] and FROM direction [deg, body, CW].

    The sensor rides on the robot, so it measures the air velocity relative to itself:
    u_rel = u_air - v_robot (the robot's ground velocity; the mast is taken to be at the
    robot centre, so turning adds nothing [G]). At the lab's 0.08 m/s cruise in a weak
    drift this relative wind dominates the reading, as it would on the real robot.
    Direction: reading_from_downwind(atan2(u_rel)) rounded to whole degrees 0..359;
    blank (None) when the reported speed is below 0.05 m/s, as the Gill does.
    """

    def __init__(self, params: WindSonicParams) -> None:
        self.params = params
        self.schedule = RateSchedule(1.0 / params.rate_hz)

    def reset(self) -> None:
        self.schedule.reset()

    def measure(
        self,
        air_ux: float,
        air_uy: float,
        robot_vx: float,
        robot_vy: float,
        yaw_rad: float,
        rng: np.random.Generator,
    ) -> WindSample:
        p = self.params
        noise = rng.standard_normal(2)
        # u_rel = u_air - v_robot
        rel_x, rel_y = air_ux - robot_vx, air_uy - robot_vy
        speed = math.hypot(rel_x, rel_y) * max(0.0, 1.0 + p.speed_noise_fraction * noise[0])
        if p.speed_resolution_mps > 0.0:
            speed = round(speed / p.speed_resolution_mps) * p.speed_resolution_mps
            speed = round(speed, 6)  # drop binary noise from the multiply
        if speed < p.min_direction_speed_mps:
            return WindSample(speed, None)
        from_deg = reading_from_downwind(math.atan2(rel_y, rel_x), yaw_rad)
        from_deg += p.direction_noise_deg * noise[1]
        return WindSample(speed, int(round(from_deg)) % 360)
