"""A tiny lab data set whose figures are worked out by hand (tests/test_lab_*.py).

Four fusion / one-fan runs from start 1, sampled every 0.5 s, cap 10 s. Three drive in a
straight line and stop on the circle of centre (3.0, 1.5), radius 0.5 m; one fails:

| repeat | from        | velocity [m/s] | ends at (t)      | path  | steps up to the stop    |
|--------|-------------|----------------|------------------|-------|-------------------------|
| 1      | (0.0, 1.5)  | (+0.5, 0)      | (2.5, 1.5) (5 s) | 2.5 m | 4 crosswind, 6 vision   |
| 2      | (3.0, -1.0) | (0, +0.25)     | (3.0, 1.0) (8 s) | 2.0 m | 16 olfaction            |
| 3      | (3.0, 4.0)  | (0, -0.5)      | (3.0, 2.0) (4 s) | 2.0 m | 8 obstacle-avoid        |
| 4      | (0.0, 0.0)  | (+0.125, 0)    | (1.25, 0) (10 s) | 1.25 m | (a failure: not counted)|

Every coordinate is a multiple of 1/8 m: exact in binary, so no sample sits a rounding
error off a 0.5 m cell boundary.
"""

from __future__ import annotations

from pathlib import Path

HEADER = "method,airflow,start,repeat,t_s,x_m,y_m,behaviour"
DT_S = 0.5


def straight_run(repeat, x0, y0, vx, vy, samples, behaviours, method="fusion", start=1):
    """CSV lines of a straight run of `samples` samples; behaviours[k] names sample k."""
    lines = []
    for k in range(samples):
        t = DT_S * k
        x, y = x0 + vx * t, y0 + vy * t
        lines.append(f"{method},one-fan,{start},{repeat},{t},{x},{y},{behaviours(k)}")
    return lines


def known_lines(method="fusion") -> list[str]:
    return (
        straight_run(
            1, 0.0, 1.5, 0.5, 0.0, 11, lambda k: "crosswind" if k < 4 else "vision", method
        )
        + straight_run(2, 3.0, -1.0, 0.0, 0.25, 17, lambda k: "olfaction", method)
        + straight_run(3, 3.0, 4.0, 0.0, -0.5, 9, lambda k: "obstacle-avoid", method)
        + straight_run(4, 0.0, 0.0, 0.125, 0.0, 21, lambda k: "crosswind", method)
    )


def write_data(folder: Path, lines: list[str], header: str = HEADER) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "trajectories.csv").write_text("\n".join([header, *lines]) + "\n")
    return folder
