"""Mirror and translation augmentation of S and C (docs/departures.md): the arena's
reflections, and moves of the position.

S holds absolute positions, so a symmetry of the problem must map the arena onto itself.
The trace arena is a 4 x 9 m rectangle (x -2.5..1.5, y -1..8). Its symmetries are the
identity, the two reflections about its centre lines and their product, the 180-degree
rotation; a 90- or 270-degree rotation about the centre turns it into a 9 x 4 m
rectangle and carries most of it outside the walls (a point 3 m from the centre along y
lands 3 m along x, past the 2 m half-width), so it is not one. Reflected about
x = x_c (x_c = (x_min + x_max) / 2):

    x' = 2 x_c - x,   u_x' = -u_x,   v_x' = -v_x,   C_x' = -C_x     (y: the same on y)

and t, rho and the other components unchanged. With the detection memory M beside S
(perception/memory.py), its LDP offset and LDP wind reflect as the position and wind do
(ldp_dx' = -ldp_dx, ldp_ux' = -ldp_ux; y the same), and one reflection alone turns the
counter-turning the other way (side' = -side; both together are a rotation, which keeps
it). This is a demonstration of the expert in
the mirrored arena (source, fan and starts reflected) only if the simulator and the
expert are mirror-equivariant: the walls and the fan are; the puffs' spread and Farrell's
meander are isotropic in law, so a reflected trial is one the simulator could have drawn,
not one it did; the moth's casts and bow-ties start to one side, so a reflected moth is
its mirror twin, another valid expert. These are assumptions of the augmentation.

A reflection of a training arena may land on a held-out one: trace-train-c's source
(0, 5) with the wind to -y reflects about x = -0.5 to (-1, 5), the source and wind of
trace-unseen-b and trace-table2. `allowed_mirrors` drops every reflection whose source
lands within HELD_OUT_RADIUS_M of a held-out source with the same wind, so the unseen
arenas stay unseen.

Translation (`translate_states`, `train_policy.py --shift-m`): the moth's commands do not
depend on where the robot is, only on the wind, the odour and positions relative to its
last detection point (planners/moth.py), so a window of S with x and y moved by one offset
(dx, dy), and C unchanged, is the moth in an arena moved by (dx, dy), its source and fan
with it. The assumption fails near the walls (the moth clips its waypoints to the search
area, and its find-plume sweeps span it) and the walls do not move in S, which has no
wall distance: there the clear-path row, not the network, keeps the robot off them. The
Bayesian expert's grid is fixed to the arena, so it is not translation-equivariant. An
offset that carries a sample's source within HELD_OUT_RADIUS_M of a held-out source of the
same wind is set to zero (`translation_clashes`), as a reflection that lands there is
dropped.
"""

from __future__ import annotations

import math

import numpy as np

from osl_lite.perception.memory import MEMORY_NAMES
from osl_lite.policy.state import COMMAND_NAMES, STATE_NAMES
from osl_lite.sim.scenarios import SCENARIOS, Scenario

MIRRORS: tuple[str, ...] = ("x", "y", "xy")  # the reflections about x = x_c, y = y_c, both
HELD_OUT_PREFIXES: tuple[str, ...] = ("trace-unseen-", "trace-table2-")
HELD_OUT_RADIUS_M = 1.0  # a reflected source this near a held-out one is that arena [m]
SAME_WIND_COS = math.cos(math.radians(10.0))  # winds within 10 deg are the same wind

_X, _Y = STATE_NAMES.index("x_m"), STATE_NAMES.index("y_m")
_UX, _UY = STATE_NAMES.index("ux_mps"), STATE_NAMES.index("uy_mps")
_VX, _VY = STATE_NAMES.index("vx_mps"), STATE_NAMES.index("vy_mps")
_CX, _CY = COMMAND_NAMES.index("vcx_mps"), COMMAND_NAMES.index("vcy_mps")
POSITION_COLUMNS: tuple[int, int] = (_X, _Y)  # x_m, y_m in S
_M = len(STATE_NAMES)  # M's columns follow S's
_LDX, _LDY = _M + MEMORY_NAMES.index("ldp_dx_m"), _M + MEMORY_NAMES.index("ldp_dy_m")
_LUX, _LUY = _M + MEMORY_NAMES.index("ldp_ux_mps"), _M + MEMORY_NAMES.index("ldp_uy_mps")
_SIDE = _M + MEMORY_NAMES.index("side")


def arena_centre(scenario: Scenario) -> tuple[float, float]:
    a = scenario.arena
    return (0.5 * (a.x_min_m + a.x_max_m), 0.5 * (a.y_min_m + a.y_max_m))


def mirror_states(states: np.ndarray, axes: str, centre_xy_m: tuple[float, float]) -> np.ndarray:
    """S (..., 8), or S and M (..., 14), reflected about the centre lines in `axes` ("x",
    "y" or "xy")."""
    out = np.array(states, dtype=np.float32, copy=True)
    memory = out.shape[-1] > _M
    if "x" in axes:
        # x' = 2 x_c - x, u_x' = -u_x, v_x' = -v_x
        out[..., _X] = 2.0 * centre_xy_m[0] - out[..., _X]
        out[..., _UX] = -out[..., _UX]
        out[..., _VX] = -out[..., _VX]
        if memory:
            out[..., _LDX] = -out[..., _LDX]
            out[..., _LUX] = -out[..., _LUX]
    if "y" in axes:
        out[..., _Y] = 2.0 * centre_xy_m[1] - out[..., _Y]
        out[..., _UY] = -out[..., _UY]
        out[..., _VY] = -out[..., _VY]
        if memory:
            out[..., _LDY] = -out[..., _LDY]
            out[..., _LUY] = -out[..., _LUY]
    if memory and len(axes) == 1:
        out[..., _SIDE] = -out[..., _SIDE]  # one reflection turns the other way
    return out


