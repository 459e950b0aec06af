"""The odour plume: Gaussian puffs released at the source and carried by the wind.

After Farrell et al. 2002 (Env. Fluid Mech. 2:143) as in pompy (reference/algorithms.md
sections 4.1, 4.2, 4.4). Each puff has a centre (x, y, z) [m], a squared radius r^2 [m^2],
and its release time [s]. Per time step dt:

    release      n_new ~ Poisson(release_rate_hz dt), at the source, r^2 = r0^2
    advection    x += u(x, y) dt                       local wind, horizontal only
    dispersion   x += sqrt(2 K_f dt) N(0, 1)           per axis, x, y and z
    growth       r^2 += gamma dt
    floor        z -> |z|                              reflection at the floor z = 0

The dispersion term is scaled by sqrt(dt), unlike pompy's noise (reference 4.1 caveat), so
the puff-centre diffusivity is K_f whatever dt is.

Obstacles and walls (our choices [G], documented here once):
- Boxes are solid and taller than the plume. A puff whose move would end inside a box
  does not enter it: the move is reverted on the axis of the face it would have crossed,
  and that blocked (normal) displacement is redirected along the face, towards the nearer
  edge of the face, on top of the puff's own tangential motion. Puffs therefore flow round
  a box instead of piling up on its upwind face. If the redirected position is still
  inside a box, the puff stays where it was for this step.
- A puff reaching an arena wall is removed: the walls of the lab are open or vented
  enough that we treat them as absorbing [G]; a reflecting wall would trap the odour of a
  closed room, which the papers' fan-ventilated setups do not show.

Storage: fixed arrays of `max_puffs` slots, allocated once. The live puffs occupy the
prefix [0, n) in release order (oldest first): removal compacts the prefix in place, a
release appends, and at the cap the oldest puffs are dropped. The alive mask is
therefore `slot < n` (`alive_mask`), and each step costs O(live puffs), not O(capacity).

Concentration (reference 4.2), a 3-D Gaussian per puff of mass Q:

    C(p) = sum_i Q / ((2 pi)^{3/2} r_i^3) exp(-|p - p_i|^2 / (2 r_i^2))      [mg/m^3]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from osl_lite.params import Params, param
from osl_lite.sim.arena import FREE, Arena
from osl_lite.sim.wind import WindField  # or sim/meander.py's MeanderingWind: same interface

_X, _Y, _Z, _R2, _T = range(5)  # rows of the puff state array
GAUSS_3D_NORM = (2.0 * math.pi) ** 1.5  # normalisation of a unit 3-D Gaussian [-]
CUTOFF_RADII = 4.0  # concentration_field sums a puff out to 4 radii: tail < exp(-8) [-]


@dataclass(frozen=True)
class PlumeParams(Params):
    """Puff source and dispersion. Defaults: the fusion scenarios (see scenarios.py)."""

    source_x_m: float = param(3.0, "m", -1e3, 1e3, "[001] source near (3.0, 1.5)")
    source_y_m: float = param(1.5, "m", -1e3, 1e3, "[001] source near (3.0, 1.5)")
    source_z_m: float = param(0.3, "m", 0.0, 10.0, "[G] humidifier outlet height")
    release_rate_hz: float = param(20.0, "puff/s", 0.0, 1e4, "[G] reference 4.4: 20-50")
    puff_mass_mg: float = param(1.5, "mg", 0.0, 1e6, "[G] 30 mg/s ethanol / 20 puff/s")
    initial_radius_m: float = param(0.03, "m", 1e-4, 10.0, "[G] reference 4.4: R(0) = 0.03")
    growth_m2ps: float = param(0.001, "m^2/s", 0.0, 1.0, "[G] reference 4.4: 0.0005-0.002")
    diffusivity_m2ps: float = param(0.01, "m^2/s", 0.0, 1.0, "[G] reference 4.4: 0.005-0.02")
    max_puffs: int = param(3000, "puffs", 1, 1_000_000, "[G] reference 4.4: 2000-5000")
    dt_s: float = param(0.1, "s", 1e-3, 1.0, "[G] sub-step; 0.1 m moves at 1 m/s")
    spinup_s: float = param(60.0, "s", 0.0, 3600.0, "[G] plume developed before the start")
    spinup_dt_s: float = param(0.2, "s", 1e-3, 2.0, "[G] coarse step for the spin-up")


class PuffPlume:
    """Puff state and its update; all randomness from the rng passed to each call."""

    def __init__(self, params: PlumeParams) -> None:
        self.params = params
        self._state = np.zeros((5, params.max_puffs))
        self._n = 0
        self.time_s = 0.0
        self._peaks_cache: np.ndarray | None = None

    # ----------------------------------------------------------------- state access
    @property
    def n_puffs(self) -> int:
        """Number of live puffs."""
        return self._n

    def alive_mask(self) -> np.ndarray:
        """Boolean mask over all `max_puffs` slots; True for a live puff."""
        return np.arange(self.params.max_puffs) < self._n

    def positions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Copies of the live puffs' (x, y, z) [m], oldest first."""
        s = self._state[:, : self._n]
        return s[_X].copy(), s[_Y].copy(), s[_Z].copy()

    def radii_m(self) -> np.ndarray:
        """Copy of the live puffs' radii [m]."""
        return np.sqrt(self._state[_R2, : self._n])

    def ages_s(self) -> np.ndarray:
        """Age of each live puff [s] (time since its release)."""
        return self.time_s - self._state[_T, : self._n]

    # ----------------------------------------------------------------- dynamics
    def reset(self) -> None:
        """Remove every puff and restart the clock at 0."""
        self._n = 0
        self.time_s = 0.0
        self._peaks_cache = None

    def spin_up(self, wind: WindField, arena: Arena, rng: np.random.Generator) -> None:
        """Develop the plume for `spinup_s` with the coarse step, advancing the wind too."""
        p = self.params
        steps = int(round(p.spinup_s / p.spinup_dt_s))
        for _ in range(steps):
            wind.step(p.spinup_dt_s, rng)
            self.step(p.spinup_dt_s, wind, arena, rng)

    def step(self, dt_s: float, wind: WindField, arena: Arena, rng: np.random.Generator) -> None:
        """Advect, disperse, grow and confine the live puffs, then release new ones."""
        p = self.params
        n = self._n
        self._peaks_cache = None
        if n:
            s = self._state[:, :n]
            x, y, z = s[_X], s[_Y], s[_Z]
            uv = wind.velocity_array(x, y)
            # dx = u dt + sqrt(2 K_f dt) N(0, 1), per axis (z has no mean wind)
            move = rng.standard_normal((3, n))
            move *= math.sqrt(2.0 * p.diffusivity_m2ps * dt_s)
            uv *= dt_s
            move[:2] += uv
            s[:3] += move  # rows x, y, z
            # reflection at the floor z = 0
            np.abs(z, out=z)
            code = arena.region_code_rows(s[:2])  # rows x, y
            arena.keep_out(x, y, move[0], move[1], code)
            # r^2 += gamma dt
            s[_R2] += p.growth_m2ps * dt_s
            keep = code == FREE
            kept = int(np.count_nonzero(keep))
            if kept < n:
                self._state[:, :kept] = s[:, keep]
                self._n = kept
        self.time_s += dt_s
        self._release(int(rng.poisson(p.release_rate_hz * dt_s)))

    def _release(self, count: int) -> None:
        """Append `count` new puffs at the source, dropping the oldest at the cap."""
        if count <= 0:
            return
        cap = self.params.max_puffs
        count = min(count, cap)
        overflow = self._n + count - cap
        if overflow > 0:
            # oldest first: shift the prefix left by `overflow` slots
            self._state[:, : self._n - overflow] = self._state[:, overflow : self._n]
            self._n -= overflow
        p = self.params
        new = self._state[:, self._n : self._n + count]
        new[_X] = p.source_x_m
        new[_Y] = p.source_y_m
        new[_Z] = p.source_z_m
        new[_R2] = p.initial_radius_m**2
        new[_T] = self.time_s
        self._n += count

    # ----------------------------------------------------------------- concentration
    def _peaks(self) -> np.ndarray:
        """Q / ((2 pi)^{3/2} r_i^3) of the live puffs [mg/m^3], cached until the next step."""
        if self._peaks_cache is None:
            r2 = self._state[_R2, : self._n]
            self._peaks_cache = (self.params.puff_mass_mg / GAUSS_3D_NORM) * r2**-1.5
        return self._peaks_cache

    def concentration_mg_per_m3(self, x: float, y: float, z: float) -> float:
        """Odour concentration [mg/m^3] at one point: the sum of the puffs' Gaussians.

        Element-wise products and a sum, not np.dot: a BLAS dot over more than ~10,000
        puffs switches OpenBLAS to several threads, which collapses when every core runs a
        trial. Nothing in the simulator's step calls BLAS on arrays of puffs.
        """
        n = self._n
        if n == 0:
            return 0.0
        s = self._state[:, :n]
        offset = s[:3] - np.array([[x], [y], [z]])
        # d^2 = |p - p_i|^2
        d2 = np.einsum("ij,ij->j", offset, offset)
        # C = sum Q / ((2 pi)^{3/2} r^3) exp(-d^2 / (2 r^2))
        d2 /= s[_R2]
        d2 *= -0.5
        weight = np.exp(d2, out=d2)
        weight *= self._peaks()
        return float(weight.sum())

    def concentration_field(self, x: np.ndarray, y: np.ndarray, z: float) -> np.ndarray:
        """Concentration [mg/m^3] at many points, each puff cut off at CUTOFF_RADII radii.

        Only pairs with |p - p_i| <= CUTOFF_RADII r_i are summed: the points are binned in
        square cells of the largest cut-off radius, and each puff visits the 3 x 3 cells
        around its own. The omitted tail of puff i is below exp(-CUTOFF_RADII^2 / 2) of its
        peak Q / ((2 pi)^{3/2} r_i^3) at every point, so

            |C_cut(p) - C(p)| <= exp(-CUTOFF_RADII^2 / 2) sum_i Q / ((2 pi)^{3/2} r_i^3)

        (tests/test_sim_plume.py checks it against the brute-force sum).
        """
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        x, y = np.broadcast_arrays(x, y)
        shape = x.shape
        px, py = x.ravel(), y.ravel()
        n = self._n
        if n == 0 or px.size == 0:
            return np.zeros(shape)
        s = self._state[:, :n]
        r2 = s[_R2]
        # only the horizontal distance decides which pairs are near enough
        cut2 = (CUTOFF_RADII * CUTOFF_RADII) * r2 - (s[_Z] - z) ** 2
        near_puff = cut2 > 0.0
        if not near_puff.any():
            return np.zeros(shape)
        qx, qy, qr2, qcut2 = s[_X][near_puff], s[_Y][near_puff], r2[near_puff], cut2[near_puff]
        qdz2 = (s[_Z][near_puff] - z) ** 2
        cell_m = float(np.sqrt(qcut2.max()))
        x0, y0 = float(px.min()), float(py.min())
        ncx = int((px.max() - x0) // cell_m) + 1
        ncy = int((py.max() - y0) // cell_m) + 1
        point_cell = ((px - x0) // cell_m).astype(np.intp) * ncy + ((py - y0) // cell_m).astype(
            np.intp
        )
        order = np.argsort(point_cell, kind="stable")
        starts = np.searchsorted(point_cell[order], np.arange(ncx * ncy + 1))
        # the 3 x 3 cells around each puff's own (cells outside the points' box skipped)
        pcx = np.floor((qx - x0) / cell_m).astype(np.intp)
        pcy = np.floor((qy - y0) / cell_m).astype(np.intp)
        offsets = np.arange(-1, 2)
        cx = pcx[:, None, None] + offsets[None, :, None]
        cy = pcy[:, None, None] + offsets[None, None, :]
        inside = (cx >= 0) & (cx < ncx) & (cy >= 0) & (cy < ncy)
        puff_of = np.broadcast_to(np.arange(qx.size)[:, None, None], inside.shape)[inside]
        cells = (cx * ncy + cy)[inside]
        begin, count = starts[cells], starts[cells + 1] - starts[cells]
        total = int(count.sum())
        if total == 0:
            return np.zeros(shape)
        # pair k: puff puff_of[j], point order[begin[j] + (k - first pair of j)]
        pair_puff = np.repeat(puff_of, count)
        first = np.cumsum(count) - count
        pair_point = order[np.repeat(begin - first, count) + np.arange(total)]
        dxy2 = (px[pair_point] - qx[pair_puff]) ** 2 + (py[pair_point] - qy[pair_puff]) ** 2
        keep = dxy2 <= qcut2[pair_puff]
        pair_puff, pair_point = pair_puff[keep], pair_point[keep]
        r2_pair = qr2[pair_puff]
        # C = sum Q / ((2 pi)^{3/2} r^3) exp(-d^2 / (2 r^2))
        d2 = dxy2[keep] + qdz2[pair_puff]
        weight = np.exp(-0.5 * d2 / r2_pair) * self._peaks()[near_puff][pair_puff]
        out = np.bincount(pair_point, weights=weight, minlength=px.size).astype(float)
        return out.reshape(shape)

    def concentration_field_exact(self, x: np.ndarray, y: np.ndarray, z: float) -> np.ndarray:
        """The brute-force sum over every puff at every point (the reference; slow)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        out = np.array(
            [
                self.concentration_mg_per_m3(float(a), float(b), z)
                for a, b in zip(x.ravel(), y.ravel())
            ]
        )
        return out.reshape(x.shape)
