"""The simulator environment: the contract `reset(seed) -> SensorFrame`, `step(command)`.

One `OslEnv` runs one scenario. `reset(seed, start_index)` creates the only random
generator (`numpy.random.default_rng(seed)`), rebuilds every piece of state, develops
the plume for `plume.spinup_s` and places the robot at the chosen start; the same seed
and start always give a bit-identical episode for the same command sequence.

`step(command)` advances one control period:

1. the robot applies the firmware limits to the command and moves (or collides);
2. the wind meander and the plume advance in sub-steps of `plume.dt_s`;
3. the clock advances: t = k x control_period_s (k steps since reset, no float drift);
4. the sensors sample the new state, each at its own rate.

Observation (SensorFrame, types.py):

| field | content | rate |
|---|---|---|
| t_s | simulated time since reset [s] | every step |
| pose | TRUE pose: the simulated localisation is perfect | every step |
| mq3_adc | MQ-3 10-bit reading, 0..1023 | every step |
| wind | WindSample (speed, FROM direction in the body frame) or None | 4 Hz |
| laser | LaserScan, 360 beams, NaN = no return, or None | 5 Hz |
| vision | VisionSample (capture time, box or None) or None | 1 Hz, 0.3 s late |

Modelling notes: the robot is transparent to the air and the plume (it neither blocks
nor stirs them); the anemometer reads the wind relative to the moving robot; the MQ-3
starts settled at the static value of the concentration at the start pose.

Episode end: "found" (terminated) when the robot centre is within success_radius_m of
the source; "collision" (terminated) when a move collided and collision_ends_trial;
"timeout" (truncated) at time_limit_s. Stepping after the end raises RuntimeError.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from osl_lite.sim.plume import PuffPlume
from osl_lite.sim.robot import DiffDriveRobot
from osl_lite.sim.scenarios import Scenario, make_wind
from osl_lite.sim.sensors import CameraOracle, Laser, Mq3Sensor, WindSonic
from osl_lite.types import Command, SensorFrame

OUTCOMES = ("found", "timeout", "collision")  # permanent outcome names


@dataclass(frozen=True)
class StepResult:
    """What one step returns; `outcome` is None while the episode runs."""

    frame: SensorFrame
    terminated: bool
    truncated: bool
    outcome: str | None
    info: dict[str, Any] = field(default_factory=dict)


class OslEnv:
    """The simulated robot in one scenario. Call `reset` before `step`."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.control_period_s = scenario.control_period_s
        self.arena = scenario.arena
        self.wind = make_wind(scenario)
        self.plume = PuffPlume(scenario.plume)
        self.robot = DiffDriveRobot(scenario.robot)
        sensors = scenario.sensors
        self.mq3 = Mq3Sensor(sensors.mq3)
        self.anemometer = WindSonic(sensors.anemometer)
        self.laser = Laser(sensors.laser)
        if sensors.camera.mode == "oracle":
            self.camera = CameraOracle(sensors.camera)
        else:  # OpenCV and onnxruntime are imported only for a rendered camera
            from osl_lite.sim.camera_render import rendered_camera

            self.camera = rendered_camera(scenario, self.plume)
        # plume sub-steps per control period: the largest dt <= plume.dt_s that divides it
        self._substeps = max(1, math.ceil(self.control_period_s / scenario.plume.dt_s - 1e-9))
        self._sub_dt_s = self.control_period_s / self._substeps
        self._rng: np.random.Generator | None = None
        self._k = 0
        self._done = True
        self._last_collided = False

    # ----------------------------------------------------------------- contract
    def reset(self, seed: int, start_index: int = 0) -> SensorFrame:
        """Start a new episode from start pose `start_index`, all randomness from `seed`."""
        starts = self.scenario.starts
        if not 0 <= start_index < len(starts):
            raise IndexError(f"start_index must be in 0..{len(starts) - 1}, got {start_index}")
        self._rng = rng = np.random.default_rng(seed)
        self.wind.reset(rng)
        self.plume.reset()
        self.plume.spin_up(self.wind, self.arena, rng)
        self.robot.reset(starts[start_index])
        self._pre_roll()
        self.anemometer.reset()
        self.laser.reset()
        self.camera.reset()
        self._k = 0
        self._done = False
        self._last_collided = False
        return self._observe(0.0)

    def step(self, command: Command) -> StepResult:
        """Advance one control period with `command` (limited as the firmware does)."""
        if self._rng is None or self._done:
            raise RuntimeError("call reset() before step(), and again after an episode ends")
        rng = self._rng
        sc = self.scenario
        collided = self.robot.step(command, self.control_period_s, self.arena)
        self._last_collided = collided
        for _ in range(self._substeps):
            self.wind.step(self._sub_dt_s, rng)
            self.plume.step(self._sub_dt_s, self.wind, self.arena, rng)
        self._k += 1
        t_s = self._k * self.control_period_s
        frame = self._observe(self.control_period_s)

        distance = self._distance_to_source_m()
        outcome = None
        terminated = truncated = False
        if distance <= sc.success_radius_m:
            outcome, terminated = "found", True
        elif collided and sc.collision_ends_trial:
            outcome, terminated = "collision", True
        elif t_s >= sc.time_limit_s - 1e-9:
            outcome, truncated = "timeout", True
        self._done = terminated or truncated
        info = {
            "collided": collided,
            "distance_to_source_m": distance,
            "n_puffs": self.plume.n_puffs,
        }
        return StepResult(frame, terminated, truncated, outcome, info)

    # ----------------------------------------------------------------- ground truth
    def truth(self) -> dict[str, float]:
        """Ground truth at the robot (for logs and metrics; never for the controller)."""
        pose = self.robot.pose
        ux, uy = self.wind.velocity_at(pose.x_m, pose.y_m)
        return {
            "t_s": self._k * self.control_period_s,
            "x_m": pose.x_m,
            "y_m": pose.y_m,
            "yaw_rad": pose.yaw_rad,
            "concentration_mg_per_m3": self._inlet_concentration(),
            "wind_ux_mps": ux,
            "wind_uy_mps": uy,
            "mq3_conductance": self.mq3.conductance,
            "distance_to_source_m": self._distance_to_source_m(),
            "collisions": self.robot.collisions,
            "distance_m": self.robot.distance_m,
            "n_puffs": self.plume.n_puffs,
        }

    # ----------------------------------------------------------------- internals
    def _pre_roll(self) -> None:
        """The MQ-3's state at t = 0.

        With no pre-roll (the -v1 scenarios) it starts settled at the concentration of the
        first instant. With `mq3_preroll_s` > 0 it starts in clean air and integrates the
        plume at the start pose for that long, the robot parked, as a real sensor warms up
        and breathes the room before a run starts; the plume and wind run on meanwhile.
        """
        preroll_s = self.scenario.mq3_preroll_s
        if preroll_s <= 0.0:
            self.mq3.reset(self._inlet_concentration())
            return
        rng = self._rng
        assert rng is not None
        self.mq3.reset(0.0)
        for _ in range(round(preroll_s / self.control_period_s)):
            for _ in range(self._substeps):
                self.wind.step(self._sub_dt_s, rng)
                self.plume.step(self._sub_dt_s, self.wind, self.arena, rng)
            self.mq3.update(self._inlet_concentration(), self.control_period_s)

    def _inlet_concentration(self) -> float:
        pose = self.robot.pose
        return self.plume.concentration_mg_per_m3(
            pose.x_m, pose.y_m, self.scenario.sensors.mq3.inlet_height_m
        )

    def _distance_to_source_m(self) -> float:
        pose = self.robot.pose
        sx, sy = self.scenario.source_xy_m
        return math.hypot(pose.x_m - sx, pose.y_m - sy)

    def _observe(self, dt_s: float) -> SensorFrame:
        """Sample every sensor due at the current time; dt_s = time since the last sample."""
        rng = self._rng
        assert rng is not None
        t_s = self._k * self.control_period_s
        pose = self.robot.pose
        concentration = self._inlet_concentration()
        if dt_s > 0.0:
            adc = self.mq3.step(concentration, dt_s, rng)
        else:
            adc = self.mq3.read(0.0, rng)
        wind = None
        if self.anemometer.schedule.due(t_s):
            ux, uy = self.wind.velocity_at(pose.x_m, pose.y_m)
            vx, vy = self.robot.velocity_world_mps()
            wind = self.anemometer.measure(ux, uy, vx, vy, pose.yaw_rad, rng)
        laser = self.laser.scan(pose, self.arena, rng) if self.laser.schedule.due(t_s) else None
        vision = self.camera.update(t_s, pose, self.scenario.source_xy_m, self.arena, rng)
        return SensorFrame(t_s=t_s, pose=pose, mq3_adc=adc, wind=wind, laser=laser, vision=vision)
