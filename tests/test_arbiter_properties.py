"""The arbiter: its truth table over every flag combination, its properties, and random
percepts and frames through the behaviours and the whole controller step.

The properties are stated over what each guard reads, and what a guard reads is derived,
not listed: `flags_read(guard)` probes the guard over every flag combination and keeps the
flags whose value, toggled alone, changes the guard's value somewhere. They hold for
whatever rows, methods and flags the tables have. The hypothesis tests run under the
profile of conftest.py ("ci": seeded, the same examples every run; "explore": new ones).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from osl_lite.arbiter import BEHAVIOURS, Behaviour, Guard, all_flag_combinations, select
from osl_lite.config import ControllerConfig, Declare, Motion, RobotLimits
from osl_lite.controller import Controller
from osl_lite.heading import resolve
from osl_lite.limits import apply_firmware_limits
from osl_lite.methods import METHOD_TABLES, METHODS, UnknownMethod, method_rows
from osl_lite.perception.lidar import Beams
from osl_lite.perception.percept import NO_PLAN, Flags, Percept, Plan, flags_of
from osl_lite.types import Command, LaserScan, PlumeBox, Pose, SensorFrame, VisionSample, WindSample

ALL_FLAGS = all_flag_combinations()
FLAG_NAMES = tuple(field.name for field in dataclasses.fields(Flags))
METHOD_NAMES = tuple(METHODS)
LIMITS = RobotLimits()


def choose(flags: Flags, method: str) -> Behaviour:
    """The row `method` runs on these flags: the arbiter's select over the method's rows."""
    return select(method_rows(method), flags)


def with_flag(flags: Flags, name: str, value: bool) -> Flags:
    return dataclasses.replace(flags, **{name: value})


def flags_read(guard: Guard) -> frozenset[str]:
    """The flags a guard's value depends on: those that, toggled alone in some flag
    combination, change it. Probed over every combination, so exact for any pure guard."""
    return frozenset(
        name
        for name in FLAG_NAMES
        if any(
            guard(flags) != guard(with_flag(flags, name, not getattr(flags, name)))
            for flags in ALL_FLAGS
        )
    )


READS: dict[int, frozenset[str]] = {row.id: flags_read(row.guard) for row in BEHAVIOURS}


def readers(method: str, name: str) -> tuple[Behaviour, ...]:
    """The rows of `method` whose guard reads flag `name`, in priority order."""
    return tuple(row for row in method_rows(method) if name in READS[row.id])


def read_by_method(method: str) -> frozenset[str]:
    return frozenset().union(*(READS[row.id] for row in method_rows(method)))


def expected_behaviour(flags: Flags, method: str) -> str:
    """The methods' flow diagrams written out as if-chains: 001 figure 2 (fusion) and
    figure 7 (olfaction, vision); the moth (reference 1.1) and Bayesian (reference 2.4)
    experts of 000, and 000's networks (the policy's row under declare and clear-path)."""
    if flags.at_source:
        return "declare"
    if method == "fusion-bayes":
        # beyond the papers (docs/fusion-bayes.md): the collision guard, Algorithm 1 where a
        # wall is close, 001's vision and olfaction, then the Bayesian map's two rows
        if flags.path_blocked:
            return "clear-path"
        if flags.obstacle_close:
            return "avoid-close"
        if flags.plume_visible:
            return "vision"
        if flags.odour_detected:
            return "olfaction"
        return "go-to-estimate" if flags.source_estimated else "find-plume"
    if method in EXPERT_METHODS + LEARNED_METHODS and flags.path_blocked:
        return "clear-path"  # the experts' collision guard (perception/path_guard.py)
    if method in LEARNED_METHODS:
        return "imitate"
    if method not in EXPERT_METHODS and flags.obstacle_near:
        return "obstacle-avoid"
    if method == "moth":
        if flags.plume_contact:
            return "track-in"
        if flags.plume_lost:
            return "track-out"
        if flags.plume_reacquire:
            return "reacquire"
        return "find-plume"
    if method == "bayes":
        return "go-to-estimate" if flags.source_estimated else "find-plume"
    uses_vision = method in ("fusion", "vision")
    uses_odour = method in ("fusion", "olfaction")
    if uses_vision and flags.plume_visible:
        return "vision"
    if uses_odour and flags.odour_detected:
        return "olfaction"
    return "crosswind"


FUSION_METHODS = ("fusion", "olfaction", "vision")
EXPERT_METHODS = ("moth", "bayes")
LEARNED_METHODS = ("fnn-moth", "lstm-moth", "fnn-bayes", "lstm-bayes")
BEYOND_METHODS = ("fusion-bayes",)

# --- the truth table: every flag combination, every method --------------------------------


def test_every_flag_combination_and_five_methods():
    assert len(set(ALL_FLAGS)) == len(ALL_FLAGS) == 2 ** len(FLAG_NAMES)
    assert set(METHOD_NAMES) == set(
        FUSION_METHODS + EXPERT_METHODS + LEARNED_METHODS + BEYOND_METHODS
    )


def test_exactly_the_diagrams_behaviour_is_chosen_for_every_flag_combination():
    """One test over all 2^flags x methods cases; a failure lists the cases that differ."""
    wrong = []
    for method in METHOD_NAMES:
        allowed = next(m.behaviour_ids for m in METHOD_TABLES if m.name == method)
        for flags in ALL_FLAGS:
            chosen = choose(flags, method)
            # exactly one: the chosen row is the first of the method's rows that is true
            first_true = [row for row in METHODS[method] if row.guard(flags)][:1]
            if (
                chosen.name != expected_behaviour(flags, method)
                or first_true != [chosen]
                or chosen.id not in allowed
            ):
                wrong.append(f"{method} {flags}: {chosen.name}")
    assert not wrong, f"{len(wrong)} cases differ, first: " + "; ".join(wrong[:5])


@pytest.mark.parametrize("method", METHOD_NAMES)
def test_the_safety_row_preempts_every_navigation_row(method):
    expert = method in EXPERT_METHODS + LEARNED_METHODS + BEYOND_METHODS
    guard_row = "clear-path" if expert else "obstacle-avoid"
    for flags in ALL_FLAGS:
        near = flags.path_blocked if expert else flags.obstacle_near
        if near and not flags.at_source:
            assert choose(flags, method).name == guard_row
        if method in BEYOND_METHODS and flags.obstacle_close and not flags.at_source:
            assert choose(flags, method).name in ("clear-path", "avoid-close")


def test_declare_preempts_everything_and_each_method_has_its_default():
    for method in METHOD_NAMES:
        for flags in ALL_FLAGS:
            if flags.at_source:
                assert choose(flags, method).name == "declare"
    for method in FUSION_METHODS:
        assert choose(Flags(), method).name == "crosswind"
    for method in EXPERT_METHODS:
        assert choose(Flags(), method).name == "find-plume"


def test_the_experts_ignore_the_fusion_flags_and_vice_versa():
    fusion_flags = Flags(obstacle_near=True, plume_visible=True, odour_detected=True)
    expert_flags = Flags(
        path_blocked=True, plume_contact=True, plume_lost=True, source_estimated=True
    )
    for method in EXPERT_METHODS:
        assert choose(fusion_flags, method).name == "find-plume"
    for method in FUSION_METHODS:
        assert choose(expert_flags, method).name == "crosswind"
    assert choose(expert_flags, "moth").name == "clear-path"
    assert choose(dataclasses.replace(expert_flags, path_blocked=False), "moth").name == "track-in"
    assert choose(Flags(plume_lost=True, plume_reacquire=True), "moth").name == "track-out"


def test_methods_ignore_the_sense_they_lack():
    assert choose(Flags(plume_visible=True), "olfaction").name == "crosswind"
    assert choose(Flags(odour_detected=True), "vision").name == "crosswind"
    assert choose(Flags(plume_visible=True, odour_detected=True), "fusion").name == "vision"


def test_unknown_method_lists_the_valid_ones():
    with pytest.raises(UnknownMethod) as error:
        choose(Flags(), "infotaxis")
    assert all(name in str(error.value) for name in METHOD_NAMES)
    with pytest.raises(UnknownMethod):
        Controller(ControllerConfig(), "Fusion")


# --- what the guards read, derived by probing ----------------------------------------------


def test_probing_finds_exactly_the_flags_a_guard_depends_on():
    first, second, third = FLAG_NAMES[:3]
    assert flags_read(lambda flags: True) == frozenset()
    assert flags_read(lambda flags: getattr(flags, first)) == {first}
    # a flag that is looked at but cannot change the value is not read
    assert flags_read(lambda flags: getattr(flags, first) and (getattr(flags, second) or True)) == {
        first
    }
    assert flags_read(lambda flags: getattr(flags, first) != getattr(flags, third)) == {
        first,
        third,
    }


def test_only_a_methods_default_reads_no_flag_and_every_row_is_reachable():
    """A guard that reads nothing is constant: true, it is the default (check_tables puts
    it last); false, its row is dead. And each row of each method wins on some flags."""
    for method in METHOD_NAMES:
        rows = method_rows(method)
        assert [row for row in rows if not READS[row.id]] == [rows[-1]], method
        chosen = {choose(flags, method).id for flags in ALL_FLAGS}
        assert chosen == {row.id for row in rows}, method


# --- properties: raising, ignoring, and nothing but the flags -------------------------------

flags_st = st.builds(Flags, **{name: st.booleans() for name in FLAG_NAMES})
method_names = st.sampled_from(METHOD_NAMES)


def raisable_above(flags: Flags, method: str) -> list[str]:
    """The flags, False in `flags`, that some row of `method` reads and that only rows of
    higher priority than the chosen one read."""
    rows = method_rows(method)
    position = rows.index(choose(flags, method))
    return [
        name
        for name in FLAG_NAMES
        if not getattr(flags, name)
        and readers(method, name)
        and all(rows.index(row) < position for row in readers(method, name))
    ]


def test_every_method_has_flags_that_only_higher_rows_read():
    """The raising property below is not vacuous: each method has such cases."""
    for method in METHOD_NAMES:
        assert any(raisable_above(flags, method) for flags in ALL_FLAGS), method


@given(flags=flags_st, method=method_names, data=st.data())
def test_raising_a_flag_only_higher_rows_read_never_selects_a_lower_row(flags, method, data):
    candidates = raisable_above(flags, method)
    assume(candidates)
    name = data.draw(st.sampled_from(candidates), label="raised flag")
    rows = method_rows(method)
    before = choose(flags, method)
    after = choose(with_flag(flags, name, True), method)
    assert rows.index(after) <= rows.index(before)
    # and if the choice moves, it moves to a row that reads the raised flag
    assert after is before or after in readers(method, name)


@given(flags=flags_st, method=method_names, data=st.data())
def test_flags_no_row_of_the_method_reads_never_change_its_choice(flags, method, data):
    unread = sorted(set(FLAG_NAMES) - read_by_method(method))
    assume(unread)
    new_values = data.draw(
        st.fixed_dictionaries({name: st.booleans() for name in unread}), label="unread flags"
    )
    assert choose(dataclasses.replace(flags, **new_values), method) is choose(flags, method)


# The choice each method makes on each flag combination, taken once at import.
CHOICES = {method: {flags: choose(flags, method) for flags in ALL_FLAGS} for method in METHODS}


@given(calls=st.lists(st.tuples(flags_st, method_names), min_size=1, max_size=40))
def test_the_choice_depends_on_the_flags_alone(calls):
    """Any sequence of calls, on equal but not identical records, gives each the choice
    the import-time pass gave: no state between calls, nothing read but the flags' values;
    and the method's rows through first_match give the same row."""
    for flags, method in calls:
        copy = Flags(**{name: getattr(flags, name) for name in FLAG_NAMES})
        chosen = choose(copy, method)
        assert chosen is CHOICES[method][flags]
        assert select(method_rows(method), flags) is chosen


