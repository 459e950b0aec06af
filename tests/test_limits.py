"""The firmware's velocity limits: quantisation, clamps, per-wheel saturation."""

import math

import pytest

from osl_lite.config import RobotLimits
from osl_lite.limits import apply_firmware_limits, quantise
from osl_lite.types import Command

LIMITS = RobotLimits()


@pytest.mark.parametrize(
    ("value", "expected"), [(0.005, 0.0), (0.019, 0.01), (-0.019, -0.01), (0.08, 0.08), (0.3, 0.3)]
)
def test_quantise_truncates_toward_zero(value, expected):
    assert quantise(value, 0.01) == pytest.approx(expected, abs=1e-12)


def test_clamps_linear_and_angular():
    assert apply_firmware_limits(Command(0.6, 0.0), LIMITS).linear_mps == pytest.approx(0.26)
    assert apply_firmware_limits(Command(-0.5, 0.0), LIMITS).linear_mps == pytest.approx(-0.26)
    turned = apply_firmware_limits(Command(0.0, 3.0), LIMITS)
    # 1.82 rad/s in place needs 0.261 m/s per wheel, within the 0.2667 m/s wheel limit
    assert turned.angular_radps == pytest.approx(1.82)


def test_per_wheel_saturation_keeps_the_turn_ratio():
    out = apply_firmware_limits(Command(0.26, 1.0), LIMITS)
    half_track = LIMITS.wheel_separation_m / 2
    peak = abs(out.linear_mps) + abs(out.angular_radps) * half_track
    assert peak == pytest.approx(LIMITS.max_wheel_mps)
    assert out.angular_radps / out.linear_mps == pytest.approx(1.0 / 0.26)


def test_non_finite_command_stops():
    assert apply_firmware_limits(Command(math.nan, 0.1), LIMITS) == Command(0.0, 0.0)
    assert apply_firmware_limits(Command(0.1, math.inf), LIMITS) == Command(0.0, 0.0)
