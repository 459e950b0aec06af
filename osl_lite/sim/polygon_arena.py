"""A polygon arena: walls and obstacles of any shape and orientation, and its geometry queries.

The queries are those of the rectangle `Arena` (sim/arena.py), with the same conventions
(free = strictly inside the walls and not strictly inside an obstacle; `cast_rays` to the
first wall or obstacle edge, +inf beyond `max_range_m`), so the robot, the sensors, the
camera and the plume run on either. `x_min_m .. y_max_m` are the walls' bounding box: the
extent that grids over the arena (meander, Bayesian map, pictures) cover.

Many puffs ask for their region every step; a point-in-polygon test for each would be the
simulator's slowest part. `region_code` looks the point up in a raster of `RASTER_M` cells
that each hold their one region's code, or MIXED where a wall or obstacle edge passes
through the cell. Where exactly one edge passes near a cell (no vertex, no second edge),
the edge's line splits the cell in two: a point in it is inside that polygon when it lies
left of the edge (the vertices run counter-clockwise), one cross product. Only points in
cells near a vertex or near two polygons get the exact test (`region_code_exact`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from osl_lite.geometry import (
    Polygon,
    SegmentColumns,
    cast_rays_to_columns,
    polygon_from_value,
    segment_columns,
)
from osl_lite.params import ConfigError
from osl_lite.sim.arena import FREE, OUTSIDE

RASTER_M = 0.02  # raster cell of the region look-up [m] [G]: ~100 k cells for a lab room
MIXED = -3  # raster codes MIXED - j: polygon j's edge crosses the cell, ask that polygon
SCALAR_MAX = 16  # up to this many points near edges, `region_code` asks them one by one [G]
MIXED_SEVERAL = -1000  # raster code: several polygons' edges cross the cell, ask them all


@dataclass(frozen=True)
class PolygonArena:
    """Walls (one polygon) and obstacles (polygons inside them), map frame [m]."""

    walls: Polygon
    obstacles: tuple[Polygon, ...] = field(default=())

    def __post_init__(self) -> None:
        object.__setattr__(self, "walls", polygon_from_value(self.walls, "walls"))
        obstacles = tuple(
            polygon_from_value(o, f"obstacles[{i}]") for i, o in enumerate(self.obstacles)
        )
        object.__setattr__(self, "obstacles", obstacles)
        for i, o in enumerate(obstacles):
            v = np.array(o.vertices_m)
            inside = self.walls.contains(v[:, 0], v[:, 1]) | (
                self.walls.boundary_distance_m(v[:, 0], v[:, 1]) <= 1e-9
            )
            if not inside.all():
                raise ConfigError(f"obstacles[{i}] is not inside the walls")

    # ----------------------------------------------------------------- the Arena interface
    @property
    def x_min_m(self) -> float:
        return self.walls.bounds_m[0]

    @property
    def x_max_m(self) -> float:
        return self.walls.bounds_m[1]

    @property
    def y_min_m(self) -> float:
        return self.walls.bounds_m[2]

    @property
    def y_max_m(self) -> float:
        return self.walls.bounds_m[3]

    @property
    def boxes(self) -> tuple[()]:
        """No axis-aligned boxes: every obstacle is a polygon (`obstacles`)."""
        return ()

    def wall_polygon(self) -> Polygon:
        return self.walls

    def obstacle_polygons(self) -> tuple[Polygon, ...]:
        return self.obstacles

    @cached_property
    def segments(self) -> np.ndarray:
        """(K, 4) [x0, y0, x1, y1]: every wall edge, then every obstacle edge; read-only."""
        segs = np.concatenate([self.walls.edges] + [o.edges for o in self.obstacles])
        segs.setflags(write=False)
        return segs

    # ----------------------------------------------------------------- point queries
    def region_code_exact(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Per point: OUTSIDE (-2), FREE (-1) or k >= 0 inside obstacle k, by the polygons."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        code = np.where(self.walls.contains(x, y), FREE, OUTSIDE).astype(np.int16)
        for k, o in enumerate(self.obstacles):
            code[(code == FREE) & o.contains(x, y)] = k
        return code

    @cached_property
    def _raster(self) -> tuple[float, float, int, int, np.ndarray, np.ndarray, np.ndarray]:
        """(x0, y0, nx, ny, codes, edge, clearance), each array (nx, ny) raveled.

        `codes`: per RASTER_M cell, its one region's code; where one polygon's edge passes
        through the cell, MIXED - j (j = 0 the walls, k + 1 obstacle k); where several do,
        MIXED_SEVERAL. `edge`: the row of `segments` of the one edge near the cell, or -1
        (none, or more than one). A border of OUTSIDE cells, wholly beyond the walls'
        bounding box, is where every point off the raster is looked up. `clearance`: for a
        free cell, a lower bound [m] on the distance from any of its points to every edge
        (its centre's less `reach`), else -inf.
        """
        x0, x1, y0, y1 = self.walls.bounds_m
        x0, y0 = x0 - RASTER_M, y0 - RASTER_M
        nx = math.ceil((x1 - x0) / RASTER_M) + 2
        ny = math.ceil((y1 - y0) / RASTER_M) + 2
        cx = x0 + (np.arange(nx) + 0.5) * RASTER_M
        cy = y0 + (np.arange(ny) + 0.5) * RASTER_M
        gx, gy = np.meshgrid(cx, cy, indexing="ij")
        codes = self.region_code_exact(gx, gy)
        # a cell is one region when no edge comes within half its diagonal of its centre
        reach = 0.5 * math.sqrt(2.0) * RASTER_M * (1.0 + 1e-6)
        near = np.zeros(codes.shape, dtype=np.int16)
        nearest = np.full(codes.shape, math.inf)  # to any edge, from the cell's centre [m]
        for j, poly in enumerate((self.walls, *self.obstacles)):
            distance = poly.boundary_distance_m(gx, gy)
            np.minimum(nearest, distance, out=nearest)
            crossed = distance <= reach
            codes[crossed] = np.where(near[crossed] > 0, MIXED_SEVERAL, MIXED - j)
            near[crossed] += 1
        edges_near = np.zeros(codes.shape, dtype=np.int16)
        edge = np.full(codes.shape, -1, dtype=np.int32)
        for row, segment in enumerate(self.segments):
            crossed = _segment_distance_m(gx, gy, segment) <= reach
            edges_near[crossed] += 1
            edge[crossed] = row
        edge[edges_near != 1] = -1
        for border in (codes[0], codes[-1], codes[:, 0], codes[:, -1]):
            border[...] = OUTSIDE
        codes.setflags(write=False)
        edge.setflags(write=False)
        # no point of a cell is nearer an edge than its centre's distance less `reach`
        clearance = np.where(codes == FREE, nearest - reach, -math.inf)
        clearance.setflags(write=False)
        return x0, y0, nx, ny, codes.ravel(), edge.ravel(), clearance.ravel()

    @cached_property
    def _edge_sides(self) -> np.ndarray:
        """(6, K) per row of `segments`: x0, y0, the edge vector (ex, ey), then the code
        left of it (inside its polygon) and right of it."""
        table = np.empty((6, self.segments.shape[0]))
        table[:2] = self.segments[:, :2].T
        table[2:4] = (self.segments[:, 2:] - self.segments[:, :2]).T
        row = 0
        for k, poly in enumerate((self.walls, *self.obstacles)):
            count = poly.edges.shape[0]
            # the walls: inside free, outside OUTSIDE; obstacle k - 1: inside it, outside free
            table[4:, row : row + count] = np.array(
                [[FREE], [OUTSIDE]] if k == 0 else [[k - 1], [FREE]]
            )
            row += count
        table.setflags(write=False)
        return table

    def region_code(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """`region_code_exact`, through the raster (the same codes, tested, but for a point
        exactly on an edge, which may get either side's, as the rectangle arena's)."""
        x = np.asarray(x, dtype=float)
        if x.ndim != 1:  # the points in a row, the codes in their shape
            shape = x.shape
            return self.region_code(x.ravel(), np.asarray(y, dtype=float).ravel()).reshape(shape)
        points = np.empty((2,) + x.shape)
        points[0] = x
        points[1] = y
        return self.region_code_rows(points)

    def region_code_rows(self, points: np.ndarray) -> np.ndarray:
        """`region_code` of points given as the rows (x, y) of one (2, n) array [m], as the
        plume keeps its puffs (no copy into one)."""
        x, y = points[0], points[1]
        _, _, _, ny, codes, edge, _ = self._raster
        origin, last = self._raster_columns
        # the cell (i, j) = ((x - x0) / RASTER_M, (y - y0) / RASTER_M), both axes at once;
        # off the raster (or not a number) the nearest border cell. By arithmetic, not a
        # binary search over the cells' edges: within a trial a search's branches
        # mispredict and cost ~9 us a step (a micro-benchmark that asks the same points
        # again and again hides that)
        f = points - origin
        f /= RASTER_M
        ij = np.fmin(np.fmax(f, 0.0, out=f), last, out=f).astype(np.intp)
        cell = ij[0] * ny
        cell += ij[1]
        out = codes.take(cell)
        mixed = (out <= MIXED).nonzero()[0]  # np.flatnonzero's, without its wrappers
        if mixed.size == 0:
            return out
        if mixed.size <= SCALAR_MAX:  # a few points near an edge: scalar code is cheaper
            for k, c, a, b in zip(
                mixed.tolist(),
                cell.take(mixed).tolist(),
                x.take(mixed).tolist(),
                y.take(mixed).tolist(),
            ):
                out[k] = self._mixed_cell_code(c, a, b)
            return out
        row = edge.take(cell.take(mixed))
        one = row >= 0
        if one.any():  # one edge near: the side of its line
            at, sides = mixed[one], self._edge_sides[:, row[one]]
            left = sides[2] * (y[at] - sides[1]) - sides[3] * (x[at] - sides[0]) > 0.0
            out[at] = np.where(left, sides[4], sides[5])
        for k in mixed[~one].tolist():  # near a vertex or two polygons: few points
            out[k] = self._exact_code_at(float(x[k]), float(y[k]))
        return out

    @cached_property
    def _raster_columns(self) -> tuple[np.ndarray, np.ndarray]:
        """The raster's origin (x0, y0) [m] and its last cell (nx - 1, ny - 1), as columns."""
        x0, y0, nx, ny, _, _, _ = self._raster
        return np.array([[x0], [y0]]), np.array([[nx - 1.0], [ny - 1.0]])

    def region_code_at(self, x: float, y: float) -> int:
        """`region_code` of one point, in scalar code (the same raster and edge sides)."""
        x0, y0, nx, ny, codes, _, _ = self._raster
        i = math.floor((x - x0) / RASTER_M) if math.isfinite(x) else -1
        j = math.floor((y - y0) / RASTER_M) if math.isfinite(y) else -1
        if not (0 <= i < nx and 0 <= j < ny):
            return OUTSIDE
        code = int(codes[i * ny + j])
        if code > MIXED:
            return code
        return self._mixed_cell_code(i * ny + j, x, y)

    def _mixed_cell_code(self, cell: int, x: float, y: float) -> int:
        """The code of (x, y) in raster cell `cell`, one that an edge crosses: the side of
        that edge's line when it is the only one near, else the polygons'."""
        row = int(self._raster[5][cell])
        if row >= 0:
            ax, ay, ex, ey, left, right = self._edge_side_rows[row]
            return int(left if ex * (y - ay) - ey * (x - ax) > 0.0 else right)
        return self._exact_code_at(x, y)

    def _exact_code_at(self, x: float, y: float) -> int:
        """`region_code_exact` of one point, in scalar code."""
        if not self.walls.contains_point(x, y):
            return OUTSIDE
        for k, o in enumerate(self.obstacles):
            if o.contains_point(x, y):
                return k
        return FREE

    @cached_property
    def _edge_side_rows(self) -> list[list[float]]:
        """`_edge_sides` per edge, as plain floats for the scalar code."""
        return self._edge_sides.T.tolist()

    def inside_walls(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """True where (x, y) lies strictly inside the walls."""
        return self.walls.contains(x, y)

    def inside_box(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """True where (x, y) lies strictly inside any obstacle (the rectangle arena's name)."""
        inside = np.zeros(np.shape(x), dtype=bool)
        for o in self.obstacles:
            inside |= o.contains(x, y)
        return inside

    def inside_obstacle(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """True where (x, y) is not free: inside an obstacle, or on/outside the walls."""
        return ~self.inside_walls(x, y) | self.inside_box(x, y)

    def disc_collides(self, x: float, y: float, radius_m: float) -> bool:
        """True when a disc of `radius_m` at (x, y) touches a wall or overlaps an obstacle.

        A disc in a free raster cell whose clearance exceeds its radius touches nothing (the
        robot's every step asks: one look-up); the polygons answer the rest."""
        x0, y0, nx, ny, _, _, clearance = self._raster
        if math.isfinite(x) and math.isfinite(y):
            i, j = math.floor((x - x0) / RASTER_M), math.floor((y - y0) / RASTER_M)
            if 0 <= i < nx and 0 <= j < ny and clearance[i * ny + j] > radius_m:
                return False
        return self.disc_collides_exact(x, y, radius_m)

    def disc_collides_exact(self, x: float, y: float, radius_m: float) -> bool:
        """`disc_collides` by the polygons alone."""
        if not self.walls.contains_point(x, y) or self.walls.boundary_distance_at(x, y) <= radius_m:
            return True
        return any(o.disc_touches(x, y, radius_m) for o in self.obstacles)

    def disc_free(self, x: np.ndarray, y: np.ndarray, radius_m: float) -> np.ndarray:
        """True where a disc of `radius_m` at (x, y) touches no wall and no obstacle."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        free = self.walls.contains(x, y) & (self.walls.boundary_distance_m(x, y) > radius_m)
        for o in self.obstacles:
            free &= ~o.contains(x, y) & (o.boundary_distance_m(x, y) >= radius_m)
        return free

    # ----------------------------------------------------------------- line queries
    def segment_clear(self, x0: float, y0: float, x1: float, y1: float) -> bool:
        """True when the segment crosses no obstacle's inside (line of sight)."""
        return not any(o.segment_crosses_inside(x0, y0, x1, y1) for o in self.obstacles)

    def cast_rays(
        self, x: float, y: float, angles_rad: np.ndarray, max_range_m: float
    ) -> np.ndarray:
        """Distance [m] from (x, y) along each world angle to the first wall or obstacle edge."""
        return cast_rays_to_columns(x, y, angles_rad, self._segment_columns, max_range_m)

    @cached_property
    def _segment_columns(self) -> SegmentColumns:
        return segment_columns(self.segments)

    # ----------------------------------------------------------------- puffs
    def keep_out(
        self, x: np.ndarray, y: np.ndarray, dx: np.ndarray, dy: np.ndarray, code: np.ndarray
    ) -> None:
        """Correct, in place, the puffs that the move (dx, dy) took into an obstacle.

        As the rectangle arena's rule: the puff slides along the edge it crossed, keeping the
        move's part along the edge and dropping its part along the edge's normal n:

            p = p_old + d - (d . n) n

        A puff still inside an obstacle after that stays at its old position. `code` is
        updated for the corrected positions.
        """
        blocked = (code >= 0).nonzero()[0]
        if blocked.size == 0:
            return
        # Few puffs are blocked in a step: scalar code is cheaper than arrays of a handful
        edges = self._edge_lists
        for i, k, ex, ey, mx, my in zip(
            blocked.tolist(),
            code[blocked].tolist(),
            x[blocked].tolist(),
            y[blocked].tolist(),
            dx[blocked].tolist(),
            dy[blocked].tolist(),
        ):
            ox, oy = ex - mx, ey - my
            nx, ny = _crossed_edge_normal(edges[k], ox, oy, ex, ey)
            dn = mx * nx + my * ny
            rx, ry = ox + mx - dn * nx, oy + my - dn * ny
            new_code = self.region_code_at(rx, ry)
            if new_code >= 0:  # still inside an obstacle: stay at the old position
                rx, ry, new_code = ox, oy, FREE
            x[i] = rx
            y[i] = ry
            code[i] = new_code

    @cached_property
    def _edge_lists(self) -> tuple[list[list[float]], ...]:
        """Each obstacle's edges as plain lists, for the scalar loop of `keep_out`."""
        return tuple(o.edges.tolist() for o in self.obstacles)


def _crossed_edge_normal(
    edges: list[list[float]], x0: float, y0: float, x1: float, y1: float
) -> tuple[float, float]:
    """The unit normal of the edge that the move (x0, y0) -> (x1, y1) crosses first.

    When the move crosses no edge (it started inside), the edge nearest the end point.
    """
    best_t, best = math.inf, None
    dx, dy = x1 - x0, y1 - y0
    for ax, ay, bx, by in edges:
        ex, ey = bx - ax, by - ay
        denom = dx * ey - dy * ex
        if denom == 0.0:
            continue
        t = ((ax - x0) * ey - (ay - y0) * ex) / denom
        s = ((ax - x0) * dy - (ay - y0) * dx) / denom
        if 0.0 <= t <= 1.0 and 0.0 <= s <= 1.0 and t < best_t:
            best_t, best = t, (ax, ay, bx, by)
    if best is None:
        best = min(edges, key=lambda e: _point_segment_distance_m(x1, y1, *e))
    ax, ay, bx, by = best
    length = math.hypot(bx - ax, by - ay)
    return ((by - ay) / length, -(bx - ax) / length)


def _segment_distance_m(x: np.ndarray, y: np.ndarray, segment: np.ndarray) -> np.ndarray:
    """Distance [m] from each point (x, y) to the segment [x0, y0, x1, y1] (vectorised)."""
    x0, y0, x1, y1 = segment.tolist()
    ex, ey = x1 - x0, y1 - y0
    # the nearest point a + s e: s = clip(((p - a) . e) / |e|^2, 0, 1)
    s = np.clip(((x - x0) * ex + (y - y0) * ey) / (ex * ex + ey * ey), 0.0, 1.0)
    return np.hypot(x - (x0 + s * ex), y - (y0 + s * ey))


def _point_segment_distance_m(
    x: float, y: float, ax: float, ay: float, bx: float, by: float
) -> float:
    """Distance [m] from (x, y) to the segment a-b: to a + s (b - a), s clipped to [0, 1]."""
    ex, ey = bx - ax, by - ay
    s = min(1.0, max(0.0, ((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey)))
    return math.hypot(x - (ax + s * ex), y - (ay + s * ey))
