"""Fan-jet wind field: the jet formulas, the meander's OU statistics, scalar = vector."""

import math

import numpy as np
import pytest

from osl_lite.sim.wind import FanSpec, WindField, ou_step

# A fan at the origin blowing +x, U = 1 m/s, D = 0.4 m => B D = 2.32 m.
FAN = FanSpec(
    x_m=0.0,
    y_m=0.0,
    heading_rad=0.0,
    exit_speed_mps=1.0,
    diameter_m=0.4,
    heading_sigma_deg=10.0,
    heading_tau_s=5.0,
    intensity_sigma=0.1,
    intensity_tau_s=3.0,
)


def test_centre_line_speed_is_capped_then_decays_as_one_over_s():
    field = WindField((FAN,), (0.0, 0.0))
    s = np.array([0.5, 2.0, 4.64, 10.0])
    ux, uy = field.mean_velocity(s, np.zeros(4))
    # U_c = min(U, U B D / s): 1, 1, 0.5, 0.232
    assert ux == pytest.approx([1.0, 1.0, 0.5, 0.232], abs=1e-12)
    assert np.all(uy == 0.0)


def test_lateral_profile_is_half_at_the_half_width():
    field = WindField((FAN,), (0.0, 0.0))
    # at s = 5 m: b = 0.094 x 5 = 0.47 m (above the D/2 floor), U_c = 2.32 / 5
    ux, _ = field.mean_velocity(np.array([5.0, 5.0]), np.array([0.47, -0.94]))
    assert ux[0] == pytest.approx(0.5 * 2.32 / 5.0, rel=1e-12)
    assert ux[1] == pytest.approx(2.32 / 5.0 * 0.5**4, rel=1e-12)  # exp(-ln2 4) = 1/16
    # near the fan the half-width is floored at D/2 = 0.2 m
    ux, _ = field.mean_velocity(np.array([1.0]), np.array([0.2]))
    assert ux[0] == pytest.approx(0.5, rel=1e-12)


def test_no_wind_behind_the_fan_and_background_adds():
    field = WindField((FAN,), (0.05, -0.02))
    ux, uy = field.mean_velocity(np.array([-0.5, -3.0]), np.array([0.0, 0.1]))
    assert ux.tolist() == [0.05, 0.05] and uy.tolist() == [-0.02, -0.02]


def test_heading_rotates_the_jet():
    fan = FanSpec(x_m=1.0, y_m=1.0, heading_rad=math.pi / 2, exit_speed_mps=1.0, diameter_m=0.4)
    ux, uy = WindField((fan,), (0.0, 0.0)).mean_velocity(np.array([1.0]), np.array([6.0]))
    assert ux[0] == pytest.approx(0.0, abs=1e-12) and uy[0] == pytest.approx(2.32 / 5.0)


def test_scalar_velocity_matches_vector_velocity_with_meander():
    field = WindField((FAN, FanSpec(x_m=3.0, y_m=-2.0, heading_rad=2.0)), (0.05, 0.0))
    rng = np.random.default_rng(11)
    field.reset(rng)
    for _ in range(20):
        field.step(0.1, rng)
    x = rng.uniform(-2.0, 8.0, 200)
    y = rng.uniform(-3.0, 3.0, 200)
    ux, uy = field.velocity(x, y)
    scalar = np.array([field.velocity_at(a, b) for a, b in zip(x, y)])
    # float for float: a run's anemometer reads what the plume's puffs are carried by
    assert np.array_equal(scalar[:, 0], ux) and np.array_equal(scalar[:, 1], uy)
    mean_ux, _ = field.mean_velocity(x, y)
    assert np.max(np.abs(mean_ux - ux)) > 1e-3  # the meander moved the jet


def test_a_fan_that_does_not_blow_adds_nothing_and_points_keep_their_shape():
    still = FanSpec(x_m=1.0, y_m=1.0, exit_speed_mps=0.0)
    alone = WindField((FAN,), (0.05, -0.02))
    both = WindField((FAN, still), (0.05, -0.02))
    rng = np.random.default_rng(12)
    x, y = rng.uniform(-2.0, 8.0, (6, 7)), rng.uniform(-3.0, 3.0, (6, 7))
    uv = both.velocity_array(x, y)
    assert uv.shape == (2, 6, 7)
    assert np.array_equal(uv, alone.velocity_array(x, y))
    assert np.array_equal(uv.reshape(2, -1), both.velocity_array(x.ravel(), y.ravel()))
    assert np.array_equal(
        WindField((), (0.05, -0.02)).velocity_array(x, y)[0], np.full((6, 7), 0.05)
    )


@pytest.mark.parametrize("dt_s", [0.1, 1.0])
def test_ou_meander_has_its_stationary_sigma_whatever_the_step(dt_s):
    field = WindField((FAN,), (0.0, 0.0))
    rng = np.random.default_rng(5)
    field.reset(rng)
    steps = 20000 if dt_s == 1.0 else 60000  # 20000 s or 6000 s: >= 600 correlation times
    headings = np.empty(steps)
    intensities = np.empty(steps)
    for k in range(steps):
        field.step(dt_s, rng)
        headings[k] = field.heading_offset_rad[0]
        intensities[k] = field.intensity_offset[0]
    assert np.std(headings) == pytest.approx(math.radians(10.0), rel=0.12)
    assert np.std(intensities) == pytest.approx(0.1, rel=0.12)
    # lag-tau autocorrelation of an OU process is e^-1
    lag = int(round(5.0 / dt_s))
    h = headings - headings.mean()
    rho = np.dot(h[:-lag], h[lag:]) / np.dot(h, h)
    assert rho == pytest.approx(math.exp(-1.0), abs=0.1)


def test_ou_step_is_the_exact_discretisation():
    # zero noise: pure exponential decay over dt
    assert ou_step(2.0, 1.0, 4.0, 1.0, 0.0) == pytest.approx(2.0 * math.exp(-0.25))
    # from zero, one step's standard deviation is sigma sqrt(1 - e^{-2 dt / tau})
    assert ou_step(0.0, 2.0, 4.0, 1.0, 1.0) == pytest.approx(2.0 * math.sqrt(1 - math.exp(-0.5)))
