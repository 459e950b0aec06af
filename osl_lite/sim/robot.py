"""The Waffle Pi as a differential-drive disc that obeys the OpenCR firmware's limits.

Each step the command goes through `apply_firmware_limits` (quantise to 0.01 toward zero,
clamp v and omega, saturate each wheel) exactly as the firmware would, then the unicycle
is integrated exactly over the step (a circular arc for constant v, omega):

    omega != 0:  x' = x + v/omega (sin(yaw + omega dt) - sin yaw)
                 y' = y - v/omega (cos(yaw + omega dt) - cos yaw)
    omega == 0:  x' = x + v dt cos yaw,  y' = y + v dt sin yaw
    yaw' = wrap(yaw + omega dt)

Collision model [G]: the footprint is a disc of the firmware's robot radius. If the new
pose would collide, the step reports `collided` and the robot slides: the part of the
step's displacement that pushes into the nearest surface (along its normal n, pointing from
the surface to the centre) is removed, d' = d - min(0, d . n) n, and the rest is kept if
that pose is free; else only the turn is kept (a disc turning on the spot touches nothing
new). A scenario whose trials end at a collision (every one but the lab's -v3) never sees
the slide; a robot that bumps in the lab's arena slides along the wall, as the lab's robots
are seen to, instead of sticking to it. The firmware applies no acceleration limit by
default (profile_acceleration = 0, reference 6.1), so neither do we.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from osl_lite.angles import wrap_pi
from osl_lite.config import RobotLimits
from osl_lite.limits import apply_firmware_limits
from osl_lite.params import Params, param
from osl_lite.robot_geometry import DISC_RADIUS_M
from osl_lite.sim.arena import Arena
from osl_lite.types import Command, Pose


@dataclass(frozen=True)
class RobotParams(Params):
    radius_m: float = param(DISC_RADIUS_M, "m", 0.01, 2.0, "[V] OpenCR waffle_info robot radius")
    limits: RobotLimits = field(default_factory=RobotLimits)


def integrate_unicycle(pose: Pose, linear_mps: float, angular_radps: float, dt_s: float) -> Pose:
    """Exact arc integration of constant (v, omega) over dt_s."""
    yaw = pose.yaw_rad
    turn = angular_radps * dt_s
    if abs(turn) < 1e-12:
        # straight line
        return Pose(
            pose.x_m + linear_mps * dt_s * math.cos(yaw),
            pose.y_m + linear_mps * dt_s * math.sin(yaw),
            yaw,
        )
    radius = linear_mps / angular_radps
    # x' = x + v/w (sin(yaw + w dt) - sin yaw);  y' = y - v/w (cos(yaw + w dt) - cos yaw)
    return Pose(
        pose.x_m + radius * (math.sin(yaw + turn) - math.sin(yaw)),
        pose.y_m - radius * (math.cos(yaw + turn) - math.cos(yaw)),
        wrap_pi(yaw + turn),
    )


SLIDE_MIN_M = 1e-9  # a slide shorter than this is a head-on push: no motion [m]


def surface_normal(arena: Arena, x_m: float, y_m: float) -> tuple[float, float]:
    """Unit normal of the wall or obstacle edge nearest (x, y), pointing toward (x, y)."""
    edges = np.concatenate([p.edges for p in (arena.wall_polygon(), *arena.obstacle_polygons())])
    x0, y0, x1, y1 = edges.T
    ex, ey = x1 - x0, y1 - y0
    # the nearest point of each edge: t = clip((p - a) . e / |e|^2, 0, 1)
    t = np.clip(((x_m - x0) * ex + (y_m - y0) * ey) / np.maximum(ex * ex + ey * ey, 1e-18), 0, 1)
    px, py = x_m - (x0 + t * ex), y_m - (y0 + t * ey)
    k = int(np.argmin(px * px + py * py))
    length_m = math.hypot(px[k], py[k])
    if length_m == 0.0:  # on the edge itself: its left normal (edges run counter-clockwise)
        length_m = math.hypot(ex[k], ey[k])
        return -ey[k] / length_m, ex[k] / length_m
    return px[k] / length_m, py[k] / length_m


class DiffDriveRobot:
    """Robot state: true pose, applied command, distance travelled [m], collision count."""

    def __init__(self, params: RobotParams) -> None:
        self.params = params
        self.pose = Pose(0.0, 0.0, 0.0)
        self.applied = Command(0.0, 0.0)
        self.distance_m = 0.0
        self.collisions = 0

    def reset(self, pose: Pose) -> None:
        self.pose = Pose(float(pose.x_m), float(pose.y_m), wrap_pi(float(pose.yaw_rad)))
        self.applied = Command(0.0, 0.0)
        self.distance_m = 0.0
        self.collisions = 0

    def step(self, command: Command, dt_s: float, arena: Arena) -> bool:
        """Apply the firmware limits and move for dt_s; returns True if the move collided."""
        applied = apply_firmware_limits(command, self.params.limits)
        new_pose = integrate_unicycle(self.pose, applied.linear_mps, applied.angular_radps, dt_s)
        radius_m = self.params.radius_m
        if arena.disc_collides(new_pose.x_m, new_pose.y_m, radius_m):
            self.collisions += 1
            dx_m, dy_m = new_pose.x_m - self.pose.x_m, new_pose.y_m - self.pose.y_m
            nx, ny = surface_normal(arena, self.pose.x_m, self.pose.y_m)
            push_m = min(0.0, dx_m * nx + dy_m * ny)  # d . n, into the surface only
            dx_m, dy_m = dx_m - push_m * nx, dy_m - push_m * ny  # d' = d - min(0, d . n) n
            slid = Pose(self.pose.x_m + dx_m, self.pose.y_m + dy_m, new_pose.yaw_rad)
            if math.hypot(dx_m, dy_m) < SLIDE_MIN_M or arena.disc_collides(
                slid.x_m, slid.y_m, radius_m
            ):
                slid = Pose(self.pose.x_m, self.pose.y_m, new_pose.yaw_rad)
            moved_m = math.hypot(slid.x_m - self.pose.x_m, slid.y_m - self.pose.y_m)
            self.distance_m += moved_m
            self.pose = slid
            speed_mps = math.copysign(moved_m / dt_s, applied.linear_mps) if dt_s > 0 else 0.0
            self.applied = Command(speed_mps, applied.angular_radps)
            return True
        # arc length |v| dt (exact for the arc, unlike the chord)
        self.distance_m += abs(applied.linear_mps) * dt_s
        self.pose = new_pose
        self.applied = applied
        return False

    def velocity_world_mps(self) -> tuple[float, float]:
        """Current ground velocity (vx, vy) [m/s] of the robot centre in the world frame."""
        v = self.applied.linear_mps
        return v * math.cos(self.pose.yaw_rad), v * math.sin(self.pose.yaw_rad)
