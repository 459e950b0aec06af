"""A Gymnasium environment over the simulator (the optional `gym` extra).

    import gymnasium as gym
    import osl_lite.gym  # registers the ids below
    env = gym.make("osl-lite/fusion-turbulent-v1")
    observation, info = env.reset(seed=0)
    observation, reward, terminated, truncated, info = env.step(env.action_space.sample())

One id per scenario, under the scenario's own versioned name (`osl-lite/` + scenario id,
`osl-lite scenarios` lists them), so a result labelled with an id always means the same
setup. The dynamics, sensors and episode end are the simulator's own (sim/env.py): this
module only turns its SensorFrame into arrays and a velocity into a Command.

Observation (a Dict; every sensor at its own rate, so each holds its latest output and a
`*_age_s`, the seconds since that output: 0 on the step it arrived):

| key | shape | content |
|---|---|---|
| pose | (3,) | x [m], y [m], yaw [rad]: the true pose (the lab's localisation), within the walls |
| mq3_adc | (1,) | MQ-3 reading, 10-bit counts 0..1023 |
| wind | (3,) | speed [m/s, 0..60], FROM direction in the body frame [deg, clockwise from the front] or -1 when the WindSonic leaves it blank, age [s] |
| laser | (n_beams,) | ranges [m], beam i at i x 360 / n_beams deg CCW from the front; range_max_m = no return |
| laser_age_s | (1,) | age of the scan [s] |
| plume_box | (4,) | the camera's latest box: centre x [px], width [px], image width [px], age [s]; zeros when none has been seen |

An age is NEVER_S (10^6 s) before a sensor's first output.

Action: Box [linear m/s, angular rad/s] within the robot's limits (0.26 m/s, 1.82 rad/s);
the simulator applies the OpenCR firmware's quantisation and wheel saturation to it, as the
robot does. Reward: 1 on the step the source is found, 0 otherwise (the trial runner's
outcome; `info["outcome"]` names it: found, collision, timeout). `terminated` at found or
collision, `truncated` at the time limit.

`reset(seed=..., options={"start_index": i})` starts from start pose i; without it the
start is drawn from the seeded generator. Two resets with the same seed give the same
episode, as `gymnasium.utils.env_checker.check_env` checks.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces

from osl_lite.angles import wrap_pi
from osl_lite.config import RobotLimits
from osl_lite.sim.env import OslEnv
from osl_lite.sim.scenarios import SCENARIOS, Scenario, get_scenario
from osl_lite.types import Command, SensorFrame

ID_PREFIX = "osl-lite/"
NO_DIRECTION_DEG = -1.0  # the WindSonic's blank direction (speed below 0.05 m/s)
NEVER_S = 1e6  # the age of a sensor output that has not come yet [s]
WINDSONIC_MAX_MPS = 60.0  # the WindSonic's range [m/s]


class OslGymEnv(gymnasium.Env):
    """The simulator in one scenario, with the module docstring's spaces."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, scenario_id: str) -> None:
        self.scenario: Scenario = get_scenario(scenario_id)
        self._sim = OslEnv(self.scenario)
        limits = RobotLimits()
        n_beams = self.scenario.sensors.laser.n_beams
        width = float(self.scenario.sensors.camera.image_width_px)
        self.action_space = spaces.Box(
            low=np.array([-limits.max_linear_mps, -limits.max_angular_radps], np.float32),
            high=np.array([limits.max_linear_mps, limits.max_angular_radps], np.float32),
            dtype=np.float32,
        )
        arena = self.scenario.arena
        range_max_m = self.scenario.sensors.laser.range_max_m
        self._range_max_m = range_max_m
        self.observation_space = spaces.Dict(
            {
                "pose": spaces.Box(
                    np.array([arena.x_min_m, arena.y_min_m, -math.pi]),
                    np.array([arena.x_max_m, arena.y_max_m, math.pi]),
                    dtype=np.float64,
                ),
                "mq3_adc": spaces.Box(0.0, 1023.0, (1,), np.float64),
                "wind": spaces.Box(
                    np.array([0.0, NO_DIRECTION_DEG, 0.0]),
                    np.array([WINDSONIC_MAX_MPS, 359.0, NEVER_S]),
                    dtype=np.float64,
                ),
                "laser": spaces.Box(0.0, range_max_m, (n_beams,), np.float64),
                "laser_age_s": spaces.Box(0.0, NEVER_S, (1,), np.float64),
                "plume_box": spaces.Box(
                    np.zeros(4), np.array([width, width, width, NEVER_S]), dtype=np.float64
                ),
            }
        )
        self._wind = np.array([0.0, NO_DIRECTION_DEG, NEVER_S])
        self._laser = np.full(n_beams, self._range_max_m)
        self._laser_t_s = -math.inf
        self._box = np.array([0.0, 0.0, 0.0, NEVER_S])
        self._wind_t_s = -math.inf
        self._box_t_s = -math.inf

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        starts = len(self.scenario.starts)
        if options is not None and not isinstance(options, dict):
            raise ValueError(
                f"options must be a dict such as {{'start_index': 0}}, got {type(options).__name__}"
            )
        start = (options or {}).get("start_index")
        if start is None:
            start = int(self.np_random.integers(starts))
        if not (isinstance(start, int) and 0 <= start < starts):
            raise ValueError(f"options['start_index'] must be an integer in 0..{starts - 1}")
        # the simulator's own generator, seeded from the environment's
        sim_seed = int(self.np_random.integers(2**63 - 1))
        self._wind = np.array([0.0, NO_DIRECTION_DEG, NEVER_S])
        self._laser = np.full(self._laser.shape, self._range_max_m)
        self._laser_t_s = self._wind_t_s = self._box_t_s = -math.inf
        self._box = np.array([0.0, 0.0, 0.0, NEVER_S])
        frame = self._sim.reset(seed=sim_seed, start_index=start)
        return self._observation(frame), {"start_index": start, "outcome": None}

    def step(
        self, action: np.ndarray
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        try:
            linear, angular = (float(v) for v in np.asarray(action, dtype=np.float64).reshape(2))
        except (TypeError, ValueError):
            raise ValueError(
                f"an action is (linear m/s, angular rad/s), two numbers; got {action!r}"
            ) from None
        result = self._sim.step(Command(linear, angular))
        reward = 1.0 if result.outcome == "found" else 0.0
        info = dict(result.info, outcome=result.outcome)
        return (
            self._observation(result.frame),
            reward,
            result.terminated,
            result.truncated,
            info,
        )

    def _observation(self, frame: SensorFrame) -> dict[str, np.ndarray]:
        t_s = frame.t_s
        if frame.wind is not None:
            direction = frame.wind.from_body_deg
            self._wind[:2] = (
                min(frame.wind.speed_mps, WINDSONIC_MAX_MPS),
                NO_DIRECTION_DEG if direction is None else float(direction),
            )
            self._wind_t_s = t_s
        if frame.laser is not None:
            ranges = np.asarray(frame.laser.ranges_m, dtype=np.float64)
            self._laser = np.where(np.isnan(ranges), self._range_max_m, ranges)
            self._laser_t_s = t_s
        if frame.vision is not None and frame.vision.box is not None:
            box = frame.vision.box
            self._box[:3] = (box.x_centre_px, box.width_px, box.image_width_px)
            self._box_t_s = frame.vision.t_s
        pose = frame.pose
        return {
            "pose": np.array([pose.x_m, pose.y_m, wrap_pi(pose.yaw_rad)]),
            "mq3_adc": np.array([float(frame.mq3_adc)]),
            "wind": np.array([self._wind[0], self._wind[1], _age(t_s, self._wind_t_s)]),
            "laser": self._laser.copy(),
            "laser_age_s": np.array([_age(t_s, self._laser_t_s)]),
            "plume_box": np.array([*self._box[:3], _age(t_s, self._box_t_s)]),
        }


def _age(now_s: float, then_s: float) -> float:
    return NEVER_S if then_s == -math.inf else min(NEVER_S, max(0.0, now_s - then_s))


def register_all() -> tuple[str, ...]:
    """Register one id per scenario (idempotent); the ids."""
    ids = []
    for scenario_id, scenario in SCENARIOS.items():
        env_id = ID_PREFIX + scenario_id
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point=OslGymEnv,
                kwargs={"scenario_id": scenario_id},
                max_episode_steps=math.ceil(scenario.time_limit_s / scenario.control_period_s),
            )
        ids.append(env_id)
    return tuple(ids)


ENV_IDS = register_all()
