"""The simulated side of a lab comparison: one cell's trials, as runs the metrics read.

A cell (method, airflow) runs on the airflow's fusion arena at the asked version
(`one-fan` -> fusion-laminar-vN, `two-fan` -> fusion-turbulent-vN), with the --config
file read as `osl-lite trials` reads it, and these changes, so that the simulated robot
is stopped and judged as the lab's was:

- the time limit is the data's cap;
- the starts are those the data's runs started from (data start k is the scenario's
  starts[k - 1], Table 2's order); trial i starts from the i-th of them in turn;
- the controller declares the source (stops) on the method's stop circle, as the lab's
  controller did;
- the scenario's own success circle is switched off (`success_radius_m` 0): a trial runs
  to the cap, success is judged from the positions as on the lab's side.

Each trial's positions and behaviours come from its step log (t, x, y, behaviour at the
control rate, 10 Hz), kept in a temporary folder for the length of the cell.
"""

from __future__ import annotations

import dataclasses
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from osl_lite.config import ConfigFile, ControllerConfig
from osl_lite.lab.metrics import Circle
from osl_lite.lab.runs import LabDataError, Run, make_run
from osl_lite.params import ConfigError, override
from osl_lite.sim.scenarios import SCENARIOS, Scenario
from osl_lite.steplog import read_log
from osl_lite.trials import (
    TrialResult,
    controller_config_for,
    log_name,
    resolve_scenario,
    run_trials,
)

ARENAS = {"one-fan": "fusion-laminar", "two-fan": "fusion-turbulent"}  # airflow -> arena


@dataclass(frozen=True)
class SimCell:
    """What one cell's trials run: scenario, method and controller, and the data's starts."""

    method: str
    airflow: str
    scenario: Scenario
    config: ControllerConfig
    data_starts: tuple[int, ...]  # the data's start numbers, scenario.starts in this order


def scenario_id(airflow: str, version: int) -> str:
    """The registered id of the airflow's arena at `version`; ConfigError if none."""
    wanted = f"{ARENAS[airflow]}-v{version}"
    if wanted not in SCENARIOS:
        prefix = f"{ARENAS[airflow]}-v"
        have = sorted(int(s.removeprefix(prefix)) for s in SCENARIOS if s.startswith(prefix))
        raise ConfigError(
            f"--scenario-version {version}: there is no scenario {wanted} for the data's "
            f"{airflow} runs; versions there are: {', '.join(map(str, have))}"
        )
    return wanted


def declare_circle(config: ControllerConfig) -> Circle:
    """The circle the controller declares the source on (the config's, or the scenario's)."""
    declare = config.declare
    if declare.source_x_m is None or declare.source_y_m is None:
        raise ConfigError("controller.declare: the source position is not set")
    return Circle(declare.source_x_m, declare.source_y_m, declare.radius_m)


def base_cell(
    method: str, airflow: str, version: int, config_file: ConfigFile, data_starts: tuple[int, ...]
) -> SimCell:
    """The cell as --config makes it, before the data's cap and stop circle are set."""
    scenario = resolve_scenario(scenario_id(airflow, version), config_file.scenario)
    config = controller_config_for(scenario, config_file.controller)
    too_far = [k for k in data_starts if not 1 <= k <= len(scenario.starts)]
    if too_far:
        raise LabDataError(
            f"{method} / {airflow}: the data's start {too_far[0]} is not one of {scenario.id}'s "
            f"starts 1..{len(scenario.starts)} (Table 2's order)"
        )
    return SimCell(method, airflow, scenario, config, data_starts)


def lab_cell(cell: SimCell, cap_s: float, stop: Circle) -> SimCell:
    """The cell as the lab ran it: the cap as time limit, the data's starts, the stop
    circle as the controller's declare circle, the scenario's own success circle off."""
    starts = tuple(cell.scenario.starts[k - 1] for k in cell.data_starts)
    scenario = override(
        cell.scenario, {"time_limit_s": cap_s, "success_radius_m": 0.0}, "lab-compare: scenario."
    )
    scenario = dataclasses.replace(scenario, starts=starts)
    config = override(
        cell.config,
        {"declare": {"source_x_m": stop.x_m, "source_y_m": stop.y_m, "radius_m": stop.radius_m}},
        "lab-compare: stop circle as controller.",
    )
    return dataclasses.replace(cell, scenario=scenario, config=config)


def simulate(
    cell: SimCell,
    trials: int,
    seed: int,
    workers: int | None = None,
    on_result: Callable[[TrialResult], None] | None = None,
) -> tuple[list[Run], list[TrialResult]]:
    """`trials` searches of the cell, each as a Run read from its step log (repeat =
    trial number from 1, start = the data's start number), and their results."""
    with tempfile.TemporaryDirectory(prefix="osl-lab-compare-") as logs_dir:
        results = run_trials(
            cell.scenario,
            cell.method,
            cell.config,
            trials,
            seed,
            workers=workers,
            logs_dir=logs_dir,
            on_result=on_result,
        )
        runs = [
            _logged_run(cell, Path(logs_dir) / log_name(r.seed, r.start), r.start, number)
            for number, r in enumerate(results, start=1)
        ]
    return runs, results


def _logged_run(cell: SimCell, path: Path, start_index: int, number: int) -> Run:
    rows = read_log(path)
    return make_run(
        cell.method,
        cell.airflow,
        cell.data_starts[start_index],
        number,
        (float(r["t"]) for r in rows),
        (float(r["x"]) for r in rows),
        (float(r["y"]) for r in rows),
        (r["behaviour"] for r in rows),
    )
