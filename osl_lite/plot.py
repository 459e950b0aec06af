"""Pictures of searches: the arena, its fans and boxes, the plume and the robot's path.

Needs the `plot` extra (matplotlib); the robot never installs it. matplotlib is imported
only when a picture is drawn; importing this module without it raises ImportError with
one line saying how to install it (`MISSING_MATPLOTLIB`).

What a picture shows, bottom layer first:

| layer | drawn as |
|---|---|
| time-averaged plume (plume_average.py, seed `plume_seed`) | faint purple, log scale |
| time-mean wind | grey arrows, 1 m/s one wind cell long, none below WIND_ARROW_MIN_MPS |
| walls, boxes | black outline, boxes filled grey |
| fans | their body with blades (sky blue) and an arrow the way they blow |
| source, success circle | yellow star, black dashed circle (both in the legend) |
| path | one colour and line style per behaviour (`BEHAVIOUR_STYLES`), start a white dot |

Colours are the Okabe-Ito palette (Okabe & Ito 2008, "Color Universal Design"), which
stays distinguishable under the common colour-vision deficiencies; each behaviour also
has its own line style, so the path reads in grey print too. The title ends with how
the search ended, read from the log's last row (`search_ending`).
"""

from __future__ import annotations

import importlib.util
import math
import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from osl_lite.robot_geometry import DISC_RADIUS_M
from osl_lite.sim.arena import Arena
from osl_lite.sim.plume_average import PlumeAverage, time_averaged_plume
from osl_lite.sim.scenarios import Scenario
from osl_lite.steplog import read_log

MISSING_MATPLOTLIB = "pictures need matplotlib: pip install 'osl-lite[plot]' (or matplotlib)"
if importlib.util.find_spec("matplotlib") is None:
    raise ImportError(MISSING_MATPLOTLIB)

# Okabe-Ito palette
BLACK = "#000000"
ORANGE = "#E69F00"
SKY_BLUE = "#56B4E9"
BLUISH_GREEN = "#009E73"
YELLOW = "#F0E442"
BLUE = "#0072B2"
VERMILLION = "#D55E00"
REDDISH_PURPLE = "#CC79A7"
BOX_GREY = "#9E9E9E"
WIND_GREY = "#6E6E6E"


@dataclass(frozen=True)
class LineStyle:
    colour: str
    dashes: str  # matplotlib line style: "-", "--", ":", "-."


# One row per behaviour of arbiter.BEHAVIOURS. Behaviours of one method never share a
# row's look; the experts' behaviours reuse the fusion colours by role (surge, cast, ...).
BEHAVIOUR_STYLES: dict[str, LineStyle] = {
    "declare": LineStyle(BLACK, "-"),
    "obstacle-avoid": LineStyle(BLUE, "--"),
    "avoid-close": LineStyle(SKY_BLUE, "--"),
    "vision": LineStyle(BLUISH_GREEN, "-"),
    "olfaction": LineStyle(VERMILLION, "-"),
    "crosswind": LineStyle(ORANGE, "-."),
    "clear-path": LineStyle(REDDISH_PURPLE, ":"),
    "track-in": LineStyle(VERMILLION, "-"),
    "go-to-estimate": LineStyle(ORANGE, "-"),
    "track-out": LineStyle(ORANGE, "-."),
    "reacquire": LineStyle(SKY_BLUE, ":"),
    "find-plume": LineStyle(BLUE, "--"),
    "imitate": LineStyle(VERMILLION, "-"),
}
UNKNOWN_BEHAVIOUR_STYLE = LineStyle(REDDISH_PURPLE, ":")

PLUME_CMAP = "Purples"
PLUME_ALPHA = 0.75  # faint: the background must not compete with the path [-]
PLUME_DYNAMIC_RANGE = 1000.0  # shaded from max / 1000 to max (log scale) [-]
WIND_ARROW_MIN_MPS = 0.08  # calmer than this: no arrow (a dot would be noise) [m/s]
FAN_ARROW_M = 0.45  # length of the arrow a fan blows along (short of 001's source) [m]
FOUND_TOLERANCE_M = 1e-4  # the log rounds positions to 0.1 mm [m]


