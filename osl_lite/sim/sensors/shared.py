"""What several sensor models share: their output schedule and their mounting point."""

from __future__ import annotations

import math

from osl_lite.types import Pose

EPS_S = 1e-9  # tolerance when comparing simulated times [s]


class RateSchedule:
    """Outputs at t = k period, k = 0, 1, ...; `due(t)` is True at the first step at or
    after each output instant (several missed instants collapse into one output)."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self._next_index = 0

    def reset(self) -> None:
        self._next_index = 0

    def due(self, t_s: float) -> bool:
        if t_s + EPS_S < self._next_index * self.period_s:
            return False
        self._next_index = int(math.floor((t_s + EPS_S) / self.period_s)) + 1
        return True


def body_to_world(pose: Pose, offset_x_m: float, offset_y_m: float) -> tuple[float, float]:
    """World position of a point mounted at (offset_x, offset_y) in the body frame."""
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    return pose.x_m + c * offset_x_m - s * offset_y_m, pose.y_m + s * offset_x_m + c * offset_y_m
