"""The Ray executor beside the local pool, in a process of its own at a lower priority
(nice 10), so that starting a local Ray does not take the CPU from
the suite's wall-clock tests running beside it.

    python tests/ray_executor_check.py OUT_DIR

runs the same trials on a local Ray (2 CPUs) and on the local pool, and the same
demonstrations on both into OUT_DIR/ray.npz and OUT_DIR/local.npz, and prints one JSON
line: each executor's per-trial results, and whether the caller's Ray was left up.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
from pathlib import Path

import ray

from osl_lite.cluster import RayExecutor
from osl_lite.training import demos
from osl_lite.trials import controller_config_for, resolve_scenario, run_trials


def main(out: Path) -> None:
    os.nice(10)  # before ray.init: the processes Ray starts inherit it
    scenario = resolve_scenario("fusion-laminar-v1", {"time_limit_s": 20.0})
    config = controller_config_for(scenario, {})
    ray.init(num_cpus=2, include_dashboard=False, logging_level="warning")
    try:
        executor = RayExecutor()  # this process's Ray, started above
        on_ray = run_trials(scenario, "bayes", config, 6, 11, executor=executor)
        local = run_trials(scenario, "bayes", config, 6, 11, workers=2)
        demos.record("moth", 3, out / "ray.npz", base_seed=4, executor=executor)
        demos.record("moth", 3, out / "local.npz", base_seed=4, workers=1)
        executor.close()
        left_up = ray.is_initialized()
    finally:
        ray.shutdown()
    rows = {
        "ray": [dataclasses.asdict(r) for r in on_ray],
        "local": [dataclasses.asdict(r) for r in local],
        "left_up": left_up,
    }
    print(json.dumps(rows))


if __name__ == "__main__":
    main(Path(sys.argv[1]))
