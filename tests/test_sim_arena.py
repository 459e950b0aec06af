"""Arena geometry: ray casting, region codes, disc collision, line of sight."""

import math

import numpy as np
import pytest

from osl_lite.sim.arena import FREE, OUTSIDE, Arena, Box, cast_ray_reference
from osl_lite.sim.scenarios import SCENARIOS

# A 10 x 5 m room with one 1 x 1 m box at x 4..5, y 2..3.
ROOM = Arena(0.0, 10.0, 0.0, 5.0, boxes=(Box(4.0, 5.0, 2.0, 3.0),))


@pytest.mark.parametrize(
    ("angle_deg", "expected_m"),
    [
        (0.0, 3.0),  # to the box's x = 4 face
        (180.0, 1.0),  # to the wall x = 0
        (90.0, 2.5),  # to the wall y = 5
        (-90.0, 2.5),  # to the wall y = 0
        (45.0, 2.5 * math.sqrt(2.0)),  # to the wall y = 5 above the box
        # at x = 4 the ray is at y = 2.5 + 3 tan(10 deg) = 3.03 > 3: it passes over the
        # box and meets the wall x = 10 at y = 2.5 + 9 tan(10 deg) = 4.09 < 5
        (10.0, 9.0 / math.cos(math.radians(10.0))),
        (5.0, 3.0 / math.cos(math.radians(5.0))),  # hits the box face at y = 2.76
    ],
)
def test_cast_rays_hand_computed(angle_deg, expected_m):
    dist = ROOM.cast_rays(1.0, 2.5, np.array([math.radians(angle_deg)]), 20.0)
    assert dist[0] == pytest.approx(expected_m, abs=1e-12)


def test_cast_rays_beyond_max_range_is_inf():
    dist = ROOM.cast_rays(1.0, 2.5, np.array([0.0, math.pi]), 2.0)
    assert math.isinf(dist[0]) and dist[1] == pytest.approx(1.0)


def test_cast_rays_from_below_the_box_hits_its_bottom_face():
    dist = ROOM.cast_rays(4.5, 0.5, np.array([math.pi / 2]), 20.0)
    assert dist[0] == pytest.approx(1.5)


def test_cast_rays_matches_the_marching_reference():
    arena = SCENARIOS["fusion-laminar-v1"].arena
    angles = np.radians(np.arange(0.0, 360.0, 7.0)) + 0.01
    for x, y in ((-3.0, 0.5), (0.3, 1.0), (2.5, 1.9), (-0.35, 0.3)):
        fast = arena.cast_rays(x, y, angles, 8.0)
        slow = np.array([cast_ray_reference(arena, x, y, a, 8.0) for a in angles])
        both_inf = np.isinf(fast) & np.isinf(slow)
        # the reference marches in 1 mm steps, so it overshoots by at most 1 mm
        assert np.all(both_inf | (np.abs(fast - slow) <= 1.0e-3 + 1e-9)), (x, y)


def test_region_code_agrees_with_exact_predicates():
    arena = SCENARIOS["fusion-turbulent-v1"].arena
    rng = np.random.default_rng(3)
    x = rng.uniform(-5.0, 4.5, 20000)
    y = rng.uniform(-1.5, 2.8, 20000)
    code = arena.region_code(x, y)
    assert np.array_equal(code == OUTSIDE, ~arena.inside_walls(x, y))
    assert np.array_equal(code >= 0, arena.inside_box(x, y) & arena.inside_walls(x, y))
    assert np.array_equal(code == FREE, ~arena.inside_obstacle(x, y))
    scalar = np.array([arena.region_code_at(a, b) for a, b in zip(x[:2000], y[:2000])])
    assert np.array_equal(scalar, code[:2000])
    # box indices: Box A is 0, Box B is 1
    assert arena.region_code(np.array([-0.75, 0.75]), np.array([0.5, 2.0])).tolist() == [0, 1]


def test_inside_obstacle_walls_and_boxes():
    x = np.array([-1.0, 0.5, 4.5, 9.99, 10.0])
    y = np.array([2.0, 2.5, 2.5, 4.99, 1.0])
    assert ROOM.inside_obstacle(x, y).tolist() == [True, False, True, False, True]


def test_disc_collides_with_walls_and_box_corner():
    assert ROOM.disc_collides(0.25, 2.5, 0.3)  # 0.25 m from the wall x = 0
    assert not ROOM.disc_collides(0.35, 2.5, 0.3)
    # box corner (4, 2); centre (3.8, 1.8) is sqrt(0.08) = 0.283 m from it
    assert ROOM.disc_collides(3.8, 1.8, 0.3)
    assert not ROOM.disc_collides(3.8, 1.8, 0.25)
    assert ROOM.disc_collides(4.5, 2.5, 0.01)  # inside the box


def test_segment_clear():
    assert not ROOM.segment_clear(1.0, 2.5, 8.0, 2.5)  # straight through the box
    assert ROOM.segment_clear(1.0, 3.5, 8.0, 3.5)  # above it
    assert not ROOM.segment_clear(1.0, 1.0, 8.0, 4.0)  # diagonal through it
    assert ROOM.segment_clear(1.0, 1.0, 3.9, 4.0)  # stops before it
    assert ROOM.segment_clear(1.0, 2.0, 8.0, 2.0)  # along its bottom face: grazing


def test_box_outside_the_walls_is_rejected():
    with pytest.raises(ValueError, match="not inside the walls"):
        Arena(0.0, 1.0, 0.0, 1.0, boxes=(Box(0.5, 1.5, 0.2, 0.4),))
