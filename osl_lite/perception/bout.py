"""Detection events for the 000 experts: rising "bouts" of the MOX reading.

000 (III.A) uses an adaptive threshold "since the chemical sensor has a long recovery
time": after a puff an MQ-3 takes tens of seconds to fall back (sim/sensors/mq3.py, tau_decay
15 s), so a level above the clean-air baseline says only that odour passed here within the
last half minute. In the wide, slow plume of a 9 x 4 m arena that level stays above any
fixed margin over most of the downwind region, and the moth's detection events (reference
1.1: d_k = 1 resets the lost-plume timer) never stop. What the sensor does report at once
is a new puff: the reading rises (tau_rise 3 s) on each filament that arrives. Reference
3.1's optional slope trigger for MOX sensors ("bouts") detects exactly that:

    slope_k = sum_i (t_i - tbar)(c_i - cbar) / sum_i (t_i - tbar)^2   over the samples in
                                                                        the last W seconds
    d_k     = 1  when slope_k > g_th                                   (a rising bout)

The slope is the least-squares line through the readings of the last W = 0.5 s (reference
3.1: "c-dot filtered over 0.5 s"). The same idea is the exponential-average threshold that
reference 8 quotes from Chen & Huang 2020 restating Li et al. 2011 (a hit when C_t exceeds
its own recent average, i.e. the reading is rising), and the "bouts" of Schmuker, Bahr and
Huerta 2016 (Sensors and Actuators B 235:636, as recalled, not checked here): segments of
positive derivative of the smoothed MOX signal, whose rate grows towards the source. Here
the rise must beat the read noise: g_th = kappa_g x sigma_slope, with sigma_slope the
slope's standard deviation under white read noise sigma_n:

    sigma_slope = sigma_n / sqrt(sum_i (t_i - tbar)^2)

(6 samples at 10 Hz: sqrt(0.175 s^2) = 0.42 s, so 2 counts of noise give 4.8 counts/s
and g_th = 14.3 counts/s at kappa_g = 3; measured on clean-air stretches of simulated
runs: 4.4-4.9 counts/s). The experts' values are moth.bout_* in config.py; Perception
runs the detector for the methods that read its events (Percept.odour_bout).

Reference 3.1 adds the slope trigger to its level test ("also d_k = 1 if ..."); here it
replaces it, because the level test is the one that never stops (docs/departures.md,
"000, the experts", measures both). A sample is a hit while the slope is above g_th; the first W seconds
after a reset only fill the window (`capacity` must hold W / period + 1 samples).
Readings are raw ADC counts, times in seconds. Per step: one pass over at most a few
samples in a fixed-size ring buffer of Python floats (no numpy per step); nothing grows.
"""

from __future__ import annotations

import math

import numpy as np


def slope_noise_cps(noise_adc: float, window_s: float, period_s: float) -> float:
    """sigma_slope [counts/s] of a least-squares slope over window_s at period_s."""
    n = int(round(window_s / period_s)) + 1
    t = np.arange(n) * period_s
    # sigma_slope = sigma_n / sqrt(sum (t_i - tbar)^2)
    return noise_adc / math.sqrt(float(np.sum((t - t.mean()) ** 2)))


class BoutDetector:
    """d_k = 1 while the 0.5 s least-squares slope of the reading exceeds g_th."""

    def __init__(self, window_s: float, threshold_cps: float, capacity: int = 64) -> None:
        self._window_s = window_s
        self._threshold_cps = threshold_cps
        self._t = [0.0] * capacity
        self._c = [0.0] * capacity
        self._capacity = capacity
        self.reset()

    def reset(self) -> None:
        self._count = 0
        self._head = 0  # next slot to write
        self._t_first_s = math.nan
        self.slope_cps = 0.0

    @property
    def threshold_cps(self) -> float:
        return self._threshold_cps

    def update(self, t_s: float, adc: float) -> bool:
        self._t[self._head] = t_s
        self._c[self._head] = float(adc)
        self._head = (self._head + 1) % self._capacity
        self._count = min(self._count + 1, self._capacity)
        if math.isnan(self._t_first_s):
            self._t_first_s = t_s
        # the samples of the last W seconds (newest backwards)
        sum_t = sum_c = sum_tt = sum_tc = 0.0
        n = 0
        for back in range(self._count):
            i = (self._head - 1 - back) % self._capacity
            dt = self._t[i] - t_s
            if dt < -self._window_s - 1e-9:
                break
            c = self._c[i]
            sum_t += dt
            sum_c += c
            sum_tt += dt * dt
            sum_tc += dt * c
            n += 1
        if n < 2 or t_s - self._t_first_s < self._window_s - 1e-9:
            self.slope_cps = 0.0
            return False
        # slope = sum (t - tbar)(c - cbar) / sum (t - tbar)^2
        sxx = sum_tt - sum_t * sum_t / n
        if sxx <= 0.0:
            self.slope_cps = 0.0
            return False
        self.slope_cps = (sum_tc - sum_t * sum_c / n) / sxx
        return self.slope_cps > self._threshold_cps
