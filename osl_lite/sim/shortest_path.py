"""The shortest collision-free path of the robot's disc from a start to the success circle.

The benchmark of path efficiency (MAPIRlab's gas-source-localisation benchmarks report the
same ratio): per trial, `path_efficiency` = shortest / travelled, and `time_lower_bound_s`
= shortest / cruise speed. Computed once per scenario, start and disc radius.

Method: the disc of radius r is free where it touches no wall and overlaps no box (fans'
bodies are boxes), so the robot's centre moves among the boxes inflated by r and inside
the walls moved in by r (the configuration space). On a grid of CELL_M cells over it:

1. A* over the 8-connected free cells, from the start's cell to any cell whose centre is
   within the success radius (plus half a cell's diagonal) of the source, with the
   admissible heuristic
   h(p) = max(0, |p - source| - radius);
2. string pulling: from each kept point, the farthest later point of the grid path that
   the disc reaches in a straight line without touching anything (the segment sampled
   every SAMPLE_M), which removes the grid's zig-zag;
3. the length of the pulled path, its last segment cut where it enters the success circle.

The result is an upper bound on the true shortest length, tight to the grid: in the tests
within 1 % of the straight line in the open, and 1.1 % above the analytic path round the
two corners of a box (the pulled path bends at cell centres, up to half a cell's diagonal
off a corner's circle).
"""

from __future__ import annotations

import heapq
import itertools
import math
from functools import lru_cache

import numpy as np

from osl_lite.sim.arena import Arena

CELL_M = 0.05  # grid cell of the search [m]
SAMPLE_M = 0.01  # spacing of the clearance checks along a straight segment [m]
SQRT2 = math.sqrt(2.0)


class NoPath(ValueError):
    """No collision-free path from the start to the success circle."""


def disc_free(arena: Arena, x: np.ndarray, y: np.ndarray, radius_m: float) -> np.ndarray:
    """True where a disc of `radius_m` centred at (x, y) touches no wall and no box."""
    return arena.disc_free(x, y, radius_m)


def _segment_free(arena: Arena, a: tuple[float, float], b: tuple[float, float], r: float) -> bool:
    count = max(2, math.ceil(math.dist(a, b) / SAMPLE_M) + 1)
    t = np.linspace(0.0, 1.0, count)
    return bool(np.all(disc_free(arena, a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), r)))


@lru_cache(maxsize=256)
def shortest_path_m(
    arena: Arena,
    start_xy_m: tuple[float, float],
    source_xy_m: tuple[float, float],
    success_radius_m: float,
    radius_m: float,
) -> float:
    """The length [m] of the module docstring's path; 0 when the start is already inside."""
    sx, sy = source_xy_m
    if math.dist(start_xy_m, source_xy_m) <= success_radius_m:
        return 0.0
    nx = math.ceil((arena.x_max_m - arena.x_min_m) / CELL_M)
    ny = math.ceil((arena.y_max_m - arena.y_min_m) / CELL_M)
    xs = arena.x_min_m + (np.arange(nx) + 0.5) * CELL_M
    ys = arena.y_min_m + (np.arange(ny) + 0.5) * CELL_M
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    free = disc_free(arena, gx, gy, radius_m)
    # a cell counts as reached when its centre is within half a diagonal of the circle
    goal = np.hypot(gx - sx, gy - sy) <= success_radius_m + CELL_M / SQRT2
    start = (
        min(nx - 1, max(0, int((start_xy_m[0] - arena.x_min_m) / CELL_M))),
        min(ny - 1, max(0, int((start_xy_m[1] - arena.y_min_m) / CELL_M))),
    )
    free[start] = True  # the start pose itself is free (the scenario checks it)

    def heuristic(i: int, j: int) -> float:
        # h = max(0, |p - s| - radius): never more than the remaining length
        return max(0.0, math.hypot(xs[i] - sx, ys[j] - sy) - success_radius_m)

    steps = [
        (di, dj, SQRT2 * CELL_M if di and dj else CELL_M)
        for di in (-1, 0, 1)
        for dj in (-1, 0, 1)
        if di or dj
    ]
    best = {start: 0.0}
    parent: dict[tuple[int, int], tuple[int, int]] = {}
    frontier = [(heuristic(*start), 0.0, start)]
    end = None
    while frontier:
        _, cost, cell = heapq.heappop(frontier)
        if cost > best.get(cell, math.inf):
            continue
        if goal[cell]:
            end = cell
            break
        i, j = cell
        for di, dj, length in steps:
            ni, nj = i + di, j + dj
            if not (0 <= ni < nx and 0 <= nj < ny) or not free[ni, nj]:
                continue
            if di and dj and not (free[i + di, j] and free[i, j + dj]):
                continue  # no corner cutting between two blocked cells
            new = cost + length
            if new < best.get((ni, nj), math.inf):
                best[(ni, nj)] = new
                parent[(ni, nj)] = cell
                heapq.heappush(frontier, (new + heuristic(ni, nj), new, (ni, nj)))
    if end is None:
        raise NoPath(f"no collision-free path from {start_xy_m} to the source at {source_xy_m}")
    cells = [end]
    while cells[-1] in parent:
        cells.append(parent[cells[-1]])
    points = [start_xy_m] + [(float(xs[i]), float(ys[j])) for i, j in reversed(cells[:-1])]
    # string pulling: from each kept point, the farthest point in a straight, clear line
    pulled = [points[0]]
    k = 0
    while k < len(points) - 1:
        far = len(points) - 1
        while far > k + 1 and not _segment_free(arena, points[k], points[far], radius_m):
            far -= 1
        pulled.append(points[far])
        k = far
    length = 0.0
    for a, b in itertools.pairwise(pulled):
        if math.dist(b, source_xy_m) <= success_radius_m:
            # the last segment ends where it enters the circle: solve |a + t (b - a) - s| = R
            return length + _distance_to_circle(a, b, source_xy_m, success_radius_m)
        length += math.dist(a, b)
    # the last cell's centre lies within half a cell of the circle: straight on to it
    return length + max(0.0, math.dist(pulled[-1], source_xy_m) - success_radius_m)


def _distance_to_circle(
    a: tuple[float, float], b: tuple[float, float], centre: tuple[float, float], radius: float
) -> float:
    """Distance along a -> b (a outside, b inside the circle) to the circle's edge."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    fx, fy = a[0] - centre[0], a[1] - centre[1]
    # |f + t d|^2 = R^2: (d.d) t^2 + 2 (f.d) t + (f.f - R^2) = 0, first root in [0, 1]
    qa, qb, qc = dx * dx + dy * dy, 2.0 * (fx * dx + fy * dy), fx * fx + fy * fy - radius**2
    if qc <= 0.0:
        return 0.0
    t = (-qb - math.sqrt(max(qb * qb - 4.0 * qa * qc, 0.0))) / (2.0 * qa)
    return max(0.0, t) * math.sqrt(qa)
