"""The lab's commands, many simulated searches at once: trials, experiment, sweep,
lab-compare, bench and demos, with where their trials run (--workers, --executor ray).

The trial runner, the experiments and Ray are imported inside the handlers, so that
building the parser loads none of them (tests/test_imports.py).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from osl_lite import signals
from osl_lite.cli.arenas import find_scenario
from osl_lite.cli.common import (
    EXIT_FAILED,
    Command,
    Interrupted,
    UsageError,
    bounded_int,
    check_method,
    max_workers,
    read_config,
)
from osl_lite.cli.simulator import add_common, add_sim_camera, camera_overrides, check_rendered
from osl_lite.sim_options import (
    DEFAULT_SCENARIO_VERSION,
    FUSION_VERSIONS,
    MAX_TRIALS,
    SCENARIO_VERSIONS,
)


def _add_trials_options(p: argparse.ArgumentParser, required: bool) -> None:
    p.add_argument(
        "--trials",
        type=bounded_int(1, MAX_TRIALS),
        required=required,
        default=None if required else 100,
        help=f"number of trials{'' if required else ' per cell'} (1..{MAX_TRIALS})",
    )
    _add_run_options(p)


def _add_run_options(p: argparse.ArgumentParser) -> None:
    """Where the trials run (--workers, --executor, --address) and --quiet."""
    p.add_argument(
        "--workers",
        type=bounded_int(1, max_workers()),
        default=None,
        help=f"processes of the local executor (1..{max_workers()}; default: all cores)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    p.add_argument(
        "--executor",
        choices=("local", "ray"),
        default="local",
        help="local: this machine's worker processes (the default); ray: each trial a Ray "
        "task, on a local Ray or the cluster at --address (pip install 'osl-lite[cluster]')",
    )
    p.add_argument(
        "--address",
        metavar="HOST:PORT",
        help="with --executor ray: the Ray cluster's address (default: start a local Ray)",
    )


def _executor(args: argparse.Namespace, connect: bool = True):
    """The trial executor the options name, with `connect` its Ray joined or started: a
    missing Ray or an unreachable cluster is a usage error here, before any trial."""
    if args.executor == "local":
        if args.address is not None:
            raise UsageError("--address needs --executor ray")
        from osl_lite.trials import LocalExecutor

        return LocalExecutor(args.workers)
    if args.workers is not None:
        raise UsageError(
            "--workers is the local executor's: with --executor ray each trial is a task "
            "on one of the Ray cluster's CPUs"
        )
    if args.address is not None and not args.address.strip():
        raise UsageError("--address: expected the Ray cluster's HOST:PORT, got ''")
    from osl_lite.cluster import ClusterError, RayExecutor

    try:
        executor = RayExecutor(args.address)
        if connect:
            executor.connect()
    except ClusterError as exc:
        raise UsageError(f"--executor ray: {exc}") from None
    return executor


class _TrialCounter:
    """Trials done and found, drawn on a progress line (shared by the cells of an experiment)."""

    def __init__(self, total: int, label: str, quiet: bool) -> None:
        from osl_lite.progress import Progress

        self.progress = Progress(total, label, quiet=quiet)
        self.done = 0
        self.found = 0

    def start_cell(self, label: str) -> None:
        self.found = 0  # success so far, of this cell
        self.progress.update(self.done, self.found, label)

    def __call__(self, result) -> None:
        signals.raise_pending()  # a signal whose first raise was dropped ends it here
        self.done += 1
        self.found += result.outcome == "found"
        self.progress.update(self.done, self.found)


def _interrupted(counter: _TrialCounter, logs: Path | None = None) -> Exception:
    counter.progress.close()
    kept = "" if logs is None else f" (the finished trials' logs are in {logs})"
    return Interrupted(
        f"interrupted after {counter.done} of {counter.progress.total} trials: "
        f"no summary written{kept}"
    )


def _add_trials(p: argparse.ArgumentParser) -> None:
    add_common(p)
    add_sim_camera(p)
    _add_trials_options(p, required=True)
    p.add_argument("--json", type=Path, help="write the summary JSON here")
    p.add_argument("--logs", type=Path, help="keep every trial's step log in this folder")


def cmd_trials(args: argparse.Namespace) -> int:
    from osl_lite.outputs import check_writable_dir, check_writable_file, write_json_atomic
    from osl_lite.trials import controller_config_for, run_trials, summarise, table3_rows

    config_file = read_config(args.config)
    check_method(args.method)
    scenario = find_scenario(args.scenario, camera_overrides(args, config_file.scenario))
    check_rendered(scenario)
    config = controller_config_for(scenario, config_file.controller)
    if args.json:
        check_writable_file(args.json, "--json")
    if args.logs:
        check_writable_dir(args.logs, "--logs")
        args.logs.mkdir(parents=True, exist_ok=True)
    executor = _executor(args)
    counter = _TrialCounter(args.trials, f"{scenario.id} / {args.method}", args.quiet)
    try:
        with contextlib.closing(executor):
            results = run_trials(
                scenario,
                args.method,
                config,
                args.trials,
                args.seed,
                logs_dir=None if args.logs is None else str(args.logs),
                on_result=counter,
                executor=executor,
            )
    except KeyboardInterrupt:
        raise _interrupted(counter, args.logs) from None
    counter.progress.close()
    summary = summarise(scenario, args.method, results, config.motion)
    if args.json:
        write_json_atomic(args.json, summary)
        print(f"wrote {args.json}")
    else:
        print(table3_rows([summary]))
    return 0


def _add_experiment(p: argparse.ArgumentParser) -> None:
    p.add_argument("experiment", nargs="?", default="fusion-table3")
    p.add_argument("--seed", type=bounded_int(0), default=0, help="first seed of every cell")
    _add_trials_options(p, required=False)
    p.add_argument("--config", type=Path, help="TOML file with [controller.*] / [scenario.*]")
    p.add_argument("--json", type=Path, help="write all summaries here")
    p.add_argument(
        "--scenario-version",
        type=int,
        choices=FUSION_VERSIONS,
        default=None,
        help="the cells' scenarios: -v3, the lab's own arena (001's default, docs/lab.md), "
        "-v2, Farrell's meandering wind (000's default), or -v1, each fan jet swinging "
        "rigidly (docs/plume.md)",
    )
    add_sim_camera(p)


def cmd_experiment(args: argparse.Namespace) -> int:
    from osl_lite.experiments import EXPERIMENTS, side_by_side
    from osl_lite.outputs import check_writable_file, write_json_atomic
    from osl_lite.trials import controller_config_for, run_trials, summarise, table3_rows

    if args.experiment not in EXPERIMENTS:
        raise UsageError(
            f"unknown experiment '{args.experiment}': valid are {', '.join(EXPERIMENTS)}"
        )
    experiment = EXPERIMENTS[args.experiment]
    if args.scenario_version is None:
        args.scenario_version = experiment.default_version
    try:
        experiment = experiment.at_version(args.scenario_version)
    except ValueError as exc:
        raise UsageError(f"--scenario-version: {exc}") from None
    config_file = read_config(args.config)
    # every cell's setup is checked before the first trial runs
    cells = []
    scenario_overrides = camera_overrides(args, config_file.scenario)
    for scenario_id, method in experiment.cells:
        scenario = find_scenario(scenario_id, scenario_overrides)
        check_rendered(scenario)
        cells.append((scenario, method, controller_config_for(scenario, config_file.controller)))
    if args.json:
        check_writable_file(args.json, "--json")
    executor = _executor(args)
    counter = _TrialCounter(len(cells) * args.trials, experiment.id, args.quiet)
    summaries = []
    try:
        with contextlib.closing(executor):
            for number, (scenario, method, config) in enumerate(cells, 1):
                counter.start_cell(f"cell {number}/{len(cells)} {scenario.id} / {method}")
                results = run_trials(
                    scenario,
                    method,
                    config,
                    args.trials,
                    args.seed,
                    on_result=counter,
                    executor=executor,
                )
                summaries.append(summarise(scenario, method, results, config.motion))
    except KeyboardInterrupt:
        raise _interrupted(counter) from None
    counter.progress.close()
    print(table3_rows(summaries))
    print()
    print(side_by_side(experiment, summaries))
    if args.json:
        write_json_atomic(
            args.json,
            {
                "experiment": experiment.id,
                "scenario_version": args.scenario_version,
                "trials_per_cell": args.trials,
                "seed": args.seed,
                "cells": summaries,
            },
        )
        print(f"wrote {args.json}")
    return 0


def _add_sweep(p: argparse.ArgumentParser) -> None:
    p.add_argument("grid", type=Path, metavar="GRID.toml", help="the grid file (docs/sweeps.md)")
    p.add_argument(
        "--out",
        type=Path,
        required=True,
        metavar="DIR",
        help="folder of the cells' JSON and summary.json; a cell already there is not run again",
    )
    _add_run_options(p)


def cmd_sweep(args: argparse.Namespace) -> int:
    from osl_lite.sweep.grid import check_cells, read_grid
    from osl_lite.sweep.run import SUMMARY_NAME, plan, run_sweep, summary_table, sweep_lock

    grid = read_grid(args.grid)
    cells = check_cells(grid)  # every cell's scenario and controller, before any trial
    for scenario in {id(c.scenario): c.scenario for c in cells}.values():
        check_rendered(scenario)
    planned = plan(cells, args.out)  # the cells already done, and a folder that is not ours
    to_run = [p for p in planned if p.done is None]
    executor = _executor(args, connect=bool(to_run))
    counter = _TrialCounter(len(to_run) * grid.trials, "sweep", args.quiet)
    started = 0

    def on_cell(checked) -> None:
        nonlocal started
        started += 1
        cell = checked.cell
        point = "".join(f" / {k} = {v}" for k, v in cell.point.items())
        counter.start_cell(
            f"cell {started}/{len(to_run)} {cell.scenario_id} / {cell.method}{point}"
        )

    try:
        with sweep_lock(args.out), contextlib.closing(executor):
            summary = run_sweep(grid, planned, args.out, executor, on_cell, on_result=counter)
    except OSError as exc:  # a full disk: the cells written are kept, the command resumes
        counter.progress.close()
        print(
            f"osl-lite: error: sweep: cannot write in {args.out}: {exc.strerror or exc}; the "
            f"cells written are kept and the same command resumes",
            file=sys.stderr,
        )
        return EXIT_FAILED
    except KeyboardInterrupt:
        counter.progress.close()
        finished = sum(1 for p in to_run if (args.out / p.checked.cell.file_name).exists())
        raise Interrupted(
            f"interrupted after {counter.done} trials: {finished} of {len(to_run)} cells "
            f"to run are written in {args.out}; the same command resumes"
        ) from None
    counter.progress.close()
    print(summary_table(grid, summary))
    print(
        f"{len(planned)} cells: {len(to_run)} run, {len(planned) - len(to_run)} already in "
        f"{args.out}; wrote {args.out / SUMMARY_NAME}"
    )
    return 0


def _add_lab_compare(p: argparse.ArgumentParser) -> None:
    p.add_argument("data_dir", type=Path, metavar="DATA_DIR", help="folder with trajectories.csv")
    p.add_argument(
        "--scenario-version",
        type=bounded_int(1),
        required=True,
        help="the fusion arenas' version the cells run on (fusion-laminar-vN, -turbulent-vN)",
    )
    p.add_argument("--config", type=Path, help="TOML file with [controller.*] / [scenario.*]")
    p.add_argument("--seed", type=bounded_int(0), default=0, help="first seed of every cell")
    p.add_argument("--json", type=Path, help="write every figure here")
    p.add_argument("--png", type=Path, help="draw the lab's and the simulated runs here")
    p.add_argument(
        "--trials",
        type=bounded_int(1, MAX_TRIALS),
        default=40,
        help=f"simulated trials per cell (1..{MAX_TRIALS})",
    )
    p.add_argument(
        "--workers",
        type=bounded_int(1, max_workers()),
        default=None,
        help=f"worker processes (1..{max_workers()}; default: all cores)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")


def cmd_lab_compare(args: argparse.Namespace) -> int:
    """osl-lite lab-compare (docs/lab.md): the work is osl_lite/lab/'s."""
    from osl_lite.lab.compare import plan_comparison, report_json, report_text, run_comparison
    from osl_lite.outputs import check_writable_file, write_json_atomic
    from osl_lite.progress import Progress

    plan = plan_comparison(args.data_dir, args.scenario_version, read_config(args.config))
    if args.json:
        check_writable_file(args.json, "--json")
    if args.png:
        check_writable_file(args.png, "--png")
        try:
            from osl_lite.lab import picture
        except ImportError as exc:
            raise UsageError(f"--png: {exc}") from None
    progress = Progress(len(plan.cells) * args.trials, "lab-compare", quiet=args.quiet)
    try:
        compared = run_comparison(plan, args.trials, args.seed, args.workers, progress)
    except KeyboardInterrupt:
        progress.close()
        raise Interrupted(
            f"interrupted after {progress.done} of {progress.total} trials: nothing written"
        ) from None
    progress.close()
    print(report_text(plan, compared))
    if args.json:
        write_json_atomic(
            args.json, report_json(plan, compared, args.trials, args.seed, args.config)
        )
        print(f"wrote {args.json}")
    if args.png:
        print(f"wrote {picture.plot_comparison(plan, compared, args.png)}")
    return 0


