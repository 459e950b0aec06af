"""Polygons in the plane: the walls and obstacles of an arena, in the robot's map frame [m].

One home for the plane geometry that both the robot (a site's walls, "pose past a wall") and
the simulator (a polygon arena's laser, collisions and puffs) need; it imports nothing of
either. A polygon is simple (no edge crosses another) and stored counter-clockwise, so each
edge's inward normal is its direction turned +90 deg.

Conventions:
- A point is *inside* when it lies strictly inside: on an edge is not inside.
- A ray p(t) = p + t (cos a, sin a), t > 0, meets the segment a + s (b - a), s in [0, 1], at

      t = cross(a - p, b - a) / cross(d, b - a),   s = cross(a - p, d) / cross(d, b - a),

  with cross(u, v) = u_x v_y - u_y v_x; parallel segments (cross = 0) are never met.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from osl_lite.params import ConfigError, show

MAX_VERTICES = 1000  # a site's wall or obstacle [G]: far more than any room needs


@dataclass(frozen=True)
class Polygon:
    """A simple polygon: its vertices [m] in order, at least 3, stored counter-clockwise."""

    vertices_m: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        pts = tuple((float(x), float(y)) for x, y in self.vertices_m)
        if len(pts) < 3:
            raise ConfigError(f"a polygon needs at least 3 vertices, got {len(pts)}")
        if len(pts) > MAX_VERTICES:
            raise ConfigError(f"a polygon has at most {MAX_VERTICES} vertices, got {len(pts)}")
        if not all(math.isfinite(v) for p in pts for v in p):
            raise ConfigError("polygon vertices must be finite numbers [m]")
        area = _signed_area(pts)
        if abs(area) < 1e-9:
            raise ConfigError("polygon has no area (its vertices are on one line)")
        if area < 0.0:
            pts = pts[::-1]
        object.__setattr__(self, "vertices_m", pts)
        crossing = _first_crossing(pts)
        if crossing is not None:
            i, j = crossing
            raise ConfigError(
                f"polygon is not simple: edge {i} (from vertex {i}) crosses edge {j} "
                "(list the vertices in order round the boundary)"
            )

    @classmethod
    def rectangle(cls, x_min_m: float, x_max_m: float, y_min_m: float, y_max_m: float) -> Polygon:
        """The axis-aligned rectangle x_min..x_max, y_min..y_max [m]."""
        return cls(((x_min_m, y_min_m), (x_max_m, y_min_m), (x_max_m, y_max_m), (x_min_m, y_max_m)))

    # ----------------------------------------------------------------- properties
    @cached_property
    def edges(self) -> np.ndarray:
        """(K, 4) [x0, y0, x1, y1] per edge, counter-clockwise; read-only."""
        v = np.array(self.vertices_m, dtype=float)
        e = np.concatenate((v, np.roll(v, -1, axis=0)), axis=1)
        e.setflags(write=False)
        return e

    @cached_property
    def bounds_box_m(self) -> tuple[float, float, float, float]:
        """`bounds_m`, computed once."""
        return self.bounds_m

    @property
    def bounds_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the vertices [m]."""
        xs = [p[0] for p in self.vertices_m]
        ys = [p[1] for p in self.vertices_m]
        return (min(xs), max(xs), min(ys), max(ys))

    @property
    def area_m2(self) -> float:
        """The enclosed area [m^2] (shoelace formula)."""
        return _signed_area(self.vertices_m)

    @property
    def is_axis_aligned_rectangle(self) -> bool:
        """True when the polygon is a rectangle with edges along x and y."""
        if len(self.vertices_m) != 4:
            return False
        x0, x1, y0, y1 = self.bounds_m
        return set(self.vertices_m) == {(x0, y0), (x1, y0), (x1, y1), (x0, y1)}

    def as_lists(self) -> list[list[float]]:
        """The vertices as [[x, y], ...], as a TOML file writes them."""
        return [[x, y] for x, y in self.vertices_m]

    # ----------------------------------------------------------------- point queries
    def crossing_odd(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The crossing-number test alone: `contains` but for points exactly on an edge,
        which may come out either way (the fast test of the polygon arena's raster)."""
        px, py = np.asarray(x, dtype=float)[..., None], np.asarray(y, dtype=float)[..., None]
        x0, y0, x1, y1 = self.edges.T
        straddles = (y0 > py) != (y1 > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = x0 + (py - y0) * (x1 - x0) / (y1 - y0)
        return np.count_nonzero(straddles & (px < x_cross), axis=-1) % 2 == 1

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """True where (x, y) lies strictly inside (vectorised over points).

        Crossing number: a point is inside when a ray towards +x crosses the boundary an odd
        number of times; an edge counts when it straddles the point's y (half-open, so a
        vertex is counted once) and its crossing is right of the point. A point on an edge
        is then excluded by its distance to the boundary.
        """
        # x where each edge crosses the horizontal line through the point: crossing_odd
        return self.crossing_odd(x, y) & (self.boundary_distance_m(x, y) > 1e-12)

    @cached_property
    def _edge_tuples(self) -> tuple[tuple[float, float, float, float], ...]:
        """The edges as plain floats: one point's queries run faster without numpy."""
        return tuple(tuple(e) for e in self.edges.tolist())

    def contains_point(self, x: float, y: float) -> bool:
        """`contains` of one point, in scalar code (the same crossing number)."""
        odd = False
        for x0, y0, x1, y1 in self._edge_tuples:
            if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
                odd = not odd
        return odd and self.boundary_distance_at(x, y) > 1e-12

    def boundary_distance_at(self, x: float, y: float) -> float:
        """`boundary_distance_m` of one point, in scalar code."""
        best = math.inf
        for x0, y0, x1, y1 in self._edge_tuples:
            ex, ey = x1 - x0, y1 - y0
            s = min(1.0, max(0.0, ((x - x0) * ex + (y - y0) * ey) / (ex * ex + ey * ey)))
            best = min(best, math.hypot(x - (x0 + s * ex), y - (y0 + s * ey)))
        return best

    def boundary_distance_m(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Distance [m] from (x, y) to the nearest point of the boundary (vectorised)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        px, py = x[..., None], y[..., None]
        x0, y0, x1, y1 = self.edges.T
        ex, ey = x1 - x0, y1 - y0
        # the nearest point of edge a + s e: s = clip(((p - a) . e) / |e|^2, 0, 1)
        s = np.clip(((px - x0) * ex + (py - y0) * ey) / (ex * ex + ey * ey), 0.0, 1.0)
        return np.hypot(px - (x0 + s * ex), py - (y0 + s * ey)).min(axis=-1)

    def disc_touches(self, x: float, y: float, radius_m: float) -> bool:
        """True when a disc of `radius_m` at (x, y) overlaps the polygon's inside or edge."""
        x0, x1, y0, y1 = self.bounds_box_m
        if x < x0 - radius_m or x > x1 + radius_m or y < y0 - radius_m or y > y1 + radius_m:
            return False  # the disc does not reach the bounding box
        return self.contains_point(x, y) or self.boundary_distance_at(x, y) < radius_m

    # ----------------------------------------------------------------- line queries
    def segment_crosses_inside(self, x0: float, y0: float, x1: float, y1: float) -> bool:
        """True when the segment (x0, y0)-(x1, y1) passes through the inside.

        The segment is cut at every edge it meets; it passes through the inside when the
        midpoint of one of its pieces is inside. Grazing a vertex or running along an edge
        does not count.
        """
        bx0, bx1, by0, by1 = self.bounds_box_m
        if max(x0, x1) <= bx0 or min(x0, x1) >= bx1 or max(y0, y1) <= by0 or min(y0, y1) >= by1:
            return False  # the segment does not reach into the bounding box
        ts = [0.0, 1.0]
        dx, dy = x1 - x0, y1 - y0
        for ax, ay, bx, by in self._edge_tuples:
            ex, ey = bx - ax, by - ay
            denom = dx * ey - dy * ex
            if denom == 0.0:
                continue
            t = ((ax - x0) * ey - (ay - y0) * ex) / denom
            s = ((ax - x0) * dy - (ay - y0) * dx) / denom
            if 0.0 < t < 1.0 and 0.0 <= s <= 1.0:
                ts.append(t)
        ts.sort()
        mids = [0.5 * (a + b) for a, b in itertools.pairwise(ts) if b - a > 1e-12]
        return any(self.contains_point(x0 + t * dx, y0 + t * dy) for t in mids)


def cast_rays_to_segments(
    x: float, y: float, angles_rad: np.ndarray, segments: np.ndarray, max_range_m: float
) -> np.ndarray:
    """Distance [m] from (x, y) along each world angle to the first of `segments` (K, 4).

    The equation is the module docstring's, vectorised over segments x beams; +inf where no
    segment is met within `max_range_m`.
    """
    return cast_rays_to_columns(x, y, angles_rad, segment_columns(segments), max_range_m)


SegmentColumns = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def segment_columns(segments: np.ndarray) -> SegmentColumns:
    """Segments (K, 4) [x0, y0, x1, y1] as the columns (K, 1) that the ray cast needs: the
    start a [m] and the vector e = b - a [m], (a_x, a_y, e_x, e_y); an arena keeps them."""
    ax, ay, bx, by = (np.asarray(segments, dtype=float)[:, i : i + 1] for i in range(4))
    return ax.copy(), ay.copy(), bx - ax, by - ay


def cast_rays_to_columns(
    x: float, y: float, angles_rad: np.ndarray, columns: SegmentColumns, max_range_m: float
) -> np.ndarray:
    """`cast_rays_to_segments` of the segments' `segment_columns`."""
    angles = np.asarray(angles_rad, dtype=float)
    ax, ay, ex, ey = columns
    if ax.shape[0] == 0:
        return np.full(angles.shape, math.inf)
    dx, dy = np.cos(angles), np.sin(angles)
    qx, qy = ax - x, ay - y
    with np.errstate(divide="ignore", invalid="ignore"):
        # t = cross(a - p, e) / cross(d, e),  s = cross(a - p, d) / cross(d, e)
        denom = dx * ey
        denom -= dy * ex
        t = (qx * ey - qy * ex) / denom
        s = qx * dy
        s -= qy * dx
        s /= denom
    # a beam parallel to a segment (denom 0) gets s = +-inf or NaN, which fails 0 <= s <= 1
    hit = t > 0.0
    hit &= s >= 0.0
    hit &= s <= 1.0
    dist = np.minimum.reduce(t, axis=0, where=hit, initial=math.inf)
    dist[~(dist <= max_range_m)] = math.inf
    return dist


def polygon_from_value(value: object, key: str) -> Polygon:
    """A polygon from a TOML value [[x, y], ...] [m]; ConfigError naming `key` otherwise."""
    if isinstance(value, Polygon):
        return value
    if not isinstance(value, (list, tuple)) or not all(
        isinstance(p, (list, tuple))
        and len(p) == 2
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in p)
        for p in value
    ):
        raise ConfigError(f"{key}: expected a list of [x_m, y_m] vertices, got {show(value)}")
    try:
        return Polygon(tuple((float(px), float(py)) for px, py in value))
    except ConfigError as exc:
        raise ConfigError(f"{key}: {exc}") from None


def _signed_area(pts: tuple[tuple[float, float], ...]) -> float:
    """Shoelace formula: A = 1/2 sum (x_i y_{i+1} - x_{i+1} y_i), positive counter-clockwise."""
    n = len(pts)
    return 0.5 * sum(
        pts[i][0] * pts[(i + 1) % n][1] - pts[(i + 1) % n][0] * pts[i][1] for i in range(n)
    )


def _first_crossing(pts: tuple[tuple[float, float], ...]) -> tuple[int, int] | None:
    """The first pair of non-adjacent edges (i, j) that touch or cross, or None."""
    n = len(pts)
    for i in range(n):
        a, b = pts[i], pts[(i + 1) % n]
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue  # adjacent edges share a vertex
            if _segments_touch(a, b, pts[j], pts[(j + 1) % n]):
                return (i, j)
    return None


def _segments_touch(
    a: tuple[float, float], b: tuple[float, float], c: tuple[float, float], d: tuple[float, float]
) -> bool:
    """True when the closed segments ab and cd share a point (orientation tests)."""

    def orient(p, q, r) -> float:  # cross(q - p, r - p)
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    def on_segment(p, q, r) -> bool:  # r on pq, given collinear
        return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(
            p[1], q[1]
        )

    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    if (o1 > 0) != (o2 > 0) and (o3 > 0) != (o4 > 0) and o1 and o2 and o3 and o4:
        return True
    return (
        (o1 == 0 and on_segment(a, b, c))
        or (o2 == 0 and on_segment(a, b, d))
        or (o3 == 0 and on_segment(c, d, a))
        or (o4 == 0 and on_segment(c, d, b))
    )
