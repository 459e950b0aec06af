"""Which inputs of S a network's command C rests on: permutation importance, per input.

    python tools/input_reliance.py --model models_onnx/lstm-bayes.onnx --dataset runs/demos/b.npz

For each of S's inputs (the pairs u = (u_x, u_y) and v = (v_x, v_y) together, as their
angle is what they carry) the dataset's values of that input are shuffled across its steps
(seeded), every trial's windows are built again (policy/window.py, as at run time), and the
network's heading psi = atan2(C_y, C_x) is compared with the label's on the steps that have
one. It prints, for the dataset as it is and for each input shuffled, the median absolute
heading error [deg] and the share of steps more than 60 deg off. An input whose shuffling
leaves the error where it was is one the network does not use. A model that reads the
detection memory M (perception/memory.py) has M computed from each trial's S first, and M's
inputs shuffled the same way (the LDP offset and the LDP wind each as a pair).

The heading error is what drives the robot: the imitate row heads for psi and cruises at
the rows' one speed (planners/learned.py), so |C| matters less than its angle.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from osl_lite.policy.contract import ContractError
from osl_lite.policy.memory import with_memory
from osl_lite.policy.runtime import PolicyModel
from osl_lite.policy.window import trial_windows
from osl_lite.training import demos

OFF_DEG = 60.0  # a heading this far off the label's is counted as wrong [deg]
INPUTS: dict[str, tuple[str, ...]] = {
    "t": ("t_s",),
    "u": ("ux_mps", "uy_mps"),
    "rho": ("rho_adc",),
    "x, y": ("x_m", "y_m"),
    "v": ("vx_mps", "vy_mps"),
}
MEMORY_INPUTS: dict[str, tuple[str, ...]] = {
    "since bout": ("since_bout_s",),
    "LDP offset": ("ldp_dx_m", "ldp_dy_m"),
    "LDP wind": ("ldp_ux_mps", "ldp_uy_mps"),
    "side": ("side",),
}


def model_states(model: PolicyModel, arrays: dict) -> np.ndarray:
    """The inputs the model reads at every step: S, or S and M (M trial by trial)."""
    if model.memory is None:
        return arrays["states"]
    trial_index = arrays["trial_index"]
    bounds = np.flatnonzero(np.diff(trial_index)) + 1
    parts = np.split(arrays["states"], bounds)
    return np.concatenate([with_memory(part, model.memory) for part in parts])


def heading_errors_deg(
    model: PolicyModel, arrays: dict, step: int = 1, inputs: np.ndarray | None = None
) -> np.ndarray:
    """|psi_net - psi_label| [deg] on every `step`-th labelled step, trial by trial;
    `inputs` the states the model reads (model_states), if not the dataset's S."""
    errors = []
    trial_index = arrays["trial_index"]
    inputs = arrays["states"] if inputs is None else inputs
    for trial in np.unique(trial_index):
        rows = np.flatnonzero(trial_index == trial)
        states, commands = inputs[rows], arrays["commands"][rows]
        windows = trial_windows(states, model.window_length).astype(np.float32)
        for i in range(0, len(rows), step):
            if not np.isfinite(commands[i]).all():
                continue
            cx, cy = model.command(windows[i])
            off = math.atan2(cy, cx) - math.atan2(commands[i][1], commands[i][0])
            errors.append(abs((off + math.pi) % (2.0 * math.pi) - math.pi))
    return np.degrees(np.asarray(errors))


def shuffled(
    states: np.ndarray, names: list[str], columns: tuple[str, ...], seed: int
) -> np.ndarray:
    """`states` with `columns` (of `names`) permuted across all steps (rows kept together)."""
    index = [names.index(name) for name in columns]
    states = states.copy()
    order = np.random.default_rng(seed).permutation(len(states))
    states[:, index] = states[order][:, index]
    return states


def reliance(model: PolicyModel, arrays: dict, seed: int = 0, step: int = 1) -> dict:
    """{"as is" or an input's name: (median error [deg], share over OFF_DEG)}."""
    result = {}
    inputs = model_states(model, arrays)
    names = list(model.sidecar["state_names"])
    groups = {**INPUTS, **(MEMORY_INPUTS if model.memory is not None else {})}
    for name, columns in [("as is", ()), *groups.items()]:
        data = inputs if not columns else shuffled(inputs, names, columns, seed)
        errors = heading_errors_deg(model, arrays, step, data)
        result[name] = (float(np.median(errors)), float(np.mean(errors > OFF_DEG)))
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", type=Path, required=True, help="NAME.onnx with its sidecar")
    parser.add_argument("--dataset", type=Path, required=True, help="osl-lite demos .npz")
    parser.add_argument("--seed", type=int, default=0, help="the shuffles' seed")
    parser.add_argument("--step", type=int, default=5, help="every N-th step (default 5)")
    args = parser.parse_args(argv)
    if args.step < 1:
        print(f"input_reliance: --step must be at least 1, got {args.step}", file=sys.stderr)
        return 2
    try:
        model = PolicyModel.load(args.model)
        arrays, provenance = demos.load(args.dataset)
    except (ContractError, OSError, ValueError) as exc:
        print(f"input_reliance: {exc}", file=sys.stderr)
        return 2
    trials = len(np.unique(arrays["trial_index"]))
    print(f"{args.model.stem} on {args.dataset.name} ({provenance['expert']}, {trials} trials)")
    print(f"{'input shuffled':<16}{'median error [deg]':>20}{f'over {OFF_DEG:g} deg':>14}")
    for name, (median, share) in reliance(model, arrays, args.seed, args.step).items():
        print(f"{name:<16}{median:>20.1f}{share:>13.1%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
