"""Farrell's meandering wind: a mean flow plus an advected, coloured-noise perturbation.

Farrell, Murlis, Long, Li & Carde 2002, "Filament-based atmospheric dispersion model to
achieve short time-scale structure of odor plumes" (Env. Fluid Mech. 2:143), section 2;
pompy's `WindModel` solves the same equations (reference/algorithms.md section 4.3).

The wind u = U + u' on a rectangular grid is Farrell's advection-diffusion equation,

    du/dt = -(u . grad) u + 1/2 k (d2u/dx2 + d2u/dy2)                              (1)

driven at the boundary: the four corners carry the mean plus independent coloured noise
(u and v at each corner: 8 channels), linearly interpolated along each edge, so a gust
that enters at the inlet is carried downstream and the plume meanders as a whole, with
eddies from the grid size up. Each noise channel is a damped second-order system driven
by white noise n(t) of unit intensity,

    x0' = x1,   x1' = -w^2 x0 - 2 zeta w x1 + G w^2 n(t)                           (2)

integrated exactly (ColouredNoise), so its variance, G^2 w / (4 zeta), and its time
scales 1/w and 1/(zeta w) do not depend on the step.
Farrell's own code (and pompy's `use_original_noise_updates`) scales the increment by h
instead, so its variance shrinks with the step: at his h = 0.01 s, his G = 3 gives a corner
standard deviation of 0.47 m/s, against 4.7 m/s for the same G in (2). We keep his
published behaviour at his step and make it step-independent: G = 3 sqrt(0.01 s) = 0.3.

The mean U is any steady field: uniform for Farrell's open-field experiment, the fans'
jets (sim/wind.py, nominal headings) in a fan-driven arena. With U steady, (1) for the
perturbation alone is

    du'/dt = -(u . grad) u' - (u' . grad) U + 1/2 k lap u'                         (3)

which for a uniform U is (1) exactly; for the jets it carries the meander along the jets
and lets it displace them. Between grid nodes u' is bilinear; U is evaluated exactly where
it is asked for, so a jet keeps its sharp edge; or, with `mean_subcells` n, U is read from
a table of n x n cells a grid cell, each holding U at its centre (the -v3 arenas: n 12,
2.1 cm cells; one look-up a puff where the jets' formula takes two dozen array operations;
docs/lab.md gives its error), and u' is then summed as four weights times the four nodes
(fewer operations, other roundings). Spatial derivatives are centred finite differences, time steps explicit
Euler, as in Farrell's and pompy's solvers.

The grid's axes may be turned from the map's (`rotation_deg`, counter-clockwise), so
that a room lying at an angle in its map frame is covered by a grid along its walls
rather than by its bounding box: nodes, extents and u' are then in the grid's frame,
(x_g, y_g) = R(-rotation) (x, y), and (3), which is the same in any orthonormal frame,
is solved there; U is taken in the map frame and turned onto the grid's axes at the
nodes, and u' is turned back where the wind is asked for.

Steps: `step(dt_s)` takes ceil(dt_s / h_max) equal sub-steps, h_max the stable step of
(3) for this grid (the diffusion limit h <= 1 / (k (1/dx^2 + 1/dy^2)), the centred
advection limit h <= k / |u|^2, both halved) and at most 0.1 / w for (2), so the statistics
do not depend on the caller's dt. The |u| of the advection limit is, by default, the
mean's peak plus three standard deviations of the corner noise, fixed for the run (the
rule of -v1 and -v2, kept so that their trials stay as they were); with
`adaptive_substep` it is the largest |U + u'| on the grid as each step begins, so a gust
gets the smaller step it needs and the calm the larger one it allows (the fixed rule takes
the gust's step all the time, and is still passed in the gusts beyond three deviations:
on fusion-turbulent-v3, |u| reaches 2.5 m/s where it assumes 2.48 m/s). The centred scheme needs the cell Peclet number
|U| dx / (k / 2) <= 2: the constructor refuses a grid too coarse for its k and mean wind.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from osl_lite.params import ConfigError, Params, param

MeanField = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (x, y) -> (2, ...) [m/s]
CORNERS = 4  # corner order: (x_min, y_min), (x_max, y_min), (x_min, y_max), (x_max, y_max)
NOISE_STEP_PER_PERIOD = 0.1  # sub-step bound: h <= 0.1 / w, the boundary noise resolved [-]
PECLET_MAX = 2.0  # centred advection-diffusion needs |u| dx / (k / 2) <= 2 [-]


@dataclass(frozen=True)
class MeanderParams(Params):
    """Farrell's wind grid and its boundary noise. Defaults: Farrell 2002's small meander."""

    x_min_m: float = param(0.0, "m", -1e4, 1e4, "[Farrell 2002] grid over 100 x 100 m")
    x_max_m: float = param(100.0, "m", -1e4, 1e4, "[Farrell 2002]")
    y_min_m: float = param(-50.0, "m", -1e4, 1e4, "[Farrell 2002]")
    y_max_m: float = param(50.0, "m", -1e4, 1e4, "[Farrell 2002]")
    nodes_x: int = param(21, "nodes", 3, 1000, "[Farrell 2002] spacing 5 m (5-10 m)")
    nodes_y: int = param(21, "nodes", 3, 1000, "[Farrell 2002] spacing 5 m")
    diffusivity_m2ps: float = param(10.0, "m^2/s", 1e-4, 1e3, "[Farrell 2002] k = 10 (1-30)")
    noise_gain: float = param(
        0.3, "m/s^0.5", 0.0, 1e3, "[Farrell 2002] G = 3 at h = 0.01 s: 3 sqrt(0.01)"
    )
    noise_damping: float = param(0.071, "-", 1e-3, 10.0, "[Farrell 2002] zeta = 0.071")
    noise_bandwidth_radps: float = param(0.71, "rad/s", 1e-3, 100.0, "[Farrell 2002] w = 0.71")
    rotation_deg: float = param(
        0.0, "deg", -180.0, 180.0, "the grid's x axis from the map's, counter-clockwise"
    )
    adaptive_substep: bool = param(
        False, "", None, None, "advection's step limit from the wind now (module docstring)"
    )
    mean_subcells: int = param(
        0, "cells a node spacing", 0, 50, "U from a table of n x n cells a grid cell; 0 exact"
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (self.x_min_m < self.x_max_m and self.y_min_m < self.y_max_m):
            raise ConfigError(
                f"meander grid has no area: x {self.x_min_m}..{self.x_max_m} m, "
                f"y {self.y_min_m}..{self.y_max_m} m"
            )

    @property
    def spacing_m(self) -> tuple[float, float]:
        return (
            (self.x_max_m - self.x_min_m) / (self.nodes_x - 1),
            (self.y_max_m - self.y_min_m) / (self.nodes_y - 1),
        )

    def max_step_s(self, peak_speed_mps: float) -> float:
        """The sub-step of the module docstring [s], for winds up to `peak_speed_mps`."""
        dx, dy = self.spacing_m
        k = self.diffusivity_m2ps
        limits = [1.0 / (k * (1.0 / dx**2 + 1.0 / dy**2))]
        if peak_speed_mps > 0.0:
            limits.append(k / peak_speed_mps**2)
        return min(0.5 * min(limits), NOISE_STEP_PER_PERIOD / self.noise_bandwidth_radps)


SMALL_MEANDER = MeanderParams()  # Farrell 2002's small meander: G 3, zeta 0.071, w 0.71
# Farrell 2002's large meander: G = 20 at h = 0.01 s (20 sqrt(0.01) = 2), zeta 0.1, w 0.2
LARGE_MEANDER = MeanderParams(noise_gain=2.0, noise_damping=0.1, noise_bandwidth_radps=0.2)


class ColouredNoise:
    """Independent channels of equation (2); `value` is x0 of each [m/s].

    Advanced by the exact discretisation of the linear system (2), s = (x0, x1):

        s_{k+1} = M s_k + eta,   M = exp(A h),   eta ~ N(0, S - M S M^T)

    with A = [[0, 1], [-w^2, -2 zeta w]] and S = diag(var x0, var x1) the stationary
    covariance, so the statistics and time scales are those of (2) for any step h
    (Euler-Maruyama would bias the variance by a term of order w h).
    """

    def __init__(self, channels: int, gain: float, damping: float, bandwidth_radps: float):
        self.gain, self.damping, self.bandwidth_radps = gain, damping, bandwidth_radps
        self._state = np.zeros((2, channels))
        self._step_cache: tuple[float, np.ndarray, np.ndarray] | None = None

    @property
    def value(self) -> np.ndarray:
        return self._state[0]

    def stationary_std(self) -> tuple[float, float]:
        """Standard deviations of x0 [m/s] and x1 [m/s^2] in the stationary state."""
        w, z, c = self.bandwidth_radps, self.damping, self.gain * self.bandwidth_radps**2
        # var x0 = c^2 / (4 zeta w^3),  var x1 = c^2 / (4 zeta w)
        return c / math.sqrt(4.0 * z * w**3), c / math.sqrt(4.0 * z * w)

    def reset(self, rng: np.random.Generator) -> None:
        """Draw the state from its stationary distribution (x0 and x1 are uncorrelated)."""
        s0, s1 = self.stationary_std()
        self._state = np.array([[s0], [s1]]) * rng.standard_normal(self._state.shape)

    def _transition(self, h_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(M, L) for step h: M = exp(A h), L L^T = S - M S M^T (Cholesky)."""
        if self._step_cache is not None and self._step_cache[0] == h_s:
            return self._step_cache[1], self._step_cache[2]
        w, z = self.bandwidth_radps, self.damping
        a = np.array([[0.0, 1.0], [-(w**2), -2.0 * z * w]])
        # Cayley-Hamilton for 2 x 2: exp(A h) = e^{mu h} (cosh(nu h) I + sinh(nu h)/nu (A - mu I))
        mu = -z * w
        nu = complex(mu * mu - w * w) ** 0.5
        arg = nu * h_s
        cosh = complex(np.cosh(arg)).real
        sinh_over_nu = h_s if abs(arg) < 1e-12 else complex(np.sinh(arg) / nu).real
        m = math.exp(mu * h_s) * (cosh * np.eye(2) + sinh_over_nu * (a - mu * np.eye(2)))
        s0, s1 = self.stationary_std()
        stationary = np.diag([s0 * s0, s1 * s1])
        q = stationary - m @ stationary @ m.T
        l00 = math.sqrt(max(q[0, 0], 0.0))
        l10 = q[1, 0] / l00 if l00 > 0.0 else 0.0
        l11 = math.sqrt(max(q[1, 1] - l10 * l10, 0.0))
        chol = np.array([[l00, 0.0], [l10, l11]])
        self._step_cache = (h_s, m, chol)
        return m, chol

    def step(self, h_s: float, rng: np.random.Generator) -> None:
        """One exact step of (2) over h_s seconds."""
        m, chol = self._transition(h_s)
        # s <- M s + L n,  n ~ N(0, I)
        self._state = m @ self._state + chol @ rng.standard_normal(self._state.shape)


