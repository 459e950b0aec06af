"""Trajectory picture coloured by behaviour, like 001 Figure 10 (needs the `plot` extra).

Importing this module raises ImportError when matplotlib is not installed; the robot
never installs it.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

from osl_lite.steplog import read_log  # noqa: E402

BEHAVIOUR_COLOURS = {
    "crosswind": "tab:blue",
    "obstacle-avoid": "tab:orange",
    "vision": "tab:green",
    "olfaction": "tab:red",
    "declare": "black",
}


def plot_trajectory(scenario, log_path: str | Path, out_path: str | Path, title: str = "") -> Path:
    """Draw the arena, obstacles, source circle and the logged path; returns the PNG path."""
    rows = read_log(log_path)
    arena = scenario.arena
    fig, ax = plt.subplots(figsize=(9, 4.2))
    ax.add_patch(Rectangle((arena.x_min_m, arena.y_min_m), arena.x_max_m - arena.x_min_m,
                           arena.y_max_m - arena.y_min_m, fill=False, lw=1.5, color="grey"))
    for box in arena.boxes:
        ax.add_patch(Rectangle((box.x_min_m, box.y_min_m), box.x_max_m - box.x_min_m,
                               box.y_max_m - box.y_min_m, color="tab:orange", alpha=0.6))
    sx, sy = scenario.source_xy_m
    ax.add_patch(Circle((sx, sy), scenario.success_radius_m, fill=False, ls="--", color="red"))
    ax.plot([sx], [sy], "o", color="red", ms=8, label="source")
    xs = [float(r["x"]) for r in rows]
    ys = [float(r["y"]) for r in rows]
    names = [r["behaviour"] for r in rows]
    seen: set[str] = set()
    for i in range(1, len(rows)):
        name = names[i]
        colour = BEHAVIOUR_COLOURS.get(name, "tab:purple")
        ax.plot(xs[i - 1:i + 1], ys[i - 1:i + 1], color=colour, lw=2,
                label=name if name not in seen else None)
        seen.add(name)
    if rows:
        ax.plot([xs[0]], [ys[0]], "*", color="blue", ms=14, label="start")
    ax.set_aspect("equal")
    ax.set_xlim(arena.x_min_m - 0.2, arena.x_max_m + 0.2)
    ax.set_ylim(arena.y_min_m - 0.2, arena.y_max_m + 0.2)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=7, ncol=3)
    out_path = Path(out_path)
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)
    plt.close(fig)
    return out_path
