"""A simulated arena by its id, for every group: the simulator's and the lab's commands
run in it, and two of the robot's options stand in it for a real site.

`run --scenario ID` (the emulator's shortcut) and `site --from-scenario ID` are the only
ways the robot's commands reach the simulator: osl_lite/cli/robot.py imports this module
inside their handlers, when those options are given (tests/test_imports.py's EXCEPTIONS).
"""

from __future__ import annotations

import argparse
from typing import Any

from osl_lite.cli.common import DEFAULT_ROBOT_SCENARIO, UsageError, parse_pose


def find_scenario(scenario_id: str, overrides: dict[str, Any]):
    """The scenario `scenario_id` with the [scenario] overrides; an unknown id is a
    usage error naming the valid ones."""
    from osl_lite.sim.scenarios import SCENARIOS
    from osl_lite.trials import resolve_scenario

    if scenario_id not in SCENARIOS:
        raise UsageError(f"unknown scenario '{scenario_id}': valid are {', '.join(SCENARIOS)}")
    return resolve_scenario(scenario_id, overrides)


def check_start(start: int, scenario) -> None:
    if not 0 <= start < len(scenario.starts):
        raise UsageError(f"--start must be in 0..{len(scenario.starts) - 1}, got {start}")


def robot_start(args: argparse.Namespace, scenario):
    """The robot's start in a scenario: --start-pose (clear of its walls and boxes), else
    its start pose number --start."""
    if args.start_pose is not None:
        try:
            pose = parse_pose(args.start_pose)
        except ValueError as exc:
            raise UsageError(f"--start-pose: {exc}") from None
        arena = scenario.arena
        if arena.disc_collides(pose.x_m, pose.y_m, scenario.robot.radius_m):
            raise UsageError(
                f"--start-pose {args.start_pose}: a robot of radius {scenario.robot.radius_m} m "
                f"there meets a wall or box of {scenario.id} (walls x {arena.x_min_m}.."
                f"{arena.x_max_m}, y {arena.y_min_m}..{arena.y_max_m} m)"
            )
        return pose
    check_start(args.start, scenario)
    return scenario.starts[args.start]


def scenario_site(args: argparse.Namespace, scenario_part: dict[str, Any]):
    """`run --scenario ID`: (the site, how to name it) of the scenario's simulated arena,
    its baseline the simulated MQ-3's clean-air reading (osl_lite/sim/site_scenario.py)."""
    from osl_lite.sim.site_scenario import emulator_site

    scenario = find_scenario(args.scenario or DEFAULT_ROBOT_SCENARIO, scenario_part)
    site = emulator_site(scenario, robot_start(args, scenario))
    return site, f"the simulated site of {scenario.id}"


def write_scenario_site(args: argparse.Namespace) -> int:
    """`site --from-scenario ID --out FILE`: the scenario's site file, not commissioned."""
    from osl_lite.outputs import check_writable_file, write_text_atomic
    from osl_lite.sim.site_scenario import site_from_scenario
    from osl_lite.site import site_toml

    scenario = find_scenario(args.from_scenario, {})
    check_start(args.start, scenario)
    check_writable_file(args.out, "--out")
    site = site_from_scenario(scenario, args.start)
    header = f"the site of {scenario.id} (start {args.start}): {scenario.description}"
    write_text_atomic(args.out, site_toml(site, header))
    print(f"wrote {args.out}: the site of {scenario.id}, not commissioned")
    return 0
