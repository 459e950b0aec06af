"""Farrell's meandering wind: stationary coloured noise whatever the step, gusts carried
downstream, a mean that stays the mean, and refusal of an unstable grid."""

import dataclasses
import math

import numpy as np
import pytest

from osl_lite.params import ConfigError
from osl_lite.sim.meander import ColouredNoise, MeanderingWind, MeanderParams, uniform_mean
from osl_lite.sim.wind import FanSpec, WindField

FARRELL = MeanderParams()


@pytest.mark.parametrize("h_s", [0.01, 0.1])
def test_coloured_noise_has_its_stationary_spread_whatever_the_step(h_s):
    noise = ColouredNoise(
        400, FARRELL.noise_gain, FARRELL.noise_damping, FARRELL.noise_bandwidth_radps
    )
    rng = np.random.default_rng(1)
    noise.reset(rng)
    samples = []
    for k in range(round(60.0 / h_s)):
        noise.step(h_s, rng)
        if k % round(5.0 / h_s) == 0:
            samples.append(noise.value.copy())
    expected, _ = noise.stationary_std()
    # G sqrt(w / (4 zeta)) = 0.3 sqrt(0.71 / 0.284) = 0.474 m/s
    assert expected == pytest.approx(0.474, abs=0.001)
    assert np.std(np.concatenate(samples)) == pytest.approx(expected, rel=0.08)


def test_a_gust_at_the_inlet_reaches_the_middle_later():
    params = MeanderParams(x_min_m=0.0, x_max_m=100.0, y_min_m=-50.0, y_max_m=50.0)
    wind = MeanderingWind(uniform_mean(1.0, 0.0), params)
    rng = np.random.default_rng(2)
    wind.reset(rng)
    wind.step(150.0, rng)
    inlet, middle = [], []
    for _ in range(3000):  # 300 s
        wind.step(0.1, rng)
        inlet.append(wind.velocity_at(5.0, 0.0)[1])
        middle.append(wind.velocity_at(50.0, 0.0)[1])
    inlet, middle = np.array(inlet) - np.mean(inlet), np.array(middle) - np.mean(middle)
    lags = np.arange(0, 900)  # 0..90 s
    corr = [np.dot(inlet[: len(inlet) - lag], middle[lag:]) for lag in lags]
    best_lag_s = 0.1 * lags[int(np.argmax(corr))]
    # 45 m at the mean speed of 1 m/s: the crosswind gust is carried, not felt at once
    assert 25.0 < best_lag_s < 70.0


def test_the_mean_flow_stays_the_mean():
    wind = MeanderingWind(uniform_mean(1.0, 0.0), FARRELL)
    rng = np.random.default_rng(3)
    wind.reset(rng)
    wind.step(100.0, rng)
    u, v = [], []
    for _ in range(400):
        wind.step(1.0, rng)
        ux, uy = wind.velocity(np.array([20.0, 50.0, 80.0]), np.array([0.0, 10.0, -10.0]))
        u.append(ux)
        v.append(uy)
    assert np.mean(u) == pytest.approx(1.0, abs=0.05)
    assert np.mean(v) == pytest.approx(0.0, abs=0.05)
    assert np.std(v) > 0.005  # and it does meander
    assert wind.mean_velocity(np.array(20.0), np.array(0.0))[0] == pytest.approx(1.0)


def crosswind_std_mps(dt_s, seeds=3):
    """Spread of v at (10, 0) m, sampled once a second over 200 s, pooled over seeds."""
    samples = []
    for seed in range(seeds):
        wind = MeanderingWind(uniform_mean(1.0, 0.0), FARRELL)
        rng = np.random.default_rng(10 + seed)
        wind.reset(rng)
        wind.step(100.0, rng)
        per_second = round(1.0 / dt_s)
        for k in range(round(200.0 / dt_s)):
            wind.step(dt_s, rng)
            if k % per_second == 0:
                samples.append(wind.velocity_at(10.0, 0.0)[1])
    return float(np.std(samples))


