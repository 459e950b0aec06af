"""The -v2 scenarios: every -v1 setup under Farrell's meander, and experiments on either."""

import math

import numpy as np
import pytest

from osl_lite.experiments import EXPERIMENTS
from osl_lite.sim.meander import MeanderingWind
from osl_lite.sim.plume_stats import circular_std_deg, scenario_statistics
from osl_lite.sim.scenarios import (
    SCENARIOS,
    V1_SCENARIOS,
    V2_RELEASE_RATE_HZ,
    V3_SCENARIOS,
    get_scenario,
    make_wind,
)

V1_IDS = [s.id for s in V1_SCENARIOS]


@pytest.mark.parametrize("v1_id", V1_IDS)
def test_every_v1_scenario_has_a_v2_with_the_same_setup_under_the_meander(v1_id):
    v1 = get_scenario(v1_id)
    v2 = get_scenario(v1_id.removesuffix("-v1") + "-v2")
    # the same room, starts, source, ethanol rate and limits
    assert (v2.arena, v2.starts, v2.source_xy_m) == (v1.arena, v1.starts, v1.source_xy_m)
    assert (v2.success_radius_m, v2.time_limit_s) == (v1.success_radius_m, v1.time_limit_s)
    rate_v1 = v1.plume.release_rate_hz * v1.plume.puff_mass_mg
    assert v2.plume.release_rate_hz * v2.plume.puff_mass_mg == pytest.approx(rate_v1)
    assert v2.plume.release_rate_hz == V2_RELEASE_RATE_HZ
    # the jets are steady: all unsteadiness is the meander's; the sensor is pre-rolled
    assert v1.meander is None and v2.meander is not None and v2.mq3_preroll_s > 0
    assert all(f.heading_sigma_deg == 0.0 and f.intensity_sigma == 0.0 for f in v2.fans)
    assert [f.heading_rad for f in v2.fans] == [f.heading_rad for f in v1.fans]
    assert isinstance(make_wind(v2), MeanderingWind)


def test_the_v1_scenarios_are_unchanged_by_the_v2_ones():
    for scenario in V1_SCENARIOS:
        assert SCENARIOS[scenario.id] is scenario
        assert scenario.meander is None and scenario.mq3_preroll_s == 0.0
        assert scenario.plume.release_rate_hz == 20.0
    assert len(SCENARIOS) == 2 * len(V1_SCENARIOS) + len(V3_SCENARIOS)


def _direction_spread_deg(scenario_id: str, seed: int, duration_s: float) -> np.ndarray:
    """The wind direction's circular std at each start [deg], sampled every 0.1 s."""
    scenario = get_scenario(scenario_id)
    x = np.array([s.x_m for s in scenario.starts])
    y = np.array([s.y_m for s in scenario.starts])
    rng = np.random.default_rng(seed)
    wind = make_wind(scenario)
    wind.reset(rng)
    angles = []
    for _ in range(round(duration_s / 0.1)):
        wind.step(0.1, rng)
        u = wind.velocity_array(x, y)
        angles.append(np.arctan2(u[1], u[0]))
    return circular_std_deg(np.array(angles))


def test_the_turbulent_v2_wind_turns_more_than_the_laminar_v2_wind():
    laminar = np.median(_direction_spread_deg("fusion-laminar-v2", 0, 120.0))
    turbulent = np.median(_direction_spread_deg("fusion-turbulent-v2", 0, 120.0))
    assert turbulent > 2.0 * laminar
    assert 5.0 < turbulent < 40.0  # reference 4.4 indoors: 10-30 deg at most starts


def test_the_plume_statistics_report_the_wind_direction_spread():
    summary = scenario_statistics(get_scenario("fusion-turbulent-v2"), seeds=1, duration_s=5.0)
    points = summary["points"]
    assert len(points) == 3 + 5
    assert all(p["wind_direction_std_deg"] >= 0.0 for p in points)
    assert all(0.0 <= p["intermittency"] <= 1.0 for p in points)


def test_circular_std_of_angles():
    assert circular_std_deg(np.zeros((50, 2))) == pytest.approx([0.0, 0.0], abs=1e-4)
    # two directions a +-a apart: R = cos a, std = sqrt(-2 ln cos a)
    a = math.radians(20.0)
    angles = np.array([[a], [-a]] * 10)
    expected = math.degrees(math.sqrt(-2.0 * math.log(math.cos(a))))
    assert circular_std_deg(angles)[0] == pytest.approx(expected)
    # the wrap at +-pi is no jump
    near_pi = np.array([[math.pi - 0.1], [-math.pi + 0.1]])
    assert circular_std_deg(near_pi)[0] < 10.0


@pytest.mark.parametrize("experiment_id", sorted(EXPERIMENTS))
def test_an_experiment_runs_on_either_version_with_the_papers_rows(experiment_id):
    experiment = EXPERIMENTS[experiment_id]
    v2 = experiment.at_version(2)
    assert [m for _, m in v2.cells] == [m for _, m in experiment.cells]
    assert all(s.endswith("-v2") and s in SCENARIOS for s, _ in v2.cells)
    assert list(v2.paper.values()) == list(experiment.paper.values())
    assert experiment.at_version(1) == experiment
    with pytest.raises(ValueError, match="scenario versions"):
        experiment.at_version(max(experiment.versions) + 1)
