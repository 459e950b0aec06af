"""The one place where the anemometer's wind convention meets the project's.

The WindSonic reports the direction the wind comes FROM, clockwise from its North marker
(mounted facing the robot's front), in whole degrees 0..359. The project works with the
downwind angle phi in the world frame (direction the air moves TO, CCW from +x).

    from_world_ccw = yaw + (-from_body_cw)          (body CW angle -> world CCW angle)
    phi            = from_world_ccw + pi            (FROM -> TO)

The fusion lab's code computes globalWindDir = localWindDir - yaw instead, i.e.
from = from_body_cw - yaw = -from_world_ccw: the true angle mirrored about the world's x
axis (`downwind_reading_minus_yaw`; controller.wind.world_from_reading, docs/lab.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from osl_lite.angles import wrap_pi


def downwind_from_reading(from_body_deg: float, yaw_rad: float) -> float:
    """World downwind angle phi [rad] from a body-frame FROM direction [deg, clockwise]."""
    return wrap_pi(yaw_rad - math.radians(from_body_deg) + math.pi)


def downwind_reading_minus_yaw(from_body_deg: float, yaw_rad: float) -> float:
    """The fusion lab's world downwind angle [rad]: from = reading - yaw, phi = from + pi.

    For a clockwise reading this is -phi of `downwind_from_reading` (mirrored about +x).
    """
    return wrap_pi(math.radians(from_body_deg) - yaw_rad + math.pi)


def downwind_converter(world_from_reading: str) -> Callable[[float, float], float]:
    """The (from_body_deg, yaw_rad) -> phi [rad] function that config.Wind names."""
    if world_from_reading == "reading-minus-yaw":
        return downwind_reading_minus_yaw
    return downwind_from_reading


def reading_from_downwind(phi_rad: float, yaw_rad: float) -> float:
    """Body-frame FROM direction [deg, clockwise, 0..360) for a world downwind angle phi."""
    return math.degrees(yaw_rad - phi_rad + math.pi) % 360.0
