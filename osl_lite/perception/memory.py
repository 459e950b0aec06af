"""The detection memory M: what the moth remembers that 000's S does not hold.

The moth's command (planners/moth.py) depends on its last detection: the time since it
(contact while t_k - t_last <= lambda), the last detection point LDP and the wind there
(the casts and bow-ties are laid out about the LDP, across phi_last), and the side s its
counter-turning is on (flipped on each rising edge of d_k). 000's S = (t, u, rho, p, v)
holds none of these; an FNN reads one S and an LSTM four (0.4 s), while the MQ-3's reading
stays up for tens of seconds after a puff (perception/bout.py), so rho alone does not say
when the last detection was. M is computed from the sequence of S alone, by the moth's own
detection rule, so a network given (S, M) sees what the expert decided on
(docs/departures.md, "The detection memory"):

| M            | unit | from the states S_0 .. S_k of the trial so far                        |
|--------------|------|-----------------------------------------------------------------------|
| since_bout_s | s    | t_k - t_last, t_last the t of the last step with d = 1; capped at     |
|              |      | SINCE_CAP_S, and SINCE_CAP_S before the first                         |
| ldp_dx_m     | m    | x_k - x_LDP, the LDP the position of the last step with d = 1 (the    |
|              |      | first step's position before the first)                               |
| ldp_dy_m     | m    | y_k - y_LDP                                                           |
| ldp_ux_mps   | m/s  | u_x of S at the last step with d = 1 (0 before the first)             |
| ldp_uy_mps   | m/s  | u_y there                                                             |
| side         | 1    | s: +1 at reset, times -1 on each rising edge of d                     |

d_k is the bout of perception/bout.py (the moth's d_k) run on S's (t, rho), with the
window and threshold the sidecar records (`MemoryParams`), so the dataset and the robot
compute M alike, with the same `DetectionMemory`: step by step in Perception at run time
(the Percept's `detection_memory`, for a method whose model reads M), and over a recorded
trial's S in training (policy/memory.py `trial_memory`). M depends on positions only through
differences, so a translation of x and y leaves it unchanged; a reflection flips
ldp_dx/ldp_ux (about x = x_c), ldp_dy/ldp_uy (about y = y_c) and, for one reflection
alone, the side (training/augment.py).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from osl_lite.config import ControllerConfig
from osl_lite.perception.bout import BoutDetector, slope_noise_cps

MEMORY_NAMES: tuple[str, ...] = (
    "since_bout_s",
    "ldp_dx_m",
    "ldp_dy_m",
    "ldp_ux_mps",
    "ldp_uy_mps",
    "side",
)
MEMORY_SIZE = len(MEMORY_NAMES)
SINCE_CAP_S = 60.0  # longer than a cast and a bow-tie together at 0.1 m/s [G]


@dataclass(frozen=True, slots=True)
class MemoryValue:
    """One step's M (the table above; float32 values, as the network reads them)."""

    since_bout_s: float
    ldp_dx_m: float
    ldp_dy_m: float
    ldp_ux_mps: float
    ldp_uy_mps: float
    side: float

    def as_array(self) -> np.ndarray:
        """M as the network's input columns (float32, MEMORY_NAMES order)."""
        return np.array(
            (
                self.since_bout_s,
                self.ldp_dx_m,
                self.ldp_dy_m,
                self.ldp_ux_mps,
                self.ldp_uy_mps,
                self.side,
            ),
            dtype=np.float32,
        )


# bounds of a sidecar's "memory" values (lo, hi, unit), the config's where it has them
# (controller.moth.bout_window_s 0.1..10 s, the loop at 1..100 Hz): a window of 1e7 s
# would hold a ring of 1e8 samples
MEMORY_BOUNDS: dict[str, tuple[float, float, str]] = {
    "bout_window_s": (0.1, 10.0, "s"),
    "bout_threshold_cps": (1e-6, 1e6, "counts/s"),
    "period_s": (0.01, 1.0, "s"),
    "since_cap_s": (1.0, 3600.0, "s"),
}


@dataclass(frozen=True)
class MemoryParams:
    """The bout rule M is computed with; recorded in the model's sidecar."""

    bout_window_s: float
    bout_threshold_cps: float
    period_s: float
    since_cap_s: float = SINCE_CAP_S

    @classmethod
    def from_config(cls, config: ControllerConfig) -> MemoryParams:
        """The moth's own rule (perception/percept.py ExpertSenses): g_th = kappa sigma_slope."""
        moth = config.moth
        period_s = 1.0 / config.loop.rate_hz
        threshold_cps = moth.bout_kappa * slope_noise_cps(
            moth.bout_noise_adc, moth.bout_window_s, period_s
        )
        return cls(moth.bout_window_s, threshold_cps, period_s)

    @classmethod
    def from_dict(cls, data: Any) -> MemoryParams:
        """From a sidecar's "memory" object; ValueError (one line) if it is malformed."""
        names = tuple(cls.__dataclass_fields__)
        if not isinstance(data, dict) or set(data) != set(names):
            raise ValueError(f"memory must be an object with exactly {list(names)}, got {data!r}")
        for name in names:
            value, (lo, hi, unit) = data[name], MEMORY_BOUNDS[name]
            if not (
                isinstance(value, int | float)
                and not isinstance(value, bool)
                and math.isfinite(value)
                and lo <= value <= hi
            ):
                raise ValueError(
                    f"memory.{name} must be a number in [{lo:g}, {hi:g}] {unit}, got {value!r}"
                )
        return cls(*(float(data[name]) for name in names))

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


class DetectionMemory:
    """M of each step from its S; `reset()` with the controller (a trial starts afresh)."""

    def __init__(self, params: MemoryParams) -> None:
        self.params = params
        capacity = math.ceil(params.bout_window_s / params.period_s) + 2
        self._bouts = BoutDetector(params.bout_window_s, params.bout_threshold_cps, capacity)
        self.reset()

    def reset(self) -> None:
        self._bouts.reset()
        self._t_last_s = -math.inf
        self._ldp_xy_m: tuple[float, float] | None = None
        self._ldp_u_mps = (0.0, 0.0)
        self._side = 1.0
        self._prev_bout = False

    def update(
        self,
        t_s: np.float32,
        rho_adc: np.float32,
        x_m: np.float32,
        y_m: np.float32,
        ux_mps: np.float32,
        uy_mps: np.float32,
    ) -> np.ndarray:
        """This step's M (float32, MEMORY_NAMES order) from this step's S components
        (t, rho, x, y, u_x, u_y as S holds them: float32, t since the trial's first step)."""
        t_s, x_m, y_m = float(t_s), float(x_m), float(y_m)
        bout = self._bouts.update(t_s, float(rho_adc))
        if self._ldp_xy_m is None:
            self._ldp_xy_m = (x_m, y_m)
        if bout:
            if not self._prev_bout:
                self._side = -self._side  # s <- -s on a rising edge (counter-turning)
            self._t_last_s = t_s
            self._ldp_xy_m = (x_m, y_m)
            self._ldp_u_mps = (float(ux_mps), float(uy_mps))
        self._prev_bout = bout
        since_s = min(t_s - self._t_last_s, self.params.since_cap_s)
        return np.array(
            (
                since_s,
                x_m - self._ldp_xy_m[0],
                y_m - self._ldp_xy_m[1],
                self._ldp_u_mps[0],
                self._ldp_u_mps[1],
                self._side,
            ),
            dtype=np.float32,
        )
