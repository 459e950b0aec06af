"""The arena: a rectangle of walls with axis-aligned box obstacles, and its geometry queries.

Everything is in the world frame, metres. Boxes are solid prisms taller than anything the
simulator models (robot, laser plane, plume), so the geometry is 2-D. All walls and box faces
are axis-aligned, which keeps the ray cast to a few array operations over (beams x boxes).

Conventions:
- A point is *free* when it lies strictly inside the walls and not strictly inside any box.
- `cast_rays` returns the distance along each ray to the first wall or box face, or +inf
  when nothing is hit within `max_range_m`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from osl_lite.geometry import Polygon
from osl_lite.params import ConfigError

if TYPE_CHECKING:
    from osl_lite.sim.polygon_arena import PolygonArena

OUTSIDE = -2  # region code: on or beyond the walls
FREE = -1  # region code: free space; a code k >= 0 means inside box k


@dataclass(frozen=True)
class Box:
    """An axis-aligned rectangular obstacle [m]."""

    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float

    def __post_init__(self) -> None:
        if not (self.x_min_m < self.x_max_m and self.y_min_m < self.y_max_m):
            raise ConfigError(f"box has no area: {self}")


@dataclass(frozen=True)
class Arena:
    """The walls x_min..x_max, y_min..y_max [m] and the obstacle boxes inside them."""

    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float
    boxes: tuple[Box, ...] = ()

    def __post_init__(self) -> None:
        if not (self.x_min_m < self.x_max_m and self.y_min_m < self.y_max_m):
            raise ConfigError(f"arena has no area: {self}")
        # A TOML override gives boxes as [x_min, x_max, y_min, y_max] lists or tables.
        object.__setattr__(self, "boxes", tuple(_as_box(b) for b in self.boxes))
        for b in self.boxes:
            if not (
                self.x_min_m <= b.x_min_m
                and b.x_max_m <= self.x_max_m
                and self.y_min_m <= b.y_min_m
                and b.y_max_m <= self.y_max_m
            ):
                raise ConfigError(f"box {b} is not inside the walls")

    # ----------------------------------------------------------------- cached geometry
    @cached_property
    def box_bounds(self) -> np.ndarray:
        """(K, 4) array of [x_min, x_max, y_min, y_max] per box [m]; read-only."""
        bounds = np.array(
            [[b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m] for b in self.boxes], dtype=float
        ).reshape(-1, 4)
        bounds.setflags(write=False)
        return bounds

    @cached_property
    def _rectangles(self) -> np.ndarray:
        """(1 + K, 4) [x_min, x_max, y_min, y_max]: the walls' rectangle, then the boxes."""
        walls = [[self.x_min_m, self.x_max_m, self.y_min_m, self.y_max_m]]
        rects = np.array(walls + self.box_bounds.tolist(), dtype=float)
        rects.setflags(write=False)
        return rects

    @cached_property
    def _region_grid(self) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
        """The plane cut at every wall and box edge: (x edges, y edges, n_y cells, codes).

        Cell (i, j) spans x_edges[i-1] < x <= x_edges[i] (likewise y); cells beyond the
        first or last edge lie outside the walls. Each cell holds one region code.
        """
        rects = self._rectangles
        x_edges = np.unique(rects[:, :2])
        y_edges = np.unique(rects[:, 2:])
        cx = np.concatenate(
            ([x_edges[0] - 1.0], 0.5 * (x_edges[1:] + x_edges[:-1]), [x_edges[-1] + 1.0])
        )
        cy = np.concatenate(
            ([y_edges[0] - 1.0], 0.5 * (y_edges[1:] + y_edges[:-1]), [y_edges[-1] + 1.0])
        )
        gx, gy = np.meshgrid(cx, cy, indexing="ij")
        codes = np.where(self.inside_walls(gx, gy), FREE, OUTSIDE).astype(np.int16)
        for k, (x0, x1, y0, y1) in enumerate(self.box_bounds):
            codes[(gx > x0) & (gx < x1) & (gy > y0) & (gy < y1)] = k
        codes = codes.ravel()
        codes.setflags(write=False)
        return x_edges, y_edges, cy.size, codes

    # ----------------------------------------------------------------- point queries
    def region_code(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Per point: OUTSIDE (-2) beyond the walls, FREE (-1), or k >= 0 inside box k.

        Fast path for many points: two binary searches over the (few) edges and a table
        look-up. A point exactly on an edge gets the code of the cell below or left of the
        edge; elsewhere it agrees with `inside_walls` / `inside_box` exactly (tested).
        """
        x_edges, y_edges, n_y, codes = self._region_grid
        cell = np.searchsorted(x_edges, x)
        cell *= n_y
        cell += np.searchsorted(y_edges, y)
        return codes.take(cell)

    def region_code_rows(self, points: np.ndarray) -> np.ndarray:
        """`region_code` of points given as the rows (x, y) of one (2, n) array [m]."""
        return self.region_code(points[0], points[1])

    def region_code_at(self, x: float, y: float) -> int:
        """`region_code` of one point, in scalar code (exact: strict inequalities)."""
        if not (self.x_min_m < x < self.x_max_m and self.y_min_m < y < self.y_max_m):
            return OUTSIDE
        for k, b in enumerate(self.boxes):
            if b.x_min_m < x < b.x_max_m and b.y_min_m < y < b.y_max_m:
                return k
        return FREE

    def inside_walls(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """True where (x, y) lies strictly inside the walls."""
        return (x > self.x_min_m) & (x < self.x_max_m) & (y > self.y_min_m) & (y < self.y_max_m)

    def inside_box(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """True where (x, y) lies strictly inside any box (vectorised over points x boxes)."""
        b = self.box_bounds
        if b.shape[0] == 0:
            return np.zeros(np.shape(x), dtype=bool)
        x = np.asarray(x, dtype=float)[..., None]
        y = np.asarray(y, dtype=float)[..., None]
        return ((x > b[:, 0]) & (x < b[:, 1]) & (y > b[:, 2]) & (y < b[:, 3])).any(axis=-1)

    def inside_obstacle(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """True where (x, y) is not free: inside a box, or on/outside the walls."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        return ~self.inside_walls(x, y) | self.inside_box(x, y)

    def disc_collides(self, x: float, y: float, radius_m: float) -> bool:
        """True when a disc of `radius_m` centred at (x, y) touches a wall or overlaps a box."""
        if (
            x - radius_m <= self.x_min_m
            or x + radius_m >= self.x_max_m
            or y - radius_m <= self.y_min_m
            or y + radius_m >= self.y_max_m
        ):
            return True
        for b in self.boxes:
            # Nearest point of the box to the centre: clamp the centre into the box.
            nx = min(max(x, b.x_min_m), b.x_max_m)
            ny = min(max(y, b.y_min_m), b.y_max_m)
            if (x - nx) ** 2 + (y - ny) ** 2 < radius_m * radius_m:
                return True
        return False

    def disc_free(self, x: np.ndarray, y: np.ndarray, radius_m: float) -> np.ndarray:
        """True where a disc of `radius_m` centred at (x, y) touches no wall and no box."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        free = (
            (x - radius_m > self.x_min_m)
            & (x + radius_m < self.x_max_m)
            & (y - radius_m > self.y_min_m)
            & (y + radius_m < self.y_max_m)
        )
        for x0, x1, y0, y1 in self.box_bounds.tolist():
            # the box's nearest point to the centre: clamp the centre into the box
            dx = x - np.clip(x, x0, x1)
            dy = y - np.clip(y, y0, y1)
            free &= dx * dx + dy * dy >= radius_m * radius_m
        return free

    # ----------------------------------------------------------------- as polygons
    def wall_polygon(self) -> Polygon:
        """The walls' rectangle as a polygon."""
        return Polygon.rectangle(self.x_min_m, self.x_max_m, self.y_min_m, self.y_max_m)

    def obstacle_polygons(self) -> tuple[Polygon, ...]:
        """Each box as a polygon."""
        return tuple(
            Polygon.rectangle(b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m) for b in self.boxes
        )

    @staticmethod
    def from_polygons(walls: Polygon, obstacles: tuple[Polygon, ...] = ()) -> Arena | PolygonArena:
        """The arena of these polygons: this rectangle class where every one is an axis-aligned
        rectangle (its fast queries), else a `PolygonArena`."""
        from osl_lite.sim.polygon_arena import PolygonArena  # it builds on this module

        if walls.is_axis_aligned_rectangle and all(o.is_axis_aligned_rectangle for o in obstacles):
            return Arena(*walls.bounds_m, boxes=tuple(Box(*o.bounds_m) for o in obstacles))
        return PolygonArena(walls, tuple(obstacles))

    # ----------------------------------------------------------------- line queries
    def segment_clear(self, x0: float, y0: float, x1: float, y1: float) -> bool:
        """True when the segment (x0, y0)-(x1, y1) crosses no box interior (line of sight).

        Liang-Barsky clipping against each box: the segment p(t) = p0 + t (p1 - p0),
        t in [0, 1], is inside the box slab on one axis for t in [t_lo, t_hi]; it crosses
        the box when the intersection of both axes' intervals and [0, 1] has positive length.
        Grazing a face or a corner does not block.
        """
        dx, dy = x1 - x0, y1 - y0
        for b in self.boxes:
            t_enter, t_exit = 0.0, 1.0
            for p, d, lo, hi in ((x0, dx, b.x_min_m, b.x_max_m), (y0, dy, b.y_min_m, b.y_max_m)):
                if d == 0.0:
                    if not (lo < p < hi):
                        t_enter, t_exit = 1.0, 0.0  # parallel and outside the slab
                    continue
                # p + t d = lo  and  p + t d = hi
                ta, tb = (lo - p) / d, (hi - p) / d
                t_enter = max(t_enter, min(ta, tb))
                t_exit = min(t_exit, max(ta, tb))
            if t_exit - t_enter > 1e-12:
                return False
        return True

    def cast_rays(
        self, x: float, y: float, angles_rad: np.ndarray, max_range_m: float
    ) -> np.ndarray:
        """Distance [m] from (x, y) along each world angle to the first wall or box face.

        The ray is p(t) = (x, y) + t (cos a, sin a), t > 0. Slab method for every rectangle
        (the walls' rectangle and each box) at once, vectorised over beams x rectangles:
        on each axis the ray is between a rectangle's two edges for t between

            t_1 = (lo - p) / d   and   t_2 = (hi - p) / d,

        so it is inside the rectangle for t_in = max over axes of min(t_1, t_2) up to
        t_out = min over axes of max(t_1, t_2). From inside the walls, the wall is hit at
        t_out of the walls' rectangle; a box is hit at t_in when t_in <= t_out and t_in > 0.
        Returns +inf where nothing is hit within max_range_m. NaN from 0 x inf (a ray along
        an edge line) is skipped by fmin/fmax. `cast_ray_reference` is the slow check.
        """
        angles = np.asarray(angles_rad, dtype=float)
        rects = self._rectangles
        # edge offsets from p, laid out (edges, beams) so every array op runs along beams
        x_off = np.concatenate((rects[:, 0], rects[:, 1])) - x
        y_off = np.concatenate((rects[:, 2], rects[:, 3])) - y
        n = rects.shape[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            # t = (edge - p) / d
            t_x = np.multiply.outer(x_off, 1.0 / np.cos(angles))
            t_y = np.multiply.outer(y_off, 1.0 / np.sin(angles))
            t_in = np.fmax(np.fmin(t_x[:n], t_x[n:]), np.fmin(t_y[:n], t_y[n:]))
            t_out = np.fmin(np.fmax(t_x[:n], t_x[n:]), np.fmax(t_y[:n], t_y[n:]))
        dist = t_out[0]
        if n > 1:
            box_in = t_in[1:]
            hits = np.where((box_in <= t_out[1:]) & (box_in > 0.0), box_in, np.inf)
            dist = np.fmin(dist, hits.min(axis=0))
        dist[~(dist <= max_range_m)] = np.inf
        return dist

    # ----------------------------------------------------------------- puffs
    def keep_out(
        self, x: np.ndarray, y: np.ndarray, dx: np.ndarray, dy: np.ndarray, code: np.ndarray
    ) -> None:
        """Correct, in place, the puffs that the move (dx, dy) took from free space into a box.

        `code` holds each puff's region code (`region_code`) after the move and is
        updated for the corrected positions. For a puff that entered a box, the face it
        crossed is the one with the later slab entry time, t = (face - p_old) / d on each axis
        (the axis already inside its slab has t <= 0). The move is undone on that face's
        normal axis, and the blocked normal displacement is added along the face, towards the
        face's nearer edge (copysign(a, b) = |a| with the sign of b):

            crossed an x face:  x = x_old,  y = y_new + copysign(dx, y_old - y_mid)
            crossed a y face:   y = y_old,  x = x_new + copysign(dy, x_old - x_mid)

        A puff still inside a box after that stays at its old position.
        """
        if not self.boxes:
            return
        blocked = np.flatnonzero(code >= 0)
        if blocked.size == 0:
            return
        # Few puffs are blocked in a step (typically ~1 % of them): scalar code is cheaper
        # than two dozen array operations on a handful of elements.
        boxes = self.box_bounds.tolist()
        for i, k, ex, ey, mx, my in zip(
            blocked.tolist(),
            code[blocked].tolist(),
            x[blocked].tolist(),
            y[blocked].tolist(),
            dx[blocked].tolist(),
            dy[blocked].tolist(),
        ):
            ox, oy = ex - mx, ey - my
            x0, x1, y0, y1 = boxes[k]
            # entry time through the face ahead on each axis: t = (face - p_old) / d
            tx = ((x0 if mx > 0.0 else x1) - ox) / mx if mx != 0.0 else -math.inf
            ty = ((y0 if my > 0.0 else y1) - oy) / my if my != 0.0 else -math.inf
            if tx >= ty:
                rx, ry = ox, ey + math.copysign(mx, oy - 0.5 * (y0 + y1))
            else:
                rx, ry = ex + math.copysign(my, ox - 0.5 * (x0 + x1)), oy
            new_code = self.region_code_at(rx, ry)
            if new_code >= 0:
                rx, ry, new_code = ox, oy, FREE
            x[i] = rx
            y[i] = ry
            code[i] = new_code


def _as_box(value: object) -> Box:
    if isinstance(value, Box):
        return value
    if isinstance(value, dict):
        try:
            return Box(**{k: float(v) for k, v in value.items()})
        except TypeError as exc:
            raise ConfigError(f"boxes: {exc}") from None
    if isinstance(value, (list, tuple)) and len(value) == 4:
        return Box(*(float(v) for v in value))
    raise ConfigError(f"boxes: expected [x_min_m, x_max_m, y_min_m, y_max_m], got {value!r}")


def cast_ray_reference(
    arena: Arena, x: float, y: float, angle_rad: float, max_range_m: float, step_m: float = 1e-3
) -> float:
    """Slow reference for `cast_rays`: march along the ray until the point is not free."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    n = int(max_range_m / step_m)
    t = np.arange(1, n + 1) * step_m
    blocked = arena.inside_obstacle(x + t * c, y + t * s)
    hits = np.flatnonzero(blocked)
    return float(t[hits[0]]) if hits.size else math.inf
