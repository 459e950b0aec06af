"""The air's own velocity, from the anemometer on a moving robot.

The WindSonic rides on the robot and reads the air relative to itself (sim/sensors/windsonic.py):
u_rel = u_air - v_robot. The 000 experts reason about where the AIR goes (the surge
heads up the air's flow, the Bayesian map back-propagates puffs with it), so the robot's
own ground velocity, known from its localisation (Vicon in the 000 lab), is added back:

    u_rel   = speed (cos phi_rel, sin phi_rel)     phi_rel = Percept.downwind_rad
    v_robot = (p_k - p_{k-1}) / (t_k - t_{k-1})    pose difference over the last step
    u_air   = u_rel + v_robot

phi_rel is the world downwind angle of the raw reading, which Perception computes once per
sample (wind_convention.downwind_from_reading). A sample without a direction (reported
speed below the sensor's 0.05 m/s) counts as u_rel = 0. The fusion methods keep the raw
relative reading, as the lab's code does. Per step: plain float arithmetic.
"""

from __future__ import annotations

import math

from osl_lite.types import Pose


class GroundWind:
    """The latest air velocity estimate [m/s, world frame]; None before the first sample."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.velocity_mps: tuple[float, float] | None = None
        self._last_pose: Pose | None = None
        self._last_t_s = 0.0

    @property
    def downwind_rad(self) -> float | None:
        """atan2(u_y, u_x) of the air; None before a sample or in still air."""
        if self.velocity_mps is None:
            return None
        ux, uy = self.velocity_mps
        if ux == 0.0 and uy == 0.0:
            return None
        return math.atan2(uy, ux)

    def update(
        self, t_s: float, pose: Pose, speed_mps: float | None, downwind_rel_rad: float | None
    ) -> None:
        """One step: `speed_mps` None = no new sample; `downwind_rel_rad` None = no direction."""
        vx = vy = 0.0
        if self._last_pose is not None and t_s > self._last_t_s:
            dt_s = t_s - self._last_t_s
            # v_robot = (p_k - p_{k-1}) / dt
            vx = (pose.x_m - self._last_pose.x_m) / dt_s
            vy = (pose.y_m - self._last_pose.y_m) / dt_s
        self._last_pose, self._last_t_s = pose, t_s
        if speed_mps is None:
            return
        rel_x = rel_y = 0.0
        if downwind_rel_rad is not None:
            rel_x = speed_mps * math.cos(downwind_rel_rad)
            rel_y = speed_mps * math.sin(downwind_rel_rad)
        # u_air = u_rel + v_robot
        self.velocity_mps = (rel_x + vx, rel_y + vy)
