"""The picture of a lab comparison: per cell, the lab's runs over the simulated ones.

One panel per (method, airflow): the arena's walls and obstacles (`wall_polygon`,
`obstacle_polygons`: any arena, rectangle or polygon), the stop circle (dashed), the
lab's trajectories in grey and the simulated ones coloured by behaviour (plot.py's
styles), each up to its stop or the cap. Needs the `plot` extra (matplotlib): importing
this module without it raises ImportError with plot.MISSING_MATPLOTLIB's line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from osl_lite.lab.compare import CellComparison, Plan
from osl_lite.lab.metrics import run_figures
from osl_lite.lab.runs import Run
from osl_lite.plot import (
    BEHAVIOUR_STYLES,
    BLACK,
    BOX_GREY,
    MISSING_MATPLOTLIB,
    UNKNOWN_BEHAVIOUR_STYLE,
    YELLOW,
    save_png,
)

LAB_GREY = "#8C8C8C"


def _matplotlib() -> Any:
    try:
        import matplotlib.figure
        import matplotlib.lines
        import matplotlib.patches
    except ImportError:
        raise ImportError(MISSING_MATPLOTLIB) from None
    return matplotlib


def comparison_figure(plan: Plan, compared: list[CellComparison]) -> Any:
    """The figure (not saved): one panel per cell, one legend for all."""
    mpl = _matplotlib()
    fig = mpl.figure.Figure(figsize=(10.0, 3.6 * max(1, len(compared)) + 0.6), layout="constrained")
    axes = fig.subplots(max(1, len(compared)), 1, squeeze=False)[:, 0]
    seen: dict[str, str] = {}
    for ax, c in zip(axes, compared, strict=False):
        _draw_cell(ax, mpl, plan, c, seen)
    handles = [mpl.lines.Line2D([], [], color=LAB_GREY, lw=1.0, label="lab run")]
    handles += [
        mpl.lines.Line2D([], [], color=colour, lw=1.6, label=f"sim: {name}")
        for name, colour in seen.items()
    ]
    handles.append(mpl.lines.Line2D([], [], color=BLACK, ls="--", label="stop circle"))
    handles.append(mpl.patches.Patch(facecolor=BOX_GREY, edgecolor=BLACK, label="obstacle"))
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(
        f"{plan.data_dir.name}: the lab's runs (grey) and simulated runs, cap {plan.cap_s:g} s"
    )
    return fig


def _draw_cell(ax: Any, mpl: Any, plan: Plan, c: CellComparison, seen: dict[str, str]) -> None:
    scenario = c.cell.scenario
    walls = scenario.arena.wall_polygon()
    ax.add_patch(
        mpl.patches.Polygon(walls.vertices_m, closed=True, fill=False, edgecolor=BLACK, lw=1.5)
    )
    for obstacle in scenario.arena.obstacle_polygons():
        ax.add_patch(
            mpl.patches.Polygon(
                obstacle.vertices_m, closed=True, facecolor=BOX_GREY, edgecolor=BLACK, lw=0.8
            )
        )
    circle = plan.circles[c.cell.method].circle
    ax.add_patch(
        mpl.patches.Circle(
            (circle.x_m, circle.y_m), circle.radius_m, fill=False, ls="--", edgecolor=BLACK
        )
    )
    sx, sy = scenario.source_xy_m
    ax.plot([sx], [sy], "*", ms=12, mfc=YELLOW, mec=BLACK, zorder=6)
    for run in c.lab_runs:
        end = run_figures(run, circle, plan.cap_s).end
        ax.plot(run.x_m[: end + 1], run.y_m[: end + 1], color=LAB_GREY, lw=1.0, zorder=3)
    for run in c.sim_runs:
        _draw_by_behaviour(ax, run, run_figures(run, circle, plan.cap_s).end, seen)
    x0, x1, y0, y1 = walls.bounds_m
    ax.set_xlim(x0 - 0.2, x1 + 0.2)
    ax.set_ylim(y0 - 0.2, y1 + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    overlap = "-" if c.overlap is None else f"{c.overlap:.2f}"
    ax.set_title(
        f"{c.cell.method} / {c.cell.airflow} on {scenario.id}: success lab "
        f"{c.lab.successes}/{c.lab.runs}, sim {c.sim.successes}/{c.sim.runs}; "
        f"occupancy overlap {overlap}",
        fontsize=10,
    )


def _draw_by_behaviour(ax: Any, run: Run, end: int, seen: dict[str, str]) -> None:
    """The run's steps up to `end`, one line per stretch of one behaviour."""
    first = 0
    for i in range(1, end + 1):
        if i == end or run.behaviour[i] != run.behaviour[first]:
            name = run.behaviour[first]
            colour = BEHAVIOUR_STYLES.get(name, UNKNOWN_BEHAVIOUR_STYLE).colour
            seen.setdefault(name, colour)
            ax.plot(run.x_m[first : i + 1], run.y_m[first : i + 1], color=colour, lw=1.3, zorder=4)
            first = i


def plot_comparison(plan: Plan, compared: list[CellComparison], out_path: Path) -> Path:
    """Draw and save the comparison's PNG (atomically); returns its path."""
    return save_png(comparison_figure(plan, compared), out_path)
