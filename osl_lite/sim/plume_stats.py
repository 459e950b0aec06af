"""How patchy a plume is: mean concentration and intermittency at fixed probe points.

`farrell_statistics` runs Farrell et al. 2002's open-field setting (their section 3, as
pompy's notebook maps it; reference/algorithms.md 4.1-4.3): a mean wind of 1 m/s along +x
with the large-meander noise of sim/meander.py (LARGE_MEANDER; the reference's spread of
13-15 % of C(10, 0) at 5 m off the axis needs it: with the small meander, pompy and we
both give 0 there), a source at (5, 0, 0) m releasing 10
puffs/s of initial radius sqrt(0.001) m that grow at 0.001 m^2/s, over a 50 x 25 m plume
region. The puff-centre diffusivity K_f = sigma_v^2 h / 2 = 0.02 m^2/s is what pompy's
centre-relative noise (sigma_v = 2 m/s^0.5 per step h = 0.01 s) amounts to.

Statistics at each probe point p, over every seed's samples (one every `sample_s`):

    mean_c(p)         = mean over time and seeds of C(p, t)
    mean_c_norm(p)    = mean_c(p) / mean_c(10, 0)
    intermittency(p)  = fraction of samples with C(p, t) > threshold

    threshold = INTERMITTENCY_FRACTION x median over seeds of max_t C(10, 0, t)

i.e. a fixed fraction (0.1 %) of the median centreline peak at the first probe. REFERENCE
holds pompy 0.1.1's values at these settings from issue 9 (20 seeds; its threshold rule
was "a fraction of the median centreline peak", the fraction not recorded). The fraction
is the one unknown of the rule, so it is fitted on one point and the others test it: at
0.1 % our intermittency at (20, 0) is the reference's 0.043 (20 seeds), and (30, 0) and
(20, +-5) come out 0.031-0.038 against the reference's 0.03-0.042 (docs/plume.md). At the
1 % used before, pompy run side by side (use_original_noise_updates, dt 0.01 s, 2 seeds
of 200 s) gave 0.034 at (20, 0), 0.013 at (30, 0) and 0.001-0.014 at (20, +-5), the same
size as ours at 1 %: the reference's fraction was smaller.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from osl_lite.sim.arena import Arena
from osl_lite.sim.meander import LARGE_MEANDER, MeanderingWind, MeanderParams, uniform_mean
from osl_lite.sim.plume import PlumeParams, PuffPlume
from osl_lite.sim.scenarios import Scenario, make_wind

# threshold as a fraction of the median centreline peak [-], fitted at (20, 0) (docstring)
INTERMITTENCY_FRACTION = 0.001
FARRELL_POINTS_M: tuple[tuple[float, float], ...] = (
    (10.0, 0.0),
    (20.0, 0.0),
    (30.0, 0.0),
    (20.0, 2.0),
    (20.0, -2.0),
    (20.0, 5.0),
    (20.0, -5.0),
)
PROFILE_X_M = 15.0  # the crosswind profile is taken this far downwind of the origin [m]
PROFILE_OFFSETS_M = (0.0, 1.0, 2.0, 3.0, 4.0, 5.0, -1.0, -2.0, -3.0, -4.0, -5.0)


FARRELL_PLUME = PlumeParams(
    source_x_m=5.0,
    source_y_m=0.0,
    source_z_m=0.0,
    release_rate_hz=10.0,
    puff_mass_mg=1.0,  # statistics are normalised: the mass is a scale
    initial_radius_m=math.sqrt(0.001),
    growth_m2ps=0.001,
    diffusivity_m2ps=0.02,
    max_puffs=1000,
    dt_s=0.05,
    spinup_s=50.0,
    spinup_dt_s=0.05,
)
FARRELL_REGION = Arena(0.0, 50.0, -12.5, 12.5)  # pompy's plume region [m]


@dataclass(frozen=True)
class FarrellSetting:
    """Farrell 2002's open field (module docstring), with the durations of one run."""

    mean_wind_mps: float = 1.0  # [Farrell 2002] u = 1 m/s along +x
    plume: PlumeParams = field(default_factory=lambda: FARRELL_PLUME)
    meander: MeanderParams = field(default_factory=lambda: LARGE_MEANDER)
    region: Arena = field(default_factory=lambda: FARRELL_REGION)
    wind_spinup_s: float = 100.0  # a gust crosses the 100 m grid at 1 m/s
    duration_s: float = 200.0
    sample_s: float = 0.05