# --- random percepts --------------------------------------------------------------------

ranges_m = st.one_of(st.floats(0.0, 10.0), st.just(math.inf))
beams = st.builds(Beams, ranges_m, ranges_m, ranges_m, ranges_m, ranges_m)
angles_rad = st.floats(-10.0, 10.0)
boxes = st.one_of(st.none(), st.builds(PlumeBox, st.floats(0.0, 640.0), st.floats(1.0, 640.0)))
motions = st.builds(
    Motion,
    cruise_mps=st.floats(0.0, 0.26),
    heading_gain_radps_per_deg=st.floats(0.0, 1.0),
    heading_rate_cap_radps=st.floats(0.0, 1.82),
    avoid_turn_radps=st.floats(0.0, 1.82),
    avoid_reverse_mps=st.floats(0.0, 0.26),
    vision_turn_radps=st.floats(0.0, 1.82),
)
optional_angles = st.one_of(st.none(), angles_rad)
optional_points = st.one_of(st.none(), st.tuples(st.floats(-5, 5), st.floats(-5, 5)))
plans = st.one_of(
    st.just(NO_PLAN),
    st.builds(
        Plan,
        plume_contact=st.booleans(),
        plume_lost=st.booleans(),
        plume_reacquire=st.booleans(),
        source_estimated=st.booleans(),
        surge_downwind_rad=optional_angles,
        surge_offset_rad=st.floats(-1.0, 1.0),
        sweep_heading_rad=optional_angles,
        cast_waypoint_xy_m=optional_points,
        bowtie_waypoint_xy_m=optional_points,
        estimate_xy_m=optional_points,
    ),
)
percepts = st.builds(
    Percept,
    t_s=st.floats(0.0, 200.0),
    pose=st.builds(Pose, st.floats(-5.0, 5.0), st.floats(-5.0, 5.0), angles_rad),
    at_source=st.booleans(),
    obstacle_near=st.booleans(),
    obstacle_close=st.booleans(),
    plume_visible=st.booleans(),
    odour_detected=st.booleans(),
    path_blocked=st.booleans(),
    downwind_rad=st.one_of(st.none(), angles_rad),
    wind_speed_mps=st.floats(0.0, 5.0),
    mq3_adc=st.integers(0, 1023),
    threshold_adc=st.floats(0.0, 1100.0),
    odour_hit=st.booleans(),
    beams_m=beams,
    plume_box=boxes,
    plume_age_s=st.floats(0.0, 10.0),
    obstacle_threshold_m=st.floats(0.1, 8.0),
    turn_beams_m=beams,
)


