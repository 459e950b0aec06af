"""The -v3 scenarios: 001's arena as the lab's one-fan runs show it (docs/lab.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from osl_lite.sim.polygon_arena import PolygonArena
from osl_lite.sim.scenarios import (
    LAB_AXIS_DEG,
    LAB_CENTRE_LOWER,
    LAB_CENTRE_UPPER,
    LAB_FAN1_TILT_DEG,
    LAB_MQ3_CLEAN_AIR_ADC,
    _lab_scenario,
    get_scenario,
)
from osl_lite.sim.sensors import clean_air_adc_counts

V3_IDS = ("fusion-laminar-v3", "fusion-turbulent-v3")


@pytest.mark.parametrize("scenario_id", V3_IDS)
def test_the_walls_lie_along_the_labs_centre_strip_3_3_m_apart(scenario_id):
    s = get_scenario(scenario_id)
    assert isinstance(s.arena, PolygonArena)
    walls = s.arena.walls
    lower, right, upper, left = walls.edges.tolist()  # counter-clockwise from the lower left
    for edge, (slope_deg, _) in ((lower, LAB_CENTRE_LOWER), (upper, LAB_CENTRE_UPPER)):
        angle = math.degrees(math.atan2(edge[3] - edge[1], edge[2] - edge[0])) % 180.0
        assert angle == pytest.approx(slope_deg % 180.0, abs=1e-9)
    for edge in (right, left):  # the end walls stand across the axis
        angle = math.degrees(math.atan2(edge[3] - edge[1], edge[2] - edge[0])) % 180.0
        assert angle == pytest.approx(LAB_AXIS_DEG + 90.0, abs=1e-9)
    # 3.3 m across at the middle of the strip, as 001's arena
    ux, uy = math.cos(math.radians(LAB_AXIS_DEG)), math.sin(math.radians(LAB_AXIS_DEG))
    across = s.arena.cast_rays(0.0, 1.0, np.array([math.atan2(ux, -uy)]), 10.0)[0]
    back = s.arena.cast_rays(0.0, 1.0, np.array([math.atan2(-ux, uy)]), 10.0)[0]
    assert across + back == pytest.approx(3.3, abs=0.03)


@pytest.mark.parametrize("scenario_id", V3_IDS)
def test_the_source_starts_and_the_labs_scale(scenario_id):
    s = get_scenario(scenario_id)
    assert s.source_xy_m == (3.0, 1.5)
    assert s.arena.region_code_at(3.0, 1.5) == -1  # free
    v1 = get_scenario(scenario_id.replace("-v3", "-v1"))
    assert s.starts == v1.starts  # Table 2's, within 0.02 m of the lab's
    assert clean_air_adc_counts(s.sensors.mq3) == pytest.approx(LAB_MQ3_CLEAN_AIR_ADC, abs=0.5)
    m = s.meander
    a = s.arena
    assert (m.x_min_m, m.y_min_m) <= (a.x_min_m, a.y_min_m)
    assert (m.x_max_m, m.y_max_m) >= (a.x_max_m, a.y_max_m)
    assert not s.collision_ends_trial


def test_fan_1_blows_down_the_room_tilted_and_fan_2_across_the_lower_wall():
    laminar, turbulent = (get_scenario(i) for i in V3_IDS)
    (fan1,) = laminar.fans
    blow_deg = LAB_AXIS_DEG + 180.0 + LAB_FAN1_TILT_DEG
    assert math.degrees(fan1.heading_rad) % 360.0 == pytest.approx(blow_deg)
    # the source lies on fan 1's jet axis, 0.6 m ahead of its face
    blow = math.radians(blow_deg)
    ahead = (fan1.x_m + 0.6 * math.cos(blow), fan1.y_m + 0.6 * math.sin(blow))
    assert ahead == pytest.approx((3.0, 1.5), abs=1e-9)
    assert turbulent.fans[0] == fan1
    fan2 = turbulent.fans[1]
    assert math.degrees(fan2.heading_rad) % 360.0 == pytest.approx(LAB_CENTRE_LOWER[0] + 90.0)
    # fan 2's body stands on the lower wall; the laminar arena has one obstacle fewer
    assert len(turbulent.arena.obstacles) == len(laminar.arena.obstacles) + 1
    body = turbulent.arena.obstacles[-1]
    lower = turbulent.arena.walls.edges[0]
    v = np.array(body.vertices_m)
    t = np.array([lower[2] - lower[0], lower[3] - lower[1]])
    t /= np.linalg.norm(t)
    offsets = (v[:, 0] - lower[0]) * -t[1] + (v[:, 1] - lower[1]) * t[0]
    assert offsets.min() == pytest.approx(0.0, abs=1e-9)
    assert offsets.max() == pytest.approx(0.2, abs=1e-9)


def test_fan_1_has_its_image_beyond_the_long_wall_its_axis_meets():
    # at its tilt, toward the upper wall, fan 1's axis meets that wall inside the room
    assert LAB_FAN1_TILT_DEG < 0.0
    for scenario_id in V3_IDS:
        (image,) = get_scenario(scenario_id).image_fans
        assert image.y_m > 3.5  # beyond the upper wall
    # nearly along the axis it meets the far end wall first; tilted toward the lower wall,
    # the lower wall
    assert _lab_scenario("t", "t", False, fan1_tilt_deg=5.0).image_fans == ()
    (image,) = _lab_scenario("t", "t", False, fan1_tilt_deg=27.0).image_fans
    assert image.y_m < -1.0  # beyond the lower wall


def test_a_jet_that_meets_the_lower_wall_and_its_image_blow_no_air_through_it():
    """The method of images: on the lower wall the two jets' normal components cancel, and
    the air runs along the wall toward -x where the tilted jet meets it."""
    from osl_lite.sim.wind import WindField

    laminar = _lab_scenario("tilted", "fan 1 tilted 27 deg", False, fan1_tilt_deg=27.0)
    (image,) = laminar.image_fans
    jets = WindField(laminar.fans + laminar.image_fans, (0.0, 0.0))
    x0, y0, x1, y1 = laminar.arena.walls.edges[0]  # the lower wall
    t = np.array([x1 - x0, y1 - y0]) / math.hypot(x1 - x0, y1 - y0)
    along = np.linspace(0.05, 0.95, 19)
    x, y = x0 + along * (x1 - x0), y0 + along * (y1 - y0)
    ux, uy = jets.velocity(x, y)
    normal = ux * -t[1] + uy * t[0]
    assert np.abs(normal).max() < 1e-9
    tangent = ux * t[0] + uy * t[1]
    meets = np.argmax(-tangent)
    assert -tangent[meets] > 0.3  # a jet's worth of air along the wall, toward -x
    # without the image the same jet crosses the wall
    alone = WindField(laminar.fans, (0.0, 0.0)).velocity(x, y)
    assert np.abs(alone[0] * -t[1] + alone[1] * t[0]).max() > 0.2

    # the image stands beyond the wall, as far from it as fan 1 is inside
    def offset(px, py):
        return (px - x0) * -t[1] + (py - y0) * t[0]

    fan1 = laminar.fans[0]
    assert offset(image.x_m, image.y_m) == pytest.approx(-offset(fan1.x_m, fan1.y_m))
