"""The simulator's speed on -v2 and -v3, for one source tree or several against each other.

    python tools/sim_speed.py . ../before --passes 8

`osl-lite bench` measures one tree (each trial's fastest of `BENCH_PASSES`); two trees
measured one after the other meet a shared 2-core machine in different moods (one pass of
the same tree read 240-305), which hides a change of a few per cent. This runs the same
trials (`osl_lite.bench.run`'s scenarios and seeds) in one worker process per tree, the
trees taking turns trial by trial, and keeps for each trial the least wall time of all
passes. Per tree it prints the simulated seconds per wall second on each scenario (what
`sim_realtime_factor` and `sim_realtime_factor_v3` measure: the search loop, set-up and
the plume's spin-up left out) and the -v3 figure over the -v2 one. Each worker imports
`osl_lite` from its own tree, so a tree is any checkout (`git worktree add ../before HEAD~`).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

SCENARIOS = ("fusion-turbulent-v2", "fusion-turbulent-v3")  # bench.run's two
SEEDS = (0, 1, 2, 3, 4)  # bench.run's BENCH_SEEDS: one trial from each start pose


def worker() -> None:
    """Answer lines `SCENARIO SEED` with `WALL_S SIMULATED_S`: one fusion trial each."""
    from osl_lite.controller import Controller
    from osl_lite.loop import SimBackend, run_loop
    from osl_lite.sim.env import OslEnv
    from osl_lite.sim.scenarios import get_scenario
    from osl_lite.trials import controller_config_for

    for line in sys.stdin:
        scenario_id, seed = line.split()
        scenario = get_scenario(scenario_id)
        env = OslEnv(scenario)
        backend = SimBackend(env, seed=int(seed), start_index=int(seed) % len(scenario.starts))
        controller = Controller(controller_config_for(scenario, {}), "fusion")
        began = time.perf_counter()
        report = run_loop(controller, backend)
        print(time.perf_counter() - began, report.time_s, flush=True)


Trial = tuple[Path, str, int]  # (tree, scenario, seed)


def measure(trees: list[Path], scenarios: tuple[str, ...], seeds: tuple[int, ...], passes: int):
    """{tree: {scenario: simulated s per wall s}}, by the fastest pass of each trial."""
    workers = {
        tree: subprocess.Popen(
            [sys.executable, str(Path(__file__).resolve()), "--worker"],
            cwd=tree,
            env=dict(os.environ, PYTHONPATH=str(tree)),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        for tree in trees
    }
    fastest: dict[Trial, float] = {}
    simulated: dict[Trial, float] = {}
    try:
        for done in range(passes):
            for scenario_id in scenarios:
                for seed in seeds:
                    # alternate which tree goes first, so neither always follows the other
                    for tree in trees if done % 2 == 0 else trees[::-1]:
                        process = workers[tree]
                        process.stdin.write(f"{scenario_id} {seed}\n")
                        process.stdin.flush()
                        answer = process.stdout.readline().split()
                        if len(answer) != 2:
                            raise SystemExit(f"sim_speed: the worker in {tree} stopped")
                        wall_s, sim_s = float(answer[0]), float(answer[1])
                        key = (tree, scenario_id, seed)
                        fastest[key] = min(fastest.get(key, float("inf")), wall_s)
                        simulated[key] = sim_s
    finally:
        for process in workers.values():
            process.stdin.close()
            process.wait()
    return factors(simulated, fastest)


def factors(simulated: dict[Trial, float], fastest: dict[Trial, float]):
    """{tree: {scenario: its trials' simulated s / their fastest wall s, summed}}: each
    tree's own simulated seconds (a tree whose numerics differ runs other searches)."""
    out: dict[Path, dict[str, float]] = {}
    for tree, scenario_id, _ in fastest:
        out.setdefault(tree, {})[scenario_id] = 0.0
    for tree, by_scenario in out.items():
        for scenario_id in by_scenario:
            trials = [k for k in fastest if k[:2] == (tree, scenario_id)]
            by_scenario[scenario_id] = sum(simulated[k] for k in trials) / sum(
                fastest[k] for k in trials
            )
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trees", nargs="+", type=Path, help="source trees (checkouts)")
    parser.add_argument("--passes", type=int, default=5, help="passes over the trials")
    parser.add_argument("--seeds", default=",".join(map(str, SEEDS)), help="e.g. 0,1,2")
    parser.add_argument("--json", type=Path, help="write the factors here")
    args = parser.parse_args(argv)
    trees = [t.resolve() for t in args.trees]
    for tree in trees:
        if not (tree / "osl_lite" / "__init__.py").is_file():
            print(f"sim_speed: {tree} is not an osl-lite source tree (no osl_lite/)")
            return 2
    if args.passes < 1:
        print(f"sim_speed: --passes must be at least 1, got {args.passes}")
        return 2
    try:
        seeds = tuple(int(s) for s in args.seeds.split(","))
    except ValueError:
        print(f"sim_speed: --seeds takes integers separated by commas, got {args.seeds!r}")
        return 2
    factors = measure(trees, SCENARIOS, seeds, args.passes)
    for tree, by_scenario in factors.items():
        v2, v3 = (by_scenario[s] for s in SCENARIOS)
        print(f"{tree}: -v2 {v2:.1f}, -v3 {v3:.1f} simulated s per wall s; -v3 / -v2 {v3 / v2:.3f}")
    if args.json:
        args.json.write_text(json.dumps({str(t): f for t, f in factors.items()}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    if sys.argv[1:] == ["--worker"]:  # one tree's trials, for `measure`
        worker()
    else:
        sys.exit(main())