def within_limits(command: Command) -> bool:
    half_track_m = LIMITS.wheel_separation_m / 2.0
    v, w = command.linear_mps, command.angular_radps
    wheel_tol = 1e-12
    return (
        math.isfinite(v)
        and math.isfinite(w)
        and abs(v) <= LIMITS.max_linear_mps
        and abs(w) <= LIMITS.max_angular_radps
        and abs(v - w * half_track_m) <= LIMITS.max_wheel_mps + wheel_tol
        and abs(v + w * half_track_m) <= LIMITS.max_wheel_mps + wheel_tol
    )


@given(percept=percepts, plan=plans, motion=motions, method=method_names)
def test_random_percepts_choose_one_behaviour_and_a_limited_command(percept, plan, motion, method):
    flags = flags_of(percept, plan)
    chosen = choose(flags, method)
    assert chosen is CHOICES[method][flags]
    assert chosen in METHODS[method]
    command = apply_firmware_limits(
        resolve(chosen.act(percept, plan, motion), percept.pose, motion), LIMITS
    )
    assert within_limits(command)
    # deterministic: the same percept gives the same row and the same command
    again = choose(flags_of(percept, plan), method)
    assert again is chosen
    assert (
        apply_firmware_limits(
            resolve(again.act(percept, plan, motion), percept.pose, motion), LIMITS
        )
        == command
    )