# ----------------------------------------------------------------- the outcome
def search_ending(scenario: Scenario, rows: list[dict[str, str]]) -> tuple[str, float]:
    """How a logged search ended, (outcome, time [s]), by the simulator's rules (env.py).

    "found" when the last logged position is within the success radius, else "timeout"
    at the time limit, else "collision" (the only other end of a simulated search) or
    "stopped" where collisions do not end it; ("empty", 0.0) for a log with no rows.
    """
    if not rows:
        return "empty", 0.0
    last = rows[-1]
    t_s = float(last["t"])
    sx, sy = scenario.source_xy_m
    distance_m = math.hypot(float(last["x"]) - sx, float(last["y"]) - sy)
    if distance_m <= scenario.success_radius_m + FOUND_TOLERANCE_M:
        return "found", t_s
    if t_s >= scenario.time_limit_s - 0.5 * scenario.control_period_s:
        return "timeout", t_s
    return ("collision" if scenario.collision_ends_trial else "stopped"), t_s


def ending_text(outcome: str, t_s: float) -> str:
    """The outcome in words: "found in 71.7 s", "timeout: not found in 200.0 s", ..."""
    if outcome == "found":
        return f"found in {t_s:.1f} s"
    if outcome == "timeout":
        return f"timeout: not found in {t_s:.1f} s"
    if outcome == "empty":
        return "empty log"
    return f"{outcome} at {t_s:.1f} s"


# ----------------------------------------------------------------- figures
def _matplotlib() -> Any:
    """The matplotlib modules a picture uses, imported on the first picture."""
    try:
        import matplotlib.collections
        import matplotlib.colors
        import matplotlib.figure
        import matplotlib.lines
        import matplotlib.patches
    except ImportError:
        raise ImportError(MISSING_MATPLOTLIB) from None
    return matplotlib


def trajectory_figure(
    scenario: Scenario, rows: list[dict[str, str]], title: str = "", plume_seed: int = 0
) -> Any:
    """The figure of one search (not saved): arena, plume, wind, path; legend below."""
    mpl = _matplotlib()
    fig = mpl.figure.Figure(figsize=_trajectory_size_in(scenario.arena), layout="constrained")
    ax = fig.add_subplot()
    ending = ending_text(*search_ending(scenario, rows))
    background = time_averaged_plume(scenario, seed=plume_seed)
    image = draw_search(ax, scenario, [rows], f"{title}: {ending}" if title else ending, background)
    fig.colorbar(
        image,
        ax=ax,
        shrink=0.8,
        label=f"mean odour at {background.height_m:.1f} m, {background.duration_s:.0f} s "
        "[mg/m$^3$]",
    )
    ax.legend(
        handles=_legend_handles(ax, scenario=scenario, wind_cell_m=_wind_cell_m(background)),
        loc="upper center",
        bbox_to_anchor=(0.5, -0.13),
        ncol=5 if fig.get_figwidth() >= 9 else 2,
        fontsize=8,
        frameon=False,
    )
    return fig


def _trajectory_size_in(arena: Arena) -> tuple[float, float]:
    """Figure (width, height) [inch] fitting the arena's shape, the colour bar and legend."""
    aspect = (arena.x_max_m - arena.x_min_m + 0.4) / (arena.y_max_m - arena.y_min_m + 0.4)
    if aspect >= 1.2:  # wide (the fusion arena): 10 inches across
        return 10.0, min(8.0, 8.0 / aspect + 1.4)
    return min(10.0, 6.0 * aspect + 2.3), 8.0  # tall (the trace arenas): 8 inches high


