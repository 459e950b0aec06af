"""Summary statistics of benchmark samples: one helper for every figure."""

from __future__ import annotations

import numpy as np


def percentiles_us(samples_ns: list[int]) -> dict[str, float]:
    values = np.asarray(samples_ns, dtype=np.float64) / 1000.0
    return {
        "p50": round(float(np.percentile(values, 50)), 2),
        "p99": round(float(np.percentile(values, 99)), 2),
        "max": round(float(values.max()), 2),
        "samples": int(values.size),
    }


def figures_text(stats: dict, keys: tuple[str, ...], unit: str, digits: int = 0) -> str:
    """Some of a figure's statistics for the docs' tables: "4.1 / 9.8 / 120 us"."""
    return " / ".join(f"{stats[k]:.{digits}f}" for k in keys) + f" {unit}"


def sci_text(value: float) -> str:
    """7.6e-4, as the paper-style tables write it (not Python's 7.6e-04)."""
    mantissa, exponent = f"{value:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"
