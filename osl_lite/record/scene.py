"""The arena as a Foxglove 3D scene (SceneUpdate): walls, obstacles, fans, the source.

Everything is drawn in the `world` frame from outlines: `outlines(arena)` is the one
function that knows the arena's shape (the walls' rectangle, then each box's), so an
arena of polygons needs only that function changed. The trajectory so far is its own
entity, `trajectory`, on its own topic (it changes; the arena does not).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from foxglove.messages import (
    Color,
    CylinderPrimitive,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    Timestamp,
    Vector3,
)

WORLD = "world"
WALL_COLOUR = Color(r=0.85, g=0.85, b=0.85, a=1.0)
BOX_COLOUR = Color(r=0.55, g=0.45, b=0.35, a=1.0)
FAN_COLOUR = Color(r=0.3, g=0.6, b=1.0, a=0.8)
SOURCE_COLOUR = Color(r=1.0, g=0.3, b=0.2, a=0.35)
TRUE_SOURCE_COLOUR = Color(r=1.0, g=0.1, b=0.1, a=1.0)
TRAJECTORY_COLOUR = Color(r=0.2, g=0.9, b=0.3, a=1.0)
_LINE_THICKNESS_M = 0.02

Outline = list[tuple[float, float]]  # a closed loop of (x, y) corners [m], world frame


def outlines(arena: Any) -> list[Outline]:
    """The walls' outline, then each obstacle's: what `scene_update` draws. `arena` is
    anything with `wall_polygon()` and `obstacle_polygons()` (a simulator arena of either
    kind, a robot's site)."""
    return [list(p.vertices_m) for p in (arena.wall_polygon(), *arena.obstacle_polygons())]


def timestamp(t_s: float) -> Timestamp:
    """Search time [s] as a Foxglove Timestamp (search time 0 is the epoch)."""
    ns = max(0, round(t_s * 1e9))
    return Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)


def _loop(points: Outline, colour: Color) -> LinePrimitive:
    return LinePrimitive(
        type=LinePrimitiveLineType.LineLoop,
        thickness=_LINE_THICKNESS_M,
        points=[Point3(x=x, y=y, z=0.0) for x, y in points],
        color=colour,
    )


def _yaw_pose(x_m: float, y_m: float, z_m: float, yaw_rad: float = 0.0) -> Pose:
    return Pose(
        position=Vector3(x=x_m, y=y_m, z=z_m),
        orientation=Quaternion(z=math.sin(yaw_rad / 2), w=math.cos(yaw_rad / 2)),
    )


def _disc(x_m: float, y_m: float, radius_m: float, height_m: float, colour: Color):
    return CylinderPrimitive(
        pose=_yaw_pose(x_m, y_m, height_m / 2),
        size=Vector3(x=2 * radius_m, y=2 * radius_m, z=height_m),
        bottom_scale=1.0,
        top_scale=1.0,
        color=colour,
    )


def _entity(entity_id: str, t_s: float, **primitives: Any) -> SceneEntity:
    return SceneEntity(timestamp=timestamp(t_s), frame_id=WORLD, id=entity_id, **primitives)


def scene_update(
    arena: Any,
    fans: Sequence[Any],
    source_xy_m: tuple[float, float],
    success_radius_m: float,
    t_s: float = 0.0,
) -> SceneUpdate:
    """The arena's outlines, the fans (a disc of their diameter and a line along their
    jet) and the declared source with its success radius."""
    loops = outlines(arena)
    entities = [
        _entity("walls", t_s, lines=[_loop(loops[0], WALL_COLOUR)]),
        _entity("obstacles", t_s, lines=[_loop(loop, BOX_COLOUR) for loop in loops[1:]]),
        _entity(
            "source",
            t_s,
            cylinders=[_disc(*source_xy_m, success_radius_m, 0.01, SOURCE_COLOUR)],
        ),
    ]
    for i, fan in enumerate(fans):
        radius_m = fan.diameter_m / 2
        jet = [
            Point3(x=fan.x_m, y=fan.y_m, z=0.05),
            Point3(
                x=fan.x_m + 0.6 * math.cos(fan.heading_rad),
                y=fan.y_m + 0.6 * math.sin(fan.heading_rad),
                z=0.05,
            ),
        ]
        entities.append(
            _entity(
                f"fan{i}",
                t_s,
                cylinders=[_disc(fan.x_m, fan.y_m, radius_m, 0.05, FAN_COLOUR)],
                lines=[LinePrimitive(thickness=0.03, points=jet, color=FAN_COLOUR)],
            )
        )
    return SceneUpdate(entities=entities)


def true_source_update(source_xy_m: tuple[float, float], t_s: float = 0.0) -> SceneUpdate:
    """The simulator's true source, a small red column."""
    x_m, y_m = source_xy_m
    return SceneUpdate(
        entities=[
            _entity("true_source", t_s, cylinders=[_disc(x_m, y_m, 0.05, 0.3, TRUE_SOURCE_COLOUR)])
        ]
    )


def trajectory_update(points: Outline, t_s: float) -> SceneUpdate:
    """The path so far, one line strip."""
    line = LinePrimitive(
        type=LinePrimitiveLineType.LineStrip,
        thickness=_LINE_THICKNESS_M,
        points=[Point3(x=x, y=y, z=0.0) for x, y in points],
        color=TRAJECTORY_COLOUR,
    )
    return SceneUpdate(entities=[_entity("trajectory", t_s, lines=[line])])
