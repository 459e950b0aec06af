"""The OpenCR firmware's velocity limits, applied to a command.

The stock Turtlebot3 ROS 2 firmware (reference/algorithms.md section 6.1) receives
int32(v x 100) and int32(omega x 100), clamps v and omega to the robot's maxima, then
splits them into wheel speeds v_L,R = v -/+ omega * L / 2 and clamps each wheel. The
controller applies the same function before sending, so that what it logs is what the
robot does; the simulator's robot applies it as the firmware would.
"""

from __future__ import annotations

import math

from osl_lite.config import RobotLimits
from osl_lite.types import Command


def quantise(value: float, step: float) -> float:
    """Truncate toward zero to a multiple of `step`, as int32(value / step) does."""
    steps = value / step if step > 0.0 else math.nan
    if not math.isfinite(steps):  # no step, or a value past any int32: left to the clamp
        return value
    return math.trunc(steps + (1e-9 if value >= 0 else -1e-9)) * step


def apply_firmware_limits(command: Command, limits: RobotLimits) -> Command:
    """Quantise, clamp v and omega, then saturate each wheel keeping the turn ratio."""
    # The wire carries int32(x * 100): a non-finite command would be a firmware fault; stop.
    if not (math.isfinite(command.linear_mps) and math.isfinite(command.angular_radps)):
        return Command(0.0, 0.0)
    v = quantise(command.linear_mps, limits.command_step)
    w = quantise(command.angular_radps, limits.command_step)
    v = min(max(v, -limits.max_linear_mps), limits.max_linear_mps)
    w = min(max(w, -limits.max_angular_radps), limits.max_angular_radps)
    half_track_m = limits.wheel_separation_m / 2.0
    # v_L = v - w L/2, v_R = v + w L/2; scale both down together if one exceeds the wheel limit.
    wheel_peak_mps = abs(v) + abs(w) * half_track_m
    if wheel_peak_mps > limits.max_wheel_mps:
        scale = limits.max_wheel_mps / wheel_peak_mps
        v, w = v * scale, w * scale
    return Command(v, w)
