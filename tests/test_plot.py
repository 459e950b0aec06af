"""The search pictures: what a newcomer must find in them, checked on the figure's artists.

No golden images: each test names the artists (gids, legend texts, the title) a reader
relies on. Logs are synthetic rows, so every case is exact and fast; the plume behind
them is the seeded time average (plume_average.py), computed once per scenario.
"""

import math
import subprocess
import sys
from pathlib import Path

import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

from osl_lite import plot
from osl_lite.sim.scenarios import get_scenario
from osl_lite.steplog import COLUMNS

ROOT = Path(__file__).resolve().parent.parent
TURBULENT = get_scenario("fusion-turbulent-v1")  # two fans, two free boxes
LAMINAR = get_scenario("fusion-laminar-v1")  # one fan


def rows_along(points, behaviours, dt_s=0.1):
    """Step-log rows (as read_log returns them) through `points`, one behaviour each."""
    rows = []
    for k, ((x, y), name) in enumerate(zip(points, behaviours)):
        row = dict.fromkeys(COLUMNS, "0")
        row.update(t=f"{k * dt_s:.2f}", x=f"{x:.4f}", y=f"{y:.4f}", behaviour=name)
        rows.append(row)
    return rows


def line(start, end, count):
    return [
        (
            start[0] + (end[0] - start[0]) * i / (count - 1),
            start[1] + (end[1] - start[1]) * i / (count - 1),
        )
        for i in range(count)
    ]


def found_rows(scenario):
    """A path from start 0 to 0.5 m short of the source, inside the success circle."""
    sx, sy = scenario.source_xy_m
    start = scenario.starts[0]
    points = line((start.x_m, start.y_m), (sx - 0.5, sy), 124)
    names = ["olfaction"] * 40 + ["obstacle-avoid"] * 40 + ["vision"] * 43 + ["declare"]
    return rows_along(points, names)


def with_gid(ax, gid):
    return [a for a in ax.get_children() if a.get_gid() == gid]


def legend_texts(legend):
    return [t.get_text() for t in legend.get_texts()]


@pytest.mark.parametrize("scenario", [TURBULENT, LAMINAR], ids=lambda s: s.id)
def test_trajectory_figure_shows_fans_boxes_plume_and_the_ending(scenario):
    fig = plot.trajectory_figure(scenario, found_rows(scenario), title=f"{scenario.id} / fusion")
    ax = fig.axes[0]
    # the title: scenario and method as given, then the outcome and the time of the last row
    assert ax.get_title() == f"{scenario.id} / fusion: found in 12.3 s"
    # one fan glyph and one arrow per fan, each arrow along the fan's blowing heading
    assert len(with_gid(ax, "fan-glyph")) == len(scenario.fans)
    arrows = with_gid(ax, "fan-arrow")
    assert len(arrows) == len(scenario.fans)
    for arrow, fan in zip(arrows, scenario.fans):
        (x0, y0), (x1, y1) = arrow._posA_posB
        assert (x0, y0) == pytest.approx((fan.x_m, fan.y_m))
        assert math.atan2(y1 - y0, x1 - x0) == pytest.approx(fan.heading_rad, abs=1e-9)
    # the fans' bodies are drawn as fans, every other box filled grey
    boxes = with_gid(ax, "box")
    assert len(boxes) == len(scenario.arena.boxes) - len(scenario.fans)
    assert all(b.get_facecolor()[:3] == matplotlib.colors.to_rgb(plot.BOX_GREY) for b in boxes)
    # the plume as a background image under everything, with the mean wind over it
    (image,) = ax.images
    assert image.get_gid() == "plume-background"
    assert image.get_zorder() < min(a.get_zorder() for a in boxes + arrows)
    assert image.get_alpha() < 1.0
    assert len(with_gid(ax, "mean-wind")) == 1
    # the legend names the success circle, the source, the start and each behaviour drawn
    texts = legend_texts(ax.get_legend())
    assert f"success circle ({scenario.success_radius_m:g} m)" in texts
    for entry in ("source", "start", "olfaction", "obstacle-avoid", "vision", "box"):
        assert entry in texts
    assert any(t.startswith("fan") for t in texts)
    assert "mean wind (1 m/s: 0.4 m)" in texts
    assert "declare" not in texts  # a single final row draws no line: no empty entry


def test_behaviours_differ_in_colour_and_line_style_within_each_method():
    from osl_lite.arbiter import BEHAVIOURS
    from osl_lite.methods import METHOD_TABLES

    names = {b.id: b.name for b in BEHAVIOURS}
    assert set(plot.BEHAVIOUR_STYLES) == set(names.values())
    for method in METHOD_TABLES:
        looks = [plot.BEHAVIOUR_STYLES[names[i]] for i in method.behaviour_ids]
        colours = [look.colour for look in looks]
        assert len(set(colours)) == len(colours), method.name


