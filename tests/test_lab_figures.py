"""tools/lab_figures.py: the lab-side figures that size -v3, on runs whose answers are known."""

from __future__ import annotations

import math

import pytest

from osl_lite.lab.runs import make_run
from osl_lite.sim.scenarios import get_scenario

ARENA = get_scenario("fusion-laminar-v3").arena


def straight_run(method: str, behaviour: str, heading_deg: float):
    """10 s at 5 Hz, 0.08 m/s along `heading_deg` from (0.9, 1.3), one behaviour: right of
    box A, more than 1.2 m from every surface."""
    n = 51
    h = math.radians(heading_deg)
    t = [0.2 * i for i in range(n)]
    return make_run(
        method,
        "one-fan",
        1,
        1,
        t,
        [0.9 + 0.08 * ti * math.cos(h) for ti in t],
        [1.3 + 0.08 * ti * math.sin(h) for ti in t],
        [behaviour] * n,
    )


def test_a_beam_probability_gives_back_its_share_of_scans(load_tool):
    tool = load_tool("lab_figures")
    d = tool.dropout_per_beam(0.176)
    assert 1.0 - (1.0 - d) ** 7 == pytest.approx(0.176)
    assert tool.dropout_per_beam(0.0) == 0.0


def test_the_circular_mean_and_spread_of_known_angles(load_tool):
    tool = load_tool("lab_figures")
    n, mean, sd = tool.circular([math.radians(a) for a in (350.0, 10.0)])
    assert (n, round(mean, 9) % 360.0, sd) == (2, 0.0, pytest.approx(10.0, abs=0.3))
    assert tool.circular([])[0] == 0


def test_steady_olfaction_steps_give_the_downwind_and_other_steps_nothing(load_tool):
    tool = load_tool("lab_figures")
    upwind = straight_run("olfaction", "olfaction", 20.0)
    turning = straight_run("olfaction", "vision", 20.0)
    samples = tool.downwind_samples([upwind, turning], ("olfaction",))
    # every sample with a full +-0.4 s window: 51 less two at each end
    assert len(samples) == 47
    assert all(math.degrees(a) % 360.0 == pytest.approx(200.0) for _, a in samples)
    assert tool.downwind_samples([upwind], ("fusion",)) == []


def test_the_blip_share_counts_avoid_steps_in_open_space_only(load_tool):
    tool = load_tool("lab_figures")
    for x_m in (0.9, 1.7):  # the run's ends: more than 1.2 m from every surface
        assert tool.clearance_m(ARENA, x_m, 1.3) > tool.OPEN_CLEARANCE_M
    assert tool.clearance_m(ARENA, -0.77, 1.1) < 0.3  # just above box A
    avoid = straight_run("fusion", "obstacle-avoid", 0.0)
    cruise = straight_run("llm", "olfaction", 0.0)
    share, open_s = tool.blip_share([avoid, cruise, avoid], ARENA)
    assert share == pytest.approx(2.0 / 3.0) and open_s > 0.0
    assert (
        tool.blip_share([avoid], ARENA, methods=("vision",))[0]
        != tool.blip_share([avoid], ARENA)[0]
    )
