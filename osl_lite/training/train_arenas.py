"""The arenas the networks may be trained on: 000's trace-train-{a,b,c} and our trace-train-d.

000 trains on three arenas whose wind blows along +-y; its unseen arena a blows along -x.
trace-train-d is ours (docs/departures.md): the same 4 x 9 m arena and fan, the wind
towards -x, so that the demonstrations hold a wind along x at all. Its source (0.5, 5.5)
was placed so that it and its mirror images (training/augment.py) stand at least 1.5 m from
every held-out source with the same wind (trace-unseen-{a,b,c}, trace-table2); the starts
were drawn once, uniformly 1.5-2.5 m downwind and within 0.6 m across the jet
(numpy.random.default_rng(11): distance, offset, yaw in turn, 8 times), as 000's are "random downwind".

trace-train-rNN (NN = 00, 01, ...) are ours too: the same arena with a source and a wind
drawn at random (`random_arena`), so that where the source is, and so which way to go
from a position, varies across the training data, and the networks cannot tell the way
by position alone (000's S holds the absolute x and y). Each is drawn from
numpy.random.default_rng(RANDOM_ARENA_SEED + NN): the wind towards +-x (even NN) or +-y
(odd NN), the
source uniform where the fan fits upwind of it and starts 1.5 m downwind fit inside the
walls, and anywhere across the wind (0.45 m from a side wall at least: arenas by a wall
and in a corner, as trace-unseen-a's source is 1 m from one), redrawn while the source or
a mirror image of it (training/augment.py) stands within RANDOM_ARENA_CLEARANCE_M (1.0 m)
of a held-out source of the same wind; 8 starts uniformly 1.5-3 m downwind (less where the
wall is nearer), within 1.0 m across the jet (000's held-out starts reach 0.97 m) and
inside the walls, yaw uniform. (Earlier draws: up to commit fc43a0d the source stood
0.6 m further from the side walls and the starts within 0.6 m across; up to commit adbb936
the clearance was 1.5 m, which left no x-wind source within 0.74 m of the upwind wall,
where trace-unseen-a's and c's stand. A model's sidecar names the commit of its data.)

The clearance is 1.0 m, the radius at which a reflection is taken for a held-out arena
(augment.HELD_OUT_RADIUS_M) and 000's own: its unseen b's source (-1, 5) stands 1.0 m
from its training arena c's (0, 5), in the same wind. At 1.5 m, the 1.5 m circles round
the mirror images of unseen a's and c's sources (x = -2 and 1; y = 0, 3, 4, 7) covered
the whole strip along both upwind walls of an x wind; at 1.0 m, gaps at y of 1-2 m and
5-6 m are drawn (9 % of the x-wind arenas have the source within 0.75 m of the upwind
wall).

They are built from the scenario module's own constructors (`_trace` and `version_2`),
so it is the trace arena in every value but the source, the wind and the starts; it is
not in the scenario registry (`osl-lite experiment` does not run on it), only here.
"""

from __future__ import annotations

import math

import numpy as np

from osl_lite.sim.scenarios import (
    V2_TRACE_NOISE_GAIN,
    Scenario,
    _trace,  # the trace arena's one constructor, reused, not copied
    get_scenario,
    version_2,
)

RANDOM_ARENA_SEED = 2000
RANDOM_ARENA_CLEARANCE_M = 1.0  # from every held-out source of the same wind [m]: 000's
_WALL_CLEARANCE_M = 0.45  # a start's distance from a wall at least [m]: the 0.22 m disc and more
_START_RANGE_M = (1.5, 3.0)  # a start's distance downwind of the source [m]
_START_ACROSS_M = (
    1.0  # a start's offset across the jet at most [m]: 000's held-out starts reach 0.97
)
_SOURCE_UPWIND_M = 0.5  # the source's distance from the upwind wall at least: fan room [m]

BASES: dict[str, str] = {
    "a": "trace-train-a",
    "b": "trace-train-b",
    "c": "trace-train-c",
    "d": "trace-train-d",
}
DEFAULT_ARENAS: tuple[str, ...] = ("a", "b", "c")  # 000's
HELD_OUT_PREFIXES: tuple[str, ...] = ("trace-unseen-", "trace-table2-")