def trials_figure(
    scenario: Scenario,
    logs: list[tuple[str, list[dict[str, str]]]],
    title: str = "",
    columns: int = 4,
    plume_seed: int = 0,
) -> Any:
    """One panel per (name, rows) trial log (as 001 Figure 10), one legend for all."""
    mpl = _matplotlib()
    columns = max(1, min(columns, len(logs)))
    rows_count = max(1, -(-len(logs) // columns))
    fig = mpl.figure.Figure(figsize=(4.2 * columns, 2.0 * rows_count + 1.0), layout="constrained")
    axes = fig.subplots(rows_count, columns, squeeze=False)
    for ax in axes.flat:
        ax.set_visible(False)
    background = time_averaged_plume(scenario, seed=plume_seed)
    found = 0
    for ax, (name, rows) in zip(axes.flat, logs):
        ax.set_visible(True)
        outcome, t_s = search_ending(scenario, rows)
        found += outcome == "found"
        draw_search(
            ax, scenario, [rows], f"{name}: {ending_text(outcome, t_s)}", background, small=True
        )
    fig.suptitle(f"{title}: {found} of {len(logs)} found" if title else f"{found} found")
    handles = _legend_handles(
        *[ax for ax in axes.flat if ax.get_visible()],
        scenario=scenario,
        wind_cell_m=_wind_cell_m(background),
    )
    fig.legend(handles=handles, loc="outside lower center", ncol=7, fontsize=8, frameon=False)
    return fig


def plot_trajectory(
    scenario: Scenario,
    log_path: str | Path,
    out_path: str | Path,
    title: str = "",
    plume_seed: int = 0,
) -> Path:
    """Draw one logged search over its arena and save it as a PNG; returns the PNG path."""
    return save_png(trajectory_figure(scenario, read_log(log_path), title, plume_seed), out_path)


def plot_trials(
    scenario: Scenario,
    log_paths: list[Path],
    out_path: str | Path,
    title: str = "",
    columns: int = 4,
    plume_seed: int = 0,
) -> Path:
    """One panel per trial log, each titled with its seed, start and outcome; returns the PNG."""
    logs = [(trial_name(path), read_log(path)) for path in log_paths]
    return save_png(trials_figure(scenario, logs, title, columns, plume_seed), out_path)


def plume_map_figure(scenario: Scenario, average: PlumeAverage) -> Any:
    """The map of tools/plume_map.py: mean concentration and time above the threshold."""
    mpl = _matplotlib()
    fig = mpl.figure.Figure(figsize=(14, 3.8), layout="constrained")
    mean_ax, above_ax = fig.subplots(1, 2)
    for ax in (mean_ax, above_ax):
        _draw_wind(ax, average, small=False)
        _draw_arena(ax, scenario.arena, _draw_fans(ax, scenario, small=False))
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    fig.colorbar(
        _draw_plume(mean_ax, average),
        ax=mean_ax,
        label=f"mean at {average.height_m:.1f} m [mg/m$^3$]",
    )
    above = above_ax.imshow(
        average.fraction_above,
        origin="lower",
        extent=average.extent_m,
        cmap=PLUME_CMAP,
        vmin=0.0,
        vmax=1.0,
        zorder=0,
    )
    fig.colorbar(above, ax=above_ax, label=f"time above {average.threshold_mg_per_m3:g} mg/m$^3$")
    fig.suptitle(
        f"{scenario.id}: {average.duration_s:.0f} s after the spin-up, seed {average.seed}, "
        f"no robot"
    )
    return fig


def trial_name(path: str | Path) -> str:
    """ "seed 3, start 2" for a trials log seed0003-start2.csv, else the file's stem."""
    stem = Path(path).stem
    match = re.fullmatch(r"seed(\d+)-start(\d+)", stem)
    return f"seed {int(match[1])}, start {int(match[2])}" if match else stem


def save_png(fig: Any, out_path: str | Path) -> Path:
    """Save as PNG through a temporary file and a rename: never half a picture."""
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{out_path.name}.", suffix=".tmp", dir=out_path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            fig.savefig(handle, format="png", dpi=110, bbox_inches="tight", pad_inches=0.1)
        os.replace(tmp_name, out_path)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise
    return out_path


# ----------------------------------------------------------------- layers
def draw_search(
    ax: Any,
    scenario: Scenario,
    logs: list[list[dict[str, str]]],
    title: str,
    background: PlumeAverage | None = None,
    small: bool = False,
) -> Any:
    """Every layer of the table above on `ax`; returns the plume image (None without one)."""
    image = None
    if background is not None:
        image = _draw_plume(ax, background)
        _draw_wind(ax, background, small)
    fan_bodies = _draw_fans(ax, scenario, small)
    _draw_arena(ax, scenario.arena, fan_bodies)
    sx, sy = scenario.source_xy_m
    ax.add_patch(
        _matplotlib().patches.Circle(
            (sx, sy),
            scenario.success_radius_m,
            fill=False,
            ls="--",
            lw=1.2,
            edgecolor=BLACK,
            zorder=4,
            label=f"success circle ({scenario.success_radius_m:g} m)",
        )
    )
    ax.plot(
        [sx], [sy], "*", ms=10 if small else 16, mfc=YELLOW, mec=BLACK, zorder=6, label="source"
    )
    for rows in logs:
        _draw_path(ax, rows, small)
    arena = scenario.arena
    ax.set_aspect("equal")
    ax.set_xlim(arena.x_min_m - 0.2, arena.x_max_m + 0.2)
    ax.set_ylim(arena.y_min_m - 0.2, arena.y_max_m + 0.2)
    ax.set_title(title, fontsize=8 if small else 11)
    if small:
        ax.set_xticks([])
        ax.set_yticks([])
    else:
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    return image


def _draw_plume(ax, background: PlumeAverage):
    """The mean concentration, shaded on a log scale over PLUME_DYNAMIC_RANGE."""
    mpl = _matplotlib()

    mean = background.mean_mg_per_m3
    top = float(mean.max())
    if top <= 0.0:
        top = 1.0  # no odour anywhere: an empty, still valid, image
    floor = top / PLUME_DYNAMIC_RANGE
    # clipped, not masked: the palest colour is near white and the edge stays smooth
    return ax.imshow(
        np.maximum(mean, floor),
        origin="lower",
        extent=background.extent_m,
        cmap=PLUME_CMAP,
        norm=mpl.colors.LogNorm(vmin=floor, vmax=top),
        alpha=PLUME_ALPHA,
        interpolation="bilinear",
        zorder=0,
        gid="plume-background",
    )


def _draw_wind(ax, background: PlumeAverage, small: bool) -> None:
    """Time-mean wind, one arrow per wind cell, 1 m/s one cell long; calm cells get none."""
    ux, uy = background.wind_ux_mps, background.wind_uy_mps
    grid_x, grid_y = np.meshgrid(background.wind_x_m, background.wind_y_m)
    windy = np.hypot(ux, uy) >= WIND_ARROW_MIN_MPS
    spacing_m = _wind_cell_m(background)
    ax.quiver(
        grid_x[windy],
        grid_y[windy],
        ux[windy],
        uy[windy],
        color=WIND_GREY,
        angles="xy",
        scale_units="xy",
        scale=1.0 / spacing_m,  # 1 m/s draws one cell long
        width=0.0025 if small else 0.0018,
        zorder=1,
        gid="mean-wind",
    )


def _fan_body(fan, boxes) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) [m] of the box the fan sits in (its front face is on
    it), or a square of the fan's diameter behind its front point when it has none."""
    for box in boxes:
        if (
            box.x_min_m - 1e-6 <= fan.x_m <= box.x_max_m + 1e-6
            and box.y_min_m - 1e-6 <= fan.y_m <= box.y_max_m + 1e-6
        ):
            return box.x_min_m, box.x_max_m, box.y_min_m, box.y_max_m
    half = fan.diameter_m / 2
    cx = fan.x_m - half * math.cos(fan.heading_rad)
    cy = fan.y_m - half * math.sin(fan.heading_rad)
    return cx - half, cx + half, cy - half, cy + half


def _draw_fans(ax, scenario, small: bool) -> set[tuple[float, float, float, float]]:
    """Each fan as its body with four blades and an arrow; returns the bodies drawn."""
    mpl = _matplotlib()
    patches = mpl.patches

    bodies = set()
    for fan in scenario.fans:
        x0, x1, y0, y1 = body = _fan_body(fan, scenario.arena.boxes)
        bodies.add(body)
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        blade_m = 0.42 * min(x1 - x0, y1 - y0)
        parts = [
            patches.Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor=SKY_BLUE),
            patches.Circle((cx, cy), blade_m, facecolor="white"),
        ]
        for k in range(4):  # four blades, 90 deg apart, each 40 deg wide
            centre_deg = 45.0 + 90.0 * k
            parts.append(
                patches.Wedge((cx, cy), blade_m, centre_deg - 20, centre_deg + 20, facecolor=BLUE)
            )
        glyph = mpl.collections.PatchCollection(
            parts, match_original=True, edgecolor=BLACK, linewidth=0.8, zorder=3
        )
        glyph.set_gid("fan-glyph")
        ax.add_collection(glyph)
        tip = (
            fan.x_m + FAN_ARROW_M * math.cos(fan.heading_rad),
            fan.y_m + FAN_ARROW_M * math.sin(fan.heading_rad),
        )
        ax.add_patch(
            patches.FancyArrowPatch(
                (fan.x_m, fan.y_m),
                tip,
                arrowstyle="simple,head_width=4,head_length=5,tail_width=1.6",
                mutation_scale=1.2 if small else 2.2,
                facecolor=SKY_BLUE,
                edgecolor=BLACK,
                linewidth=0.8,
                zorder=5,
                gid="fan-arrow",
            )
        )
    return bodies


