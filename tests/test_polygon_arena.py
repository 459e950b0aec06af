"""The polygon geometry (osl_lite/geometry.py) and the polygon arena, against brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from osl_lite.geometry import Polygon, cast_rays_to_segments, polygon_from_value
from osl_lite.params import ConfigError
from osl_lite.sim.arena import FREE, OUTSIDE, Arena, Box, cast_ray_reference
from osl_lite.sim.polygon_arena import PolygonArena


def rotated_rectangle(cx, cy, w, h, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    corners = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]
    return Polygon(tuple((cx + c * x - s * y, cy + s * x + c * y) for x, y in corners))


TILT = math.radians(10.0)
ARENA = PolygonArena(
    rotated_rectangle(0.0, 0.9, 8.2, 3.3, TILT),
    (
        rotated_rectangle(-0.8, 0.4, 0.5, 0.8, TILT),
        rotated_rectangle(1.5, 1.6, 0.6, 0.6, TILT + 0.3),
        Polygon(((2.0, 0.0), (3.0, 0.2), (2.4, 0.5), (2.2, 1.2))),  # not convex
    ),
)


def point_in_polygon_reference(poly: Polygon, x: float, y: float) -> bool:
    """Winding angle: inside when the boundary turns once round the point (slow, float64)."""
    v = np.array(poly.vertices_m) - (x, y)
    a = np.arctan2(v[:, 1], v[:, 0])
    turn = np.angle(np.exp(1j * (np.roll(a, -1) - a))).sum()
    return abs(turn) > math.pi and poly.boundary_distance_m(x, y) > 1e-12


def test_polygon_is_stored_counter_clockwise_and_keeps_its_area():
    cw = Polygon(((0, 0), (0, 1), (2, 1), (2, 0)))
    assert cw.area_m2 == pytest.approx(2.0)
    assert cw.vertices_m[0] == (2.0, 0.0)  # reversed
    assert cw.is_axis_aligned_rectangle
    assert not rotated_rectangle(0, 0, 1, 1, 0.1).is_axis_aligned_rectangle


@pytest.mark.parametrize(
    ("value", "words"),
    [
        ([[0, 0], [1, 0]], "at least 3 vertices"),
        ([[0, 0], [1, 1], [2, 2]], "no area"),
        ([[0, 0], [2, 2], [2, 0], [0, 1]], "not simple"),
        ([[0, 0], [1, "a"], [0, 1]], "list of [x_m, y_m]"),
        ("square", "list of [x_m, y_m]"),
        ([[0, 0], [1, math.inf], [0, 1]], "finite"),
    ],
)
def test_bad_polygons_are_refused_naming_the_key(value, words):
    with pytest.raises(ConfigError, match="^walls: ") as err:
        polygon_from_value(value, "walls")
    assert words in str(err.value)


@settings(max_examples=200, deadline=None)
@given(st.floats(-5.0, 5.0), st.floats(-2.5, 4.0))
def test_containment_matches_the_winding_reference(x, y):
    for poly in (ARENA.walls, *ARENA.obstacles):
        assert poly.contains_point(x, y) == point_in_polygon_reference(poly, x, y)


def test_region_codes_through_the_raster_match_the_exact_ones():
    rng = np.random.default_rng(3)
    x = rng.uniform(-5.0, 5.0, 200_000)
    y = rng.uniform(-2.5, 4.0, 200_000)
    exact = ARENA.region_code_exact(x, y)
    assert np.array_equal(ARENA.region_code(x, y), exact)
    assert {OUTSIDE, FREE, 0, 1, 2} <= set(exact.tolist())
    assert max(ARENA.region_code(x, y).tolist()) < len(ARENA.obstacles)
    assert min(ARENA.region_code(x, y).tolist()) >= OUTSIDE


def test_region_codes_of_points_in_any_shape_keep_it():
    # a grid over the arena (many points near edges) and a small one across an edge (few),
    # off the grid lines that would put points exactly on an edge (either side's code)
    for gx, gy in (
        np.meshgrid(np.linspace(-5.0, 5.0, 301) + 1.3e-3, np.linspace(-2.5, 4.0, 157) + 0.7e-3),
        np.meshgrid(
            np.linspace(-0.02, 0.02, 3) + ARENA.segments[0, 0] / 2 + ARENA.segments[0, 2] / 2,
            np.linspace(-0.02, 0.02, 3) + ARENA.segments[0, 1] / 2 + ARENA.segments[0, 3] / 2,
        ),
    ):
        codes = ARENA.region_code(gx, gy)
        assert codes.shape == gx.shape
        assert np.array_equal(codes, ARENA.region_code_exact(gx, gy))
        assert len(set(codes.ravel().tolist())) > 1


@settings(max_examples=40, deadline=None)
@given(st.floats(-3.5, 3.5), st.floats(-0.2, 2.0), st.floats(-math.pi, math.pi))
def test_rays_meet_what_a_march_meets(x, y, angle):
    if ARENA.region_code_at(x, y) != FREE:
        return
    got = ARENA.cast_rays(x, y, np.array([angle]), 12.0)[0]
    ref = cast_ray_reference(ARENA, x, y, angle, 12.0)
    if got < ref - 2e-3:  # a ray that grazes a corner meets it; a march steps past it
        hit = (x + got * math.cos(angle), y + got * math.sin(angle))
        corners = [v for p in ARENA.obstacles for v in p.vertices_m]
        assert min(math.dist(hit, v) for v in corners) < 2e-3  # within one march step
    else:
        assert got == pytest.approx(ref, abs=2e-3)


def test_a_rotated_wall_is_met_where_the_line_is():
    # from the centre, straight up the arena's own axis: half the width 3.3 m away
    c = ARENA.walls.vertices_m
    cx = sum(p[0] for p in c) / 4
    cy = sum(p[1] for p in c) / 4
    up = TILT + math.pi / 2
    empty = PolygonArena(ARENA.walls)
    assert empty.cast_rays(cx, cy, np.array([up]), 10.0)[0] == pytest.approx(1.65)
    assert empty.cast_rays(cx, cy, np.array([up]), 1.0)[0] == math.inf


@settings(max_examples=100, deadline=None)
@given(st.floats(-4.5, 4.5), st.floats(-1.5, 3.0), st.floats(0.05, 0.4))
def test_disc_collisions_match_a_sampled_disc(x, y, r):
    angles = np.linspace(-math.pi, math.pi, 721)
    radii = np.linspace(0.0, r, 40)
    px = (x + np.outer(radii, np.cos(angles))).ravel()
    py = (y + np.outer(radii, np.sin(angles))).ravel()
    sampled = bool(ARENA.inside_obstacle(px, py).any())
    got = ARENA.disc_collides(x, y, r)
    margin = min(
        abs(float(p.boundary_distance_m(x, y)) - r) for p in (ARENA.walls, *ARENA.obstacles)
    )
    if margin > 0.01:  # sampling is exact enough away from grazing
        assert got == sampled
    assert bool(ARENA.disc_free(np.array(x), np.array(y), r)) == (not got) or margin <= 0.01


@settings(max_examples=100, deadline=None)
@given(st.floats(-3.5, 3.5), st.floats(-0.2, 2.0), st.floats(-3.5, 3.5), st.floats(-0.2, 2.0))
def test_line_of_sight_matches_a_sampled_segment(x0, y0, x1, y1):
    t = np.linspace(0.0, 1.0, 4001)
    sampled = not ARENA.inside_box(x0 + t * (x1 - x0), y0 + t * (y1 - y0)).any()
    got = ARENA.segment_clear(x0, y0, x1, y1)
    if got != sampled:  # only a cut thinner than the sampling may differ
        assert not got
        px, py = x0 + t * (x1 - x0), y0 + t * (y1 - y0)
        assert min(float(p.boundary_distance_m(px, py).min()) for p in ARENA.obstacles) < 1e-3


def test_axis_aligned_polygons_make_the_rectangle_arena_and_agree_with_it():
    walls = Polygon.rectangle(-4.4, 3.8, -1.0, 2.3)
    boxes = (Polygon.rectangle(-1.0, -0.5, 0.1, 0.95), Polygon.rectangle(0.5, 1.0, 1.3, 2.3))
    rect = Arena.from_polygons(walls, boxes)
    assert isinstance(rect, Arena)
    assert rect.boxes == (Box(-1.0, -0.5, 0.1, 0.95), Box(0.5, 1.0, 1.3, 2.3))
    assert rect.wall_polygon() == walls and rect.obstacle_polygons() == boxes
    poly = PolygonArena(walls, boxes)
    angles = np.linspace(-math.pi, math.pi, 360, endpoint=False)
    for x, y in ((-3.0, 0.5), (2.0, 1.0), (-0.75, 1.5)):
        assert np.allclose(rect.cast_rays(x, y, angles, 8.0), poly.cast_rays(x, y, angles, 8.0))
    rng = np.random.default_rng(5)
    px, py = rng.uniform(-5, 4, 20_000), rng.uniform(-1.5, 2.8, 20_000)
    assert np.array_equal(rect.region_code(px, py), poly.region_code(px, py))
    assert isinstance(Arena.from_polygons(ARENA.walls, ARENA.obstacles), PolygonArena)


def test_obstacles_outside_the_walls_are_refused():
    with pytest.raises(ConfigError, match=r"obstacles\[0\] is not inside the walls"):
        PolygonArena(Polygon.rectangle(0, 1, 0, 1), (Polygon.rectangle(0.5, 1.5, 0.2, 0.4),))


def test_puffs_slide_along_a_rotated_face_and_never_end_inside():
    rng = np.random.default_rng(7)
    box = ARENA.obstacles[0]
    x0, x1, y0, y1 = box.bounds_m
    ox = rng.uniform(x0 - 0.3, x1 + 0.3, 5000)
    oy = rng.uniform(y0 - 0.3, y1 + 0.3, 5000)
    free = ARENA.region_code_exact(ox, oy) == FREE
    ox, oy = ox[free], oy[free]
    dx, dy = rng.normal(0, 0.05, ox.size), rng.normal(0, 0.05, ox.size)
    x, y = ox + dx, oy + dy
    code = ARENA.region_code(x, y)
    entered = code >= 0
    assert entered.sum() > 50
    ARENA.keep_out(x, y, dx, dy, code)
    assert not (ARENA.region_code_exact(x, y) >= 0).any()
    assert np.array_equal(code, ARENA.region_code_exact(x, y))
    # a slide keeps the move's part along the face: never farther than the move itself
    moved = np.hypot(x - ox, y - oy)
    assert (moved <= np.hypot(dx, dy) + 1e-12).all()


def test_cast_rays_to_no_segments_meets_nothing():
    got = cast_rays_to_segments(0.0, 0.0, np.array([0.0, 1.0]), np.zeros((0, 4)), 5.0)
    assert np.isinf(got).all()


def test_region_codes_beside_every_edge_match_the_exact_ones():
    """Points within a raster cell of an edge: the cells that one edge's side decides."""
    rng = np.random.default_rng(4)
    segments = ARENA.segments
    s = rng.uniform(0.0, 1.0, (len(segments), 2000))
    off = rng.uniform(-0.03, 0.03, s.shape)
    x0, y0, x1, y1 = (segments[:, i : i + 1] for i in range(4))
    length = np.hypot(x1 - x0, y1 - y0)
    # along each edge, then off it along its normal
    x = (x0 + s * (x1 - x0) + off * (y1 - y0) / length).ravel()
    y = (y0 + s * (y1 - y0) - off * (x1 - x0) / length).ravel()
    away = np.abs(off.ravel()) > 1e-9  # not on the edge itself
    x, y = x[away], y[away]
    exact = ARENA.region_code_exact(x, y)
    assert np.array_equal(ARENA.region_code(x, y), exact)  # many at once
    few = [ARENA.region_code(x[i : i + 5], y[i : i + 5]) for i in range(0, 4000, 5)]
    assert np.array_equal(np.concatenate(few), exact[:4000])  # a few at a time