TRACE_TRAIN_D_V1 = _trace(
    "trace-train-d-v1",
    "ours (training/train_arenas.py): 4 x 9 m arena, source (0.5, 5.5), fan blowing towards -x",
    (0.5, 5.5),
    math.pi,
    (
        (-1.13, 5.5, 0.64),
        (-1.03, 5.08, 2.69),
        (-1.07, 5.06, 2.82),
        (-1.62, 5.34, 0.07),
        (-1.66, 5.23, -2.27),
        (-1.79, 5.7, 0.08),
        (-1.82, 5.56, 3.02),
        (-1.2, 5.56, -0.1),
    ),
)
TRACE_TRAIN_D_V2 = version_2(TRACE_TRAIN_D_V1, V2_TRACE_NOISE_GAIN)
_EXTRA: dict[str, Scenario] = {s.id: s for s in (TRACE_TRAIN_D_V1, TRACE_TRAIN_D_V2)}


def random_arena(index: int, version: int = 2) -> Scenario:
    """trace-train-r{index:02d}-v{version}: the trace arena, source, wind and starts drawn
    (module docstring)."""
    from osl_lite.training.augment import MIRRORS, held_out_clash

    x_min, x_max = TRACE_TRAIN_D_V1.arena.x_min_m, TRACE_TRAIN_D_V1.arena.x_max_m
    y_min, y_max = TRACE_TRAIN_D_V1.arena.y_min_m, TRACE_TRAIN_D_V1.arena.y_max_m
    rng = np.random.default_rng(RANDOM_ARENA_SEED + index)
    scenario_id = f"trace-train-r{index:02d}-v{version}"
    while True:
        # even NN: a wind along x, odd: along y, so half the arenas blow along each axis
        heading = float(rng.choice([0.0, math.pi] if index % 2 == 0 else [0.5, -0.5]))
        heading *= 1.0 if index % 2 == 0 else math.pi
        dx, dy = round(math.cos(heading)), round(math.sin(heading))
        c = _WALL_CLEARANCE_M
        near = _START_RANGE_M[0]
        # along the wind: room for the fan upwind and the nearest starts downwind
        if dx:
            lo, hi = (
                (x_min + _SOURCE_UPWIND_M, x_max - near - c)
                if dx > 0
                else (
                    x_min + near + c,
                    x_max - _SOURCE_UPWIND_M,
                )
            )
            sx, sy = rng.uniform(lo, hi), rng.uniform(y_min + c, y_max - c)
        else:
            lo, hi = (
                (y_min + _SOURCE_UPWIND_M, y_max - near - c)
                if dy > 0
                else (
                    y_min + near + c,
                    y_max - _SOURCE_UPWIND_M,
                )
            )
            sx, sy = rng.uniform(x_min + c, x_max - c), rng.uniform(lo, hi)
        sx, sy = round(float(sx), 2), round(float(sy), 2)
        # the room downwind of the source, to the wall less the clearance
        if dx:
            room = (x_max - c - sx) if dx > 0 else (sx - x_min - c)
        else:
            room = (y_max - c - sy) if dy > 0 else (sy - y_min - c)
        starts = []
        while len(starts) < 8:
            d = rng.uniform(_START_RANGE_M[0], min(_START_RANGE_M[1], room))
            across = rng.uniform(-_START_ACROSS_M, _START_ACROSS_M)
            yaw = rng.uniform(-math.pi, math.pi)
            x, y = sx + dx * d - dy * across, sy + dy * d + dx * across  # downwind
            if x_min + c <= x <= x_max - c and y_min + c <= y <= y_max - c:
                starts.append((round(float(x), 2), round(float(y), 2), round(float(yaw), 2)))
        base = _trace(
            scenario_id.removesuffix(f"-v{version}") + "-v1",
            f"ours (training/train_arenas.py): 4 x 9 m arena, source ({sx:g}, {sy:g}), drawn",
            (sx, sy),
            heading,
            tuple(starts),
        )
        clear = all(
            held_out_clash(base, axes, RANDOM_ARENA_CLEARANCE_M) is None for axes in ("", *MIRRORS)
        )
        if clear:
            return base if version == 1 else version_2(base, V2_TRACE_NOISE_GAIN)