def developed_plume(
    setting: FarrellSetting, seed: int
) -> tuple[MeanderingWind, PuffPlume, np.random.Generator]:
    """The setting's wind spun up, then its plume spun up in it: ready to step."""
    rng = np.random.default_rng(seed)
    wind = MeanderingWind(uniform_mean(setting.mean_wind_mps, 0.0), setting.meander)
    wind.reset(rng)
    wind.step(setting.wind_spinup_s, rng)
    plume = PuffPlume(setting.plume)
    plume.spin_up(wind, setting.region, rng)
    return wind, plume, rng


def holding(setting: FarrellSetting, puffs: int) -> FarrellSetting:
    """The setting with a puff cap of `puffs` and a release fast enough to keep it full
    (twice the cap per 40 s, the time a puff takes to cross the region)."""
    plume = dataclasses.replace(
        setting.plume, max_puffs=puffs, release_rate_hz=max(10.0, 2.0 * puffs / 40.0)
    )
    return dataclasses.replace(setting, plume=plume)


def run_probes(
    setting: FarrellSetting, seed: int, points_m: Sequence[tuple[float, float]]
) -> np.ndarray:
    """Concentration at the points [mg/m^3], one row per sample: (samples, points)."""
    wind, plume, rng = developed_plume(setting, seed)
    dt_s = setting.plume.dt_s
    every = max(1, round(setting.sample_s / dt_s))
    px = np.array([p[0] for p in points_m])
    py = np.array([p[1] for p in points_m])
    rows = []
    for k in range(round(setting.duration_s / dt_s)):
        wind.step(dt_s, rng)
        plume.step(dt_s, wind, setting.region, rng)
        if k % every == 0:
            rows.append(plume.concentration_field(px, py, 0.0))
    return np.array(rows)


def summarise(
    series: Sequence[np.ndarray], points_m: Sequence[tuple[float, float]]
) -> dict[str, object]:
    """The statistics of the module docstring; point 0 is the normalising (10, 0)."""
    threshold = INTERMITTENCY_FRACTION * statistics.median(float(s[:, 0].max()) for s in series)
    stacked = np.concatenate(series, axis=0)
    mean_c = stacked.mean(axis=0)
    out = []
    for j, (x_m, y_m) in enumerate(points_m):
        out.append(
            {
                "x_m": x_m,
                "y_m": y_m,
                "mean_c": float(mean_c[j]),
                "mean_c_norm": float(mean_c[j] / mean_c[0]) if mean_c[0] > 0 else math.nan,
                "intermittency": float(np.mean(stacked[:, j] > threshold)),
            }
        )
    return {"points": out, "threshold": threshold}


def farrell_statistics(
    seeds: int = 20,
    setting: FarrellSetting | None = None,
    on_seed: Callable[[int], None] | None = None,
) -> dict[str, object]:
    """Run `seeds` seeds (0..seeds-1) of the setting; the JSON of `osl-lite plume-stats`."""
    setting = setting or FarrellSetting()
    points = FARRELL_POINTS_M + tuple((PROFILE_X_M, dy) for dy in PROFILE_OFFSETS_M)
    series = []
    for seed in range(seeds):
        series.append(run_probes(setting, seed, points))
        if on_seed is not None:
            on_seed(seed)
    summary = summarise(series, points)
    all_points = summary["points"]
    summary["points"] = all_points[: len(FARRELL_POINTS_M)]
    axis = all_points[len(FARRELL_POINTS_M)]["mean_c"]
    summary["crosswind_profile"] = [
        {"y_m": p["y_m"], "mean_c_over_axis": p["mean_c"] / axis if axis > 0 else math.nan}
        for p in sorted(all_points[len(FARRELL_POINTS_M) :], key=lambda p: p["y_m"])
    ]
    summary["profile_x_m"] = PROFILE_X_M
    summary["seeds"] = seeds
    summary["duration_s"] = setting.duration_s
    summary["setting"] = {
        "mean_wind_mps": setting.mean_wind_mps,
        "plume": dataclasses.asdict(setting.plume),
        "meander": dataclasses.asdict(setting.meander),
    }
    return summary


