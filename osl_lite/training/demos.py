"""Expert demonstrations (000 section III.B.2): S and C at every step of the experts' trials.

Each expert (`moth`, `bayes`) runs on the training scenarios (training/train_arenas.py:
trace-train-{a,b,c}-v2 by default, or -v1, and our trace-train-d where asked) through the trial runner
(`trials.run_trials`, on its executor: all cores by default, or Ray tasks), trial i of a scenario from its start i mod n (the starts
were drawn at random downwind, sim/scenarios.py) with seed base_seed + i. The trial runner's
per-trial log is replaced by a `DemoRecorder`, which writes the state S (policy/state.py)
and the expert's command C of every step, in full precision; `collect` then gathers the
trials into one dataset file (.npz):

| array           | shape   | what                                                          |
|-----------------|---------|---------------------------------------------------------------|
| states          | (N, 8)  | S, STATE_NAMES order, float32                                 |
| commands        | (N, 2)  | C, COMMAND_NAMES order, float32; NaN where the row had no C   |
| behaviour_ids   | (N,)    | the expert's row that step (permanent id, arbiter.py)         |
| trial_index     | (N,)    | which trial (0..trials-1) the step belongs to                 |
| trial_outcome   | (T,)    | each trial's outcome ("found", "timeout", ...)                |
| provenance_json | ()      | expert, scenarios, seeds, plume model, version, git commit    |

The loop also logs the frame the search ended on; that step is recorded like the rest.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import osl_lite
from osl_lite.arbiter import BEHAVIOURS_BY_ID
from osl_lite.behaviours import HeadingIntent
from osl_lite.config import Motion
from osl_lite.controller import Decision
from osl_lite.experiments import DEFAULT_SCENARIO_VERSION, SCENARIO_VERSIONS
from osl_lite.inputs import InputError, check_regular, parse_json, size_text
from osl_lite.outputs import check_destination
from osl_lite.policy.contract import ContractError
from osl_lite.policy.provenance import provenance_path, read_provenance
from osl_lite.policy.runtime import PolicyModel, models_dir
from osl_lite.policy.state import (
    COMMAND_NAMES,
    STATE_NAMES,
    T_DEFINITION,
    StateFunction,
    command_of,
)
from osl_lite.training.dagger import ShadowRecorderFactory
from osl_lite.training.train_arenas import DEFAULT_ARENAS, training_ids, training_scenario
from osl_lite.trials import (
    LocalExecutor,
    TrialExecutor,
    controller_config_for,
    log_name,
    run_trials,
)

EXPERTS: tuple[str, ...] = ("moth", "bayes")
# the demonstrations' default: 000's arenas at the -v2, as `osl-lite experiment` runs
TRAIN_SCENARIOS: tuple[str, ...] = training_ids(DEFAULT_ARENAS, DEFAULT_SCENARIO_VERSION)
DATASET_FORMAT = "osl-lite-demos/1"


class DemoRecorder:
    """A step log (write(decision, step_us), close()) that records S and C, one CSV row a
    step: behaviour id, the 8 numbers of S, the 2 of C (empty without a C)."""

    def __init__(self, path: str, motion: Motion) -> None:
        self._handle = open(path, "w", encoding="utf-8")
        self._motion = motion
        self._state = StateFunction()

    def write(self, decision: Decision, step_us: float) -> None:
        state = self._state.update(decision.percept)
        row = BEHAVIOURS_BY_ID[decision.behaviour_id]
        # behaviours are pure: the row's intent, recomputed, is the one the step used
        intent = row.act(decision.percept, decision.plan, self._motion)
        cells = [str(decision.behaviour_id), *(repr(float(v)) for v in state)]
        if isinstance(intent, HeadingIntent):
            # C = v_c (cos psi_c, sin psi_c), v_c the rows' cruise speed (policy/state.py)
            cells += [
                repr(v) for v in command_of(self._motion.trace_cruise_mps, intent.heading_rad)
            ]
        else:
            cells += ["", ""]
        self._handle.write(",".join(cells) + "\n")

    def close(self) -> None:
        self._handle.close()


@dataclasses.dataclass(frozen=True)
class RecorderFactory:
    """Picklable `log_factory` for the trial runner's worker processes."""

    motion: Motion

    def __call__(self, path: str) -> DemoRecorder:
        return DemoRecorder(path, self.motion)


