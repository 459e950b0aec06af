"""The room's gyre (sim/circulation.py): incompressible, along the walls, the sense it is told."""

from __future__ import annotations

import math

import numpy as np
import pytest

from osl_lite.params import ConfigError, override
from osl_lite.sim.circulation import RoomGyre
from osl_lite.sim.wind import WindField

ROOM = RoomGyre(
    centre_x_m=0.5, centre_y_m=-0.2, axis_deg=30.0, length_m=8.0, width_m=3.0, peak_mps=0.2
)


def _room_point(gyre: RoomGyre, u_m: float, v_m: float) -> tuple[float, float]:
    """World (x, y) of the room-frame point (u, v)."""
    c, s = math.cos(math.radians(gyre.axis_deg)), math.sin(math.radians(gyre.axis_deg))
    return (gyre.centre_x_m + u_m * c - v_m * s, gyre.centre_y_m + u_m * s + v_m * c)


def test_divergence_free_by_centred_differences():
    rng = np.random.default_rng(3)
    h = 1e-4
    for _ in range(50):
        u, v = rng.uniform(-4.0, 4.0), rng.uniform(-1.5, 1.5)
        x, y = _room_point(ROOM, u, v)
        dudx = (ROOM.velocity_at(x + h, y)[0] - ROOM.velocity_at(x - h, y)[0]) / (2 * h)
        dvdy = (ROOM.velocity_at(x, y + h)[1] - ROOM.velocity_at(x, y - h)[1]) / (2 * h)
        assert abs(dudx + dvdy) < 1e-6


def test_no_flow_through_any_wall_and_peak_along_the_long_walls():
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    along, across = (c, s), (-s, c)
    for t in np.linspace(-0.95, 0.95, 9):
        for wall_v in (-1.5, 1.5):  # the long walls: no velocity across them
            x, y = _room_point(ROOM, 4.0 * t, wall_v)
            ux, uy = ROOM.velocity_at(x, y)
            assert abs(ux * across[0] + uy * across[1]) < 1e-12
        for wall_u in (-4.0, 4.0):  # the end walls: none along the axis
            x, y = _room_point(ROOM, wall_u, 1.5 * t)
            ux, uy = ROOM.velocity_at(x, y)
            assert abs(ux * along[0] + uy * along[1]) < 1e-12
    # U_g at the middle of the long walls, along them
    x, y = _room_point(ROOM, 0.0, 1.5)
    assert ROOM.velocity_at(x, y) == pytest.approx((0.2 * c, 0.2 * s), abs=1e-12)
    assert ROOM.velocity_at(ROOM.centre_x_m, ROOM.centre_y_m) == pytest.approx((0.0, 0.0))


def test_clockwise_and_counter_clockwise():
    # clockwise seen from above: the +v wall flows toward +u, the left end wall toward +v
    top = _room_point(ROOM, 0.0, 1.4)
    left = _room_point(ROOM, -3.9, 0.0)
    axis = math.radians(30.0)
    assert (
        ROOM.velocity_at(*top)[0] * math.cos(axis) + ROOM.velocity_at(*top)[1] * math.sin(axis)
        > 0.19
    )
    ux, uy = ROOM.velocity_at(*left)
    assert -ux * math.sin(axis) + uy * math.cos(axis) > 0.0
    ccw = RoomGyre(**{**ROOM.__dict__, "clockwise": False})
    assert ccw.velocity_at(*top) == pytest.approx(tuple(-v for v in ROOM.velocity_at(*top)))


def test_arrays_agree_with_the_scalar_form():
    rng = np.random.default_rng(7)
    x, y = rng.uniform(-4.0, 4.0, (2, 5, 3))
    uv = ROOM.velocity_array(x, y)
    assert uv.shape == (2, 5, 3)
    for i in range(5):
        for j in range(3):
            assert tuple(uv[:, i, j]) == pytest.approx(ROOM.velocity_at(x[i, j], y[i, j]))


def test_the_wind_field_adds_it_everywhere_it_is_asked():
    wind = WindField((), (0.01, -0.02), ROOM)
    x, y = np.array([1.0, -2.0]), np.array([0.3, 0.9])
    gyre = ROOM.velocity_array(x, y)
    ux, uy = wind.velocity(x, y)
    assert ux == pytest.approx(gyre[0] + 0.01) and uy == pytest.approx(gyre[1] - 0.02)
    assert wind.velocity_array(x, y) == pytest.approx(np.stack((ux, uy)))
    assert np.stack(wind.mean_velocity(x, y)) == pytest.approx(np.stack((ux, uy)))
    assert wind.velocity_at(1.0, 0.3) == pytest.approx((ux[0], uy[0]))


def test_a_bad_speed_is_one_line_naming_the_key():
    with pytest.raises(
        ConfigError, match=r"circulation.peak_mps = -1.0 is out of range: valid is \[0.0, 5.0\] m/s"
    ):
        override(ROOM, {"peak_mps": -1}, "circulation.")


def test_a_scenario_takes_a_gyre_from_its_config_table():
    from osl_lite.sim.scenarios import get_scenario, make_wind

    base = get_scenario("fusion-laminar-v3")
    assert base.circulation is None
    table = {
        "circulation": {
            "centre_x_m": -0.3,
            "centre_y_m": 1.0,
            "axis_deg": 10.1,
            "length_m": 8.5,
            "width_m": 3.3,
            "peak_mps": 0.15,
        }
    }
    scenario = override(base, table, "scenario.")
    with_gyre, without = make_wind(scenario), make_wind(base)
    x, y = np.array([-1.0, 2.0]), np.array([2.2, 0.1])
    added = np.stack(with_gyre.mean_velocity(x, y)) - np.stack(without.mean_velocity(x, y))
    # -v3 reads the steady field from its table: the gyre at the 2.1 cm cell's centre
    assert added == pytest.approx(scenario.circulation.velocity_array(x, y), abs=2e-3)


def test_a_gyre_that_does_not_fill_the_room_is_refused_naming_the_keys():
    from osl_lite.sim.scenarios import get_scenario

    with pytest.raises(ConfigError, match=r"scenario\.circulation: its rectangle .* must lie on"):
        override(get_scenario("fusion-laminar-v3"), {"circulation": {"peak_mps": 0.1}}, "scenario.")
    # the -v2 room, an axis-aligned 8.2 x 3.3 m about (-0.3, 0.65) m, takes its own
    room = {"centre_x_m": -0.3, "centre_y_m": 0.65, "length_m": 8.2, "width_m": 3.3}
    assert override(get_scenario("fusion-laminar-v2"), {"circulation": room}, "scenario.")