@pytest.mark.parametrize(
    ("last_xy", "t_steps", "expected"),
    [
        ("inside", 10, ("found", 0.9)),
        ("outside", 2001, ("timeout", 200.0)),  # rows 0.0 .. 200.0 s
        ("outside", 2000, ("collision", 199.9)),  # ended before the limit
        ("outside", 10, ("collision", 0.9)),
    ],
)
def test_search_ending_follows_the_simulators_rules(last_xy, t_steps, expected):
    sx, sy = TURBULENT.source_xy_m
    end = (sx - 0.89, sy) if last_xy == "inside" else (sx - 0.91, sy)
    rows = rows_along([(0.0, 0.0)] * (t_steps - 1) + [end], ["crosswind"] * t_steps)
    outcome, t_s = plot.search_ending(TURBULENT, rows)
    assert (outcome, t_s) == pytest.approx(expected)
    assert plot.search_ending(TURBULENT, []) == ("empty", 0.0)
    assert plot.ending_text("timeout", 200.0) == "timeout: not found in 200.0 s"


def test_timeout_title_and_montage_count_the_outcomes():
    found = found_rows(TURBULENT)
    lost = rows_along([(-2.0, 0.0), (-2.0, 0.1)], ["crosswind", "crosswind"], dt_s=200.0)
    fig = plot.trials_figure(
        TURBULENT, [("seed 0, start 0", found), ("seed 1, start 1", lost)], title="T / M"
    )
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in visible] == [
        "seed 0, start 0: found in 12.3 s",
        "seed 1, start 1: timeout: not found in 200.0 s",
    ]
    assert fig.get_suptitle() == "T / M: 1 of 2 found"
    for ax in visible:
        assert len(ax.images) == 1
        assert len(with_gid(ax, "fan-glyph")) == len(with_gid(ax, "fan-arrow")) == 2
    texts = legend_texts(fig.legends[0])
    assert "success circle (0.9 m)" in texts and "crosswind" in texts and "vision" in texts


def test_plot_trajectory_writes_a_png_from_a_log(tmp_path):
    log = tmp_path / "steps.csv"
    rows = found_rows(LAMINAR)
    log.write_text(",".join(COLUMNS) + "\n" + "".join(",".join(r.values()) + "\n" for r in rows))
    out = plot.plot_trajectory(LAMINAR, log, tmp_path / "pictures" / "t.png", title="x")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in out.parent.iterdir()] == ["t.png"]  # no temporary file left
    assert plot.trial_name(Path("runs/seed0012-start3.csv")) == "seed 12, start 3"
    assert plot.trial_name(Path("other.csv")) == "other"


def test_matplotlib_is_imported_only_to_draw_and_its_absence_is_one_line():
    lazy = "import sys, osl_lite.plot; print('matplotlib' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", lazy], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"
    missing = (
        "import sys; sys.modules['matplotlib'] = None\n"
        "try:\n    import osl_lite.plot\nexcept ImportError as exc:\n    print(exc)"
    )
    done = subprocess.run([sys.executable, "-c", missing], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == plot.MISSING_MATPLOTLIB


def test_plot_trials_tool_refuses_bad_input_without_a_traceback(tmp_path):
    empty = tmp_path / "empty"
    logs = tmp_path / "logs"
    empty.mkdir()
    logs.mkdir()
    (logs / "seed0000-start0.csv").write_text(",".join(COLUMNS) + "\n")
    out = str(tmp_path / "o.png")
    cases = [
        (["nowhere-v1", str(logs), out], "unknown scenario 'nowhere-v1'"),
        (["fusion-turbulent-v1", str(empty), out], "no step logs"),
        (["fusion-turbulent-v1", str(logs), str(tmp_path)], "is a directory"),
    ]
    for argv, message in cases:
        done = subprocess.run(
            [sys.executable, str(ROOT / "tools" / "plot_trials.py"), *argv],
            capture_output=True,
            text=True,
        )
        err = done.stderr.strip()
        assert done.returncode == 2, err
        assert message in err.splitlines()[-1] and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty", "logs"]  # nothing written


def test_plume_snapshots_draws_a_picture_and_refuses_bad_input(tmp_path):
    tool = str(ROOT / "tools" / "plume_snapshots.py")
    out = tmp_path / "snap.png"
    done = subprocess.run(
        [sys.executable, tool, "--scenario", "fusion-laminar-v1", str(out), "--times", "1,2"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for argv, message in (
        (["--scenario", "nowhere-v1", str(out)], "unknown scenario"),
        (["--farrell", str(out), "--times", "x"], "--times 'x'"),
        (["--farrell", str(tmp_path)], "is a directory"),
    ):
        done = subprocess.run([sys.executable, tool, *argv], capture_output=True, text=True)
        err = done.stderr.strip()
        assert done.returncode == 2, err
        assert message in err.splitlines()[-1] and "Traceback" not in err
