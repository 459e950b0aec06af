"""The navigation methods: per method, its rows, its planner and what it senses.

A method is one Method row of METHOD_TABLES: the behaviour ids it may use (rows of the
arbiter's BEHAVIOURS; order does not matter, the table's priority decides), the planner
whose Plan adds facts and the geometry its rows read (None: Perception's facts alone,
NO_PLAN), and whether Perception adds the expert senses (bouts, the air's velocity, the
collision guard) its planner reads. This module sits above the arbiter and the planners
and wires them together; the controller (controller.py) builds a method from its row.

Adding a method (a moth or Bayesian planner, say) is two edits: new behaviour rows with
fresh ids in arbiter.py, at their priority, and one new Method row here naming the ids it
uses. `check_tables` runs at import and refuses tables that break the arbiter's rules.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Protocol

from osl_lite.arbiter import BEHAVIOURS, RETIRED_IDS, Behaviour, check_tables, rows_of
from osl_lite.config import ControllerConfig
from osl_lite.perception.percept import Percept, Plan
from osl_lite.planners.bayes import BayesPlanner, map_guided
from osl_lite.planners.learned import PolicyPlannerFactory
from osl_lite.planners.moth import MothPlanner


class Planner(Protocol):
    def reset(self) -> None: ...

    def update(self, percept: Percept) -> Plan: ...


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


class UnknownMethod(ValueError):
    """A method name that no table defines; the message lists the valid ones."""

    def __init__(self, name: str, valid: Iterable[str]) -> None:
        self.name = name
        self.valid = tuple(valid)
        super().__init__(f"unknown method {name!r}: valid are {', '.join(self.valid)}")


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

check_tables(BEHAVIOURS, METHOD_TABLES, RETIRED_IDS)

METHODS: Mapping[str, tuple[Behaviour, ...]] = MappingProxyType(
    {method.name: rows_of(BEHAVIOURS, method) for method in METHOD_TABLES}
)


def method_rows(method: str) -> tuple[Behaviour, ...]:
    """The rows a method may use, highest priority first; UnknownMethod if none."""
    try:
        return METHODS[method]
    except KeyError:
        raise UnknownMethod(method, METHODS) from None


def method_of(method: str) -> Method:
    """The Method row of a name; UnknownMethod if none."""
    method_rows(method)  # UnknownMethod first
    return next(m for m in METHOD_TABLES if m.name == method)


def describe_method(method: str) -> str:
    """One line: the method's rows in priority order and where it comes from."""
    rows = method_rows(method)
    why = method_of(method).why
    return f"{' > '.join(row.name for row in rows)}  ({why})"


def behaviour_table_markdown() -> str:
    """The behaviour table as Markdown (the README's): each row of the arbiter's BEHAVIOURS,
    and per method the row's place in that method's order (1 is tried first)."""
    methods = [m.name for m in METHOD_TABLES]
    lines = [
        "| id | behaviour | priority | guard | why | " + " | ".join(methods) + " |",
        "|---|---|---|---|---|" + "---|" * len(methods),
    ]
    for row in BEHAVIOURS:
        places = []
        for name in methods:
            ids = [r.id for r in METHODS[name]]
            places.append(str(ids.index(row.id) + 1) if row.id in ids else "")
        why = row.why.replace("|", "\\|")
        lines.append(
            f"| {row.id} | {row.name} | {row.priority} | `{row.guard.__name__}` "
            f"| {why} | " + " | ".join(places) + " |"
        )
    return "\n".join(lines)