def _draw_arena(ax, arena, fan_bodies: set[tuple[float, float, float, float]]) -> None:
    """The walls and every box that is not a fan's body, filled grey."""
    patches = _matplotlib().patches
    if not isinstance(arena, Arena):  # a polygon arena: its walls and obstacles as drawn
        ax.add_patch(
            patches.Polygon(
                arena.wall_polygon().vertices_m, fill=False, lw=1.5, edgecolor=BLACK, zorder=2
            )
        )
        for obstacle in arena.obstacle_polygons():
            ax.add_patch(
                patches.Polygon(
                    obstacle.vertices_m,
                    facecolor=BOX_GREY,
                    edgecolor=BLACK,
                    lw=0.8,
                    zorder=2,
                    gid="box",
                )
            )
        return
    ax.add_patch(
        patches.Rectangle(
            (arena.x_min_m, arena.y_min_m),
            arena.x_max_m - arena.x_min_m,
            arena.y_max_m - arena.y_min_m,
            fill=False,
            lw=1.5,
            edgecolor=BLACK,
            zorder=2,
        )
    )
    for box in arena.boxes:
        if (box.x_min_m, box.x_max_m, box.y_min_m, box.y_max_m) in fan_bodies:
            continue
        ax.add_patch(
            patches.Rectangle(
                (box.x_min_m, box.y_min_m),
                box.x_max_m - box.x_min_m,
                box.y_max_m - box.y_min_m,
                facecolor=BOX_GREY,
                edgecolor=BLACK,
                lw=0.8,
                zorder=2,
                gid="box",
            )
        )


