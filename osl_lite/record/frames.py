"""A SensorFrame as a JSON message and back, exactly: what replay feeds the controller.

Floats are written by `json` as the shortest text that reads back to the same double, so
a frame read back is the frame recorded, bit for bit. Laser ranges keep their dtype
(`ranges_dtype`, the LDS-02 driver's float32 or the simulator's float64); NaN (no return)
is written as null, as JSON has no NaN. Fields are the SensorFrame's (types.py), nested:

    {"t_s", "pose": {"x_m", "y_m", "yaw_rad"}, "mq3_adc",
     "wind": {"speed_mps", "from_body_deg"} | null,
     "laser": {"ranges_m": [...], "ranges_dtype", "angle_min_rad", "angle_increment_rad",
               "range_min_m", "range_max_m"} | null,
     "vision": {"t_s", "box": {"x_centre_px", "width_px", "image_width_px"} | null} | null}

`frame_schema()` is its JSON Schema (the MCAP channel's).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from osl_lite.types import LaserScan, PlumeBox, Pose, SensorFrame, VisionSample, WindSample

FRAME_SCHEMA_NAME = "osl.SensorFrame"


def frame_to_json(frame: SensorFrame) -> dict[str, Any]:
    """The frame as a JSON-ready dict (module docstring)."""
    pose = frame.pose
    wind = frame.wind
    laser = frame.laser
    vision = frame.vision
    return {
        "t_s": float(frame.t_s),
        "pose": {"x_m": float(pose.x_m), "y_m": float(pose.y_m), "yaw_rad": float(pose.yaw_rad)},
        "mq3_adc": int(frame.mq3_adc),
        "wind": None
        if wind is None
        else {"speed_mps": float(wind.speed_mps), "from_body_deg": wind.from_body_deg},
        "laser": None if laser is None else _laser_json(laser),
        "vision": None
        if vision is None
        else {
            "t_s": float(vision.t_s),
            "box": None if vision.box is None else _box_json(vision.box),
        },
    }


def _laser_json(laser: LaserScan) -> dict[str, Any]:
    ranges = np.asarray(laser.ranges_m)
    return {
        "ranges_m": [None if math.isnan(r) else r for r in ranges.tolist()],
        "ranges_dtype": str(ranges.dtype),
        "angle_min_rad": float(laser.angle_min_rad),
        "angle_increment_rad": float(laser.angle_increment_rad),
        "range_min_m": float(laser.range_min_m),
        "range_max_m": float(laser.range_max_m),
    }


def _box_json(box: PlumeBox) -> dict[str, Any]:
    return {
        "x_centre_px": float(box.x_centre_px),
        "width_px": float(box.width_px),
        "image_width_px": int(box.image_width_px),
    }


def frame_from_json(data: dict[str, Any]) -> SensorFrame:
    """The SensorFrame a `frame_to_json` dict was made from; KeyError / TypeError /
    ValueError for a dict that is not one."""
    pose = data["pose"]
    wind = data["wind"]
    laser = data["laser"]
    vision = data["vision"]
    return SensorFrame(
        t_s=float(data["t_s"]),
        pose=Pose(float(pose["x_m"]), float(pose["y_m"]), float(pose["yaw_rad"])),
        mq3_adc=int(data["mq3_adc"]),
        wind=None
        if wind is None
        else WindSample(float(wind["speed_mps"]), _optional_int(wind["from_body_deg"])),
        laser=None if laser is None else _laser_from(laser),
        vision=None if vision is None else _vision_from(vision),
    )


def _optional_int(value: Any) -> int | None:
    return None if value is None else int(value)


def _laser_from(data: dict[str, Any]) -> LaserScan:
    ranges = np.array(
        [math.nan if r is None else r for r in data["ranges_m"]],
        dtype=np.dtype(data["ranges_dtype"]),
    )
    return LaserScan(
        ranges,
        float(data["angle_min_rad"]),
        float(data["angle_increment_rad"]),
        float(data["range_min_m"]),
        float(data["range_max_m"]),
    )


def _vision_from(data: dict[str, Any]) -> VisionSample:
    box = data["box"]
    return VisionSample(
        float(data["t_s"]),
        None
        if box is None
        else PlumeBox(
            float(box["x_centre_px"]), float(box["width_px"]), int(box["image_width_px"])
        ),
    )


def _nullable(kind: str | list[str], properties: dict[str, Any] | None = None) -> dict[str, Any]:
    kinds = [kind] if isinstance(kind, str) else list(kind)
    schema: dict[str, Any] = {"type": [*kinds, "null"]}
    if properties is not None:
        schema["properties"] = properties
    return schema


def frame_schema() -> dict[str, Any]:
    """The JSON Schema of a frame message."""
    number = {"type": "number"}
    return {
        "title": FRAME_SCHEMA_NAME,
        "type": "object",
        "properties": {
            "t_s": number,
            "pose": {
                "type": "object",
                "properties": {"x_m": number, "y_m": number, "yaw_rad": number},
            },
            "mq3_adc": {"type": "integer"},
            "wind": _nullable(
                "object", {"speed_mps": number, "from_body_deg": _nullable("integer")}
            ),
            "laser": _nullable(
                "object",
                {
                    "ranges_m": {"type": "array", "items": _nullable("number")},
                    "ranges_dtype": {"type": "string"},
                    "angle_min_rad": number,
                    "angle_increment_rad": number,
                    "range_min_m": number,
                    "range_max_m": number,
                },
            ),
            "vision": _nullable(
                "object",
                {
                    "t_s": number,
                    "box": _nullable(
                        "object",
                        {
                            "x_centre_px": number,
                            "width_px": number,
                            "image_width_px": {"type": "integer"},
                        },
                    ),
                },
            ),
        },
    }
