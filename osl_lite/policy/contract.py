"""A policy model's contract: the JSON sidecar beside each ONNX file, and the load check.

`models_onnx/NAME.onnx` comes with `models_onnx/NAME.json`:

| key             | what                                                              |
|-----------------|-------------------------------------------------------------------|
| format          | SIDECAR_FORMAT                                                    |
| name            | the method it drives (fnn-moth, ...)                              |
| architecture    | "fnn" or "lstm"                                                   |
| window_length   | states per input: 1 (FNN), k (LSTM; policy/window.py)             |
| input           | {name, shape, dtype}: shape [1, n] (FNN) or [1, k, n] (LSTM), n   |
|                 | the number of state_names (8, or 14 with M)                       |
| output          | {name, shape, dtype}: shape [1, 2]                                |
| state_names     | S, in order (policy/state.py STATE_NAMES), with t_definition; or  |
|                 | S then the detection memory M (perception/memory.py MEMORY_NAMES) |
| memory          | with M only: the bout rule M is computed with (MemoryParams)      |
| command_names   | C, in order, and output_meaning                                   |
| normalisation   | state_mean, state_std (8 each), command_mean, command_std (2 each)|
|                 | (n each with M) the network reads (S - mean) / std and writes     |
|                 | (C - mean) / std                                                  |

How the network was trained and on what are not in the sidecar: they stay in the
repository, in models_onnx/provenance/NAME.json (osl_lite/policy/provenance.py), which the
robot's install does not carry.

`check_contract` refuses, with one line saying what differs, a sidecar that does not
match this package's S and C or is malformed, and an ONNX file whose inputs, outputs,
shapes or dtype differ from its sidecar, that holds a random-number op, a non-standard op
domain or a model-local function (the ONNX layer, osl_lite/onnx/, reads the file, caps
its size and applies the policy's refusal rules). Every number of the sidecar is bounded
as a config value is (NORMALISATION_BOUNDS, MemoryParams.from_dict): a state_std of
1e-300 would turn the network's input into inf and the robot into a statue.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from osl_lite.inputs import SIDECAR_MAX_BYTES, InputError, read_json
from osl_lite.perception.memory import MEMORY_NAMES, MemoryParams
from osl_lite.policy.state import (
    COMMAND_NAMES,
    COMMAND_SIZE,
    STATE_NAMES,
    T_DEFINITION,
)

SIDECAR_FORMAT = "osl-lite-policy/1"
ARCHITECTURES = ("fnn", "lstm")
# |value| bounds of the normalisation (the shipped models' are 1e-3 .. 1e2): a std below
# its least turns an input into inf, one above its most zeroes it
NORMALISATION_BOUNDS: dict[str, tuple[float, float]] = {
    "mean": (0.0, 1e6),  # |mean| at most
    "std": (1e-6, 1e6),  # std in this range
}
OUTPUT_MEANING = (
    "C = (v_c cos psi_c, v_c sin psi_c) [m/s, world frame]: the policy's row heads for "
    "psi_c = atan2(C_y, C_x) (policy/state.py)"
)
# the two inputs a model may read: 000's S, or S and the detection memory M
STATE_LAYOUTS: tuple[tuple[str, ...], ...] = (STATE_NAMES, STATE_NAMES + MEMORY_NAMES)


class ContractError(ValueError):
    """A model or sidecar that breaks the contract; the message says what differs."""


def make_sidecar(
    name: str,
    architecture: str,
    window_length: int,
    normalisation: dict[str, list[float]],
    input_name: str = "state",
    output_name: str = "command",
    memory: MemoryParams | None = None,
) -> dict[str, Any]:
    """The sidecar of a model, as `check_contract` expects it; `memory` for a model that
    reads S and M."""
    names = STATE_NAMES if memory is None else STATE_NAMES + MEMORY_NAMES
    width = len(names)
    input_shape = [1, width] if architecture == "fnn" else [1, window_length, width]
    sidecar = {
        "format": SIDECAR_FORMAT,
        "name": name,
        "architecture": architecture,
        "window_length": window_length,
        "input": {"name": input_name, "shape": input_shape, "dtype": "float32"},
        "output": {"name": output_name, "shape": [1, COMMAND_SIZE], "dtype": "float32"},
        "state_names": list(names),
        "t_definition": T_DEFINITION,
        "command_names": list(COMMAND_NAMES),
        "output_meaning": OUTPUT_MEANING,
        "normalisation": normalisation,
    }
    if memory is not None:
        sidecar["memory"] = memory.to_dict()
    return sidecar


def read_sidecar(path: Path) -> dict[str, Any]:
    """The sidecar JSON; ContractError if it is missing, not a regular file, over
    SIDECAR_MAX_BYTES or not JSON."""
    if not path.exists() and not path.is_symlink():
        raise ContractError(f"{path}: no sidecar (every model needs its NAME.json)")
    try:
        data = read_json(path, "sidecar", SIDECAR_MAX_BYTES)
    except InputError as exc:
        raise ContractError(str(exc)) from None
    if not isinstance(data, dict):
        raise ContractError(f"{path}: the sidecar must be a JSON object")
    return data


def _expect(path: Path, what: str, found: Any, expected: Any) -> None:
    if found != expected:
        raise ContractError(f"{path}: {what} is {found!r}, expected {expected!r}")


def check_sidecar(path: Path, sidecar: dict[str, Any]) -> None:
    """The sidecar matches this package's S and C and is complete; else ContractError."""
    _expect(path, "format", sidecar.get("format"), SIDECAR_FORMAT)
    architecture = sidecar.get("architecture")
    if architecture not in ARCHITECTURES:
        raise ContractError(
            f"{path}: architecture is {architecture!r}, expected one of {ARCHITECTURES}"
        )
    window = sidecar.get("window_length")
    if architecture == "fnn":
        _expect(path, "window_length of an FNN", window, 1)
    elif not isinstance(window, int) or isinstance(window, bool) or not 1 <= window <= 64:
        raise ContractError(f"{path}: window_length is {window!r}, expected an integer in 1..64")
    names = sidecar.get("state_names")
    layouts = [list(layout) for layout in STATE_LAYOUTS]
    if names not in layouts:
        raise ContractError(f"{path}: state_names is {names!r}, expected one of {layouts}")
    state_size = len(names)
    if state_size > len(STATE_NAMES):
        memory_params(path, sidecar)  # M needs the rule it was computed with
    elif "memory" in sidecar:
        raise ContractError(f"{path}: a memory object, but state_names has no M")
    _expect(path, "t_definition", sidecar.get("t_definition"), T_DEFINITION)
    _expect(path, "command_names", sidecar.get("command_names"), list(COMMAND_NAMES))
    shape = [1, state_size] if architecture == "fnn" else [1, window, state_size]
    for key, expected_shape in (("input", shape), ("output", [1, COMMAND_SIZE])):
        tensor = sidecar.get(key)
        if not isinstance(tensor, dict) or not isinstance(tensor.get("name"), str):
            raise ContractError(f"{path}: {key} must be an object with a name, shape and dtype")
        _expect(path, f"{key} shape", tensor.get("shape"), expected_shape)
        _expect(path, f"{key} dtype", tensor.get("dtype"), "float32")
    norm = sidecar.get("normalisation")
    if not isinstance(norm, dict):
        raise ContractError(f"{path}: normalisation must be an object")
    for key, size in (
        ("state_mean", state_size),
        ("state_std", state_size),
        ("command_mean", COMMAND_SIZE),
        ("command_std", COMMAND_SIZE),
    ):
        values = norm.get(key)
        if (
            not isinstance(values, list)
            or len(values) != size
            or not all(
                isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                for v in values
            )
        ):
            raise ContractError(
                f"{path}: normalisation.{key} must be {size} finite numbers, got {values!r}"
            )
        kind = key.rsplit("_", 1)[1]
        lo, hi = NORMALISATION_BOUNDS[kind]
        if kind == "std" and not all(lo <= v <= hi for v in values):
            raise ContractError(
                f"{path}: normalisation.{key} must be in [{lo:g}, {hi:g}], got {values}"
            )
        if kind == "mean" and not all(abs(v) <= hi for v in values):
            raise ContractError(
                f"{path}: normalisation.{key} must be in [-{hi:g}, {hi:g}], got {values}"
            )


def memory_params(path: Path, sidecar: dict[str, Any]) -> MemoryParams | None:
    """The sidecar's MemoryParams (None for a model of S alone); ContractError if malformed."""
    if len(sidecar.get("state_names", ())) == len(STATE_NAMES):
        return None
    try:
        return MemoryParams.from_dict(sidecar.get("memory"))
    except ValueError as exc:
        raise ContractError(f"{path}: {exc}") from None


def check_session(path: Path, session: Any, sidecar: dict[str, Any]) -> None:
    """The onnxruntime session's one input and one output are the sidecar's; else
    ContractError (a symbolic batch dimension is accepted, run with batch 1)."""
    for key, tensors in (("input", session.get_inputs()), ("output", session.get_outputs())):
        expected = sidecar[key]
        names = [t.name for t in tensors]
        if names != [expected["name"]]:
            raise ContractError(
                f"{path}: the model's {key}s are {names}, the sidecar's {[expected['name']]}"
            )
        tensor = tensors[0]
        _expect(path, f"the model's {key} type", tensor.type, "tensor(float)")
        shape = [1 if i == 0 and not isinstance(d, int) else d for i, d in enumerate(tensor.shape)]
        _expect(path, f"the model's {key} shape", shape, expected["shape"])
