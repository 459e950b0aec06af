"""Sensor models: MQ-3 gas sensor, WindSonic anemometer, LDS-02 laser, camera detector oracle.

Each model turns ground truth into what the real driver delivers, in the real units and
conventions (types.py), at the sensor's own rate. All noise comes from the rng passed in.
One module per sensor (mq3, windsonic, laser, camera); what they share is in shared.py.
SensorParams gathers the four models' settings (a scenario's `sensors`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from osl_lite.sim.sensors.camera import (
    CAMERA_MODES,
    CameraOracle,
    CameraParams,
    focal_length_px,
    true_plume_box,
)
from osl_lite.sim.sensors.laser import Laser, LaserParams
from osl_lite.sim.sensors.mq3 import (
    Mq3Params,
    Mq3Sensor,
    clean_air_adc_counts,
    ideal_adc_counts,
    ratio_from_concentration,
)
from osl_lite.sim.sensors.shared import RateSchedule, body_to_world
from osl_lite.sim.sensors.windsonic import WindSonic, WindSonicParams

__all__ = [
    "CAMERA_MODES",
    "CameraOracle",
    "CameraParams",
    "Laser",
    "LaserParams",
    "Mq3Params",
    "Mq3Sensor",
    "RateSchedule",
    "SensorParams",
    "WindSonic",
    "WindSonicParams",
    "body_to_world",
    "clean_air_adc_counts",
    "focal_length_px",
    "ideal_adc_counts",
    "ratio_from_concentration",
    "true_plume_box",
]


@dataclass(frozen=True)
class SensorParams:
    """All sensor models of the robot."""

    mq3: Mq3Params = field(default_factory=Mq3Params)
    anemometer: WindSonicParams = field(default_factory=WindSonicParams)
    laser: LaserParams = field(default_factory=LaserParams)
    camera: CameraParams = field(default_factory=CameraParams)
