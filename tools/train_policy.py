"""Train one of 000's networks on an expert's demonstrations and export it to ONNX.

    .venv/bin/pip install -e '.[train]'
    .venv/bin/osl-lite demos --expert moth --trials 100 --out runs/demos/moth.npz
    .venv/bin/python tools/train_policy.py --dataset runs/demos/moth.npz --arch fnn \
        --out models_onnx/fnn-moth.onnx

As 000 section III.B.3 and III.D: inputs and outputs z-scored (statistics of the training
split, into the sidecar), an 80/10/10 split by trial (no trial in two splits), Adam,
mini-batches of 32, mean squared error, at most 200 epochs, stopping after 20 epochs
without improvement of the validation mean absolute error (on the z-scored outputs), and
the weights of the best validation epoch kept. FNN: 4 hidden layers of 128 (ReLU). LSTM:
the last k = 4 states (policy/window.py), 3 layers for the moth expert, 2 for the
Bayesian one, `--hidden` units (000 does not give the size; 64 here). The samples are the
steps where the expert's row had a command C (not declare or clear-path: the policy's row
sits under them); the LSTM's windows are built from every step of the trial, as at run
time. `--memory` adds the detection memory M to every state (policy/memory.py; a
departure from 000's S, docs/departures.md), computed from each trial's states in order,
before any reflection. Seeded (torch, numpy, the split); one thread. `--max-minutes` stops training early
and says so in the sidecar. Prints epoch and losses; writes NAME.onnx, NAME.json (the
contract, policy/contract.py), NAME.loss.png and NAME.golden.json (inputs and outputs of
the exported model through onnxruntime, for the tests).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from osl_lite.config import ControllerConfig
from osl_lite.outputs import write_json_atomic
from osl_lite.perception.memory import MemoryParams
from osl_lite.policy.contract import make_sidecar
from osl_lite.policy.memory import with_memory
from osl_lite.policy.provenance import make_provenance, provenance_path
from osl_lite.policy.state import COMMAND_SIZE
from osl_lite.policy.window import trial_windows
from osl_lite.training import augment, demos
from osl_lite.training.train_arenas import training_scenario

MAX_EPOCHS = 200  # [000 III.D]
PATIENCE_EPOCHS = 20  # [000 III.B.3] epochs without validation-MAE improvement
BATCH = 32  # [000 eq. 5] N_B
WINDOW = 4  # [000 III.C] k
FNN_LAYERS, FNN_WIDTH = 4, 128  # [000 Fig. 4]
LSTM_LAYERS = {"moth": 3, "bayes": 2}  # [000 III.C]
LEARNING_RATE = 1e-3  # Adam's default (000 names Adam, not its rate)


def split_trials(n_trials: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Trial ids of the training, validation and test splits: 80/10/10, by trial."""
    order = np.random.default_rng(seed).permutation(n_trials)
    n_val = max(1, round(0.1 * n_trials))
    n_test = max(1, round(0.1 * n_trials))
    n_train = n_trials - n_val - n_test
    return order[:n_train], order[n_train : n_train + n_val], order[n_train + n_val :]