def train_scenarios(
    version: int = DEFAULT_SCENARIO_VERSION,
    arenas: tuple[str, ...] = DEFAULT_ARENAS,
    random_arenas: int = 0,
    random_arenas_from: int = 0,
) -> tuple[str, ...]:
    """The training scenarios trace-train-{arenas} and `random_arenas` drawn ones
    (trace-train-rNN, training/train_arenas.py), NN from `random_arenas_from` on, at scenario
    version `version`."""
    if version not in SCENARIO_VERSIONS:
        raise ValueError(f"scenario version must be one of {SCENARIO_VERSIONS}, got {version}")
    drawn = tuple(
        f"trace-train-r{i:02d}-v{version}"
        for i in range(random_arenas_from, random_arenas_from + random_arenas)
    )
    return training_ids(arenas, version) + drawn


def split_trials(trials: int, scenarios: tuple[str, ...]) -> list[int]:
    """`trials` spread over the scenarios as evenly as can be (the first get one more)."""
    base, extra = divmod(trials, len(scenarios))
    return [base + (1 if i < extra else 0) for i in range(len(scenarios))]


def git_commit() -> str | None:
    """The checkout's commit (with '+dirty' for uncommitted changes), None outside git."""
    root = Path(osl_lite.__file__).resolve().parent.parent
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10
        )
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if commit.returncode != 0:
        return None
    return commit.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def record(
    expert: str,
    trials: int,
    out_path: Path,
    base_seed: int = 0,
    scenarios: tuple[str, ...] = TRAIN_SCENARIOS,
    workers: int | None = None,
    on_result: Callable[[Any], None] | None = None,
    executor: TrialExecutor | None = None,
    driver: str | None = None,
) -> dict[str, Any]:
    """Run `trials` demonstrations of `expert` over `scenarios` on `executor` (default:
    this machine's `workers` processes) and write the dataset to `out_path`; returns its
    provenance. With a `driver` (a learned method) the driver steers every trial and the
    expert labels its states in shadow (training/dagger.py): DAgger's data."""
    if expert not in EXPERTS:
        raise ValueError(f"unknown expert {expert!r}: valid are {', '.join(EXPERTS)}")
    if driver is not None and not driver.endswith(f"-{expert}"):
        raise ValueError(f"driver {driver!r} is not a network trained on the {expert} expert")
    driver_model = None if driver is None else _model_identity(driver)
    if trials < len(scenarios):
        raise ValueError(f"at least one trial per scenario ({len(scenarios)}), got {trials}")
    if executor is not None and workers is not None:
        raise ValueError("workers is the local executor's: give LocalExecutor(workers)")
    executor = executor or LocalExecutor(workers)
    states, commands, ids, trial_index, outcomes, seeds, plumes = [], [], [], [], [], [], {}
    out_path.parent.mkdir(parents=True, exist_ok=True)  # checked writable by the caller
    with tempfile.TemporaryDirectory(prefix=".demos-", dir=out_path.parent) as tmp:
        for scenario_id, count in zip(scenarios, split_trials(trials, scenarios), strict=True):
            scenario = training_scenario(scenario_id)
            config = controller_config_for(scenario, {})
            logs = Path(tmp) / scenario_id
            logs.mkdir()
            factory = (
                RecorderFactory(config.motion)
                if driver is None
                else ShadowRecorderFactory(config, expert)
            )
            results = run_trials(
                scenario,
                driver or expert,
                config,
                count,
                base_seed=base_seed,
                logs_dir=str(logs),
                on_result=on_result,
                log_factory=factory,
                executor=executor,
            )
            plumes[scenario_id] = dataclasses.asdict(scenario.plume)
            for result in results:
                rows = np.loadtxt(
                    logs / log_name(result.seed, result.start),
                    delimiter=",",
                    dtype=np.float64,
                    converters={9: _cell, 10: _cell},
                    ndmin=2,
                )
                trial = len(outcomes)
                ids.append(rows[:, 0].astype(np.int16))
                states.append(rows[:, 1:9].astype(np.float32))
                commands.append(rows[:, 9:11].astype(np.float32))
                trial_index.append(np.full(len(rows), trial, dtype=np.int32))
                outcomes.append(result.outcome)
                seeds.append({"scenario": scenario_id, "seed": result.seed, "start": result.start})
    provenance = {
        "format": DATASET_FORMAT,
        "expert": expert,
        "driver": driver or expert,
        "labels": "the expert driving"
        if driver is None
        else "the expert in shadow of the driver (DAgger, training/dagger.py)",
        "scenarios": list(scenarios),
        "trials": trials,
        "base_seed": base_seed,
        "trial_seeds": seeds,
        "plume_model": plumes,
        "package_version": osl_lite.__version__,
        "git_commit": git_commit(),
        "state_names": list(STATE_NAMES),
        "command_names": list(COMMAND_NAMES),
        "t_definition": T_DEFINITION,
        "found": sum(1 for o in outcomes if o == "found"),
    }
    if driver_model is not None:
        provenance["driver_model"] = driver_model
    _write_npz_atomic(
        out_path,
        states=np.concatenate(states),
        commands=np.concatenate(commands),
        behaviour_ids=np.concatenate(ids),
        trial_index=np.concatenate(trial_index),
        trial_outcome=np.array(outcomes),
        provenance_json=np.array(json.dumps(provenance)),
    )
    return provenance


