"""A commissioned clean-air reading lets a robot placed inside a plume detect it at once."""

import numpy as np

from osl_lite.config import Threshold
from osl_lite.perception.threshold import AdaptiveThreshold

CLEAN_ADC = 17.0
PLUME_ADC = 120.0  # a weak plume all around the start pose


def hits(detector, readings, dt_s=0.1):
    return [detector.update(k * dt_s, adc) for k, adc in enumerate(readings)]


def test_commissioned_baseline_detects_a_plume_present_from_the_start():
    rng = np.random.default_rng(4)
    readings = PLUME_ADC + rng.normal(0.0, 2.0, 100)
    detector = AdaptiveThreshold(Threshold(clean_air_adc=CLEAN_ADC))
    result = hits(detector, readings)
    assert all(result)
    assert detector.baseline_adc == CLEAN_ADC  # detections do not enter the baseline


def test_learnt_baseline_takes_that_plume_for_clean_air():
    rng = np.random.default_rng(4)
    readings = PLUME_ADC + rng.normal(0.0, 2.0, 100)
    detector = AdaptiveThreshold(Threshold())
    assert not any(hits(detector, readings))
    assert abs(detector.baseline_adc - PLUME_ADC) < 3.0


def test_commissioned_baseline_stays_quiet_in_clean_air_and_tracks_drift():
    rng = np.random.default_rng(5)
    drift = np.linspace(0.0, 10.0, 3000)  # +10 counts over 300 s
    readings = CLEAN_ADC + drift + rng.normal(0.0, 2.0, drift.size)
    detector = AdaptiveThreshold(Threshold(clean_air_adc=CLEAN_ADC))
    assert not any(hits(detector, readings))
    assert abs(detector.baseline_adc - (CLEAN_ADC + 10.0)) < 2.5
