"""The figures of osl_lite/lab/metrics.py on runs whose figures are known by hand."""

import math

import numpy as np
import pytest

from osl_lite.lab import metrics
from osl_lite.lab.metrics import Circle
from osl_lite.lab.runs import make_run, read_lab_runs
from osl_lite.methods import METHODS
from tests.lab_data import known_lines, write_data

FALLBACK = Circle(0.0, 0.0, 9.0)


@pytest.fixture
def known_runs(tmp_path):
    return read_lab_runs(write_data(tmp_path / "lab", known_lines()))


def test_the_cap_is_the_largest_time_rounded():
    run = make_run("fusion", "one-fan", 1, 1, [0.0, 60.0, 120.03], [0, 1, 2], [0, 0, 0], "abc")
    assert metrics.data_cap_s([run]) == 120.0
    short = make_run("fusion", "one-fan", 1, 2, [0.0, 9.6], [0, 1], [0, 0], "ab")
    assert metrics.data_cap_s([short]) == 10.0


def test_stopped_before_the_cap_is_a_second_short_of_it():
    def ending_at(t_s):
        return make_run("fusion", "one-fan", 1, 1, [0.0, t_s], [0, 1], [0, 0], "ab")

    assert metrics.stopped_before_cap(ending_at(118.9), 120.0)
    assert not metrics.stopped_before_cap(ending_at(119.0), 120.0)


def test_the_circle_fit_recovers_a_known_circle():
    angles = np.linspace(0.3, 2.0 * math.pi, 7, endpoint=False)
    x, y = 2.99 + 0.69 * np.cos(angles), 1.5 + 0.69 * np.sin(angles)
    fitted = metrics.fit_circle(x, y)
    assert (fitted.x_m, fitted.y_m, fitted.radius_m) == pytest.approx((2.99, 1.5, 0.69), abs=1e-9)
    # on an arc of a quarter turn, with 1 cm of noise: still within 3 cm
    rng = np.random.default_rng(0)
    arc = np.linspace(-0.8, 0.8, 12)
    noisy = metrics.fit_circle(
        3.2 - 0.8 * np.cos(arc) + rng.normal(0, 0.01, 12), 1.5 + 0.8 * np.sin(arc)
    )
    assert (noisy.x_m, noisy.y_m, noisy.radius_m) == pytest.approx((3.2, 1.5, 0.8), abs=0.03)


def test_no_circle_from_too_few_points_or_a_line():
    assert metrics.fit_circle(np.array([0.0, 1.0]), np.array([0.0, 1.0])) is None
    assert metrics.fit_circle(np.array([0.0, 1.0, 2.0]), np.array([1.0, 2.0, 3.0])) is None


def test_the_stop_circle_is_fitted_on_the_stopped_runs(known_runs):
    stop = metrics.stop_circle(known_runs, 10.0, FALLBACK)
    assert stop.fitted and stop.stopped_runs == 3  # the failing run ends at the cap
    circle = stop.circle
    assert (circle.x_m, circle.y_m, circle.radius_m) == pytest.approx((3.0, 1.5, 0.5), abs=1e-9)


def test_fewer_than_three_stopped_runs_give_the_fallback(known_runs):
    two_stopped = [r for r in known_runs if r.repeat != 3]
    stop = metrics.stop_circle(two_stopped, 10.0, FALLBACK)
    assert not stop.fitted and stop.stopped_runs == 2 and stop.circle == FALLBACK


def test_figures_of_the_known_runs(known_runs):
    figures = metrics.cell_figures(known_runs, Circle(3.0, 1.5, 0.5), 10.0)
    assert [(f.success, f.time_s) for f in figures.per_run] == [
        (True, 5.0),
        (True, 8.0),
        (True, 4.0),
        (False, 10.0),  # a failure counts as the cap
    ]
    assert [f.path_m for f in figures.per_run] == pytest.approx([2.5, 2.0, 2.0, 1.25])
    assert figures.successes == 3 and figures.success_rate == 0.75
    assert figures.mean_time_s == pytest.approx(6.75)
    assert figures.mean_time_success_s == pytest.approx(17.0 / 3.0)
    assert figures.mean_path_m == pytest.approx(1.9375)
    # the successful runs' steps up to the stop; the failure's crosswind is not counted
    assert figures.behaviour_steps == {
        "crosswind": 4,
        "vision": 6,
        "olfaction": 16,
        "obstacle-avoid": 8,
    }
    assert figures.shares() == pytest.approx(
        {"crosswind": 4 / 34, "vision": 6 / 34, "olfaction": 16 / 34, "obstacle-avoid": 8 / 34}
    )