def samples(
    arrays: dict,
    trials: np.ndarray,
    window: int,
    trial_scenarios: list[str] | None = None,
    mirror: bool = True,
    memory: MemoryParams | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(inputs, targets, setups) of the steps of `trials` that have a C; inputs (n, window,
    8), or (n, window, 14) with `memory` (M of each trial beside its S). With `trial_scenarios` (the scenario id of every trial): setups (n, 4) holds each
    sample's source x, y [m] and unit wind x, y (for the translation's held-out check), and
    with `mirror` each trial comes again reflected about every centre line that lands on no
    held-out arena (training/augment.py), the whole trial at once, so the LSTM's windows are
    of one reflected trial. Without them setups is None."""
    inputs, targets, setups = [], [], []
    starts = np.searchsorted(arrays["trial_index"], trials, side="left")
    ends = np.searchsorted(arrays["trial_index"], trials, side="right")
    for trial, begin, end in zip(trials, starts, ends, strict=True):
        states = arrays["states"][begin:end]
        if memory is not None:
            states = with_memory(states, memory)
        commands = arrays["commands"][begin:end]
        keep = np.isfinite(commands).all(axis=1)
        inputs.append(trial_windows(states, window)[keep])
        targets.append(commands[keep])
        if trial_scenarios is None:
            continue
        scenario = training_scenario(trial_scenarios[trial])
        centre = augment.arena_centre(scenario)
        for axes in ("", *(augment.allowed_mirrors(scenario) if mirror else ())):
            (sx, sy), (wx, wy) = augment.mirrored_setup(scenario, axes)
            setups.append(np.tile([sx, sy, wx, wy], (int(keep.sum()), 1)))
            if axes:
                mirrored = augment.mirror_states(states, axes, centre)
                inputs.append(trial_windows(mirrored, window)[keep])
                targets.append(augment.mirror_commands(commands[keep], axes))
    x = np.concatenate(inputs).astype(np.float32)
    y = np.concatenate(targets).astype(np.float32)
    return x, y, (np.concatenate(setups) if setups else None)


def translation_offsets(
    setups: np.ndarray, shift_m: float, held_out: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """(n, 2) offsets [m], each axis uniform in [-shift_m, shift_m], zero where the moved
    source would land on a held-out one (augment.translation_clashes)."""
    offsets = rng.uniform(-shift_m, shift_m, size=(len(setups), 2))
    offsets[augment.translation_clashes(setups, offsets, held_out)] = 0.0
    return offsets


def load_datasets(paths: list[Path]) -> tuple[dict, dict, list[str]]:
    """The datasets as one: trials numbered on from one file to the next; the provenance
    (the one file's, or of each file under "datasets"); and every trial's scenario id."""
    parts = [demos.load(path) for path in paths]
    experts = {provenance["expert"] for _, provenance in parts}
    if len(experts) != 1:
        raise ValueError(f"the datasets are of different experts: {sorted(experts)}")
    merged: dict[str, list] = {"states": [], "commands": [], "behaviour_ids": [], "trial_index": []}
    trial_scenarios: list[str] = []
    for arrays, provenance in parts:
        if np.any(np.diff(arrays["trial_index"]) < 0):
            raise ValueError("a dataset's steps are not in trial order")
        for name in ("states", "commands", "behaviour_ids"):
            merged[name].append(arrays[name])
        merged["trial_index"].append(arrays["trial_index"] + len(trial_scenarios))
        trial_scenarios += [seed["scenario"] for seed in provenance["trial_seeds"]]
    for scenario_id in sorted(set(trial_scenarios)):
        training_scenario(scenario_id)  # ValueError for a held-out arena: never trained on
    arrays = {name: np.concatenate(chunks) for name, chunks in merged.items()}
    if len(parts) == 1:
        provenance = dict(parts[0][1])
    else:
        files = []
        for path, (_, one) in zip(paths, parts, strict=True):
            files.append({"dataset_file": path.name, **_without_seeds(one)})
        provenance = {
            "expert": experts.pop(),
            "scenarios": sorted({s for _, one in parts for s in one["scenarios"]}),
            "trials": len(trial_scenarios),
            "found": sum(one["found"] for _, one in parts),
            "datasets": files,
        }
    return arrays, provenance, trial_scenarios


def _without_seeds(provenance: dict) -> dict:
    return {k: v for k, v in provenance.items() if k != "trial_seeds"}


def build_model(torch, arch: str, layers: int, hidden: int, state_size: int):
    nn = torch.nn

    class Fnn(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            parts, width = [], state_size
            for _ in range(layers):
                parts += [nn.Linear(width, hidden), nn.ReLU()]
                width = hidden
            parts.append(nn.Linear(width, COMMAND_SIZE))
            self.net = nn.Sequential(*parts)

        def forward(self, x):  # x: (batch, state_size)
            return self.net(x)

    class Lstm(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.lstm = nn.LSTM(state_size, hidden, num_layers=layers, batch_first=True)
            self.head = nn.Linear(hidden, COMMAND_SIZE)

        def forward(self, x):  # x: (batch, k, state_size); C from the last step's output
            out, _ = self.lstm(x)
            return self.head(out[:, -1, :])

    return Fnn() if arch == "fnn" else Lstm()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--dataset",
        type=Path,
        action="append",
        required=True,
        help="a dataset (.npz); again to aggregate several (DAgger's rounds)",
    )
    parser.add_argument(
        "--mirror",
        action="store_true",
        help="add each training trial reflected about the arena's centre lines "
        "(training/augment.py; docs/departures.md)",
    )
    parser.add_argument(
        "--shift-m",
        type=float,
        default=None,
        help="moth expert only: every epoch, move each training sample's x and y by an "
        "offset uniform in +-SHIFT_M on each axis (training/augment.py; docs/departures.md)",
    )
    parser.add_argument(
        "--memory",
        action="store_true",
        help="add the detection memory M to S (policy/memory.py; docs/departures.md)",
    )
    parser.add_argument("--arch", choices=("fnn", "lstm"), required=True)
    parser.add_argument("--out", type=Path, required=True, help="NAME.onnx")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--epochs", type=int, default=MAX_EPOCHS)
    parser.add_argument("--patience", type=int, default=PATIENCE_EPOCHS)
    parser.add_argument("--layers", type=int, help="default: FNN 4, LSTM 3 (moth) / 2 (bayes)")
    parser.add_argument("--hidden", type=int, help="default: FNN 128, LSTM 64")
    parser.add_argument("--max-minutes", type=float, default=None, help="stop training after")
    parser.add_argument("--max-trials", type=int, default=None, help="use the first N trials")
    args = parser.parse_args(argv)
    try:
        import torch
    except ImportError:
        print("train_policy: torch is not installed (pip install -e '.[train]')", file=sys.stderr)
        return 2
    try:
        arrays, provenance, trial_scenarios = load_datasets(args.dataset)
    except ValueError as exc:
        print(f"train_policy: {exc}", file=sys.stderr)
        return 2
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)
    expert = provenance["expert"]
    if args.shift_m is not None and (expert != "moth" or not 0.0 < args.shift_m <= 5.0):
        print(
            f"train_policy: --shift-m {args.shift_m} with the {expert} expert: valid is "
            "0 < SHIFT_M <= 5 m, with the moth expert only (the Bayesian grid is fixed to "
            "the arena)",
            file=sys.stderr,
        )
        return 2
    layers = args.layers or (FNN_LAYERS if args.arch == "fnn" else LSTM_LAYERS[expert])
    hidden = args.hidden or (FNN_WIDTH if args.arch == "fnn" else 64)
    window = 1 if args.arch == "fnn" else WINDOW
    n_trials = int(arrays["trial_index"].max()) + 1
    if args.max_trials:
        n_trials = min(n_trials, args.max_trials)
    train_ids, val_ids, test_ids = split_trials(n_trials, args.seed)
    with_setups = args.mirror or args.shift_m is not None
    memory = MemoryParams.from_config(ControllerConfig()) if args.memory else None
    x_train, y_train, setups = samples(
        arrays, train_ids, window, trial_scenarios if with_setups else None, args.mirror, memory
    )
    x_val, y_val, _ = samples(arrays, val_ids, window, memory=memory)
    x_test, y_test, _ = samples(arrays, test_ids, window, memory=memory)
    state_size = x_train.shape[-1]
    # z-scores from the training split: (S - mean) / std, (C - mean) / std   [000 III.D]
    flat = x_train.reshape(-1, state_size)
    s_mean, s_std = flat.mean(axis=0), flat.std(axis=0)
    c_mean, c_std = y_train.mean(axis=0), y_train.std(axis=0)
    s_std = np.where(s_std > 1e-6, s_std, 1.0).astype(np.float32)
    c_std = np.where(c_std > 1e-6, c_std, 1.0).astype(np.float32)

    def prepare(x: np.ndarray, y: np.ndarray):
        xz = (x - s_mean) / s_std
        if args.arch == "fnn":
            xz = xz[:, 0, :]
        return torch.from_numpy(xz.astype(np.float32)), torch.from_numpy(
            ((y - c_mean) / c_std).astype(np.float32)
        )

    xt, yt = prepare(x_train, y_train)
    xv, yv = prepare(x_val, y_val)
    xs, ys = prepare(x_test, y_test)
    model = build_model(torch, args.arch, layers, hidden, state_size)
    optimiser = torch.optim.Adam(model.parameters(), lr=LEARNING_RATE)
    loss_fn = torch.nn.MSELoss()
    generator = torch.Generator().manual_seed(args.seed)
    shift_rng = np.random.default_rng(args.seed)
    xt_z = xt.numpy()  # the same memory as xt
    if args.shift_m is not None:
        held_out = augment.held_out_setups(training_scenario(trial_scenarios[int(train_ids[0])]))
        position_std = s_std[list(augment.POSITION_COLUMNS)]
    print(
        f"{args.out.stem}: {args.arch} {layers}x{hidden}, window {window}, state {state_size}; trials "
        f"{len(train_ids)}/{len(val_ids)}/{len(test_ids)}, samples {len(xt)}/{len(xv)}/{len(xs)}"
    )
    history: list[dict] = []
    best_mae, best_epoch, best_state = float("inf"), 0, None
    began = time.monotonic()

    def over_budget() -> bool:
        return args.max_minutes is not None and time.monotonic() - began > 60 * args.max_minutes

    stop_reason = f"the epoch limit ({args.epochs})"
    for epoch in range(1, args.epochs + 1):
        model.train()
        order = torch.randperm(len(xt), generator=generator)
        epoch_inputs = xt
        if args.shift_m is not None:  # this epoch's offsets, in z-score units (z is affine)
            offsets_m = translation_offsets(setups, args.shift_m, held_out, shift_rng)
            offsets_z = (offsets_m / position_std).astype(np.float32)
            epoch_inputs = torch.from_numpy(augment.translate_states(xt_z, offsets_z))
        total, seen, cut_short = 0.0, 0, False
        for start in range(0, len(xt), BATCH):
            batch = order[start : start + BATCH]
            optimiser.zero_grad()
            # J = 1/N_B sum (F(S_i) - C_i)^2   [000 eq. 5]
            loss = loss_fn(model(epoch_inputs[batch]), yt[batch])
            loss.backward()
            optimiser.step()
            total += loss.item() * len(batch)
            seen += len(batch)
            # a large dataset's epoch may outlast the budget: stop within it (then validate)
            if (start // BATCH) % 1000 == 999 and over_budget():
                cut_short = True
                break
        model.eval()
        with torch.no_grad():
            pred = model(xv)
            val_mse = float(loss_fn(pred, yv))
            val_mae = float((pred - yv).abs().mean())
        history.append(
            {"epoch": epoch, "train_mse": total / seen, "val_mse": val_mse, "val_mae": val_mae}
        )
        print(
            f"epoch {epoch:3d}  train MSE {total / seen:.4f}  val MSE {val_mse:.4f}  "
            f"val MAE {val_mae:.4f}" + (f"  ({seen} of {len(xt)} samples)" if cut_short else ""),
            flush=True,
        )
        if val_mae < best_mae:
            best_mae, best_epoch = val_mae, epoch
            best_state = {k: v.clone() for k, v in model.state_dict().items()}
        elif epoch - best_epoch >= args.patience:
            stop_reason = f"early stop: {args.patience} epochs without validation-MAE improvement"
            break
        if cut_short or over_budget():
            stop_reason = f"TIME BUDGET: stopped after {args.max_minutes} min (not converged)"
            if cut_short:
                stop_reason += f"; epoch {epoch} cut short after {seen} of {len(xt)} samples"
            break
    assert best_state is not None
    model.load_state_dict(best_state)
    model.eval()
    with torch.no_grad():
        pred = model(xs)
        test_mse_z = float(loss_fn(pred, ys))
        pred_mps = pred.numpy() * c_std + c_mean
    test_mse = float(np.mean((pred_mps - y_test) ** 2))
    print(
        f"{args.out.stem}: {stop_reason}; best epoch {best_epoch}; test MSE {test_mse:.3e} (m/s)^2, z-scored {test_mse_z:.4f}"
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    example = xs[:1]
    torch.onnx.export(
        model,
        (example,),
        str(args.out),
        input_names=["state"],
        output_names=["command"],
        opset_version=17,
        dynamo=False,
    )
    training = {
        "framework": f"torch {torch.__version__}",
        "layers": layers,
        "hidden": hidden,
        "activation": "relu" if args.arch == "fnn" else "lstm (tanh, sigmoid gates)",
        "optimiser": f"Adam lr {LEARNING_RATE}",
        "batch": BATCH,
        "loss": "MSE on z-scored C",
        "max_epochs": args.epochs,
        "patience_epochs": args.patience,
        "epochs_run": len(history),
        "best_epoch": best_epoch,
        "stopped_by": stop_reason,
        "seed": args.seed,
        "split": "80/10/10 by trial",
        "augmentation": "training trials reflected about the arena's centre lines, "
        "held-out arenas' reflections dropped (training/augment.py)"
        if args.mirror
        else None,
        "translation_m": args.shift_m,
        "trials_train_val_test": [len(train_ids), len(val_ids), len(test_ids)],
        "samples_train_val_test": [len(xt), len(xv), len(xs)],
        "best_val_mae_z": best_mae,
        "test_mse_mps2": test_mse,
        "test_mse_z": test_mse_z,
        "train_mse_by_epoch": [round(h["train_mse"], 6) for h in history],
        "val_mae_by_epoch": [round(h["val_mae"], 6) for h in history],
    }
    norm = {
        "state_mean": [float(v) for v in s_mean],
        "state_std": [float(v) for v in s_std],
        "command_mean": [float(v) for v in c_mean],
        "command_std": [float(v) for v in c_std],
    }
    provenance = _without_seeds(provenance)
    if len(args.dataset) == 1:
        provenance["dataset_file"] = args.dataset[0].name
    name = args.out.stem
    sidecar = make_sidecar(name, args.arch, window, norm, memory=memory)
    write_json_atomic(args.out.with_suffix(".json"), sidecar)
    record = make_provenance(args.out, training, provenance)  # after the export: its SHA-256
    provenance_path(args.out).parent.mkdir(exist_ok=True)
    write_json_atomic(provenance_path(args.out), record)
    write_golden(args.out, sidecar, x_test[:8], torch, model)
    plot_losses(args.out.with_suffix(".loss.png"), name, history, best_epoch)
    print(f"wrote {args.out}, {args.out.with_suffix('.json')}, {provenance_path(args.out)}")
    return 0


def write_golden(out: Path, sidecar: dict, windows: np.ndarray, torch, model) -> None:
    """Raw S windows, and C through onnxruntime and torch: the tests' golden vectors."""
    from osl_lite.policy.runtime import PolicyModel

    policy = PolicyModel.load(out)
    rows = []
    for w in windows:
        state_window = w if sidecar["architecture"] == "lstm" else w[-1:]
        command = policy.command(state_window)
        rows.append({"window": state_window.tolist(), "command": list(command)})
    write_json_atomic(out.with_suffix(".golden.json"), {"model": out.name, "vectors": rows})


def plot_losses(path: Path, name: str, history: list[dict], best_epoch: int) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("loss curve skipped: matplotlib is not installed")
        return
    epochs = [h["epoch"] for h in history]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(epochs, [h["train_mse"] for h in history], label="train MSE")
    ax.plot(epochs, [h["val_mse"] for h in history], label="validation MSE")
    ax.plot(epochs, [h["val_mae"] for h in history], label="validation MAE")
    ax.axvline(best_epoch, color="grey", linestyle=":", label=f"best epoch {best_epoch}")
    ax.set_xlabel("epoch")
    ax.set_ylabel("z-scored loss")
    ax.set_yscale("log")
    ax.set_title(name)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
