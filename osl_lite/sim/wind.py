"""The wind field: round fan jets over a weak uniform room drift, each jet meandering.

Model (reference/algorithms.md section 4.5, items 1 and 2) [G: a cheap stand-in for a
flow solution; no wall or obstacle blockage, no divergence-free projection]:

For a fan at p with heading d (unit vector of the direction it blows), exit speed U and
diameter D, a point at offset r = x - p has axial coordinate s = r . d and lateral
coordinate n = r x d. The far-field round-jet similarity solution (Pope 2000, ch. 5),
with the virtual origin s0 = 0:

    U_c(s) = min(U, U B D / s)            centre-line speed, s > 0
    b(s)   = max(S s, D / 2)              half-width (speed = U_c / 2 at n = b)
    u(s,n) = U_c(s) exp(-ln2 (n / b)^2) d  and zero behind the fan (s <= 0)

B = 5.8 (centre-line decay constant) and S = 0.094 (spreading rate) are the textbook
round-jet constants [reference 4.5, "from memory"]. The floor D/2 keeps the near field
as wide as the fan itself instead of pinching to zero width at the outlet.

Unsteadiness: each fan's heading and intensity carry independent Ornstein-Uhlenbeck
perturbations (reference 4.5 item 2). `velocity` uses the CURRENT heading and intensity,
so the whole jet swings like the oscillating flow behind a real fan. The OU processes are
advanced with the exact discretisation, so statistics do not depend on dt:

    x_{k+1} = x_k e^{-dt/tau} + sigma sqrt(1 - e^{-2 dt/tau}) N(0, 1)

The total field is the uniform background drift plus the sum of the jets, plus the room's
circulation where a scenario gives one (sim/circulation.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from osl_lite.params import Params, param
from osl_lite.sim.circulation import RoomGyre

JET_DECAY_B = 5.8  # round-jet centre-line decay constant [-] (Pope 2000; reference 4.5)
JET_SPREAD_S = 0.094  # round-jet spreading rate d b / d s [-] (Pope 2000; reference 4.5)
LN2 = math.log(2.0)  # half-width definition: u = U_c / 2 at n = b [-]


@dataclass(frozen=True)
class FanSpec(Params):
    """One fan: where it is, where it blows, and how its jet meanders."""

    x_m: float = param(0.0, "m", -1e3, 1e3, "scenario")
    y_m: float = param(0.0, "m", -1e3, 1e3, "scenario")
    heading_rad: float = param(0.0, "rad", -10.0, 10.0, "scenario: direction the air is blown")
    exit_speed_mps: float = param(1.0, "m/s", 0.0, 20.0, "[G] box fan outlet speed")
    diameter_m: float = param(0.4, "m", 0.01, 5.0, "[G] 16-inch box fan")
    heading_sigma_deg: float = param(5.0, "deg", 0.0, 90.0, "[G] reference 4.5: 5-15 deg")
    heading_tau_s: float = param(5.0, "s", 0.01, 1e4, "[G] reference 4.5: 3-10 s")
    intensity_sigma: float = param(0.1, "fraction", 0.0, 1.0, "[G] reference 4.5: 10-20 %")
    intensity_tau_s: float = param(3.0, "s", 0.01, 1e4, "[G] reference 4.5: 2-5 s")


def ou_step(value: float, sigma: float, tau_s: float, dt_s: float, normal: float) -> float:
    """Exact OU update with stationary standard deviation `sigma` and time constant `tau_s`."""
    # x' = x e^{-dt/tau} + sigma sqrt(1 - e^{-2 dt/tau}) N(0, 1)
    decay = math.exp(-dt_s / tau_s)
    return value * decay + sigma * math.sqrt(1.0 - decay * decay) * normal


class WindField:
    """Fan jets plus uniform drift; `velocity` [m/s] at arbitrary points.

    State: per fan, a heading offset [rad] and an intensity offset [fraction], both OU.
    Call `reset(rng)` before use; `step(dt_s, rng)` advances the meander.
    """

    def __init__(
        self,
        fans: tuple[FanSpec, ...],
        background_mps: tuple[float, float],
        circulation: RoomGyre | None = None,
    ) -> None:
        self.fans = tuple(fans)
        self.background_mps = (float(background_mps[0]), float(background_mps[1]))
        self.circulation = circulation
        self.heading_offset_rad: tuple[float, ...] = (0.0,) * len(self.fans)
        self.intensity_offset: tuple[float, ...] = (0.0,) * len(self.fans)
        self._jets: tuple[tuple[float, ...], ...] = ()
        self._table = _jet_table(())
        self._refresh()

    # ----------------------------------------------------------------- meander state
    def reset(self, rng: np.random.Generator) -> None:
        """Draw the meander state from its stationary distribution."""
        n = len(self.fans)
        normal = rng.standard_normal(2 * n).tolist()
        self.heading_offset_rad = tuple(
            math.radians(f.heading_sigma_deg) * z for f, z in zip(self.fans, normal[:n])
        )
        self.intensity_offset = tuple(f.intensity_sigma * z for f, z in zip(self.fans, normal[n:]))
        self._refresh()

    def step(self, dt_s: float, rng: np.random.Generator) -> None:
        """Advance every fan's heading and intensity OU process by dt_s."""
        n = len(self.fans)
        if n == 0:
            return
        normal = rng.standard_normal(2 * n).tolist()
        self.heading_offset_rad = tuple(
            ou_step(h, math.radians(f.heading_sigma_deg), f.heading_tau_s, dt_s, z)
            for f, h, z in zip(self.fans, self.heading_offset_rad, normal[:n])
        )
        self.intensity_offset = tuple(
            ou_step(i, f.intensity_sigma, f.intensity_tau_s, dt_s, z)
            for f, i, z in zip(self.fans, self.intensity_offset, normal[n:])
        )
        self._refresh()

    def _refresh(self) -> None:
        """Cache per fan: (x, y, cos h, sin h, U now, B D, S, D/2) with the current meander,
        and the blowing jets' table for `_field`."""
        self._jets = tuple(
            _jet(f, f.heading_rad + dh, f.exit_speed_mps * max(0.0, 1.0 + di))
            for f, dh, di in zip(self.fans, self.heading_offset_rad, self.intensity_offset)
        )
        self._table = _jet_table(self._jets)

    def _mean_jets(self) -> tuple[tuple[float, ...], ...]:
        return tuple(_jet(f, f.heading_rad, f.exit_speed_mps) for f in self.fans)

    # ----------------------------------------------------------------- evaluation
    def velocity(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wind (ux, uy) [m/s] at points (x, y) [m] with the current meander."""
        uv = self._total(self._table, x, y)
        return uv[0], uv[1]

    def velocity_array(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Wind as one fresh (2, ...) array [ux; uy] [m/s] (the plume's fast path)."""
        return self._total(self._table, x, y)

    def mean_velocity(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wind (ux, uy) [m/s] without the meander (nominal headings and intensities)."""
        uv = self._total(_jet_table(self._mean_jets()), x, y)
        return uv[0], uv[1]

    def velocity_at(self, x: float, y: float) -> tuple[float, float]:
        """Wind (ux, uy) [m/s] at one point, in scalar math (cheaper than arrays of one):
        float for float `velocity_array`'s (`_field_at`)."""
        ux, uy = _field_at(self._jets, self.background_mps, x, y)
        if self.circulation is not None:
            gyre = self.circulation.velocity_array(np.array([x]), np.array([y]))
            ux, uy = ux + float(gyre[0, 0]), uy + float(gyre[1, 0])
        return ux, uy

    def _total(self, table: JetTable, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The jets and the drift, plus the room's gyre if there is one."""
        uv = _field(table, self.background_mps, x, y)
        if self.circulation is not None:
            uv += self.circulation.velocity_array(x, y)
        return uv


def _jet(fan: FanSpec, heading_rad: float, speed_mps: float) -> tuple[float, ...]:
    """(x, y, cos h, sin h, U, B D, S, D/2): what the jet formula needs, precomputed."""
    return (
        fan.x_m,
        fan.y_m,
        math.cos(heading_rad),
        math.sin(heading_rad),
        speed_mps,
        JET_DECAY_B * fan.diameter_m,
        JET_SPREAD_S,
        0.5 * fan.diameter_m,
    )


@dataclass(frozen=True)
class JetTable:
    """The jets that blow (U > 0): each one's `_jet` tuple, and the same numbers as one
    array, a column per jet, rows x, y, cos h, sin h, U, U B D, S, D/2 (`_field` takes
    every jet at once: a few array operations a step, not a few per jet)."""

    jets: tuple[tuple[float, ...], ...]
    columns: np.ndarray  # (8, jets)


def _jet_table(jets: tuple[tuple[float, ...], ...]) -> JetTable:
    blowing = tuple(j for j in jets if j[4] != 0.0)
    columns = (
        np.array(
            [
                (px, py, c, s, speed, speed * bd, spread, half_d)
                for px, py, c, s, speed, bd, spread, half_d in blowing
            ],
            dtype=float,
        )
        .reshape(len(blowing), 8)
        .T.copy()
    )
    return JetTable(blowing, columns)


def _field(
    table: JetTable, background_mps: tuple[float, float], x: np.ndarray, y: np.ndarray
) -> np.ndarray:
    """Sum of the jets plus the background, vectorised over points and jets at once.

    Returns a fresh (2, ...) array [ux; uy]. Each jet's numbers broadcast along the points
    (arrays (jets, ...)); the jets are added to the background one by one, in their order.
    Written with in-place operations: this runs once per plume step over every puff.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    uv = np.empty((2,) + x.shape)
    ux, uy = uv[0], uv[1]
    ux[...] = background_mps[0]
    uy[...] = background_mps[1]
    if not table.jets:
        return uv
    columns = table.columns.reshape(table.columns.shape + (1,) * x.ndim)
    px, py, c, s, speed, speed_bd, spread, half_d = columns
    dx = x - px
    dy = y - py
    # s = r . d,  n = r x d
    axial = dx * c
    axial += dy * s
    lateral = dy * c
    lateral -= dx * s
    ahead = axial > 0.0
    np.maximum(axial, 1e-9, out=axial)
    # b = max(S s, D / 2);  (n / b)^2
    half_width = np.maximum(axial * spread, half_d)
    lateral /= half_width
    lateral *= lateral
    lateral *= -LN2
    profile = np.exp(lateral, out=lateral)
    # U_c = min(U, U B D / s), zero behind the fan (s <= 0)
    centre = np.reciprocal(axial, out=axial)
    centre *= speed_bd
    np.minimum(centre, speed, out=centre)
    centre *= ahead
    # u = U_c exp(-ln2 (n / b)^2) along the heading
    centre *= profile
    for jet_u, jet in zip(centre, table.jets):
        ux += jet_u * jet[2]
        uy += jet_u * jet[3]
    return uv


def _field_at(
    jets: tuple[tuple[float, ...], ...], background_mps: tuple[float, float], x: float, y: float
) -> tuple[float, float]:
    """`_field` at one point in scalar code: its operations in its order, and numpy's exp
    (which differs from math.exp in the last bit of a few per cent of arguments), so that
    a one-point query reads what the array would."""
    ux, uy = background_mps
    for px, py, c, s, speed, bd, spread, half_d in jets:
        if speed == 0.0:
            continue
        dx, dy = x - px, y - py
        axial = dx * c + dy * s
        if not axial > 0.0:  # behind the fan: _field's centre times 0
            continue
        axial = max(axial, 1e-9)
        lateral = dy * c - dx * s
        # b = max(S s, D / 2);  (n / b)^2
        n = lateral / max(axial * spread, half_d)
        profile = float(np.exp(n * n * -LN2))
        # U_c = min(U, U B D / s)
        centre = min((1.0 / axial) * (speed * bd), speed) * profile
        ux += centre * c
        uy += centre * s
    return ux, uy
