"""What commissioning found (osl-lite commission, osl_lite/hw/commission.py), as the site
file's `[commissioned]` table holds it (osl_lite/site.py reads and writes the file)."""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, field

from osl_lite.params import ConfigError, Params, param, show


@dataclass(frozen=True)
class CommissionedDevices(Params):
    """[commissioned.devices]: what each device said at commissioning, one line each."""

    opencr: str = ""
    sensor_board: str = ""
    laser: str = "not checked"
    windsonic: str = "not checked"
    camera: str = "not checked"


@dataclass(frozen=True)
class Commissioned(Params):
    """[commissioned]: written by `osl-lite commission` (osl_lite/hw/commission.py)."""

    time_utc: str = ""  # ISO 8601 with its offset, e.g. 2026-12-21T18:30:00+00:00
    seconds: float = param(60.0, "s", 1.0, 3600.0, "the window the figures are over")
    samples: int = param(0, "", 0, 10_000_000, "MQ-3 samples in the window")
    clean_air_adc: float = param(0.0, "ADC counts", 0.0, 1023.0, "mean over the window")
    clean_air_spread_adc: float = param(0.0, "ADC counts", 0.0, 1023.0, "standard deviation")
    clean_air_drift_adc_per_min: float = param(
        0.0, "ADC counts/min", -1e4, 1e4, "least-squares slope over the window"
    )
    wind_at_rest_mps: float = param(0.0, "m/s", 0.0, 100.0, "mean speed, robot still")
    wind_samples: int = param(0, "", 0, 10_000_000, "anemometer outputs in the window")
    devices: CommissionedDevices = field(default_factory=CommissionedDevices)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.time_utc:
            parse_utc(self.time_utc, "time_utc")

    def age_s(self, now: dt.datetime) -> float:
        """Seconds since commissioning (negative if the clock is behind it)."""
        return (now - parse_utc(self.time_utc, "time_utc")).total_seconds()


def parse_utc(text: str, key: str) -> dt.datetime:
    """An ISO 8601 time with its UTC offset; ConfigError naming `key` otherwise."""
    try:
        when = dt.datetime.fromisoformat(text)
    except ValueError:
        when = None
    if when is None or when.tzinfo is None:
        raise ConfigError(
            f"{key}: expected an ISO 8601 time with its offset, e.g. "
            f"2026-12-21T18:30:00+00:00, got {show(text)}"
        )
    return when