def _model_identity(method: str) -> dict[str, Any]:
    """The driver's ONNX file: its name, SHA-256 and the datasets it was trained on;
    ContractError (one line) for a model that is missing, broken or has no provenance."""
    path = models_dir() / f"{method}.onnx"
    model = PolicyModel.load(path)  # every check of a load
    try:
        trained_on = read_provenance(path)["provenance"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ContractError(
            f"{provenance_path(path)}: no readable training record ({type(exc).__name__}): "
            f"a DAgger driver must name the datasets it was trained on"
        ) from None
    if not isinstance(trained_on, dict):
        raise ContractError(f"{provenance_path(path)}: its provenance is not an object")
    files = [trained_on.get("dataset_file")] if "dataset_file" in trained_on else []
    datasets = trained_on.get("datasets", [])
    files += (
        [d.get("dataset_file") for d in datasets if isinstance(d, dict)]
        if isinstance(datasets, list)
        else []
    )
    return {"file": model.path.name, "sha256": model.sha256, "trained_on": files}


def _cell(text: str) -> float:
    return float(text) if text else math.nan


def _write_npz_atomic(path: Path, **arrays: np.ndarray) -> None:
    """The arrays as one .npz, through a temporary file in the same folder and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        umask = os.umask(0)  # mkstemp makes the file 0600; give it an ordinary open()'s mode
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)
        with os.fdopen(fd, "wb") as handle:
            np.savez_compressed(handle, **arrays)
            handle.flush()
            os.fsync(handle.fileno())
        check_destination(path, "--out")  # never renamed over a device, a FIFO, a folder
        os.replace(tmp_name, path)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise


DATASET_MAX_BYTES = 4 << 30  # the largest dataset recorded here is a few hundred MB


def load(path: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """A dataset's arrays and its provenance; ValueError names what is wrong (a FIFO,
    a device or a file over DATASET_MAX_BYTES is refused before it is opened)."""
    size = check_regular(Path(path), "demonstrations dataset").st_size
    if size > DATASET_MAX_BYTES:
        raise InputError(
            f"{path} is {size_text(size)}, over the {size_text(DATASET_MAX_BYTES)} cap of a "
            f"demonstrations dataset"
        )
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: not a demonstrations dataset: {exc}") from None
    missing = {"states", "commands", "behaviour_ids", "trial_index", "provenance_json"} - set(
        arrays
    )
    if missing:
        raise ValueError(f"{path}: not a demonstrations dataset: missing {sorted(missing)}")
    provenance = parse_json(str(arrays.pop("provenance_json")).encode(), f"{path}: its provenance")
    names = provenance.get("state_names") if isinstance(provenance, dict) else "no object"
    if names != list(STATE_NAMES):
        raise ValueError(f"{path}: its S is {names}, this package's {list(STATE_NAMES)}")
    if provenance.get("state_names") != list(STATE_NAMES):
        raise ValueError(
            f"{path}: its S is {provenance.get('state_names')}, this package's {list(STATE_NAMES)}"
        )
    return arrays, provenance
