"""Odour hit detection: is this MQ-3 reading above the clean-air level?

Two detectors share one interface (`update(t_s, adc) -> hit`, `baseline_adc`,
`threshold_adc`, `reset()`), chosen by `threshold.kind`:

``baseline-noise`` (default; reference/algorithms.md section 3.1 [G]), with c the reading:

    alpha_b = min(1, max(dt / tau_b, 1 / n))       running mean at first, then an EMA
    b_k     = b_{k-1} + alpha_b (c_k - b_{k-1})    baseline, learnt only while not detecting
    s_k     = s_{k-1} + alpha_s (|c_k - b_k| - s_{k-1})     noise scale, same gating
    theta_k = b_k + max(kappa s_k, margin_min)
    hit     : c_k > theta  (rising edge);  held while c_k >= b + r (theta - b)  (hysteresis)

  The first `warmup_s` seconds only learn b and s and never detect. When the sensor's
  clean-air reading is known from commissioning (`clean_air_adc`), b starts there, s at
  zero (the margin rules), and there is no warm-up: a robot placed inside a plume then
  detects it at once, as 001's robot did ("found sufficient chemical concentration" at
  t = 1 s, section 4.4), instead of learning the plume as its baseline. A sample that is a hit
  does not enter b or s (section 3.1 gates on d_{k-1}; gating on d_k keeps the rising
  edge itself out of the baseline too). The 1/n gain makes the first seconds a plain
  sample mean, so the learnt baseline does not depend on the first reading alone.

``ema`` (Chen & Huang 2020, Measurement 154:107482; reference section 8 [S]):

    hit       : C_t > Cbar_{t-1}
    Cbar_t    = k Cbar_{t-1} + (1 - k) C_t,   k = ema_weight (0.5)

  Cbar starts at the first reading. The same warm-up applies (the first sample cannot be
  a hit, having nothing to compare with).

``fixed`` (the fusion lab's controller, `turtlebot_fusion_nav3.py`'s `chmThr` [lab]):

    hit       : c_k >= fixed_adc

  No baseline, no warm-up: the threshold means what the lab's raw scale makes it mean
  (docs/lab.md).

Readings are raw 10-bit ADC counts; times in seconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Protocol

from osl_lite.config import THRESHOLD_KINDS, Threshold


class OdourDetector(Protocol):
    """What the perception step needs from a detector."""

    def reset(self) -> None: ...

    def update(self, t_s: float, adc: float) -> bool: ...

    @property
    def baseline_adc(self) -> float: ...

    @property
    def threshold_adc(self) -> float: ...


class AdaptiveThreshold:
    """Baseline-and-noise detector with hysteresis and a warm-up (section 3.1)."""

    def __init__(self, config: Threshold) -> None:
        self._tau_b_s = config.baseline_tau_s
        self._tau_s_s = config.noise_tau_s
        self._kappa = config.kappa
        self._margin_adc = config.min_margin_adc
        self._release = config.release_fraction
        self._warmup_s = config.warmup_s
        self._clean_air_adc = config.clean_air_adc
        self.reset()

    def reset(self) -> None:
        self._baseline_adc = math.nan
        self._noise_adc = 0.0
        self._learnt = 0  # samples that entered the baseline
        self._t_start_s = 0.0
        self._t_prev_s = 0.0
        self._detecting = False
        if self._clean_air_adc is not None:
            self._baseline_adc = self._clean_air_adc
            self._learnt = 1
            self._t_start_s = -math.inf  # no warm-up
            self._t_prev_s = math.nan  # the first sample sets the clock

    @property
    def baseline_adc(self) -> float:
        return self._baseline_adc

    @property
    def noise_adc(self) -> float:
        return self._noise_adc

    @property
    def threshold_adc(self) -> float:
        # theta = b + max(kappa s, margin_min)
        return self._baseline_adc + max(self._kappa * self._noise_adc, self._margin_adc)

    @property
    def detecting(self) -> bool:
        return self._detecting

    def update(self, t_s: float, adc: float) -> bool:
        c = float(adc)
        if self._learnt == 0:
            self._t_start_s = self._t_prev_s = t_s
            self._baseline_adc = c
            self._learnt = 1
            return False
        dt_s = t_s - self._t_prev_s
        if not dt_s >= 0.0:  # clock went back, or first sample after a commissioned reset
            dt_s = 0.0
        self._t_prev_s = t_s
        b = self._baseline_adc
        s = self._noise_adc
        if t_s - self._t_start_s >= self._warmup_s:
            # theta = b + max(kappa s, margin_min)
            theta = b + max(self._kappa * s, self._margin_adc)
            if self._detecting:
                # hold until c < b + r (theta - b)
                self._detecting = c >= b + self._release * (theta - b)
            else:
                self._detecting = c > theta
            if self._detecting:
                return True
        self._learnt += 1
        n = self._learnt
        # alpha_b = min(1, max(dt / tau_b, 1 / n))
        alpha_b = min(1.0, max(dt_s / self._tau_b_s, 1.0 / n))
        # b_k = b_{k-1} + alpha_b (c_k - b_{k-1})
        b += alpha_b * (c - b)
        # alpha_s = min(1, max(dt / tau_s, 1 / (n - 1)))   (n - 1 deviations seen so far)
        alpha_s = min(1.0, max(dt_s / self._tau_s_s, 1.0 / (n - 1)))
        # s_k = s_{k-1} + alpha_s (|c_k - b_k| - s_{k-1})
        s += alpha_s * (abs(c - b) - s)
        self._baseline_adc = b
        self._noise_adc = s
        return False


class EmaThreshold:
    """Chen & Huang 2020: a hit when the reading exceeds the previous exponential average."""

    def __init__(self, config: Threshold) -> None:
        self._k = config.ema_weight
        self._warmup_s = config.warmup_s
        self.reset()

    def reset(self) -> None:
        self._average_adc = math.nan
        self._started = False
        self._t_start_s = 0.0

    @property
    def baseline_adc(self) -> float:
        return self._average_adc

    @property
    def threshold_adc(self) -> float:
        # the next sample is a hit when C_t > Cbar_{t-1}
        return self._average_adc

    def update(self, t_s: float, adc: float) -> bool:
        c = float(adc)
        if not self._started:
            self._started = True
            self._t_start_s = t_s
            self._average_adc = c
            return False
        # hit: C_t > Cbar_{t-1}
        hit = c > self._average_adc and t_s - self._t_start_s >= self._warmup_s
        # Cbar_t = k Cbar_{t-1} + (1 - k) C_t
        self._average_adc = self._k * self._average_adc + (1.0 - self._k) * c
        return hit


class FixedThreshold:
    """The lab's detector: a hit whenever the raw reading is at or above `fixed_adc`."""

    def __init__(self, config: Threshold) -> None:
        self._threshold_adc = config.fixed_adc

    def reset(self) -> None:
        """Nothing to forget: the threshold is fixed."""

    @property
    def baseline_adc(self) -> float:
        return math.nan  # none is learnt

    @property
    def threshold_adc(self) -> float:
        return self._threshold_adc

    def update(self, t_s: float, adc: float) -> bool:
        # hit: c_k >= fixed_adc
        return float(adc) >= self._threshold_adc


DETECTORS: Mapping[str, Callable[[Threshold], OdourDetector]] = MappingProxyType(
    {"baseline-noise": AdaptiveThreshold, "ema": EmaThreshold, "fixed": FixedThreshold}
)
if tuple(DETECTORS) != THRESHOLD_KINDS:
    raise ImportError(f"detectors {tuple(DETECTORS)} differ from THRESHOLD_KINDS {THRESHOLD_KINDS}")


def make_detector(config: Threshold) -> OdourDetector:
    """The detector named by `config.kind` (validated by the config on construction)."""
    return DETECTORS[config.kind](config)