def test_region_codes_of_points_as_rows_are_the_pairs():
    """The plume's query, its puffs as the rows of one array (every fourth column, as in
    its state), on the polygon arena and the rectangle one."""
    rng = np.random.default_rng(6)
    state = np.stack([rng.uniform(-5.0, 5.0, 4000), rng.uniform(-2.5, 4.0, 4000)])[:, ::4]
    rectangle = Arena(-4.0, 4.0, -1.0, 2.0, boxes=(Box(0.0, 1.0, 0.0, 1.0),))
    for arena in (ARENA, rectangle):
        codes = arena.region_code_rows(state)
        assert np.array_equal(codes, arena.region_code(state[0].copy(), state[1].copy()))
        assert len(set(codes.tolist())) >= 3


def test_one_points_region_code_is_the_arrays():
    rng = np.random.default_rng(5)
    x = np.concatenate([rng.uniform(-5.0, 5.0, 3000), [np.nan, np.inf, 1e9]])
    y = np.concatenate([rng.uniform(-2.5, 4.0, 3000), [0.0, 0.0, -1e9]])
    scalar = [ARENA.region_code_at(a, b) for a, b in zip(x.tolist(), y.tolist())]
    assert scalar == ARENA.region_code(x, y).tolist()
    assert scalar[-3:] == [OUTSIDE] * 3


def test_the_rasters_clearance_answers_disc_collisions_as_the_polygons_do():
    rng = np.random.default_rng(11)
    x, y = rng.uniform(-4.6, 4.6, 4000), rng.uniform(-1.4, 3.2, 4000)
    radii = rng.uniform(0.0, 0.5, 4000)
    got = [ARENA.disc_collides(a, b, r) for a, b, r in zip(x, y, radii, strict=True)]
    exact = [ARENA.disc_collides_exact(a, b, r) for a, b, r in zip(x, y, radii, strict=True)]
    assert got == exact
    assert 0 < sum(got) < len(got)  # both answers occur
