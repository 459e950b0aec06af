"""tools/arrivals.py: how the found searches reached the source, from step logs."""

from __future__ import annotations

from pathlib import Path

import pytest

from osl_lite.sim.scenarios import get_scenario


@pytest.fixture(scope="module")
def arrivals(load_tool):
    """tools/arrivals.py as a module."""
    return load_tool("arrivals")


def _log(path: Path, rows: list[tuple[float, float, float, str]]) -> Path:
    path.write_text("t,x,y,behaviour\n" + "".join(f"{t},{x},{y},{b}\n" for t, x, y, b in rows))
    return path


def test_wall_distance_counts_walls_and_boxes(arrivals):
    arena = get_scenario("fusion-laminar-v1").arena  # walls x -4.4..3.8, y -1..2.3
    assert arrivals.wall_distance_m(arena, 3.5, 0.0) == pytest.approx(0.3)  # right wall
    assert arrivals.wall_distance_m(arena, -0.75, 1.2) == pytest.approx(0.25)  # box A's top
    assert arrivals.wall_distance_m(arena, -3.0, 0.6) == pytest.approx(1.4)  # open floor


def test_a_search_up_the_right_wall_and_one_through_the_open_are_told_apart(tmp_path, arrivals):
    # fusion arena, source (3.0, 1.5): one robot comes up the right wall from below, one
    # comes along the plume's axis from -x; a third never declares
    wall = [(0.1 * i, 3.3, -0.8 + 0.1 * i, "obstacle-avoid") for i in range(15)]
    wall.append((1.5, 3.3, 0.7, "declare"))
    open_air = [(0.1 * i, 1.7 + 0.1 * i, 1.5, "olfaction") for i in range(10)]
    open_air.append((1.0, 2.6, 1.5, "declare"))
    lost = [(0.1 * i, -2.0, 0.5, "crosswind") for i in range(5)]
    logs = [
        _log(tmp_path / "a.csv", wall),
        _log(tmp_path / "b.csv", open_air),
        _log(tmp_path / "c.csv", lost),
    ]
    result = arrivals.arrivals("fusion-laminar-v1", logs, window_s=15.0, wall_m=0.6)
    assert (result["trials"], result["found"], result["along_walls"]) == (3, 2, 1)
    assert result["behaviours"] == {"obstacle-avoid": 1, "olfaction": 1}
    assert result["sides"] == {"+x": 0, "+y": 0, "-x": 1, "-y": 1}


def test_bad_arguments_are_one_line_and_status_2(tmp_path, capsys, arrivals):
    assert arrivals.main(["fusion-laminar-v1", str(tmp_path)]) == 2
    assert "no step logs" in capsys.readouterr().err
    _log(tmp_path / "a.csv", [(0.0, 0.0, 0.0, "declare")])
    assert arrivals.main(["nope", str(tmp_path)]) == 2
    assert "unknown scenario" in capsys.readouterr().err
