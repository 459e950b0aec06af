"""tools/input_reliance.py: permutation importance finds the input a network follows."""

from __future__ import annotations

import math

import numpy as np

from osl_lite.policy.state import STATE_NAMES


class HeadingCopier:
    """A stand-in network that heads where the robot was heading: C along v."""

    window_length = 4
    memory = None

    def __init__(self) -> None:
        self.sidecar = {"state_names": list(STATE_NAMES)}

    def command(self, window: np.ndarray) -> tuple[float, float]:
        vx, vy = window[-1, STATE_NAMES.index("vx_mps")], window[-1, STATE_NAMES.index("vy_mps")]
        return (0.15 * math.cos(math.atan2(vy, vx)), 0.15 * math.sin(math.atan2(vy, vx)))


def _dataset(seed: int = 0, trials: int = 6, steps: int = 40) -> dict:
    rng = np.random.default_rng(seed)
    n = trials * steps
    states = rng.standard_normal((n, len(STATE_NAMES))).astype(np.float32)
    vx, vy = STATE_NAMES.index("vx_mps"), STATE_NAMES.index("vy_mps")
    heading = np.arctan2(states[:, vy], states[:, vx])
    commands = (0.15 * np.stack([np.cos(heading), np.sin(heading)], axis=1)).astype(np.float32)
    commands[::9] = np.nan  # steps without a C are not scored
    trial_index = np.repeat(np.arange(trials, dtype=np.int32), steps)
    return {"states": states, "commands": commands, "trial_index": trial_index}


def test_shuffling_moves_only_the_columns_named_and_keeps_their_values(load_tool):
    tool = load_tool("input_reliance")
    arrays = _dataset()
    out = tool.shuffled(arrays["states"], list(STATE_NAMES), ("ux_mps", "uy_mps"), seed=1)
    u = [STATE_NAMES.index("ux_mps"), STATE_NAMES.index("uy_mps")]
    rest = [i for i in range(len(STATE_NAMES)) if i not in u]
    assert np.array_equal(out[:, rest], arrays["states"][:, rest])
    assert not np.array_equal(out[:, u], arrays["states"][:, u])
    assert sorted(map(tuple, out[:, u])) == sorted(map(tuple, arrays["states"][:, u]))
    assert out is not arrays["states"]  # the dataset itself is left as it was


def test_the_input_a_network_follows_is_the_one_whose_shuffling_hurts(load_tool):
    tool = load_tool("input_reliance")
    result = tool.reliance(HeadingCopier(), _dataset(), seed=2)
    assert list(result) == ["as is", *tool.INPUTS]
    assert result["as is"][0] < 1e-3 and result["as is"][1] == 0.0  # it matches the labels
    for name in ("t", "u", "rho", "x, y"):  # inputs it does not read change nothing
        assert result[name] == result["as is"]
    median, share = result["v"]
    assert 60.0 < median < 120.0 and 0.4 < share < 0.8  # a random heading: 90 deg, 2/3 off


def test_a_missing_model_is_one_line_and_status_2(load_tool, tmp_path, capsys):
    tool = load_tool("input_reliance")
    status = tool.main(
        ["--model", str(tmp_path / "none.onnx"), "--dataset", str(tmp_path / "d.npz")]
    )
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and "none.onnx" in err
    assert tool.main(["--model", "m.onnx", "--dataset", "d.npz", "--step", "0"]) == 2


class SideFollower(HeadingCopier):
    """A stand-in that reads the detection memory: heads +x on side +1, -x on side -1."""

    def __init__(self) -> None:
        from osl_lite.config import ControllerConfig
        from osl_lite.perception.memory import MEMORY_NAMES, MemoryParams

        self.memory = MemoryParams.from_config(ControllerConfig())
        self.sidecar = {"state_names": list(STATE_NAMES + MEMORY_NAMES)}

    def command(self, window: np.ndarray) -> tuple[float, float]:
        return (0.15 * float(window[-1, -1]), 0.0)


def test_a_memory_model_reads_m_built_from_each_trial_and_its_shuffles_count(load_tool):
    tool = load_tool("input_reliance")
    arrays = _dataset(steps=60)
    rho = STATE_NAMES.index("rho_adc")
    arrays["states"][:, STATE_NAMES.index("t_s")] = np.tile(0.1 * np.arange(60), 6)
    # a 60 counts/s rise from step 30 of every other trial: those trials turn to side -1
    ramp = 300.0 + np.clip(np.arange(60) - 29, 0, 5) * 6.0
    arrays["states"][:, rho] = np.concatenate(
        [ramp if k % 2 else np.full(60, 300.0) for k in range(6)]
    )
    model = SideFollower()
    inputs = tool.model_states(model, arrays)
    side = inputs[:, -1].reshape(6, 60)
    assert np.all(side[0::2] == 1.0) and np.all(side[1::2, :30] == 1.0)
    assert np.all(side[1::2, 40:] == -1.0)  # M restarts with each trial
    labels = np.stack([0.15 * side.ravel(), np.zeros(360)], axis=1).astype(np.float32)
    arrays["commands"] = labels
    result = tool.reliance(model, arrays, seed=3)
    assert list(result) == ["as is", *tool.INPUTS, *tool.MEMORY_INPUTS]
    assert result["as is"] == (0.0, 0.0) and result["LDP offset"] == result["as is"]
    assert result["side"][1] > 0.1  # shuffled sides send some steps the wrong way
