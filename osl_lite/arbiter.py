"""The behaviour table, the per-method tables, and `select()`.

Priority is the order of one literal table (BEHAVIOURS), highest first, as a PX4 failsafe
or Betaflight mode table. A row is (permanent id, name, priority, guard, act, why):

- `id` is permanent: once a row ships, its id means that behaviour forever, in logs and
  in the method tables. A removed row's id goes to RETIRED_IDS and is never reused.
- `guard(flags)` reads only the frozen Flags record: pure, no I/O, no clock.
- `act(percept, plan, motion)` is a behaviour of `osl_lite.behaviours`, returning an intent.

A method is a named subset of the rows (METHOD_TABLES, by id). `select(flags, method)`
returns the first row of the method's table, in priority order, whose guard holds; it
knows no behaviour by name. Each method's table ends in an always-true default, so
exactly one row is always chosen.

Adding a method (a moth or Bayesian planner, say) is two edits: new behaviour rows with
fresh ids, at their priority, and one new Method row naming the ids it uses. The checks
below run at import and refuse a table that breaks any of these rules.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Protocol

from osl_lite import behaviours
from osl_lite.behaviours import Intent
from osl_lite.config import ControllerConfig, Motion
from osl_lite.perception.percept import Flags, Percept, Plan
from osl_lite.planners.bayes import BayesPlanner, map_guided
from osl_lite.planners.moth import MothPlanner
from osl_lite.policy.planner import PolicyPlannerFactory

Guard = Callable[[Flags], bool]
Act = Callable[[Percept, Plan, Motion], Intent]


@dataclass(frozen=True, slots=True)
class Behaviour:
    """One row of the behaviour table. Larger `priority` wins."""

    id: int
    name: str
    priority: int
    guard: Guard
    act: Act
    why: str


@dataclass(frozen=True, slots=True)
class Method:
    """A navigation method: the behaviour ids it may use (order does not matter), the
    planner whose Plan adds facts and the geometry its rows read (None: Perception's facts
    alone, NO_PLAN), and whether Perception adds the expert senses (bouts, the air's
    velocity, the collision guard) its planner reads. A planner is built as
    `planner(config)` and has `reset()` and `update(percept) -> Plan`."""

    name: str
    behaviour_ids: tuple[int, ...]
    why: str
    planner: Callable[[ControllerConfig], Planner] | None = None
    expert_senses: bool = False


class Planner(Protocol):
    def reset(self) -> None: ...

    def update(self, percept: Percept) -> Plan: ...


class BehaviourTableError(Exception):
    """The behaviour or method tables break a rule; raised at import."""


class UnknownMethod(ValueError):
    """A method name that no table defines; the message lists the valid ones."""

    def __init__(self, name: str, valid: Iterable[str]) -> None:
        self.name = name
        self.valid = tuple(valid)
        super().__init__(f"unknown method {name!r}: valid are {', '.join(self.valid)}")


def at_source(flags: Flags) -> bool:
    return flags.at_source


def obstacle_near(flags: Flags) -> bool:
    return flags.obstacle_near


def obstacle_close(flags: Flags) -> bool:
    return flags.obstacle_close


def plume_visible(flags: Flags) -> bool:
    return flags.plume_visible


def odour_detected(flags: Flags) -> bool:
    return flags.odour_detected


def plume_contact(flags: Flags) -> bool:
    return flags.plume_contact


def source_estimated(flags: Flags) -> bool:
    return flags.source_estimated


def plume_lost(flags: Flags) -> bool:
    return flags.plume_lost


def plume_reacquire(flags: Flags) -> bool:
    return flags.plume_reacquire


def path_blocked(flags: Flags) -> bool:
    return flags.path_blocked


def always(flags: Flags) -> bool:
    return True


# fmt: off
BEHAVIOURS: tuple[Behaviour, ...] = (
    #         id  name              prio  guard           act
    Behaviour(1,  "declare",        50,   at_source,      behaviours.declare,
              "at the source the search is over: stop [001 3.6]"),
    Behaviour(11, "clear-path",     45,   path_blocked,   behaviours.clear_path,
              "the experts' path is blocked: turn on the spot, no more [000; docs/departures.md]"),
    Behaviour(13, "avoid-close",    42,   obstacle_close, behaviours.obstacle_avoid,
              "fusion-bayes: Algorithm 1 where a wall is close, not merely near [docs/fusion-bayes.md]"),
    Behaviour(2,  "obstacle-avoid", 40,   obstacle_near,  behaviours.obstacle_avoid,
              "no sensed plume is worth a collision [001 3.3, Algorithm 1]"),
    Behaviour(3,  "vision",         30,   plume_visible,  behaviours.vision,
              "a seen plume points at the source, whatever the wind does [001 3.4]"),
    Behaviour(4,  "olfaction",      20,   odour_detected, behaviours.olfaction,
              "inside the plume: surge upwind [001 3.5]"),
    Behaviour(6,  "track-in",       18,   plume_contact,  behaviours.track_in,
              "odour within the lost-plume time: surge up the flow [000; ref 1.1]"),
    Behaviour(7,  "go-to-estimate", 16,   source_estimated, behaviours.go_to_estimate,
              "the map is confident: head for its most probable cell [000; ref 2.4]"),
    Behaviour(8,  "track-out",      14,   plume_lost,     behaviours.track_out,
              "plume just lost: cast across the flow about the last hit [000; ref 1.1]"),
    Behaviour(9,  "reacquire",      12,   plume_reacquire, behaviours.reacquire,
              "casting found nothing: bow-tie about the last hit [ref 1.1, 8]"),
    Behaviour(5,  "crosswind",      10,   always,         behaviours.crosswind,
              "nothing sensed: cross the wind to meet the plume [001 3.2]"),
    Behaviour(10, "find-plume",     5,    always,         behaviours.find_plume,
              "no plume yet or given up: sweep across the flow [000; ref 1.1]"),
    Behaviour(12, "imitate",        3,    always,         behaviours.imitate,
              "a network trained on an expert's demonstrations steers [000 III]"),
)
# fmt: on

# Ids of rows that once existed and were removed: never to be reused.
RETIRED_IDS: tuple[int, ...] = ()

METHOD_TABLES: tuple[Method, ...] = (
    Method("fusion", (1, 2, 3, 4, 5), "001 figure 2: vision and olfaction fusion"),
    Method("olfaction", (1, 2, 4, 5), "001 section 4.3, figure 7: olfaction-only"),
    Method("vision", (1, 2, 3, 5), "001 section 4.3, figure 7: vision-only"),
    Method(
        "moth",
        (1, 11, 6, 8, 9, 10),
        "000 expert: moth-inspired, Farrell/Li (ref 1.1, 8)",
        MothPlanner,
        expert_senses=True,
    ),
    Method(
        "bayes",
        (1, 11, 7, 10),
        "000 expert: Bayesian map, Pang & Farrell (ref 2)",
        BayesPlanner,
        expert_senses=True,
    ),
    Method(
        "fusion-bayes",
        (1, 11, 13, 3, 4, 7, 10),
        "beyond the papers: 001's fusion, with 000's Bayesian map once the odour is lost "
        "(docs/fusion-bayes.md)",
        map_guided,
        expert_senses=True,
    ),
    *(
        Method(
            f"{network}-{expert}",
            (1, 11, 12),
            f"000 {network.upper()} trained on the {expert} expert (models_onnx/)",
            PolicyPlannerFactory(f"{network}-{expert}"),
            expert_senses=True,
        )
        for expert in ("moth", "bayes")
        for network in ("fnn", "lstm")
    ),
)


def all_flag_combinations() -> tuple[Flags, ...]:
    """Every Flags record there is (2^fields of them)."""
    names = tuple(f.name for f in dataclasses.fields(Flags))
    return tuple(
        Flags(**dict(zip(names, bits, strict=True)))
        for bits in itertools.product((False, True), repeat=len(names))
    )


def check_tables(
    rows: tuple[Behaviour, ...], methods: tuple[Method, ...], retired_ids: tuple[int, ...]
) -> None:
    """Raise BehaviourTableError unless the tables follow the rules in the docstring."""
    ids = [row.id for row in rows]
    names = [row.name for row in rows]
    if len(set(ids)) != len(ids):
        raise BehaviourTableError(f"behaviour ids are not unique: {ids}")
    if len(set(names)) != len(names):
        raise BehaviourTableError(f"behaviour names are not unique: {names}")
    reused = sorted(set(ids) & set(retired_ids))
    if reused:
        raise BehaviourTableError(f"retired behaviour ids reused: {reused}")
    priorities = [row.priority for row in rows]
    if any(a <= b for a, b in itertools.pairwise(priorities)):
        raise BehaviourTableError(
            f"rows must be written in strictly decreasing priority: {priorities}"
        )
    method_names = [method.name for method in methods]
    if len(set(method_names)) != len(method_names):
        raise BehaviourTableError(f"method names are not unique: {method_names}")
    flag_cases = all_flag_combinations()
    for method in methods:
        if not method.behaviour_ids:
            raise BehaviourTableError(f"method {method.name!r} has an empty table")
        unknown = sorted(set(method.behaviour_ids) - set(ids))
        if unknown:
            raise BehaviourTableError(f"method {method.name!r} names unknown ids {unknown}")
        if len(set(method.behaviour_ids)) != len(method.behaviour_ids):
            raise BehaviourTableError(f"method {method.name!r} names an id twice")
        table = rows_of(rows, method)
        for position, row in enumerate(table):
            total = all(row.guard(flags) for flags in flag_cases)
            last = position == len(table) - 1
            if last and not total:
                raise BehaviourTableError(
                    f"method {method.name!r} must end in an always-true default, not {row.name!r}"
                )
            if total and not last:
                raise BehaviourTableError(
                    f"in method {method.name!r}, always-true {row.name!r} hides the rows after it"
                )


def rows_of(rows: tuple[Behaviour, ...], method: Method) -> tuple[Behaviour, ...]:
    """The method's rows, in the table's priority order."""
    wanted = set(method.behaviour_ids)
    return tuple(row for row in rows if row.id in wanted)


check_tables(BEHAVIOURS, METHOD_TABLES, RETIRED_IDS)

METHODS: Mapping[str, tuple[Behaviour, ...]] = MappingProxyType(
    {method.name: rows_of(BEHAVIOURS, method) for method in METHOD_TABLES}
)

BEHAVIOURS_BY_ID: Mapping[int, Behaviour] = MappingProxyType({row.id: row for row in BEHAVIOURS})


def method_rows(method: str) -> tuple[Behaviour, ...]:
    """The rows a method may use, highest priority first; UnknownMethod if none."""
    try:
        return METHODS[method]
    except KeyError:
        raise UnknownMethod(method, METHODS) from None


def first_match(rows: tuple[Behaviour, ...], flags: Flags) -> Behaviour:
    """The first row whose guard holds."""
    for row in rows:
        if row.guard(flags):
            return row
    raise AssertionError("unreachable: every method table ends in an always-true default")


def select(flags: Flags, method: str) -> Behaviour:
    """The behaviour `method` runs on these flags."""
    return first_match(method_rows(method), flags)


def method_of(method: str) -> Method:
    """The Method row of a name; UnknownMethod if none."""
    method_rows(method)  # UnknownMethod first
    return next(m for m in METHOD_TABLES if m.name == method)


def method_planner(method: str) -> Callable[[ControllerConfig], Planner] | None:
    """The planner factory of a method (None for the table-only fusion methods)."""
    return method_of(method).planner


def describe_method(method: str) -> str:
    """One line: the method's rows in priority order and where it comes from."""
    rows = method_rows(method)
    why = method_of(method).why
    return f"{' > '.join(row.name for row in rows)}  ({why})"