def training_scenario(scenario_id: str) -> Scenario:
    """A training arena by id (trace-train-{a,b,c,d}-v{1,2}); ValueError for a held-out
    one (trace-unseen-*, trace-table2-*), which no dataset may hold."""
    if scenario_id.startswith(HELD_OUT_PREFIXES):
        raise ValueError(f"{scenario_id} is held out: the networks are never trained on it")
    if scenario_id in _EXTRA:
        return _EXTRA[scenario_id]
    if scenario_id.startswith("trace-train-r"):
        index, version = scenario_id.removeprefix("trace-train-r").split("-v")
        return random_arena(int(index), int(version))
    return get_scenario(scenario_id)


def training_ids(arenas: tuple[str, ...], version: int) -> tuple[str, ...]:
    """The ids of the arenas named by letter (a, b, c, d) at scenario version `version`."""
    unknown = [a for a in arenas if a not in BASES]
    if unknown:
        raise ValueError(f"unknown training arenas {unknown}: valid are {', '.join(BASES)}")
    return tuple(f"{BASES[a]}-v{version}" for a in arenas)


def side_wall_distance_m(scenario: Scenario) -> float:
    """How far [m] the source stands from the nearer wall along the wind (a side wall)."""
    (sx, sy), (wx, _) = scenario.source_xy_m, scenario.background_mps
    a = scenario.arena
    if wx != 0:  # the wind along x: the side walls are y = y_min, y_max
        return min(sy - a.y_min_m, a.y_max_m - sy)
    return min(sx - a.x_min_m, a.x_max_m - sx)


def upwind_wall_distance_m(scenario: Scenario) -> float:
    """How far [m] the source stands from the wall the wind blows from (the fan's wall)."""
    (sx, sy), (wx, wy) = scenario.source_xy_m, scenario.background_mps
    a = scenario.arena
    if wx > 0:
        return sx - a.x_min_m
    if wx < 0:
        return a.x_max_m - sx
    return (sy - a.y_min_m) if wy > 0 else (a.y_max_m - sy)


def near_wall_arenas(count: int, first: int, within_m: float, version: int = 2) -> tuple[str, ...]:
    """The first `count` drawn arenas from trace-train-r{first} on whose source stands within
    `within_m` of a side wall (trace-unseen-a's kind: its source is 1 m from one)."""
    ids, index = [], first
    while len(ids) < count:
        scenario = random_arena(index, version)
        if side_wall_distance_m(scenario) <= within_m:
            ids.append(scenario.id)
        index += 1
    return tuple(ids)


def upwind_wall_arenas(
    count: int, first: int, within_m: float, version: int = 2
) -> tuple[str, ...]:
    """The first `count` drawn arenas from trace-train-r{first} on whose wind blows along x
    and whose source stands within `within_m` of the upwind wall (trace-unseen-a's and c's
    kind: their sources are 0.5 m from it)."""
    ids, index = [], first
    while len(ids) < count:
        scenario = random_arena(index, version)
        if scenario.background_mps[0] != 0 and upwind_wall_distance_m(scenario) <= within_m:
            ids.append(scenario.id)
        index += 2  # odd NN blow along y
    return tuple(ids)


def corner_arenas(
    count: int, first: int, side_within_m: float, upwind_within_m: float, version: int = 2
) -> tuple[str, ...]:
    """The first `count` drawn arenas from trace-train-r{first} on whose source stands
    within `side_within_m` of a side wall and `upwind_within_m` of the upwind wall: in a
    corner, as trace-unseen-a's (1 m and 0.5 m). With the wind along x none is drawn
    (the held-out clearance keeps the sources from unseen a's corners and their mirror
    images), so these blow along y."""
    ids, index = [], first
    while len(ids) < count:
        scenario = random_arena(index, version)
        near_side = side_wall_distance_m(scenario) <= side_within_m
        if near_side and upwind_wall_distance_m(scenario) <= upwind_within_m:
            ids.append(scenario.id)
        index += 1
    return tuple(ids)
