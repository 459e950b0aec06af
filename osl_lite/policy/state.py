"""000's state S and command C (section III.B.1, Table I, equations (2)-(4)).

One `StateFunction` builds S from the Percept, for the demonstrations (training/demos.py)
and for the policy at run time (planners/learned.py): the network sees at run time exactly
what it saw in training, in the same units.

    S = (t, u_x, u_y, rho, x, y, v_x, v_y)            (000 eq. 3)
    C = (v_c,x, v_c,y) = v_c (cos psi_c, sin psi_c)    (000 eqs. 2, 4)

| S   | unit   | from the Percept                                                   |
|-----|--------|--------------------------------------------------------------------|
| t   | s      | algorithm running time: t_s minus the t_s of the first step since  |
|     |        | reset (the trial's, the controller's): 0 on the first step         |
| u_x | m/s    | the air's velocity, world x (air_velocity_xy_mps; 0 before any)    |
| u_y | m/s    | the same, world y                                                  |
| rho | counts | the MQ-3's reading (mq3_adc): our odour concentration              |
| x   | m      | pose.x_m, world                                                    |
| y   | m      | pose.y_m, world                                                    |
| v_x | m/s    | v cos psi: v the robot's signed forward speed over the last step,  |
|     |        | (p_k - p_{k-1}) . (cos psi, sin psi) / dt; 0 on the first step     |
| v_y | m/s    | v sin psi                                                          |

C is what the expert's row asked for: psi_c the heading of its HeadingIntent, and v_c the
speed its rows cruise at (`motion.trace_cruise_mps`). Every 000 trace row drives at that
speed, turning on the spot first when the heading error is large; that on-the-spot speed
0 is the heading controller's doing, not the expert's choice of heading, and with v_c = 0
C would carry no heading at all (000: "angles should not matter if the corresponding speed
is zero"). The steps where declare or clear-path chose (a VelocityIntent) have no C: the
policy's row sits under those two rows, so it never has to imitate them.
"""

from __future__ import annotations

import math

import numpy as np

from osl_lite.perception.percept import Percept

STATE_NAMES: tuple[str, ...] = (
    "t_s",
    "ux_mps",
    "uy_mps",
    "rho_adc",
    "x_m",
    "y_m",
    "vx_mps",
    "vy_mps",
)
COMMAND_NAMES: tuple[str, ...] = ("vcx_mps", "vcy_mps")
STATE_SIZE = len(STATE_NAMES)
COMMAND_SIZE = len(COMMAND_NAMES)
T_DEFINITION = "algorithm running time: seconds since the first step after reset"


class StateFunction:
    """S of each step from its Percept; `reset()` with the controller (t and v restart)."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self._start_t_s: float | None = None
        self._last_t_s = 0.0
        self._last_xy_m: tuple[float, float] | None = None

    def update(self, percept: Percept) -> np.ndarray:
        """This step's S (float32, STATE_NAMES order)."""
        pose = percept.pose
        t_s = percept.t_s
        if self._start_t_s is None:
            self._start_t_s = t_s
        forward_mps = 0.0
        cos_yaw, sin_yaw = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
        if self._last_xy_m is not None and t_s > self._last_t_s:
            # v = (p_k - p_{k-1}) . (cos psi, sin psi) / dt
            dx_m = pose.x_m - self._last_xy_m[0]
            dy_m = pose.y_m - self._last_xy_m[1]
            forward_mps = (dx_m * cos_yaw + dy_m * sin_yaw) / (t_s - self._last_t_s)
        self._last_xy_m = (pose.x_m, pose.y_m)
        self._last_t_s = t_s
        air = percept.air_velocity_xy_mps
        ux_mps, uy_mps = (0.0, 0.0) if air is None else air
        # S = (t, u_x, u_y, rho, x, y, v cos psi, v sin psi)   (000 eqs. 2, 3)
        return np.array(
            (
                t_s - self._start_t_s,
                ux_mps,
                uy_mps,
                float(percept.mq3_adc),
                pose.x_m,
                pose.y_m,
                forward_mps * cos_yaw,
                forward_mps * sin_yaw,
            ),
            dtype=np.float32,
        )


def command_of(speed_mps: float, heading_rad: float) -> tuple[float, float]:
    """C = (v_c cos psi_c, v_c sin psi_c)   (000 eq. 2)."""
    return (speed_mps * math.cos(heading_rad), speed_mps * math.sin(heading_rad))