# pompy 0.1.1 at the same settings, 20 seeds of 200 s (issue 9's measurement): C / C(10, 0)
# and intermittency; (20, +-5) is given as a range over the two sides.
REFERENCE: dict[tuple[float, float], tuple[tuple[float, float], float]] = {
    (20.0, 0.0): ((0.21, 0.21), 0.043),
    (30.0, 0.0): ((0.12, 0.12), 0.042),
    (20.0, 5.0): ((0.13, 0.15), 0.03),
    (20.0, -5.0): ((0.13, 0.15), 0.03),
}
MEAN_FACTOR = 1.5  # target: every normalised mean within this factor of the reference [-]
INTERMITTENCY_RANGE = (0.02, 0.10)  # target band for the intermittency [-]
PROFILE_KEEP = 0.5  # target: C(15, +-5) / C(15, 0) at least this [-]


def check_against_reference(summary: dict) -> list[str]:
    """One line per target of issue 9 that the summary misses (empty: all met)."""
    misses = []
    for p in summary["points"]:
        key = (p["x_m"], p["y_m"])
        if key not in REFERENCE:
            continue
        (low, high), _ = REFERENCE[key]
        if not (low / MEAN_FACTOR <= p["mean_c_norm"] <= high * MEAN_FACTOR):
            misses.append(
                f"C{key} / C(10, 0) = {p['mean_c_norm']:.3f}, outside "
                f"{low / MEAN_FACTOR:.3f}..{high * MEAN_FACTOR:.3f}"
            )
        lo, hi = INTERMITTENCY_RANGE
        if not (lo <= p["intermittency"] <= hi):
            misses.append(f"intermittency at {key} = {p['intermittency']:.3f}, outside {lo}..{hi}")
    for q in summary["crosswind_profile"]:
        if abs(q["y_m"]) == 5.0 and q["mean_c_over_axis"] < PROFILE_KEEP:
            misses.append(
                f"C({summary['profile_x_m']}, {q['y_m']}) / axis = {q['mean_c_over_axis']:.2f} "
                f"< {PROFILE_KEEP}"
            )
    return misses


def format_table(summary: dict) -> str:
    """The statistics beside the reference, as `osl-lite plume-stats --farrell` prints them."""
    lines = [
        f"Farrell 2002 open field, {summary['seeds']} seeds x {summary['duration_s']:.0f} s; "
        f"intermittency threshold {summary['threshold']:.4g} mg/m^3 "
        f"({INTERMITTENCY_FRACTION} x median peak of C(10, 0))",
        "| point (m) | C / C(10,0) | reference | intermittency | reference |",
        "|---|---|---|---|---|",
    ]
    for p in summary["points"]:
        key = (p["x_m"], p["y_m"])
        ref = REFERENCE.get(key)
        ref_c = (
            "-"
            if ref is None
            else (
                f"{ref[0][0]:.2f}" if ref[0][0] == ref[0][1] else f"{ref[0][0]:.2f}-{ref[0][1]:.2f}"
            )
        )
        ref_i = "-" if ref is None else f"{ref[1]:.3f}"
        lines.append(
            f"| ({p['x_m']:g}, {p['y_m']:g}) | {p['mean_c_norm']:.3f} | {ref_c} | "
            f"{p['intermittency']:.3f} | {ref_i} |"
        )
    profile = ", ".join(
        f"{q['y_m']:+g}: {q['mean_c_over_axis']:.2f}" for q in summary["crosswind_profile"]
    )
    lines.append(f"crosswind profile at x = {summary['profile_x_m']:g} m, C / C(axis): {profile}")
    misses = check_against_reference(summary)
    lines.append("targets: all met" if not misses else "targets missed: " + "; ".join(misses))
    return "\n".join(lines)


def scenario_probes_m(scenario: Scenario) -> tuple[tuple[float, float], ...]:
    """Probes in an arena: 25, 50 and 75 % of the way from the source to start 0, then every
    start pose (the first probe normalises, as (10, 0) does in the open field)."""
    sx, sy = scenario.source_xy_m
    first = scenario.starts[0]
    line = tuple((sx + f * (first.x_m - sx), sy + f * (first.y_m - sy)) for f in (0.25, 0.5, 0.75))
    return line + tuple((s.x_m, s.y_m) for s in scenario.starts)