def _draw_path(ax, rows: list[dict[str, str]], small: bool) -> None:
    """The logged path, one segment per run of one behaviour, and its start."""
    if not rows:
        return
    for first, last, name in _segments([r["behaviour"] for r in rows]):
        if first == last:
            continue  # one row (the final "declare"): no line to draw
        style = BEHAVIOUR_STYLES.get(name, UNKNOWN_BEHAVIOUR_STYLE)
        ax.plot(
            [float(r["x"]) for r in rows[first : last + 1]],
            [float(r["y"]) for r in rows[first : last + 1]],
            color=style.colour,
            ls=style.dashes,
            lw=1.3 if small else 2.2,
            zorder=7,
            label=name,
            gid=f"path-{name}",
        )
    ax.plot(
        [float(rows[0]["x"])],
        [float(rows[0]["y"])],
        "o",
        ms=6 if small else 10,
        mfc="white",
        mec=BLACK,
        mew=1.5,
        zorder=8,
        label="start",
    )


def _wind_cell_m(background: PlumeAverage) -> float:
    """Spacing of the mean-wind arrows [m]: 1 m/s draws this long."""
    x_m = background.wind_x_m
    return float(x_m[1] - x_m[0]) if x_m.size > 1 else 1.0


def _legend_handles(*axes, scenario, wind_cell_m: float) -> list:
    """One entry per thing drawn: the behaviours seen on any axes, then the arena's parts."""
    mpl = _matplotlib()
    patches, Line2D = mpl.patches, mpl.lines.Line2D
    behaviours: dict[str, Any] = {}
    source = start = circle = None
    for ax in axes:
        for line in ax.get_lines():
            label = line.get_label()
            if (line.get_gid() or "").startswith("path-"):
                behaviours.setdefault(label, line)
            elif label == "source":
                source = source or line
            elif label == "start":
                start = start or line
        for patch in ax.patches:
            if patch.get_label().startswith("success circle"):
                circle = circle or patch
    handles = [
        Line2D([], [], color=h.get_color(), ls=h.get_linestyle(), lw=2.2, label=name)
        for name, h in behaviours.items()
    ]
    handles += [h for h in (start, source, circle) if h is not None]
    if any(patch.get_gid() == "box" for ax in axes for patch in ax.patches):
        handles.append(patches.Patch(facecolor=BOX_GREY, edgecolor=BLACK, label="box"))
    if scenario.fans:
        handles.append(
            patches.Patch(facecolor=SKY_BLUE, edgecolor=BLACK, label="fan, blowing along its arrow")
        )
    if any(ax.images for ax in axes):
        odour = mpl.colormaps[PLUME_CMAP](0.6)
        handles.append(patches.Patch(facecolor=odour, label="mean odour (log scale)"))
        handles.append(
            Line2D(
                [],
                [],
                color=WIND_GREY,
                marker=r"$\rightarrow$",
                ms=12,
                ls="",
                label=f"mean wind (1 m/s: {wind_cell_m:.1f} m)",
            )
        )
    return handles