def test_the_meander_statistics_do_not_depend_on_the_callers_step():
    fine, coarse = crosswind_std_mps(0.05), crosswind_std_mps(0.5)
    assert fine > 0.005
    assert coarse == pytest.approx(fine, rel=0.25)


def test_an_unstable_grid_is_refused_with_the_reason():
    coarse = MeanderParams(nodes_x=3, nodes_y=3, diffusivity_m2ps=0.01)
    with pytest.raises(ConfigError, match="Peclet"):
        MeanderingWind(uniform_mean(1.0, 0.0), coarse)
    with pytest.raises(ConfigError, match="no area"):
        MeanderParams(x_min_m=1.0, x_max_m=1.0)


def test_an_arena_variant_runs_the_meander_over_steady_jets_and_is_seeded():
    from osl_lite.sim.env import OslEnv
    from osl_lite.sim.scenarios import FUSION_TURBULENT_V1, meander_variant
    from osl_lite.types import Command

    variant = meander_variant(FUSION_TURBULENT_V1, "test-meander", noise_gain=0.25)
    assert all(f.heading_sigma_deg == 0.0 and f.intensity_sigma == 0.0 for f in variant.fans)
    runs = []
    for _ in range(2):
        env = OslEnv(variant)
        assert isinstance(env.wind, MeanderingWind)
        frames = [env.reset(seed=4, start_index=1)]
        frames += [env.step(Command(0.05, 0.1)).frame for _ in range(30)]
        runs.append([(f.mq3_adc, f.wind, f.pose) for f in frames])
    assert runs[0] == runs[1]


def test_the_pre_roll_starts_the_sensor_in_clean_air_and_breathes_the_plume():
    from osl_lite.sim.env import OslEnv
    from osl_lite.sim.scenarios import FUSION_LAMINAR_V1, meander_variant

    variant = meander_variant(FUSION_LAMINAR_V1, "test-preroll", noise_gain=0.02)
    env = OslEnv(variant)
    env.reset(seed=0, start_index=0)  # start 0 lies in the plume's core
    in_plume = env.mq3.conductance
    clean = OslEnv(variant).mq3
    clean.reset(0.0)
    assert in_plume > 1.5 * clean.conductance
    # without a pre-roll the sensor is settled at the first instant's concentration
    env_v1 = OslEnv(FUSION_LAMINAR_V1)
    env_v1.reset(seed=0, start_index=0)
    settled = OslEnv(FUSION_LAMINAR_V1).mq3
    settled.reset(env_v1._inlet_concentration())
    assert env_v1.mq3.conductance == settled.conductance


def test_a_meander_grid_that_does_not_cover_the_arena_is_refused_naming_the_key():
    from osl_lite.params import override
    from osl_lite.sim.scenarios import FUSION_LAMINAR_V1

    with pytest.raises(ConfigError, match="meander: its grid .* must cover the arena"):
        override(FUSION_LAMINAR_V1, {"meander": {"noise_gain": 0.5}}, "scenario.")


def test_a_turned_grid_must_cover_the_walls_in_its_own_frame():
    from osl_lite.params import override
    from osl_lite.sim.scenarios import get_scenario

    v2, v3 = get_scenario("fusion-laminar-v2"), get_scenario("fusion-laminar-v3")
    assert v3.meander.rotation_deg == pytest.approx(10.1)  # along the lab's room
    assert v3.meander.adaptive_substep
    for scenario_id in ("fusion-laminar-v2", "fusion-turbulent-v2", "trace-table2-v2"):
        m = get_scenario(scenario_id).meander  # -v2 as it was: box grid, fixed sub-step
        assert m.rotation_deg == 0.0 and not m.adaptive_substep
    assert v3.meander.nodes_x * v3.meander.nodes_y < 0.75 * 41 * 24  # its box would take
    with pytest.raises(ConfigError, match=r"\(in its frame, turned 30 deg\)"):
        override(v2, {"meander": {"rotation_deg": 30.0}}, "scenario.")