def _add_bench(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", type=Path, help="write the results here")
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")


def cmd_bench(args: argparse.Namespace) -> int:
    from osl_lite.bench.run import BENCH_GROUPS, flat_figures, run_benchmarks
    from osl_lite.outputs import check_writable_file, write_json_atomic
    from osl_lite.progress import Progress

    if args.json:
        check_writable_file(args.json, "--json")
    progress = Progress(len(BENCH_GROUPS), "bench", quiet=args.quiet, show_remaining=False)
    measured = 0

    def announce(name: str) -> None:
        nonlocal measured
        signals.raise_pending()
        progress.update(measured, note=f"measuring {name}")
        measured += 1

    try:
        results = run_benchmarks(announce)
    except KeyboardInterrupt:
        progress.close()
        raise Interrupted("bench interrupted: nothing written") from None
    progress.update(measured)
    progress.close()
    for key, value in flat_figures(results):
        print(f"{key}: {value}")
    if args.json:
        write_json_atomic(args.json, results)
        print(f"wrote {args.json}")
    return 0


def _add_demos(p: argparse.ArgumentParser) -> None:
    p.add_argument("--expert", required=True, choices=("moth", "bayes"), help="the expert")
    p.add_argument("--out", type=Path, required=True, help="the dataset file (.npz)")
    p.add_argument("--seed", type=bounded_int(0), default=0, help="first seed per scenario")
    p.add_argument(
        "--scenario-version",
        type=int,
        choices=SCENARIO_VERSIONS,
        default=DEFAULT_SCENARIO_VERSION,
        help="record on trace-train-{a,b,c}-v2, Farrell's meandering wind (default), or -v1, "
        "each fan jet swinging rigidly (docs/plume.md), as experiment --scenario-version",
    )
    p.add_argument(
        "--arenas",
        nargs="*",
        choices=("a", "b", "c", "d"),
        default=["a", "b", "c"],
        help="training arenas trace-train-X (default: 000's a b c; d is ours, wind along x: "
        "docs/departures.md)",
    )
    p.add_argument(
        "--random-arenas",
        type=bounded_int(0, 1000),
        default=0,
        help="and N drawn arenas trace-train-rNN (ours: osl_lite/training/train_arenas.py), "
        "from the first on",
    )
    p.add_argument(
        "--random-arenas-from",
        type=bounded_int(0, 100000),
        default=0,
        metavar="K",
        help="the drawn arenas start at trace-train-rK (default 0): arenas K .. K+N-1, so that "
        "a set kept out of training can judge a network",
    )
    p.add_argument(
        "--driver",
        choices=("fnn-moth", "lstm-moth", "fnn-bayes", "lstm-bayes"),
        help="DAgger: this learned method drives and the expert labels its states in shadow "
        "(training/dagger.py); the network of the same expert",
    )
    _add_trials_options(p, required=False)


def cmd_demos(args: argparse.Namespace) -> int:
    from osl_lite.outputs import check_writable_file
    from osl_lite.training.demos import record, train_scenarios

    check_writable_file(args.out, "--out")
    repeated = sorted({a for a in args.arenas if args.arenas.count(a) > 1})
    if repeated:
        raise UsageError(f"--arenas: {' '.join(repeated)} given twice; each arena once")
    scenarios = train_scenarios(
        args.scenario_version, tuple(args.arenas), args.random_arenas, args.random_arenas_from
    )
    if not scenarios:
        raise UsageError("no training arenas: give --arenas or --random-arenas")
    if args.trials < len(scenarios):
        raise UsageError(f"--trials must be at least {len(scenarios)} (one per scenario)")
    if args.driver is not None and not args.driver.endswith(f"-{args.expert}"):
        raise UsageError(f"--driver {args.driver} is not trained on the {args.expert} expert")
    executor = _executor(args)
    label = args.expert if args.driver is None else f"{args.driver} / {args.expert} in shadow"
    counter = _TrialCounter(args.trials, f"demos / {label}", args.quiet)
    try:
        with contextlib.closing(executor):
            provenance = record(
                args.expert,
                args.trials,
                args.out,
                args.seed,
                scenarios=scenarios,
                on_result=counter,
                executor=executor,
                driver=args.driver,
            )
    except KeyboardInterrupt:
        raise _interrupted(counter) from None
    counter.progress.close()
    print(
        f"{label}: {provenance['trials']} trials on {', '.join(scenarios)}, "
        f"{provenance['found']} found; dataset {args.out}"
    )
    return 0


COMMANDS = {
    "trials": Command(
        "repeated simulated searches: a Table 3 row or a JSON", _add_trials, cmd_trials
    ),
    "experiment": Command(
        "a paper's whole experiment, ours beside the paper's", _add_experiment, cmd_experiment
    ),
    "sweep": Command("a grid of scenarios x methods x overrides, resumable", _add_sweep, cmd_sweep),
    "lab-compare": Command(
        "a lab's own runs beside simulated runs of each cell", _add_lab_compare, cmd_lab_compare
    ),
    "bench": Command("latency and speed benchmarks of this machine", _add_bench, cmd_bench),
    "demos": Command(
        "expert demonstrations: S and C of every step, one dataset file", _add_demos, cmd_demos
    ),
}