def _segments(names: list[str]) -> list[tuple[int, int, str]]:
    """Runs of one behaviour as (first row, last row, name); each run joins the next."""
    runs: list[tuple[int, int, str]] = []
    start = 0
    for i in range(1, len(names) + 1):
        if i == len(names) or names[i] != names[start]:
            runs.append((start, min(i, len(names) - 1), names[start]))
            start = i
    return runs


def site_figure(site: Any, title: str = "") -> Any:
    """A site file (osl_lite/site.py) as its robot will meet it: the walls, the obstacles
    filled grey, the start pose as a robot disc with its heading, the known source's
    declaration circle (a sensors-rule site has none)."""
    mpl = _matplotlib()
    patches = mpl.patches
    fig = mpl.figure.Figure(figsize=(8, 5), layout="constrained")
    ax = fig.subplots()
    ax.add_patch(
        patches.Polygon(site.walls.vertices_m, closed=True, fill=False, lw=1.5, edgecolor=BLACK)
    )
    for obstacle in site.obstacles:
        ax.add_patch(patches.Polygon(obstacle.vertices_m, closed=True, color=BOX_GREY, lw=0))
    pose = site.start_pose
    ax.add_patch(patches.Circle((pose.x_m, pose.y_m), DISC_RADIUS_M, fill=False, lw=1.2))
    ax.annotate(
        "start",
        (pose.x_m + 0.4 * math.cos(pose.yaw_rad), pose.y_m + 0.4 * math.sin(pose.yaw_rad)),
        xytext=(pose.x_m, pose.y_m),
        arrowprops={"arrowstyle": "->"},
        ha="center",
        va="center",
    )
    end = site.end
    if hasattr(end, "source_xy_m"):
        sx, sy = end.source_xy_m
        ax.plot([sx], [sy], marker="*", markersize=12, color=VERMILLION, ls="none")
        ax.add_patch(
            patches.Circle((sx, sy), end.radius_m, fill=False, ls="--", edgecolor=VERMILLION)
        )
    x_min, x_max, y_min, y_max = site.walls.bounds_m
    ax.set_xlim(x_min - 0.3, x_max + 0.3)
    ax.set_ylim(y_min - 0.3, y_max + 0.3)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    return fig


def plot_site(site: Any, out_path: str | Path, title: str = "") -> Path:
    """Draw a site file and save it as a PNG; returns the PNG path."""
    return save_png(site_figure(site, title), out_path)
