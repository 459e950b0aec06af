"""The environment contract: check_env on every scenario, determinism, outcomes, rates."""

import dataclasses
import math

import numpy as np
import pytest

from osl_lite.sim.check import check_env
from osl_lite.sim.env import OslEnv, StepResult
from osl_lite.sim.scenarios import SCENARIOS, get_scenario
from osl_lite.types import Command, Pose, SensorFrame

# checked as registered; the others with a short plume spin-up and pre-roll, which the
# contract (seeding, shapes, bounds) does not depend on, to keep the suite quick
CHECKED_AS_REGISTERED = ("fusion-laminar-v1", "fusion-turbulent-v2", "trace-table2-v2")


@pytest.mark.parametrize("scenario_id", sorted(SCENARIOS))
def test_check_env_on_every_registered_scenario(scenario_id):
    scenario = get_scenario(scenario_id)
    if scenario_id not in CHECKED_AS_REGISTERED:
        plume = dataclasses.replace(scenario.plume, spinup_s=10.0)
        scenario = dataclasses.replace(
            scenario, plume=plume, mq3_preroll_s=min(scenario.mq3_preroll_s, 5.0)
        )
    check_env(OslEnv(scenario), seed=3)


class _Unseeded(OslEnv):
    """An environment that breaks the contract: its MQ-3 noise ignores the seed."""

    def reset(self, seed, start_index=0):
        return super().reset(seed=0, start_index=start_index)


def test_check_env_catches_an_unseeded_environment():
    with pytest.raises(AssertionError, match="identical episodes"):
        check_env(_Unseeded(get_scenario("fusion-laminar-v1")), seed=1, n_steps=10)


def _episode(env, seed, steps, start_index=0):
    frames = [env.reset(seed=seed, start_index=start_index)]
    rng = np.random.default_rng(123)  # the command sequence, fixed
    for _ in range(steps):
        command = Command(float(rng.uniform(-0.1, 0.26)), float(rng.uniform(-1.0, 1.0)))
        result = env.step(command)
        frames.append(result.frame)
        if result.terminated or result.truncated:
            break
    return frames, env.truth()


def test_same_seed_gives_a_bit_identical_trajectory_over_500_steps():
    # random commands may hit a box: keep going after collisions so all 500 steps run
    scenario = dataclasses.replace(get_scenario("fusion-turbulent-v1"), collision_ends_trial=False)
    (a, truth_a), (b, truth_b) = (_episode(OslEnv(scenario), 42, 500, 3) for _ in range(2))
    assert len(a) == len(b) == 501
    for fa, fb in zip(a, b):
        assert (fa.t_s, fa.pose, fa.mq3_adc, fa.wind, fa.vision) == (
            fb.t_s,
            fb.pose,
            fb.mq3_adc,
            fb.wind,
            fb.vision,
        )
        assert (fa.laser is None) == (fb.laser is None)
        if fa.laser is not None:
            assert np.array_equal(fa.laser.ranges_m, fb.laser.ranges_m, equal_nan=True)
    assert truth_a == truth_b
    (c, _) = _episode(OslEnv(scenario), 43, 50, 3)
    assert [f.mq3_adc for f in c] != [f.mq3_adc for f in a[:51]]


def test_reset_returns_the_start_pose_at_time_zero():
    scenario = get_scenario("fusion-laminar-v1")
    env = OslEnv(scenario)
    for index, start in enumerate(scenario.starts):
        frame = env.reset(seed=0, start_index=index)
        assert isinstance(frame, SensorFrame) and frame.t_s == 0.0
        assert (frame.pose.x_m, frame.pose.y_m) == (start.x_m, start.y_m)
        assert frame.wind is not None and frame.laser is not None and frame.vision is None
    with pytest.raises(IndexError):
        env.reset(seed=0, start_index=5)


def test_sensor_rates_over_four_seconds():
    env = OslEnv(get_scenario("fusion-laminar-v1"))
    env.reset(seed=1)
    frames = [env.step(Command(0.0, 0.2)).frame for _ in range(40)]  # 0.1 .. 4.0 s
    assert sum(f.wind is not None for f in frames) == 16  # 4 Hz
    assert sum(f.laser is not None for f in frames) == 20  # 5 Hz
    vision = [(round(f.t_s, 1), f.vision.t_s) for f in frames if f.vision is not None]
    assert vision == [(0.3, 0.0), (1.3, 1.0), (2.3, 2.0), (3.3, 3.0)]  # 1 Hz, 0.3 s late


def _with_start(scenario_id, pose, **changes):
    return dataclasses.replace(get_scenario(scenario_id), starts=(pose,), **changes)


def test_found_when_within_the_success_radius():
    # 1.0 m from the source, facing it: 0.26 m/s closes the last 0.1 m in < 1 s
    env = OslEnv(_with_start("fusion-laminar-v1", Pose(2.0, 1.5, 0.0)))
    env.reset(seed=0)
    for _ in range(20):
        result = env.step(Command(0.26, 0.0))
        if result.terminated:
            break
    assert isinstance(result, StepResult)
    assert (result.outcome, result.terminated, result.truncated) == ("found", True, False)
    assert result.info["distance_to_source_m"] <= 0.9
    with pytest.raises(RuntimeError):
        env.step(Command())


def test_collision_ends_the_trial_and_can_be_disabled():
    pose = Pose(-4.1, 0.5, math.pi)  # 0.3 m from the wall x = -4.4, facing it
    env = OslEnv(_with_start("fusion-laminar-v1", pose))
    env.reset(seed=0)
    outcomes = [env.step(Command(0.26, 0.0)) for _ in range(4)]
    assert outcomes[-1].outcome == "collision" and outcomes[-1].terminated
    assert env.truth()["collisions"] == 1
    env = OslEnv(_with_start("fusion-laminar-v1", pose, collision_ends_trial=False))
    env.reset(seed=0)
    results = [env.step(Command(0.26, 0.0)) for _ in range(10)]
    assert all(r.outcome is None for r in results)
    assert env.truth()["collisions"] >= 6
    assert results[-1].frame.pose.x_m > -4.4 + 0.22


def test_timeout_truncates_at_the_time_limit():
    env = OslEnv(dataclasses.replace(get_scenario("fusion-turbulent-v1"), time_limit_s=1.0))
    env.reset(seed=0)
    results = [env.step(Command()) for _ in range(10)]
    assert [r.truncated for r in results] == [False] * 9 + [True]
    assert results[-1].outcome == "timeout" and not results[-1].terminated
    assert results[-1].frame.t_s == pytest.approx(1.0)


def test_truth_reports_ground_truth_at_the_robot():
    env = OslEnv(get_scenario("fusion-laminar-v1"))
    env.reset(seed=5)
    for _ in range(30):
        env.step(Command(0.08, 0.0))
    truth = env.truth()
    pose = env.robot.pose
    assert truth["concentration_mg_per_m3"] == env.plume.concentration_mg_per_m3(
        pose.x_m, pose.y_m, 0.2
    )
    assert (truth["wind_ux_mps"], truth["wind_uy_mps"]) == env.wind.velocity_at(pose.x_m, pose.y_m)
    assert truth["distance_m"] == pytest.approx(30 * 0.008)
    assert truth["collisions"] == 0 and truth["n_puffs"] > 100