def scenario_statistics(
    scenario: Scenario,
    seeds: int = 5,
    duration_s: float = 200.0,
    on_seed: Callable[[int], None] | None = None,
) -> dict[str, object]:
    """The module's statistics in an arena, at the MQ-3 inlet height, no robot in the way."""
    points = scenario_probes_m(scenario)
    px = np.array([p[0] for p in points])
    py = np.array([p[1] for p in points])
    z_m = scenario.sensors.mq3.inlet_height_m
    dt_s = scenario.control_period_s
    series = []
    directions = []  # the wind's direction at the probes [rad], (samples, points) per seed
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        wind = make_wind(scenario)
        wind.reset(rng)
        plume = PuffPlume(scenario.plume)
        plume.spin_up(wind, scenario.arena, rng)
        rows, angles = [], []
        for _ in range(round(duration_s / dt_s)):
            wind.step(dt_s, rng)
            plume.step(dt_s, wind, scenario.arena, rng)
            rows.append(plume.concentration_field(px, py, z_m))
            u = wind.velocity_array(px, py)
            angles.append(np.arctan2(u[1], u[0]))
        series.append(np.array(rows))
        directions.append(np.array(angles))
        if on_seed is not None:
            on_seed(seed)
    summary = summarise(series, points)
    spread = circular_std_deg(np.concatenate(directions, axis=0))
    for point, std_deg in zip(summary["points"], spread, strict=True):
        point["wind_direction_std_deg"] = float(std_deg)
    summary.update(scenario=scenario.id, seeds=seeds, duration_s=duration_s)
    return summary


def circular_std_deg(angles_rad: np.ndarray) -> np.ndarray:
    """The circular standard deviation sqrt(-2 ln R) [deg] of each column of angles, R the
    length of the mean unit vector: what an anemometer's direction spread means."""
    r = np.hypot(np.cos(angles_rad).mean(axis=0), np.sin(angles_rad).mean(axis=0))
    return np.degrees(np.sqrt(-2.0 * np.log(np.clip(r, 1e-12, 1.0))))


def format_points(summary: dict) -> str:
    """An arena's statistics (`osl-lite plume-stats --scenario`), one row per probe."""
    lines = [
        f"{summary['scenario']}, {summary['seeds']} seeds x {summary['duration_s']:.0f} s; "
        f"intermittency threshold {summary['threshold']:.4g} mg/m^3 "
        f"({INTERMITTENCY_FRACTION} x median peak at the first probe)",
        "| probe (m) | C / C(first) | mean C (mg/m^3) | intermittency | wind direction std (deg) |",
        "|---|---|---|---|---|",
    ]
    for p in summary["points"]:
        lines.append(
            f"| ({p['x_m']:.2f}, {p['y_m']:.2f}) | {p['mean_c_norm']:.3f} | {p['mean_c']:.3g} | "
            f"{p['intermittency']:.3f} | {p['wind_direction_std_deg']:.1f} |"
        )
    return "\n".join(lines)


def _span(points: Sequence[dict], key: str, digits: int) -> str:
    """min-max of one statistic over the points."""
    values = [p[key] for p in points]
    return f"{min(values):.{digits}f}-{max(values):.{digits}f}"


def patchiness_table(summaries: Sequence[dict]) -> str:
    """How patchy each arena's plume is (docs/plume.md), one row per `osl-lite plume-stats
    --scenario ID --json` summary: the three probes on the source-to-start-0 line, then the
    spread over the starts."""
    lines = [
        "| scenario | intermittency at 25 / 50 / 75 % of the way to start 0 "
        "| intermittency at the starts | wind direction std at the starts (deg) "
        "| mean C at the starts / C(25 %) |",
        "|---|---|---|---|---|",
    ]
    for summary in summaries:
        line, starts = summary["points"][:3], summary["points"][3:]
        on_line = " / ".join(f"{p['intermittency']:.2f}" for p in line)
        lines.append(
            f"| {summary['scenario']} | {on_line} "
            f"| {_span(starts, 'intermittency', 2)} "
            f"| {_span(starts, 'wind_direction_std_deg', 0)} "
            f"| {_span(starts, 'mean_c_norm', 2)} |"
        )
    return "\n".join(lines)
