"""The behaviour table and `select()`.

Priority is the order of one literal table (BEHAVIOURS), highest first, as a PX4 failsafe
or Betaflight mode table. A row is (permanent id, name, priority, guard, act, why):

- `id` is permanent: once a row ships, its id means that behaviour forever, in logs and
  in the method tables. A removed row's id goes to RETIRED_IDS and is never reused.
- `guard(flags)` reads only the frozen Flags record: pure, no I/O, no clock.
- `act(percept, plan, motion)` is a behaviour of `osl_lite.behaviours`, returning an intent.

A method (osl_lite/methods.py, above this module) names a subset of the rows by id.
`select(rows, flags)` returns the first of a method's rows, in priority order, whose guard
holds; it knows no behaviour by name. `check_tables` refuses rows and method tables that
break the rules (unique ids and names, strictly decreasing priorities, each method's
table ending in an always-true default that hides no row); methods.py runs it at import.
This module knows no planner, no model and no method by name.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Protocol

from osl_lite import behaviours
from osl_lite.behaviours import Intent
from osl_lite.config import Motion
from osl_lite.perception.percept import Flags, Percept, Plan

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


class MethodTable(Protocol):
    """What the checks read of a method (osl_lite/methods.py's Method): its name and ids."""

    @property
    def name(self) -> str: ...

    @property
    def behaviour_ids(self) -> tuple[int, ...]: ...


class BehaviourTableError(Exception):
    """The behaviour or method tables break a rule; raised at import."""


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


def all_flag_combinations() -> tuple[Flags, ...]:
    """Every Flags record there is (2^fields of them)."""
    names = tuple(f.name for f in dataclasses.fields(Flags))
    return tuple(
        Flags(**dict(zip(names, bits, strict=True)))
        for bits in itertools.product((False, True), repeat=len(names))
    )


def check_tables(
    rows: tuple[Behaviour, ...],
    methods: tuple[MethodTable, ...],
    retired_ids: tuple[int, ...],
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


def rows_of(rows: tuple[Behaviour, ...], method: MethodTable) -> tuple[Behaviour, ...]:
    """The method's rows, in the table's priority order."""
    wanted = set(method.behaviour_ids)
    return tuple(row for row in rows if row.id in wanted)


BEHAVIOURS_BY_ID: Mapping[int, Behaviour] = MappingProxyType({row.id: row for row in BEHAVIOURS})


def select(rows: tuple[Behaviour, ...], flags: Flags) -> Behaviour:
    """The first of a method's rows (highest priority first) whose guard holds."""
    for row in rows:
        if row.guard(flags):
            return row
    raise AssertionError("unreachable: every method table ends in an always-true default")
