"""Differential-drive robot: firmware limits, exact arcs, collisions, distance."""

import math

import pytest

from osl_lite.config import RobotLimits
from osl_lite.limits import apply_firmware_limits
from osl_lite.sim.arena import Arena, Box
from osl_lite.sim.robot import DiffDriveRobot, RobotParams, integrate_unicycle
from osl_lite.types import Command, Pose

ROOM = Arena(-5.0, 5.0, -5.0, 5.0, boxes=(Box(2.0, 3.0, -0.5, 0.5),))


def robot_at(pose: Pose) -> DiffDriveRobot:
    robot = DiffDriveRobot(RobotParams())
    robot.reset(pose)
    return robot


def test_command_beyond_the_limits_saturates_per_wheel():
    robot = robot_at(Pose(0.0, 0.0, 0.0))
    robot.step(Command(5.0, 9.0), 0.1, ROOM)
    v, w = robot.applied.linear_mps, robot.applied.angular_radps
    limits = RobotLimits()
    # v, w clamped to 0.26 / 1.82 first, then both scaled so |v| + |w| L/2 = max wheel speed
    assert abs(v) + abs(w) * limits.wheel_separation_m / 2 == pytest.approx(limits.max_wheel_mps)
    assert w / v == pytest.approx(1.82 / 0.26)
    assert robot.applied == apply_firmware_limits(Command(5.0, 9.0), limits)


def test_commands_are_quantised_toward_zero():
    robot = robot_at(Pose(0.0, 0.0, 0.0))
    for _ in range(10):
        robot.step(Command(0.0859, 0.005), 0.1, ROOM)  # -> 0.08 m/s, 0.00 rad/s
    assert robot.applied == Command(0.08, 0.0)
    assert robot.pose.x_m == pytest.approx(0.08, abs=1e-12)  # 0.08 m/s for 1 s
    assert robot.pose.y_m == 0.0 and robot.pose.yaw_rad == 0.0
    assert robot.distance_m == pytest.approx(0.08, abs=1e-12)


def test_arc_integration_is_exact():
    # a full circle of radius v / w = 0.2 m in 2 pi / w seconds, in 100 steps, returns home
    pose = Pose(1.0, -1.0, 0.3)
    w, v = 0.5, 0.1
    dt = 2 * math.pi / w / 100
    for _ in range(100):
        pose = integrate_unicycle(pose, v, w, dt)
    assert (pose.x_m, pose.y_m) == pytest.approx((1.0, -1.0), abs=1e-12)
    # a quarter turn from yaw 0 ends at (r, r)
    quarter = integrate_unicycle(Pose(0.0, 0.0, 0.0), v, w, math.pi / 2 / w)
    assert (quarter.x_m, quarter.y_m, quarter.yaw_rad) == pytest.approx((0.2, 0.2, math.pi / 2))


def test_no_motion_into_an_obstacle():
    # 0.23 m from the box face x = 2 with a 0.22 m radius: a 0.026 m step hits it
    robot = robot_at(Pose(1.77, 0.0, 0.0))
    collided = robot.step(Command(0.26, 0.0), 0.1, ROOM)
    assert collided and robot.collisions == 1
    assert robot.pose == Pose(1.77, 0.0, 0.0)
    assert robot.applied == Command(0.0, 0.0) and robot.distance_m == 0.0
    # turning on the spot near the box is fine
    assert not robot.step(Command(0.0, 1.0), 0.1, ROOM)
    assert robot.pose.yaw_rad == pytest.approx(0.1)


def test_no_motion_into_a_wall():
    robot = robot_at(Pose(0.0, 4.77, math.pi / 2))
    assert robot.step(Command(0.26, 0.0), 0.1, ROOM)
    assert robot.pose == Pose(0.0, 4.77, math.pi / 2)
    assert robot.applied == Command(0.0, 0.0) and robot.distance_m == 0.0


def test_a_push_at_an_angle_slides_along_the_wall():
    # 45 deg into the wall y = 5: the push across it is removed, the part along it kept
    robot = robot_at(Pose(0.0, 4.77, math.pi / 4))
    assert robot.step(Command(0.26, 0.0), 0.1, ROOM)
    along_m = 0.026 * math.cos(math.pi / 4)
    assert (robot.pose.x_m, robot.pose.y_m) == pytest.approx((along_m, 4.77), abs=1e-12)
    assert robot.pose.yaw_rad == pytest.approx(math.pi / 4)
    assert robot.distance_m == pytest.approx(along_m)
    assert robot.applied.linear_mps == pytest.approx(along_m / 0.1)


def test_a_turn_against_a_wall_still_turns():
    robot = robot_at(Pose(0.0, 4.77, math.pi / 2))
    assert robot.step(Command(0.2, 0.5), 0.1, ROOM)
    turned = apply_firmware_limits(Command(0.2, 0.5), RobotLimits()).angular_radps
    assert robot.applied.angular_radps == turned > 0.0
    assert robot.pose.yaw_rad == pytest.approx(math.pi / 2 + turned * 0.1)
    assert robot.pose.y_m == pytest.approx(4.77, abs=1e-12)  # no nearer the wall
    assert robot.collisions == 1


def test_in_a_corner_the_slide_is_refused_too():
    # pushed into the corner (5, 5) at 45 deg: sliding along either wall meets the other
    robot = robot_at(Pose(4.77, 4.77, math.pi / 4))
    assert robot.step(Command(0.26, 0.0), 0.1, ROOM)
    assert (robot.pose.x_m, robot.pose.y_m) == (4.77, 4.77)


def test_the_slide_follows_a_rotated_wall():
    # a room tilted 20 deg: pushed 30 deg into its upper wall, the robot keeps its
    # distance from that wall and moves along it by |d| cos 30 deg
    from osl_lite.geometry import Polygon

    tilt = math.radians(20.0)
    c, s = math.cos(tilt), math.sin(tilt)
    corners = ((-5.0, -2.0), (5.0, -2.0), (5.0, 2.0), (-5.0, 2.0))
    room = Arena.from_polygons(Polygon(tuple((c * x - s * y, s * x + c * y) for x, y in corners)))
    start = (-s * 1.77, c * 1.77)  # 0.23 m below the upper wall, on the room's centre line
    robot = robot_at(Pose(*start, tilt + math.radians(30.0)))
    assert robot.step(Command(0.26, 0.0), 0.1, room)
    dx, dy = robot.pose.x_m - start[0], robot.pose.y_m - start[1]
    assert dx * c + dy * s == pytest.approx(0.026 * math.cos(math.radians(30.0)), abs=1e-12)
    assert -dx * s + dy * c == pytest.approx(0.0, abs=1e-12)


def test_non_finite_command_stops():
    robot = robot_at(Pose(0.0, 0.0, 0.0))
    robot.step(Command(math.nan, math.inf), 0.1, ROOM)
    assert robot.pose == Pose(0.0, 0.0, 0.0) and robot.applied == Command(0.0, 0.0)