def mirror_commands(commands: np.ndarray, axes: str) -> np.ndarray:
    """C (..., 2) reflected as S is: C_x' = -C_x, C_y' = -C_y for the axes given."""
    out = np.array(commands, dtype=np.float32, copy=True)
    if "x" in axes:
        out[..., _CX] = -out[..., _CX]
    if "y" in axes:
        out[..., _CY] = -out[..., _CY]
    return out


def _walls(scenario: Scenario) -> tuple[float, float, float, float]:
    a = scenario.arena
    return (a.x_min_m, a.x_max_m, a.y_min_m, a.y_max_m)


def _setup(scenario: Scenario) -> tuple[tuple[float, float], tuple[float, float]]:
    """The source and the unit wind direction (the drift the fan blows along)."""
    bx, by = scenario.background_mps
    norm = math.hypot(bx, by)
    return (scenario.plume.source_x_m, scenario.plume.source_y_m), (bx / norm, by / norm)


def mirrored_setup(
    scenario: Scenario, axes: str
) -> tuple[tuple[float, float], tuple[float, float]]:
    """The source and wind direction of `scenario` reflected about the axes given."""
    (sx, sy), (wx, wy) = _setup(scenario)
    cx, cy = arena_centre(scenario)
    if "x" in axes:
        sx, wx = 2.0 * cx - sx, -wx
    if "y" in axes:
        sy, wy = 2.0 * cy - sy, -wy
    return (sx, sy), (wx, wy)


def held_out_clash(
    scenario: Scenario, axes: str, radius_m: float = HELD_OUT_RADIUS_M
) -> str | None:
    """The held-out scenario (same version suffix) that this reflection of `scenario`
    ("" for none) lands on, within `radius_m`, or None."""
    (sx, sy), (wx, wy) = mirrored_setup(scenario, axes)
    version = scenario.id.rsplit("-", 1)[-1]
    for other in SCENARIOS.values():
        if not other.id.startswith(HELD_OUT_PREFIXES) or not other.id.endswith(f"-{version}"):
            continue
        if _walls(other) != _walls(scenario):
            continue
        (ox, oy), (owx, owy) = _setup(other)
        same_wind = wx * owx + wy * owy >= SAME_WIND_COS
        if same_wind and math.hypot(sx - ox, sy - oy) < radius_m:
            return other.id
    return None


def allowed_mirrors(scenario: Scenario) -> tuple[str, ...]:
    """The reflections of `scenario` that land on no held-out arena."""
    return tuple(axes for axes in MIRRORS if held_out_clash(scenario, axes) is None)


def held_out_setups(scenario: Scenario) -> np.ndarray:
    """(m, 4): source x, y [m] and unit wind x, y of every held-out scenario with
    `scenario`'s walls and version suffix."""
    version = scenario.id.rsplit("-", 1)[-1]
    rows = []
    for other in SCENARIOS.values():
        if not other.id.startswith(HELD_OUT_PREFIXES) or not other.id.endswith(f"-{version}"):
            continue
        if _walls(other) == _walls(scenario):
            (ox, oy), (owx, owy) = _setup(other)
            rows.append((ox, oy, owx, owy))
    return np.array(rows, dtype=np.float64).reshape(-1, 4)


def translation_clashes(
    setups: np.ndarray,
    offsets_m: np.ndarray,
    held_out: np.ndarray,
    radius_m: float = HELD_OUT_RADIUS_M,
) -> np.ndarray:
    """(n,) bool: True where sample i's source (setups[i, :2], wind setups[i, 2:]) moved by
    offsets_m[i] lands within `radius_m` of a held-out source (rows of `held_out`, as
    `held_out_setups`) with the same wind."""
    clash = np.zeros(len(setups), dtype=bool)
    for ox, oy, owx, owy in held_out:
        same_wind = setups[:, 2] * owx + setups[:, 3] * owy >= SAME_WIND_COS
        dx = setups[:, 0] + offsets_m[:, 0] - ox
        dy = setups[:, 1] + offsets_m[:, 1] - oy
        clash |= same_wind & (np.hypot(dx, dy) < radius_m)
    return clash


def translate_states(states: np.ndarray, offsets_m: np.ndarray) -> np.ndarray:
    """S (n, ..., 8) with x and y of sample i moved by offsets_m[i] = (dx, dy) [m], every
    step of its window alike; the rest unchanged."""
    out = np.array(states, dtype=np.float32, copy=True)
    shape = (len(out),) + (1,) * (out.ndim - 2)
    out[..., _X] += offsets_m[:, 0].reshape(shape)
    out[..., _Y] += offsets_m[:, 1].reshape(shape)
    return out
