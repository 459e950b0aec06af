"""The air's own velocity, from the anemometer on a moving robot.

The WindSonic rides on the robot and reads the air relative to itself (sim/sensors.py):
u_rel = u_air - v_robot. The 000 experts reason about where the AIR goes (the surge
heads up the air's flow, the Bayesian map back-propagates puffs with it), so the robot's
own ground velocity, known from its localisation (Vicon in the 000 lab), is added back:

    u_rel   = speed (cos phi_rel, sin phi_rel)     phi_rel = downwind_from_reading(...)
    v_robot = (p_k - p_{k-1}) / (t_k - t_{k-1})    pose difference over the last step
    u_air   = u_rel + v_robot

A sample without a direction (reported speed below the sensor's 0.05 m/s) counts as
u_rel = 0. The fusion methods keep the raw relative reading, as the lab's code does.
"""

from __future__ import annotations

import math

from osl_lite.types import Pose, SensorFrame
from osl_lite.wind_convention import downwind_from_reading


class GroundWind:
    """The latest air velocity estimate [m/s, world frame]; None before the first sample."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.velocity_mps: tuple[float, float] | None = None
        self.fresh = False  # True on a step that brought a new sample
        self._last_pose: Pose | None = None
        self._last_t_s = 0.0

    @property
    def downwind_rad(self) -> float | None:
        if self.velocity_mps is None:
            return None
        ux, uy = self.velocity_mps
        if ux == 0.0 and uy == 0.0:
            return None
        return math.atan2(uy, ux)

    def update(self, frame: SensorFrame) -> None:
        pose = frame.pose
        vx = vy = 0.0
        if self._last_pose is not None and frame.t_s > self._last_t_s:
            dt_s = frame.t_s - self._last_t_s
            # v_robot = (p_k - p_{k-1}) / dt
            vx = (pose.x_m - self._last_pose.x_m) / dt_s
            vy = (pose.y_m - self._last_pose.y_m) / dt_s
        self._last_pose, self._last_t_s = pose, frame.t_s
        wind = frame.wind
        self.fresh = wind is not None
        if wind is None:
            return
        rel_x = rel_y = 0.0
        if wind.from_body_deg is not None:
            phi_rel = downwind_from_reading(wind.from_body_deg, pose.yaw_rad)
            rel_x, rel_y = wind.speed_mps * math.cos(phi_rel), wind.speed_mps * math.sin(phi_rel)
        # u_air = u_rel + v_robot
        self.velocity_mps = (rel_x + vx, rel_y + vy)
