"""The import-time checks of the behaviour table refuse every broken table."""

from __future__ import annotations

import dataclasses

import pytest

from osl_lite import behaviours
from osl_lite.arbiter import (
    BEHAVIOURS,
    BEHAVIOURS_BY_ID,
    RETIRED_IDS,
    Behaviour,
    BehaviourTableError,
    always,
    check_tables,
)
from osl_lite.methods import METHOD_TABLES, METHODS, Method, describe_method


def replace_row(index: int, **changes) -> tuple[Behaviour, ...]:
    rows = list(BEHAVIOURS)
    rows[index] = dataclasses.replace(rows[index], **changes)
    return tuple(rows)


def test_the_shipped_tables_pass():
    check_tables(BEHAVIOURS, METHOD_TABLES, RETIRED_IDS)


def test_the_shipped_table_is_001s_and_000s():
    assert [(row.id, row.name) for row in BEHAVIOURS] == [
        (1, "declare"),
        (11, "clear-path"),
        (13, "avoid-close"),
        (2, "obstacle-avoid"),
        (3, "vision"),
        (4, "olfaction"),
        (6, "track-in"),
        (7, "go-to-estimate"),
        (8, "track-out"),
        (9, "reacquire"),
        (5, "crosswind"),
        (10, "find-plume"),
        (12, "imitate"),
    ]
    assert [row.name for row in METHODS["fusion"]] == [
        "declare",
        "obstacle-avoid",
        "vision",
        "olfaction",
        "crosswind",
    ]
    assert [row.name for row in METHODS["moth"]] == [
        "declare",
        "clear-path",
        "track-in",
        "track-out",
        "reacquire",
        "find-plume",
    ]
    assert [row.name for row in METHODS["bayes"]] == [
        "declare",
        "clear-path",
        "go-to-estimate",
        "find-plume",
    ]
    # fusion's rows, then the map's where fusion crosses the wind (a seen plume first)
    assert [row.name for row in METHODS["fusion-bayes"]] == [
        "declare",
        "clear-path",
        "avoid-close",
        "vision",
        "olfaction",
        "go-to-estimate",
        "find-plume",
    ]
    assert [row.name for row in METHODS["olfaction"]] == [
        "declare",
        "obstacle-avoid",
        "olfaction",
        "crosswind",
    ]
    assert [row.name for row in METHODS["vision"]] == [
        "declare",
        "obstacle-avoid",
        "vision",
        "crosswind",
    ]
    assert BEHAVIOURS_BY_ID[2].act is behaviours.obstacle_avoid
    assert BEHAVIOURS_BY_ID[11].act is behaviours.clear_path
    assert all(row.why for row in BEHAVIOURS)


BAD_TABLES = [
    ("ids are not unique", replace_row(1, id=1), METHOD_TABLES, ()),
    ("names are not unique", replace_row(1, name="declare"), METHOD_TABLES, ()),
    ("retired behaviour ids reused", BEHAVIOURS, METHOD_TABLES, (3,)),
    # a row above the one before it, and a row level with it
    ("decreasing priority", replace_row(3, priority=BEHAVIOURS[2].priority + 1), METHOD_TABLES, ()),
    ("decreasing priority", replace_row(3, priority=BEHAVIOURS[2].priority), METHOD_TABLES, ()),
    (
        "method names are not unique",
        BEHAVIOURS,
        METHOD_TABLES + (Method("fusion", (5,), "again"),),
        (),
    ),
    ("empty table", BEHAVIOURS, METHOD_TABLES + (Method("none", (), "nothing"),), ()),
    ("unknown ids", BEHAVIOURS, METHOD_TABLES + (Method("future", (2, 99, 5), "?"),), ()),
    ("names an id twice", BEHAVIOURS, METHOD_TABLES + (Method("twice", (5, 5), "dup"),), ()),
    ("always-true default", BEHAVIOURS, METHOD_TABLES + (Method("no-default", (1, 2), ""),), ()),
    ("hides the rows", replace_row(2, guard=always), METHOD_TABLES, ()),
]


@pytest.mark.parametrize(
    "message, rows, methods, retired", BAD_TABLES, ids=[case[0] for case in BAD_TABLES]
)
def test_a_broken_table_is_refused(message, rows, methods, retired):
    with pytest.raises(BehaviourTableError, match=message):
        check_tables(rows, methods, retired)


def test_a_new_method_joins_through_the_same_tables():
    """Room to grow: a new row with a fresh id and a new method naming it pass the checks."""
    planner = Behaviour(
        14,
        "infotaxis-step",
        25,
        lambda flags: flags.odour_detected,
        behaviours.olfaction,
        "a later planner row",
    )
    rows = BEHAVIOURS[:5] + (planner,) + BEHAVIOURS[5:]
    check_tables(rows, METHOD_TABLES + (Method("infotaxis", (1, 2, 14, 5), "later"),), RETIRED_IDS)


def test_describe_method_lists_the_rows_in_priority_order():
    assert describe_method("olfaction").startswith(
        "declare > obstacle-avoid > olfaction > crosswind"
    )