def test_a_turned_grid_is_the_same_meander_turned():
    """Grid and mean flow turned by 30 deg: the wind at turned points is the wind turned,
    step for step, from the same draws (the boundary noise is on the grid's axes)."""
    turn = math.radians(30.0)
    c, s = math.cos(turn), math.sin(turn)
    extents = {
        "x_min_m": -5.0,
        "x_max_m": 5.0,
        "y_min_m": -2.0,
        "y_max_m": 2.0,
        "nodes_x": 21,
        "nodes_y": 9,
    }
    plain = MeanderingWind(uniform_mean(1.0, 0.2), MeanderParams(**extents))
    turned = MeanderingWind(
        uniform_mean(c * 1.0 - s * 0.2, s * 1.0 + c * 0.2),
        MeanderParams(**extents, rotation_deg=30.0),
    )
    rngs = np.random.default_rng(8), np.random.default_rng(8)
    plain.reset(rngs[0])
    turned.reset(rngs[1])
    x = np.array([-4.0, 0.3, 2.2, 6.0])  # the last beyond the grid: its edge's value
    y = np.array([1.5, -0.7, 0.0, 0.0])
    for _ in range(50):
        plain.step(0.1, rngs[0])
        turned.step(0.1, rngs[1])
    u, v = plain.velocity(x, y)
    tu, tv = turned.velocity(c * x - s * y, s * x + c * y)
    assert np.std(u) > 0.01  # it meanders
    np.testing.assert_allclose(tu, c * u - s * v, atol=1e-9)
    np.testing.assert_allclose(tv, s * u + c * v, atol=1e-9)
    assert turned.velocity_at(c * 0.3 + s * 0.7, s * 0.3 - c * 0.7) == pytest.approx(
        (c * u[1] - s * v[1], s * u[1] + c * v[1]), abs=1e-9
    )


def test_the_adaptive_sub_step_follows_the_wind_on_the_grid():
    extents = {
        "x_min_m": 0.0,
        "x_max_m": 10.0,
        "y_min_m": 0.0,
        "y_max_m": 4.0,
        "nodes_x": 41,
        "nodes_y": 17,
    }
    k = 0.35
    fixed = MeanderingWind(uniform_mean(1.0, 0.0), MeanderParams(**extents, diffusivity_m2ps=k))
    adaptive = MeanderingWind(
        uniform_mean(1.0, 0.0),
        MeanderParams(**extents, diffusivity_m2ps=k, adaptive_substep=True),
    )
    # the fixed rule: the mean's 1 m/s plus three deviations of the noise (0.474 m/s)
    assert fixed.max_step_s() == pytest.approx(0.5 * k / (1.0 + 3 * 0.474) ** 2, rel=1e-2)
    adaptive.perturbation[...] = 0.0
    calm = adaptive.max_step_s()  # 1 m/s everywhere: the diffusion limit, halved
    assert calm == pytest.approx(0.5 / (k * 2 / 0.25**2), rel=1e-9)
    adaptive.perturbation[0, 20, 8] = 1.5  # a 2.5 m/s gust at one node
    assert adaptive.max_step_s() == pytest.approx(0.5 * k / 2.5**2, rel=1e-9)
    fixed.perturbation[0, 20, 8] = 1.5  # the fixed rule ignores the gust
    assert fixed.max_step_s() == pytest.approx(0.5 * k / (1.0 + 3 * 0.474) ** 2, rel=1e-2)


