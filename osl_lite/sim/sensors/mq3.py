"""MQ-3 gas sensor on the OpenCR ADC: static curve, first-order dynamics, electrics, noise.

Tags: [V] verified value (reference/algorithms.md), [G] our estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from osl_lite.params import Params, param


@dataclass(frozen=True)
class Mq3Params(Params):
    curve_a_mg_per_l: float = param(0.3934, "mg/L", 0.0, 100.0, "[V] MQSensorsLib MQ-3 fit")
    curve_b: float = param(-1.504, "", -10.0, 0.0, "[V] MQSensorsLib MQ-3 fit")
    clean_air_ratio: float = param(60.0, "Rs/R0", 1.0, 1e3, "[V] MQSensorsLib clean-air ratio")
    tau_rise_s: float = param(3.0, "s", 0.01, 600.0, "[G] TGS2620 proxy, GADEN 2.96 s")
    tau_decay_s: float = param(15.0, "s", 0.01, 600.0, "[G] TGS2620 proxy, GADEN 15.71 s")
    circuit_v: float = param(5.0, "V", 0.1, 24.0, "[V] datasheet V_c = 5 V")
    load_kohm: float = param(10.0, "kOhm", 0.01, 1e4, "[G] module load resistor")
    r0_kohm: float = param(10.0, "kOhm", 0.01, 1e4, "[G] datasheet Rs 2-20 kOhm at 0.4 mg/L")
    divider: float = param(3.3 / 5.0, "", 0.0, 1.0, "[G] 5 V output to the 3.3 V ADC")
    adc_ref_v: float = param(3.3, "V", 0.1, 10.0, "[V] OpenCR analog reference")
    adc_full_scale: int = param(1023, "counts", 1, 65535, "[V] OpenCR analogRead 10-bit")
    # Reference 3.3 guesses 1 % of full scale for both; a 10-bit ADC on a 10 kOhm divider
    # reads within a few LSB, and MOX baselines drift over hours, not minutes: 0.2 % [G].
    noise_fraction: float = param(0.002, "of full scale", 0.0, 1.0, "[G] ~2 LSB read noise")
    drift_fraction_per_sqrt_min: float = param(
        0.002, "of full scale/sqrt(min)", 0.0, 1.0, "[G] slow baseline random walk"
    )
    inlet_height_m: float = param(0.2, "m", 0.0, 5.0, "[G] MQ-3 inlet above the floor")


def ratio_from_concentration(c_mg_per_l: float, p: Mq3Params) -> float:
    """Static curve Rs/R0 for a concentration [mg/L], capped at the clean-air ratio."""
    if c_mg_per_l <= 0.0:
        return p.clean_air_ratio
    # C = a (Rs/R0)^b  =>  Rs/R0 = (C / a)^(1/b)
    return min(p.clean_air_ratio, (c_mg_per_l / p.curve_a_mg_per_l) ** (1.0 / p.curve_b))


def ideal_adc_counts(conductance: float, p: Mq3Params) -> float:
    """Noise-free ADC reading [counts, unrounded] for a normalised conductance g = R0/Rs."""
    rs_kohm = p.r0_kohm / conductance
    # V_out = V_c R_L / (Rs + R_L), then the divider to the ADC
    v_adc = p.circuit_v * p.load_kohm / (rs_kohm + p.load_kohm) * p.divider
    # ADC = V / V_ref (2^n - 1)
    return v_adc / p.adc_ref_v * p.adc_full_scale


def clean_air_adc_counts(p: Mq3Params) -> float:
    """What commissioning would read in clean air: g = 1 / clean-air ratio, noise-free."""
    return ideal_adc_counts(1.0 / p.clean_air_ratio, p)


class Mq3Sensor:
    """MQ-3 on the OpenCR ADC: static curve, asymmetric first-order dynamics, electrics.

    Static curve: C[mg/L] = a (Rs/R0)^b (a = 0.3934, b = -1.504), Rs/R0 capped at the
    clean-air 60; the plume's mg/m^3 are divided by 1000. Dynamics, per step dt:

        g* = R0/Rs from the static curve      (normalised conductance, rises with gas)
        tau = tau_rise if g* > g else tau_decay
        alpha = dt / (tau + dt);  g <- alpha g* + (1 - alpha) g

    GADEN filters the resistance ratio Rs/R0 instead (reference 3.3). We filter the
    conductance because the ratio starts at 60 in clean air: a linear filter on it needs
    the ratio to fall most of the way to ~1 before the output moves, which hides short
    puffs almost completely; the adsorption kinetics of SnO2 are first order in surface
    coverage, i.e. roughly in conductance.

    Electrics: V = V_c R_L/(Rs + R_L) x 3.3/5 divider, ADC = round(V / 3.3 V x 1023),
    clipped to 0..1023, plus Gaussian read noise (1 % of full scale) and a random-walk
    baseline drift (1 % of full scale per sqrt(minute)). With the defaults clean air reads
    ~17 counts and the datasheet's 0.4 mg/L reference point ~514 counts, so the lab's fixed
    threshold of 500 counts sits at about the datasheet's 0.4 mg/L.
    """

    def __init__(self, params: Mq3Params) -> None:
        self.params = params
        self.conductance = 1.0 / params.clean_air_ratio
        self.drift_counts = 0.0

    def reset(self, concentration_mg_per_m3: float) -> None:
        """Settle at the static value of the concentration (a pre-heated, settled sensor)."""
        ratio = ratio_from_concentration(concentration_mg_per_m3 / 1000.0, self.params)
        self.conductance = 1.0 / ratio
        self.drift_counts = 0.0

    def update(self, concentration_mg_per_m3: float, dt_s: float) -> None:
        """Advance the conductance filter by dt_s towards the static value."""
        p = self.params
        target = 1.0 / ratio_from_concentration(concentration_mg_per_m3 / 1000.0, p)
        tau = p.tau_rise_s if target > self.conductance else p.tau_decay_s
        # alpha = dt / (tau + dt);  g = alpha g* + (1 - alpha) g
        alpha = dt_s / (tau + dt_s)
        self.conductance += alpha * (target - self.conductance)

    def read(self, dt_s: float, rng: np.random.Generator) -> int:
        """One ADC sample: drift advanced by dt_s, read noise, rounding, clipping."""
        p = self.params
        noise = rng.standard_normal(2)
        # random walk: sigma_step = sigma_drift sqrt(dt / 60 s)
        self.drift_counts += (
            p.drift_fraction_per_sqrt_min * p.adc_full_scale * math.sqrt(dt_s / 60.0) * noise[0]
        )
        counts = (
            ideal_adc_counts(self.conductance, p)
            + self.drift_counts
            + p.noise_fraction * p.adc_full_scale * noise[1]
        )
        return int(min(max(round(counts), 0), p.adc_full_scale))

    def step(self, concentration_mg_per_m3: float, dt_s: float, rng: np.random.Generator) -> int:
        self.update(concentration_mg_per_m3, dt_s)
        return self.read(dt_s, rng)
