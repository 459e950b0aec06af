"""A sweep's grid file: scenarios x methods x parameter overrides, every cell checked.

    [sweep]
    scenarios = ["fusion-laminar-v1", "fusion-turbulent-v1"]
    methods = ["fusion", "bayes"]
    trials = 100          # per cell, 1..MAX_TRIALS
    seed = 0              # each cell's first seed, as `trials --seed` (default 0)

    [grid]                # the cartesian product of these values: dotted --config keys
    "controller.bayes.cell_m" = [0.1, 0.2]
    "controller.bayes.release_area_m2" = [0.25, 1.0]

    [scenario]            # fixed overrides of every cell, a --config file's tables
    time_limit_s = 100.0

The cells are the nested loops scenarios, methods, then the [grid] keys in the file's
order (the last varies fastest); every method runs at every point of the grid. A cell's
overrides are the fixed [controller] / [scenario] tables with its grid values set into
them; a key set twice (in [grid] and a fixed table, or a key inside another) is refused.
Everything is checked by the --config file's own code (`config.split_config`,
`trials.resolve_scenario`, `trials.controller_config_for`), so a wrong key or value is
the same one-line ConfigError, naming the full key, before any trial runs.

A cell's identity is its definition: format, scenario, method, merged overrides, trials
and seed. `Cell.key` is the first KEY_HEX_DIGITS hex digits of the SHA-256 of that
definition as canonical JSON (sorted keys), so the order of keys in the file, or a key
moved between [grid] and a fixed table, does not change it; any value that does.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from osl_lite.config import ControllerConfig, read_toml, split_config
from osl_lite.methods import METHODS
from osl_lite.params import ConfigError, key_text, show
from osl_lite.sim.scenarios import SCENARIOS, Scenario
from osl_lite.trials import MAX_TRIALS, controller_config_for, resolve_scenario

SECTIONS: tuple[str, ...] = ("sweep", "grid", "controller", "scenario")
SWEEP_KEYS: tuple[str, ...] = ("scenarios", "methods", "trials", "seed")
OVERRIDE_SECTIONS: tuple[str, ...] = ("controller", "scenario")
# A product of a few lists grows fast; a typo in one should not start a month of trials.
MAX_CELLS = 10_000
CELL_FORMAT = "osl-lite-sweep-cell/1"  # part of every cell's definition, so of its key
KEY_HEX_DIGITS = 12  # 48 bits: no two of MAX_CELLS cells share a key (p < 1e-6)


@dataclass(frozen=True)
class Cell:
    """One cell: what one `osl-lite trials` call computes."""

    scenario_id: str
    method: str
    point: dict[str, Any]  # its grid values, by dotted key, in the [grid] order
    controller: dict[str, Any]  # the [controller] overrides, fixed and grid merged
    scenario: dict[str, Any]  # the [scenario] overrides, fixed and grid merged
    trials: int
    seed: int

    def definition(self) -> dict[str, Any]:
        """What determines the cell's results (with the code), as stored in its JSON."""
        return {
            "format": CELL_FORMAT,
            "scenario": self.scenario_id,
            "method": self.method,
            "overrides": {"controller": self.controller, "scenario": self.scenario},
            "trials": self.trials,
            "seed": self.seed,
        }

    @property
    def key(self) -> str:
        canonical = json.dumps(self.definition(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canonical.encode("utf-8")).hexdigest()[:KEY_HEX_DIGITS]

    @property
    def file_name(self) -> str:
        """Its result's file in the sweep's folder: scenario--method--key.json."""
        return f"{self.scenario_id}--{self.method}--{self.key}.json"


@dataclass(frozen=True)
class CheckedCell:
    """A cell with the scenario and controller it resolved to."""

    cell: Cell
    scenario: Scenario
    config: ControllerConfig


@dataclass(frozen=True)
class Grid:
    """A grid file, its shape checked (`read_grid`); `check_cells` checks the values."""

    scenarios: tuple[str, ...]
    methods: tuple[str, ...]
    trials: int
    seed: int
    axes: tuple[tuple[str, tuple[Any, ...]], ...]  # (dotted key, its values), file order
    controller: dict[str, Any]  # the fixed [controller] overrides
    scenario: dict[str, Any]  # the fixed [scenario] overrides
    data: dict[str, Any]  # the file as read

    def points(self) -> list[dict[str, Any]]:
        """Every point of the grid (one empty point when [grid] is empty)."""
        keys = [key for key, _ in self.axes]
        return [
            dict(zip(keys, values, strict=True))
            for values in itertools.product(*(values for _, values in self.axes))
        ]

    def cells(self) -> list[Cell]:
        cells = []
        for scenario_id, method in itertools.product(self.scenarios, self.methods):
            for point in self.points():
                tables = merged(self, point)
                cells.append(
                    Cell(scenario_id, method, point, *tables, trials=self.trials, seed=self.seed)
                )
        return cells


def read_grid(path: str | Path) -> Grid:
    """A grid file, read and its shape checked; ConfigError naming the key if not."""
    return parse_grid(read_toml(path))


def parse_grid(data: dict[str, Any]) -> Grid:
    unknown = [key for key in data if key not in SECTIONS]
    if unknown:
        raise ConfigError(
            f"unknown top-level key '{key_text(min(unknown))}': valid are {', '.join(SECTIONS)}"
        )
    for name in SECTIONS:
        if name in data and not isinstance(data[name], dict):
            raise ConfigError(f"'{name}' is a section: give it as a [{name}] table")
    if "sweep" not in data:
        raise ConfigError("a grid file needs a [sweep] table: scenarios, methods, trials")
    sweep = data["sweep"]
    for key in sweep:
        if key not in SWEEP_KEYS:
            valid = ", ".join(sorted(SWEEP_KEYS))
            raise ConfigError(f"unknown key 'sweep.{key_text(key)}': valid keys here are {valid}")
    scenarios = _names(sweep, "scenarios", tuple(SCENARIOS))
    methods = _names(sweep, "methods", tuple(METHODS))
    trials = _integer(sweep, "trials", 1, MAX_TRIALS)
    seed = _integer(sweep, "seed", 0, None, default=0)
    # the fixed tables: split_config's shape checks and its keys a file may not set
    fixed = split_config({name: data[name] for name in OVERRIDE_SECTIONS if name in data})
    axes = tuple(_axes(data.get("grid", {})))
    grid = Grid(
        scenarios,
        methods,
        trials,
        seed,
        axes,
        fixed.controller,
        fixed.scenario,
        copy.deepcopy(data),
    )
    count = len(scenarios) * len(methods) * math.prod(len(values) for _, values in axes)
    if count > MAX_CELLS:
        raise ConfigError(
            f"the grid has {count} cells, over {MAX_CELLS}: split it into several files"
        )
    # the first point already shows a key set twice, or one [grid] key that may not be set
    first = {key: values[0] for key, values in axes}
    controller, scenario = merged(grid, first)
    split_config({"controller": controller, "scenario": scenario})
    return grid


def check_cells(grid: Grid) -> list[CheckedCell]:
    """Every cell resolved to its scenario and controller, as `osl-lite trials` would:
    the first wrong value is a ConfigError naming its key. A scenario and its controller
    are resolved once per grid point and shared by the methods."""
    resolved: dict[tuple[str, str], tuple[Scenario, ControllerConfig]] = {}
    checked = []
    for cell in grid.cells():
        point = json.dumps(cell.point, sort_keys=True, default=str)
        if (cell.scenario_id, point) not in resolved:
            scenario = resolve_scenario(cell.scenario_id, cell.scenario)
            config = controller_config_for(scenario, cell.controller)
            resolved[cell.scenario_id, point] = (scenario, config)
        checked.append(CheckedCell(cell, *resolved[cell.scenario_id, point]))
    return checked


def merged(grid: Grid, point: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The fixed [controller] and [scenario] tables with the point's values set in."""
    tables = {
        "controller": copy.deepcopy(grid.controller),
        "scenario": copy.deepcopy(grid.scenario),
    }
    placed: set[str] = set()  # the keys set from the point: their values are not tables to enter
    for dotted, value in point.items():
        section, *path = dotted.split(".")
        node = tables[section]
        for depth, part in enumerate(path[:-1], 2):
            outer = ".".join(dotted.split(".")[:depth])
            node = node.setdefault(part, {})
            if outer in placed or not isinstance(node, dict):
                raise ConfigError(f"[grid] key '{dotted}' lies inside '{outer}', set as a whole")
        if path[-1] in node:
            raise ConfigError(
                f"'{dotted}' is set twice (in [grid], and in [grid] or a fixed table): "
                f"set it in one place"
            )
        node[path[-1]] = copy.deepcopy(value)
        placed.add(dotted)
    return tables["controller"], tables["scenario"]


def _axes(table: dict[str, Any], prefix: str = "") -> list[tuple[str, tuple[Any, ...]]]:
    """(dotted key, values) of every [grid] entry; `"a.b.c" = [...]` and `a.b.c = [...]`
    (TOML's nested tables) are the same key."""
    axes = []
    for key, value in table.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, dict):
            axes += _axes(value, dotted + ".")
            continue
        section, _, rest = dotted.partition(".")
        if section not in OVERRIDE_SECTIONS or not rest or "" in dotted.split("."):
            raise ConfigError(
                f"[grid] key '{dotted}' is not a dotted --config key: it starts with "
                f"{' or '.join(s + '.' for s in OVERRIDE_SECTIONS)} "
                f"and names a value, e.g. controller.bayes.cell_m"
            )
        if not isinstance(value, list) or not value:
            raise ConfigError(
                f"grid.{key_text(dotted)}: expected a list of the values to sweep, got {show(value)}"
            )
        seen: set[str] = set()
        for item in value:
            shown = json.dumps(item, sort_keys=True, default=str)
            if shown in seen:
                raise ConfigError(f"grid.{key_text(dotted)}: the value {shown} is listed twice")
            seen.add(shown)
        axes.append((dotted, tuple(value)))
    return axes


def _names(sweep: dict[str, Any], key: str, valid: tuple[str, ...]) -> tuple[str, ...]:
    """A non-empty list of distinct names, each one of `valid`."""
    what = key.removesuffix("s")
    expected = f"a non-empty list of {what} names (`osl-lite {key}` lists them)"
    if key not in sweep:
        raise ConfigError(f"sweep.{key} is missing: {expected}")
    names = sweep[key]
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ConfigError(f"sweep.{key}: expected {expected}, got {show(names)}")
    for i, name in enumerate(names):
        if name not in valid:
            raise ConfigError(f"sweep.{key}: unknown {what} '{name}': valid are {', '.join(valid)}")
        if name in names[:i]:
            raise ConfigError(f"sweep.{key}: '{name}' is listed twice")
    return tuple(names)


def _integer(
    sweep: dict[str, Any], key: str, lo: int, hi: int | None, default: int | None = None
) -> int:
    valid = f"an integer in {lo}..{hi}" if hi is not None else f"an integer >= {lo}"
    if key not in sweep:
        if default is None:
            raise ConfigError(f"sweep.{key} is missing: {valid}")
        return default
    value = sweep[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"sweep.{key}: expected {valid}, got {show(value)}")
    if value < lo or (hi is not None and value > hi):
        raise ConfigError(f"sweep.{key} = {value} is out of range: expected {valid}")
    return value