def test_occupancy_of_the_known_runs(known_runs):
    occupancy = metrics.cell_figures(known_runs, Circle(3.0, 1.5, 0.5), 10.0).occupancy_s
    expected = {}

    def add(cell, seconds):
        expected[cell] = expected.get(cell, 0.0) + seconds

    for i in range(5):  # repeat 1: y 1.5, x 0..2.25, 1 s in each of five cells
        add((i, 3), 1.0)
    for j in (-2, -1, 0, 1):  # repeat 2: x 3.0, y -1..0.875, 2 s in each cell
        add((6, j), 2.0)
    for j, seconds in ((8, 0.5), (7, 1.0), (6, 1.0), (5, 1.0), (4, 0.5)):  # repeat 3
        add((6, j), seconds)
    for i, seconds in ((0, 4.0), (1, 4.0), (2, 2.0)):  # repeat 4: x 0..1.1875, to the cap
        add((i, 0), seconds)
    assert occupancy == pytest.approx(expected)
    assert sum(occupancy.values()) == pytest.approx(27.0)  # every run by its time


def test_overlap_of_a_set_with_itself_and_with_a_disjoint_one(known_runs):
    circle = Circle(3.0, 1.5, 0.5)
    occupancy = metrics.cell_figures(known_runs, circle, 10.0).occupancy_s
    assert metrics.overlap(occupancy, occupancy) == pytest.approx(1.0)
    shifted = [
        make_run(r.method, r.airflow, r.start, r.repeat, r.t_s, r.x_m + 20.0, r.y_m, r.behaviour)
        for r in known_runs
    ]
    far = metrics.cell_figures(shifted, circle, 10.0).occupancy_s
    assert metrics.overlap(occupancy, far) == 0.0
    assert metrics.overlap({(0, 0): 2.0, (1, 0): 2.0}, {(1, 0): 4.0}) == pytest.approx(0.5)
    assert metrics.overlap({}, occupancy) is None


def test_the_halves_are_the_lower_and_upper_repeats(known_runs):
    first, second = metrics.halves(known_runs)
    assert [r.repeat for r in first] == [1, 2] and [r.repeat for r in second] == [3, 4]
    assert metrics.halves(known_runs[:1]) is None


def test_the_figures_barely_depend_on_the_sampling_rate():
    """A curved run and a failing one sampled at 40 Hz, then at 20, 10 and 5 Hz."""
    t = np.arange(0.0, 60.0 + 1e-9, 0.025)
    x = -2.0 + 0.1 * t
    y = 1.5 + 0.6 * np.sin(0.3 * t)
    names = tuple("crosswind" if s < 20.0 else "vision" for s in t)
    circle = Circle(3.0, 1.5, 0.5)

    def sampled(every):
        return [
            make_run("fusion", "one-fan", 1, 1, t[::every], x[::every], y[::every], names[::every]),
            make_run(
                "fusion", "one-fan", 2, 2, t[::every], x[::every] - 1.5, -y[::every], names[::every]
            ),
        ]

    reference = metrics.cell_figures(sampled(1), circle, 60.0)
    assert reference.successes == 1  # the first run arrives, the second never does
    for every in (2, 4, 8):  # 20, 10, 5 Hz
        figures = metrics.cell_figures(sampled(every), circle, 60.0)
        assert [f.success for f in figures.per_run] == [True, False]
        assert figures.mean_time_s == pytest.approx(reference.mean_time_s, abs=0.2)
        assert figures.mean_path_m == pytest.approx(reference.mean_path_m, rel=0.01)
        for name, share in reference.shares().items():
            assert figures.shares()[name] == pytest.approx(share, abs=0.02)
        assert metrics.overlap(figures.occupancy_s, reference.occupancy_s) > 0.97


def test_the_lab_behaviour_names_are_001s_rows():
    """The data's names are our step log's for the 001 methods: no mapping is needed."""
    fusion_rows = {row.name for row in METHODS["fusion"]}
    assert set(metrics.SHARED_BEHAVIOURS) <= fusion_rows