def uniform_mean(u_mps: float, v_mps: float) -> MeanField:
    """A uniform mean flow (Farrell's open field)."""

    def field(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        out = np.empty((2,) + x.shape)
        out[0], out[1] = u_mps, v_mps
        return out

    return field


class MeanderingWind:
    """U + u' of the module docstring; the wind interface of sim/wind.py's WindField.

    Outside the grid u' is taken at the nearest grid edge (puffs and robots stay inside it
    in every scenario; the plume drops puffs at the arena's walls).
    """

    def __init__(
        self,
        mean: MeanField,
        params: MeanderParams,
        mean_at: Callable[[float, float], tuple[float, float]] | None = None,
        table: np.ndarray | None = None,
    ) -> None:
        """`table`: `mean_table(mean, params)`, when the caller keeps one (it is the same
        for every wind of a scenario); built here when `mean_subcells` asks for one."""
        self.params = params
        self._mean = mean
        self._mean_at = mean_at  # `mean` at one point, float for float, if it has that form
        p = params
        self.x_nodes_m = np.linspace(p.x_min_m, p.x_max_m, p.nodes_x)
        self.y_nodes_m = np.linspace(p.y_min_m, p.y_max_m, p.nodes_y)
        self._dx, self._dy = p.spacing_m
        gx, gy = np.meshgrid(self.x_nodes_m, self.y_nodes_m, indexing="ij")
        turn = math.radians(p.rotation_deg)
        self._turned = turn != 0.0
        self._cos, self._sin = math.cos(turn), math.sin(turn)
        c, s = self._cos, self._sin
        # the rotations' factors as columns, for rows of points (`_perturbation_at`)
        self._turn_columns = (np.array([[c], [-s]]), np.array([[s], [c]]), np.array([[-s], [s]]))
        if self._turned:  # U at the nodes' map positions, on the grid's axes
            u, v = mean(c * gx - s * gy, s * gx + c * gy)
            self._mean_grid = np.array([c * u + s * v, c * v - s * u])
        else:
            self._mean_grid = mean(gx, gy)  # (2, nx, ny)
        peak = float(np.max(np.hypot(self._mean_grid[0], self._mean_grid[1])))
        # the centred scheme's Peclet limit, for the mean flow (Farrell's and pompy's large
        # meander runs past it in gusts, and the diffusion holds them)
        peclet = peak * max(self._dx, self._dy) / (0.5 * p.diffusivity_m2ps)
        if peclet > PECLET_MAX:
            raise ConfigError(
                f"meander grid too coarse: cell Peclet number {peclet:.2f} > {PECLET_MAX} "
                f"(mean |u| up to {peak:.2f} m/s, spacing {max(self._dx, self._dy):.3g} m, "
                f"k {p.diffusivity_m2ps} m^2/s): use more nodes or a larger diffusivity_m2ps"
            )
        # grad U, once: (d/dx, d/dy) of each component, centred inside, one-sided at edges
        self._mean_dx = np.gradient(self._mean_grid, self._dx, axis=1)
        self._mean_dy = np.gradient(self._mean_grid, self._dy, axis=2)
        self._noise = ColouredNoise(
            2 * CORNERS, p.noise_gain, p.noise_damping, p.noise_bandwidth_radps
        )
        noise_std = ColouredNoise(1, p.noise_gain, p.noise_damping, p.noise_bandwidth_radps)
        # the fixed rule: the mean flow plus three standard deviations of the noise
        self._h_fixed_s = p.max_step_s(peak + 3.0 * noise_std.stationary_std()[0])
        self._h_calm_s = p.max_step_s(0.0)  # every limit but advection's
        self._ramp_x = np.linspace(0.0, 1.0, p.nodes_x)
        self._ramp_y = np.linspace(0.0, 1.0, p.nodes_y)
        self.perturbation = np.zeros(self._mean_grid.shape)  # u' on the nodes (2, nx, ny)
        self._flat = self.perturbation.reshape(2, -1)  # the same memory, nodes flattened
        self._scratch = np.empty_like(self._mean_grid)  # max_step_s's working array
        # the grid's origin [m], spacing [m], last node and last cell's first node, per axis
        self._grid_columns = (
            np.array([[p.x_min_m], [p.y_min_m]]),
            np.array([[self._dx], [self._dy]]),
            np.array([[p.nodes_x - 1.0], [p.nodes_y - 1.0]]),
            np.array([[p.nodes_x - 2], [p.nodes_y - 2]], dtype=np.intp),
        )
        self._table = None  # U per table cell (2, cells), `mean_subcells` > 0
        # a node's flat offsets to the corners of its cell: (i, j), (i, j+1), (i+1, j), (i+1, j+1)
        self._corners = np.array([[0], [1], [p.nodes_y], [p.nodes_y + 1]], dtype=np.intp)
        if p.mean_subcells:
            self._table = mean_table(mean, p) if table is None else table
            self._table_rows = p.mean_subcells * (p.nodes_y - 1) + 1  # cells along y_g

    # ----------------------------------------------------------------- dynamics
    def reset(self, rng: np.random.Generator) -> None:
        """u' = 0 inside, the noise drawn stationary: a plume spin-up fills the grid."""
        self.perturbation[...] = 0.0
        self._noise.reset(rng)
        self._apply_boundary()

    def step(self, dt_s: float, rng: np.random.Generator) -> None:
        """Advance (2) and (3) by dt_s in equal stable sub-steps."""
        if dt_s <= 0.0:
            return
        count = max(1, math.ceil(dt_s / self.max_step_s() - 1e-9))
        h_s = dt_s / count
        for _ in range(count):
            self._noise.step(h_s, rng)
            self._apply_boundary()
            self._advance(h_s)

    def max_step_s(self) -> float:
        """h_max of the module docstring [s]: fixed, or for the wind on the grid now."""
        if not self.params.adaptive_substep:
            return self._h_fixed_s
        # |U + u'|^2 on the nodes, in one scratch array: (u, v) squared, then u^2 + v^2
        total = np.add(self._mean_grid, self.perturbation, out=self._scratch)
        total *= total
        peak_sq = float(np.add(total[0], total[1], out=total[0]).max())
        if peak_sq == 0.0:
            return self._h_calm_s
        return min(self._h_calm_s, 0.5 * self.params.diffusivity_m2ps / peak_sq)

    def _apply_boundary(self) -> None:
        """Corner noise, linear along each edge (pompy's `_apply_boundary_conditions`)."""
        corner = self._noise.value.reshape(2, CORNERS)  # rows u', v'
        f = self.perturbation
        c00, c10, c01, c11 = corner[:, 0:1], corner[:, 1:2], corner[:, 2:3], corner[:, 3:4]
        f[:, :, 0] = c00 + self._ramp_x * (c10 - c00)  # y = y_min edge
        f[:, :, -1] = c01 + self._ramp_x * (c11 - c01)  # y = y_max edge
        f[:, 0, :] = c00 + self._ramp_y * (c01 - c00)  # x = x_min edge
        f[:, -1, :] = c10 + self._ramp_y * (c11 - c10)  # x = x_max edge

    def _advance(self, h_s: float) -> None:
        """One explicit Euler step of (3) on the interior nodes."""
        f = self.perturbation
        dx, dy, k = self._dx, self._dy, self.params.diffusivity_m2ps
        inner = f[:, 1:-1, 1:-1]
        mean = self._mean_grid[:, 1:-1, 1:-1]
        # centred d/dx, d/dy and second differences of u'
        fx = (f[:, 2:, 1:-1] - f[:, :-2, 1:-1]) / (2.0 * dx)
        fy = (f[:, 1:-1, 2:] - f[:, 1:-1, :-2]) / (2.0 * dy)
        lap = (f[:, 2:, 1:-1] - 2.0 * inner + f[:, :-2, 1:-1]) / dx**2 + (
            f[:, 1:-1, 2:] - 2.0 * inner + f[:, 1:-1, :-2]
        ) / dy**2
        total = mean + inner  # u = U + u'
        # du'/dt = -(u . grad) u' - (u' . grad) U + 1/2 k lap u'
        rate = -(total[0] * fx + total[1] * fy)
        rate -= inner[0] * self._mean_dx[:, 1:-1, 1:-1] + inner[1] * self._mean_dy[:, 1:-1, 1:-1]
        rate += 0.5 * k * lap
        inner += h_s * rate

    # ----------------------------------------------------------------- evaluation
    def _perturbation_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bilinear u' at map points, on the map's axes; clamped to the grid outside it.
        (2, ...) [m/s]."""
        return self._wind_at(x, y, with_mean=False)

    def _wind_at(self, x: np.ndarray, y: np.ndarray, with_mean: bool) -> np.ndarray:
        """u' at map points (`_perturbation_at`), plus the table's U `with_mean`."""
        uv, mean = self._grid_wind(self._grid_points(x, y), with_mean)
        if self._turned:
            # u' back onto the map's axes by R(rotation): (c u - s v, c v + s u), as the
            # rows c (u, v) + (-s v, s u)
            back = self._turn_columns[2]
            swapped = uv[::-1] * (back if uv.ndim == 2 else back.reshape(_columns(uv.ndim)))
            uv *= self._cos
            uv += swapped
        if mean is None:
            return uv
        mean += uv
        return mean

    def _grid_points(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Map points as the rows (x_g, y_g) of the grid's frame, (2, ...) [m]."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if not self._turned:
            grid = np.empty((2,) + x.shape)
            grid[0] = x
            grid[1] = y
            return grid
        along_x, along_y, _ = self._turn_columns  # (c, -s), (s, c) as columns
        if x.ndim != 1:
            shape = _columns(x.ndim + 1)
            along_x, along_y = along_x.reshape(shape), along_y.reshape(shape)
        # (x_g, y_g) = R(-rotation) (x, y) = (c x + s y, c y - s x), as the rows
        # (c x, -s x) + (s y, c y): the same floats, three array operations for six
        grid = along_x * x
        grid += along_y * y
        return grid

    def _grid_perturbation_at(self, grid: np.ndarray) -> np.ndarray:
        """Bilinear u' at points of the grid's frame, the rows (x_g, y_g) of `grid`
        (2, ...), on its axes. (2, ...) [m/s]."""
        return self._grid_wind(grid, False)[0]

    def _grid_wind(self, grid: np.ndarray, with_mean: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """(`_grid_perturbation_at`, the table's U at the points on the map's axes
        `with_mean`, else None), both (2, ...) [m/s]."""
        origin, spacing, last_node, last_cell = self._grid_columns
        if grid.ndim != 2:
            shape = _columns(grid.ndim)
            origin, spacing = origin.reshape(shape), spacing.reshape(shape)
            last_node, last_cell = last_node.reshape(shape), last_cell.reshape(shape)
        # per axis the node index (x_g - x_min) / dx, clamped to the grid, its whole part
        # (one cell short of the last node) and the fraction t past it
        f = grid - origin
        f /= spacing
        np.minimum(np.maximum(f, 0.0, out=f), last_node, out=f)
        mean = None
        if with_mean:  # the table's cell: n per node spacing (the far edges' own: `mean_table`)
            cell = (f * float(self.params.mean_subcells)).astype(np.intp)
            index = cell[0] * self._table_rows
            index += cell[1]
            mean = self._table.take(index, axis=1)
        node = np.minimum(f.astype(np.intp), last_cell)
        f -= node
        tx, ty = f[0], f[1]
        # node (i, j) of the flattened grid, and its neighbours (i, j+1), (i+1, j), (i+1, j+1)
        ny = self.params.nodes_y
        k = node[0] * ny
        k += node[1]
        flat = self._flat
        if with_mean:  # the bilinear sum as four weights times the four nodes (fewer operations)
            corners = self._corners if k.ndim == 1 else self._corners.reshape((4,) + (1,) * k.ndim)
            nodes = flat.take(k + corners, axis=1)  # (2, 4, ...): f00, f01, f10, f11
            rest = 1.0 - f  # rows 1 - tx, 1 - ty
            weights = np.empty((4,) + k.shape)
            np.multiply(rest[0], rest[1], out=weights[0])
            np.multiply(rest[0], ty, out=weights[1])
            np.multiply(tx, rest[1], out=weights[2])
            np.multiply(tx, ty, out=weights[3])
            nodes *= weights
            return np.add.reduce(nodes, axis=1), mean
        f00, f01 = flat.take(k, axis=1), flat.take(k + 1, axis=1)
        f10, f11 = flat.take(k + ny, axis=1), flat.take(k + (ny + 1), axis=1)
        # (1-tx)(1-ty) f00 + tx (1-ty) f10 + (1-tx) ty f01 + tx ty f11
        rest_y = 1.0 - ty
        return (1.0 - tx) * (rest_y * f00 + ty * f01) + tx * (rest_y * f10 + ty * f11), mean

    def velocity_array(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Wind as one fresh (2, ...) array [ux; uy] [m/s] (the plume's fast path)."""
        if self._table is not None:
            return self._wind_at(x, y, with_mean=True)
        out = self._mean(x, y)
        out += self._perturbation_at(x, y)
        return out

    def velocity(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wind (ux, uy) [m/s] at points (x, y) [m]."""
        uv = self.velocity_array(x, y)
        return uv[0], uv[1]

    def mean_velocity(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The mean flow U (ux, uy) [m/s], without the meander (the table's, if it has one)."""
        if self._table is not None:
            uv = self._grid_wind(self._grid_points(x, y), True)[1]
        else:
            uv = self._mean(x, y)
        return uv[0], uv[1]

    def velocity_at(self, x: float, y: float) -> tuple[float, float]:
        """Wind (ux, uy) [m/s] at one point: `velocity_array`'s, in scalar math when the
        mean flow has its one-point form (`mean_at`) or comes from the table."""
        if self._table is not None:
            ux, uy = self._table_at_point(x, y)
        elif self._mean_at is None:
            uv = self.velocity_array(np.array([x]), np.array([y]))
            return float(uv[0, 0]), float(uv[1, 0])
        else:
            ux, uy = self._mean_at(x, y)
        pu, pv = self._perturbation_at_point(x, y, weighted=self._table is not None)
        return ux + pu, uy + pv

    def _table_at_point(self, x: float, y: float) -> tuple[float, float]:
        """The table's U at one map point, as `_grid_perturbation_at` finds its cell."""
        if self._turned:
            c, s = self._cos, self._sin
            x, y = c * x + s * y, c * y - s * x
        fx, fy = self._node_coordinates_at(x, y)
        p = self.params
        n = float(p.mean_subcells)
        k = int(fx * n) * self._table_rows + int(fy * n)
        return float(self._table[0, k]), float(self._table[1, k])

    def _node_coordinates_at(self, x: float, y: float) -> tuple[float, float]:
        """(x_g - x_min) / dx and (y_g - y_min) / dy of one grid-frame point, clamped to
        the grid: `_grid_perturbation_at`'s f, in scalar code."""
        p = self.params
        fx = min(max((x - p.x_min_m) / self._dx, 0.0), float(p.nodes_x - 1))
        fy = min(max((y - p.y_min_m) / self._dy, 0.0), float(p.nodes_y - 1))
        return fx, fy

    def _perturbation_at_point(
        self, x: float, y: float, weighted: bool = False
    ) -> tuple[float, float]:
        """`_perturbation_at` of one point, operation for operation in scalar code;
        `weighted`, as `velocity_array` sums the nodes with the table."""
        if not self._turned:
            return self._grid_perturbation_at_point(x, y, weighted)
        c, s = self._cos, self._sin
        u, v = self._grid_perturbation_at_point(c * x + s * y, c * y - s * x, weighted)
        return u * c - s * v, v * c + s * u

    def _grid_perturbation_at_point(
        self, x: float, y: float, weighted: bool = False
    ) -> tuple[float, float]:
        """`_grid_perturbation_at` of one point, operation for operation in scalar code
        (`weighted`: `_grid_wind`'s sum with the table)."""
        p = self.params
        fx, fy = self._node_coordinates_at(x, y)
        i, j = min(int(fx), p.nodes_x - 2), min(int(fy), p.nodes_y - 2)
        tx, ty = fx - i, fy - j
        k = i * p.nodes_y + j
        out = []
        for row in self._flat:
            f00, f01 = float(row[k]), float(row[k + 1])
            f10, f11 = float(row[k + p.nodes_y]), float(row[k + p.nodes_y + 1])
            if weighted:
                rx, ry = 1.0 - tx, 1.0 - ty
                out.append(rx * ry * f00 + rx * ty * f01 + tx * ry * f10 + tx * ty * f11)
            else:
                out.append(
                    (1.0 - tx) * ((1.0 - ty) * f00 + ty * f01) + tx * ((1.0 - ty) * f10 + ty * f11)
                )
        return out[0], out[1]


def _columns(ndim: int) -> tuple[int, ...]:
    """The shape (2, 1, ...) of ndim axes: a column pair broadcast over points (2, ...)."""
    return (2,) + (1,) * (ndim - 1)


def mean_table(mean: MeanField, params: MeanderParams) -> np.ndarray:
    """U [m/s] on the map's axes at the centres of `mean_subcells` x `mean_subcells` cells
    a grid cell, (2, cells), cell (i, j) at i (n (nodes_y - 1) + 1) + j; read-only. One more
    cell along each axis, a copy of the last, takes the grid's far edges (a point there
    has i = n (nodes_x - 1)), so that a look-up needs no clamp."""
    n = params.mean_subcells
    dx, dy = params.spacing_m
    gx = params.x_min_m + (np.arange(n * (params.nodes_x - 1)) + 0.5) * (dx / n)
    gy = params.y_min_m + (np.arange(n * (params.nodes_y - 1)) + 0.5) * (dy / n)
    gx, gy = np.meshgrid(gx, gy, indexing="ij")
    turn = math.radians(params.rotation_deg)
    c, s = math.cos(turn), math.sin(turn)
    # the centres' map positions (x, y) = R(rotation) (x_g, y_g)
    inner = np.array(mean(c * gx - s * gy, s * gx + c * gy), dtype=float)
    table = np.pad(inner, ((0, 0), (0, 1), (0, 1)), mode="edge").reshape(2, -1)
    table.setflags(write=False)
    return table


def grid_frame_extents(
    points_m: Sequence[tuple[float, float]], rotation_deg: float
) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) [m] of map points in a grid frame turned by
    `rotation_deg`: (x_g, y_g) = R(-rotation) (x, y)."""
    turn = math.radians(rotation_deg)
    c, s = math.cos(turn), math.sin(turn)
    if turn == 0.0:
        c, s = 1.0, 0.0
    gx = [c * x + s * y for x, y in points_m]
    gy = [c * y - s * x for x, y in points_m]
    return min(gx), max(gx), min(gy), max(gy)


def arena_meander(
    x_min_m: float, x_max_m: float, y_min_m: float, y_max_m: float, **noise: float | bool
) -> MeanderParams:
    """A meander grid over an indoor arena: its walls plus ARENA_MARGIN_M, nodes every
    ARENA_SPACING_M, k = ARENA_DIFFUSIVITY_M2PS (the Peclet limit of a 1 m/s fan jet on
    that grid), and the given noise (noise_gain, noise_damping, noise_bandwidth_radps).
    With a `rotation_deg` among them, the extents are in that grid's frame
    (`grid_frame_extents` of the walls)."""
    m = ARENA_MARGIN_M
    return MeanderParams(
        x_min_m=x_min_m - m,
        x_max_m=x_max_m + m,
        y_min_m=y_min_m - m,
        y_max_m=y_max_m + m,
        nodes_x=round((x_max_m - x_min_m + 2 * m) / ARENA_SPACING_M) + 1,
        nodes_y=round((y_max_m - y_min_m + 2 * m) / ARENA_SPACING_M) + 1,
        diffusivity_m2ps=ARENA_DIFFUSIVITY_M2PS,
        **noise,
    )


ARENA_MARGIN_M = 0.5  # the grid reaches past the walls: no puff or robot meets its edge [m] [G]
ARENA_SPACING_M = 0.25  # node spacing indoors [m] [G] reference 4.4: 0.5 m, halved for jets
# |U| dx <= k: two 1 m/s jets plus the drift reach 1.23 m/s; 0.25 m nodes need k >= 0.31 [G]
ARENA_DIFFUSIVITY_M2PS = 0.35