@pytest.mark.parametrize("subcells", [0, 12])
@pytest.mark.parametrize("rotation_deg", [0.0, 10.1])
def test_one_points_wind_is_the_arrays_float_for_float(rotation_deg, subcells):
    """The anemometer's scalar query and the puffs' array query agree to the last bit, on a
    plain and a turned grid, inside it, beyond its edge and behind the fans, with the mean
    from the jets' formula and from its table."""
    fans = WindField(
        (FanSpec(x_m=3.6, y_m=1.5, heading_rad=math.pi), FanSpec(x_m=0.5, y_m=-0.9)),
        (0.02, -0.01),
    )
    extents = {"x_min_m": -5.0, "x_max_m": 5.0, "y_min_m": -2.0, "y_max_m": 3.0}
    grid = MeanderParams(**extents, nodes_x=41, nodes_y=21, diffusivity_m2ps=0.35)
    wind = MeanderingWind(
        fans.velocity_array,
        dataclasses.replace(
            grid, noise_gain=0.3, rotation_deg=rotation_deg, mean_subcells=subcells
        ),
        fans.velocity_at,
    )
    rng = np.random.default_rng(21)
    wind.reset(rng)
    for _ in range(30):
        wind.step(0.1, rng)
    x, y = rng.uniform(-6.0, 6.0, 300), rng.uniform(-3.0, 4.0, 300)
    uv = wind.velocity_array(x, y)
    scalar = np.array([wind.velocity_at(a, b) for a, b in zip(x, y, strict=True)])
    assert np.std(uv[1]) > 0.01  # it meanders
    assert np.array_equal(scalar.T, uv)
    # points in any shape: the same winds in that shape
    assert np.array_equal(
        wind.velocity_array(x.reshape(20, 15), y.reshape(20, 15)), uv.reshape(2, 20, 15)
    )


@pytest.mark.parametrize("rotation_deg", [0.0, 10.1])
def test_the_mean_from_its_table_is_the_jets_at_each_cells_centre(rotation_deg):
    """n x n cells a grid cell, each U at its centre: exact there, within the jets' gradient
    times half a cell's diagonal elsewhere, and the meander added as without the table."""
    fans = WindField((FanSpec(x_m=3.6, y_m=1.5, heading_rad=math.pi),), (0.02, -0.01))
    grid = MeanderParams(
        x_min_m=-5.0, x_max_m=5.0, y_min_m=-2.0, y_max_m=3.0, nodes_x=41, nodes_y=21,
        diffusivity_m2ps=0.35, rotation_deg=rotation_deg,
    )  # fmt: skip
    exact = MeanderingWind(fans.velocity_array, grid, fans.velocity_at)
    tabled = MeanderingWind(
        fans.velocity_array, dataclasses.replace(grid, mean_subcells=12), fans.velocity_at
    )
    c, s = math.cos(math.radians(rotation_deg)), math.sin(math.radians(rotation_deg))
    cell = 0.25 / 12
    # the centres of cells (i, j) along y_g = 0.5 + (j + 1/2) cell, in the map frame
    gx = -5.0 + (np.arange(0, 480, 7) + 0.5) * cell
    gy = np.full(gx.shape, -2.0 + (120 + 0.5) * cell)
    x, y = c * gx - s * gy, s * gx + c * gy
    np.testing.assert_allclose(
        np.stack(tabled.mean_velocity(x, y)), np.stack(exact.mean_velocity(x, y)), atol=1e-12
    )
    rng = np.random.default_rng(22)
    x, y = rng.uniform(-2.0, 3.0, 5000), rng.uniform(-1.0, 2.5, 5000)
    error = np.hypot(*(np.stack(tabled.mean_velocity(x, y)) - np.stack(exact.mean_velocity(x, y))))
    assert 0.0 < np.sqrt(np.mean(error**2)) < 0.02  # [m/s], the jet's speed up to 1 m/s
    for wind in (exact, tabled):
        wind.reset(np.random.default_rng(23))
        wind.step(1.0, np.random.default_rng(24))
    assert np.array_equal(tabled.perturbation, exact.perturbation)  # the PDE's U: exact
    meander = tabled.velocity_array(x, y) - np.stack(tabled.mean_velocity(x, y))
    np.testing.assert_allclose(meander, tabled._perturbation_at(x, y), atol=1e-12)
    assert np.std(meander) > 0.01


def test_a_scenario_builds_its_mean_table_once():
    from osl_lite.sim.scenarios import get_scenario, make_wind

    v3 = get_scenario("fusion-turbulent-v3")
    assert v3.meander.mean_subcells == 12
    first, second = make_wind(v3), make_wind(v3)
    assert first._table is second._table
    assert not first._table.flags.writeable
    assert make_wind(get_scenario("fusion-turbulent-v2"))._table is None  # -v2 as it was