@given(percept=percepts, plan=plans, motion=motions)
def test_every_behaviour_is_limited_on_any_percept(percept, plan, motion):
    for row in BEHAVIOURS:
        command = apply_firmware_limits(
            resolve(row.act(percept, plan, motion), percept.pose, motion), LIMITS
        )
        assert within_limits(command), row.name


# --- random frames, through the whole controller step ------------------------------------

SOURCE = (3.0, 1.5)


@st.composite
def scans(draw):
    count = draw(st.sampled_from([240, 360, 460]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    ranges = rng.uniform(draw(st.floats(0.0, 3.0)), 9.0, count)  # clutter: nearest return
    ranges[rng.random(count) < draw(st.floats(0.0, 1.0))] = np.nan
    angle_min_rad = draw(st.sampled_from([0.0, -math.pi]))
    return LaserScan(ranges, angle_min_rad, 2.0 * math.pi / count, 0.12, 8.0)


@st.composite
def frame_sequences(draw):
    frames = []
    t_s = 0.0
    for _ in range(draw(st.integers(1, 12))):
        t_s += draw(st.sampled_from([0.05, 0.1, 0.25, 1.0]))
        pose = Pose(draw(st.floats(-4.5, 4.0)), draw(st.floats(-1.0, 2.5)), draw(angles_rad))
        wind = draw(
            st.one_of(
                st.none(),
                st.builds(
                    WindSample, st.floats(0.0, 3.0), st.one_of(st.none(), st.integers(0, 359))
                ),
            )
        )
        vision = draw(
            st.one_of(
                st.none(), st.builds(VisionSample, st.floats(max(0.0, t_s - 3.0), t_s), boxes)
            )
        )
        laser = draw(st.one_of(st.none(), scans()))
        adc = draw(st.integers(0, 1023))
        frames.append(SensorFrame(t_s, pose, adc, wind, laser, vision))
    return frames


@settings(max_examples=60)  # each example runs up to 12 controller steps, twice
@given(frames=frame_sequences(), method=method_names, motion=motions)
def test_controller_step_is_limited_in_table_and_deterministic(frames, method, motion):
    config = ControllerConfig(
        motion=motion, declare=Declare(source_x_m=SOURCE[0], source_y_m=SOURCE[1])
    )
    first, second = Controller(config, method), Controller(config, method)
    allowed = {row.id for row in METHODS[method]}
    for frame in frames:
        decision = first.step(frame)
        assert decision.behaviour_id in allowed
        # the controller's choice is the table's on the step's flags, nothing else
        assert decision.flags == flags_of(decision.percept, decision.plan)
        assert decision.behaviour_id == choose(decision.flags, method).id
        assert decision.behaviour_name == expected_behaviour(decision.flags, method)
        assert within_limits(decision.command)
        if decision.behaviour_name == "declare":
            assert decision.command == Command(0.0, 0.0)
        assert second.step(frame) == decision
    # and after reset, the same frames give the same decisions again
    first.reset()
    replay = Controller(config, method)
    for frame in frames:
        assert first.step(frame) == replay.step(frame)
