"""The detection memory M (perception/memory.py): its rule, its reflections, the contract."""

from __future__ import annotations

import dataclasses
import json
import shutil

import numpy as np
import pytest

from osl_lite.config import ControllerConfig
from osl_lite.controller import Controller
from osl_lite.loop import SimBackend, run_loop
from osl_lite.perception.memory import MEMORY_NAMES, SINCE_CAP_S, DetectionMemory, MemoryParams
from osl_lite.perception.percept import Perception
from osl_lite.planners.learned import PolicyPlanner
from osl_lite.policy.contract import ContractError
from osl_lite.policy.memory import memory_inputs, trial_memory, with_memory
from osl_lite.policy.runtime import PolicyModel, models_dir
from osl_lite.policy.state import STATE_NAMES
from osl_lite.sim.env import OslEnv
from osl_lite.sim.scenarios import get_scenario
from osl_lite.training import augment, demos
from osl_lite.trials import controller_config_for

PARAMS = MemoryParams.from_config(ControllerConfig())
SINCE, DX, DY, UX, UY, SIDE = range(6)


def ramp_trial(ramps: tuple[int, ...], n: int = 120) -> np.ndarray:
    """S at 10 Hz: the robot moves +1 cm/step along x, the air (0.1 k, -0.5) m/s; rho flat
    at 300 counts but for a 60 counts/s rise over the 5 steps from each of `ramps`."""
    states = np.zeros((n, len(STATE_NAMES)), dtype=np.float32)
    col = {name: i for i, name in enumerate(STATE_NAMES)}
    states[:, col["t_s"]] = 0.1 * np.arange(n)
    states[:, col["x_m"]] = 0.01 * np.arange(n)
    states[:, col["y_m"]] = 2.0
    states[:, col["ux_mps"]] = 0.1 * np.arange(n)
    states[:, col["uy_mps"]] = -0.5
    rho = np.full(n, 300.0)
    for start in ramps:
        rho[start:] += np.clip(np.arange(n - start) + 1, 0, 5) * 6.0  # +6 counts a step
    states[:, col["rho_adc"]] = rho
    return states


def record_moth(scenario_id: str, seed: int, start: int, steps: int, path, memory=None) -> tuple:
    """One moth search: (the S the demonstrations' recorder wrote, every step's Percept);
    with `memory`, each Percept is that of a Perception with the detection memory run on
    the same frames beside the moth's (so it carries M)."""
    scenario = get_scenario(scenario_id)
    config = controller_config_for(scenario, {})
    recorder = demos.DemoRecorder(str(path), config.motion)
    percepts = []
    beside = None if memory is None else Perception(config, expert_senses=True, memory=memory)

    class Tee:
        def write(self, decision, step_us):
            if beside is None:
                percepts.append(decision.percept)
            recorder.write(decision, step_us)

        def close(self):
            recorder.close()

    class Moth(Controller):
        def step(self, frame):
            if beside is not None:
                percepts.append(beside.update(frame))
            return super().step(frame)

    backend = SimBackend(OslEnv(scenario), seed=seed, start_index=start)
    run_loop(Moth(config, "moth"), backend, log=Tee(), max_steps=steps)
    states = np.loadtxt(path, delimiter=",", usecols=range(1, 9), dtype=np.float32)
    return states, percepts


def test_memory_holds_the_time_place_wind_and_side_of_the_last_bout():
    states = ramp_trial((20, 70))
    m = trial_memory(states, PARAMS)
    bouts = np.flatnonzero(m[:, SINCE] == 0.0)
    first, second = bouts[bouts < 60], bouts[bouts >= 60]
    # a bout within the rise's 5 steps and the 0.5 s slope window after them
    assert len(first) and len(second) and first.min() > 20 and first.max() <= 30
    # before any bout: the cap, the offset from the first position, no wind, side +1
    before = slice(0, first.min())
    assert np.all(m[before, SINCE] == SINCE_CAP_S) and np.all(m[before, SIDE] == 1.0)
    assert np.allclose(m[before, DX], 0.01 * np.arange(first.min()), atol=1e-6)
    assert np.all(m[before, UX] == 0.0)
    # after the first bout: the time since, the offset from it and the wind there
    last = first.max()
    after = np.arange(last + 1, second.min())
    assert np.allclose(m[after, SINCE], 0.1 * (after - last), atol=1e-5)
    assert np.allclose(m[after, DX], 0.01 * (after - last), atol=1e-5)
    assert np.allclose(m[after, UX], 0.1 * last, atol=1e-6) and np.all(m[after, UY] == -0.5)
    # one rising edge per ramp: the side flips once on each, not on every bout step
    assert np.all(m[first.min() : second.min(), SIDE] == -1.0)
    assert np.all(m[second.min() :, SIDE] == 1.0)


def test_memory_restarts_on_reset_and_runs_step_by_step_as_on_a_trial():
    states = ramp_trial((20,))
    memory = DetectionMemory(PARAMS)
    stepped = np.stack([memory.update(*memory_inputs(s)) for s in states])
    assert np.array_equal(stepped, trial_memory(states, PARAMS))
    memory.reset()
    assert np.array_equal(memory.update(*memory_inputs(states[40])), [SINCE_CAP_S, 0, 0, 0, 0, 1])


def test_the_memory_s_bouts_are_the_moth_s_detection_events(tmp_path):
    """The moth's own d_k (Percept.odour_bout) against the d of M recomputed from the S the
    demonstrations record: the same rule on the same readings (t in float32: a slope within
    rounding of g_th may fall the other way)."""
    config = controller_config_for(get_scenario("trace-table2-v2"), {})
    assert MemoryParams.from_config(config) == PARAMS
    for seed, start in ((0, 0), (1, 1)):
        states, percepts = record_moth("trace-table2-v2", seed, start, 800, tmp_path / "d.csv")
        bouts = np.array([p.odour_bout for p in percepts])
        memory_bouts = trial_memory(states, PARAMS)[:, SINCE] == 0.0
        assert bouts.sum() > 50
        assert np.count_nonzero(memory_bouts != bouts) <= 2


def test_a_reflection_flips_the_memory_s_offsets_winds_and_side_and_a_move_keeps_it():
    extended = with_memory(ramp_trial((20,)), PARAMS)[None]  # (1, n, 14)
    centre = (-0.5, 3.5)
    m0 = extended[..., 8:]
    for axes, sign_x, sign_y, side in (("x", -1, 1, -1), ("y", 1, -1, -1), ("xy", -1, -1, 1)):
        m = augment.mirror_states(extended, axes, centre)[..., 8:]
        assert np.array_equal(m[..., DX], sign_x * m0[..., DX])
        assert np.array_equal(m[..., UX], sign_x * m0[..., UX])
        assert np.array_equal(m[..., DY], sign_y * m0[..., DY])
        assert np.array_equal(m[..., UY], sign_y * m0[..., UY])
        assert np.array_equal(m[..., SIDE], side * m0[..., SIDE])
        assert np.array_equal(m[..., SINCE], m0[..., SINCE])
    moved = augment.translate_states(extended, np.array([[1.2, -0.7]]))
    assert np.array_equal(moved[..., 8:], m0)


def test_the_policy_planner_feeds_the_memory_training_computes(tmp_path):
    """The run-time path (Perception's detection_memory beside StateFunction's S) against
    the training path (the recorded S, then with_memory) for one expert search."""
    from test_policy import RecordingModel

    recorded, percepts = record_moth(
        "trace-table2-v1", 3, 0, 300, tmp_path / "d.csv", memory=PARAMS
    )
    assert all(p.detection_memory is not None for p in percepts)
    planner = PolicyPlanner(RecordingModel(4, memory=PARAMS))  # type: ignore[arg-type]
    for p in percepts:
        planner.update(p)
    fed = np.stack([w[-1] for w in planner.model.windows])
    assert fed.shape == (len(recorded), 14)
    assert np.array_equal(fed, with_memory(recorded, PARAMS))
    assert np.any(fed[:, 8] == 0.0)  # a bout happened: M is not its empty value throughout
    with pytest.raises(ValueError, match="reads M"):  # a Percept without M is refused
        planner.update(dataclasses.replace(percepts[0], detection_memory=None))


# ------------------------------------------------------------------------ the contract
@pytest.fixture()
def model_copy(tmp_path):
    """A copy of fnn-bayes: an FNN of S alone."""
    for suffix in (".onnx", ".json"):
        shutil.copy(models_dir() / f"fnn-bayes{suffix}", tmp_path / f"fnn-bayes{suffix}")
    return tmp_path / "fnn-bayes.onnx"


def _with_m(data: dict) -> None:
    data["state_names"] += list(MEMORY_NAMES)
    data["input"]["shape"] = [1, 14]


@pytest.mark.parametrize(
    ("edit", "says"),
    [
        (_with_m, "memory must be an object with exactly"),
        (
            lambda d: (_with_m(d), d.update(memory={**PARAMS.to_dict(), "period_s": -0.1})),
            "memory.period_s must be a number in [0.01, 1] s, got -0.1",
        ),
        (lambda d: d.update(memory=PARAMS.to_dict()), "a memory object, but state_names has no M"),
        (lambda d: d["state_names"].extend(MEMORY_NAMES[:3]), "state_names is"),
        (
            lambda d: (_with_m(d), d.update(memory=PARAMS.to_dict())),
            "state_mean must be 14 finite numbers",
        ),
    ],
)
def test_a_memory_sidecar_that_differs_is_refused_with_what_differs(model_copy, edit, says):
    sidecar_path = model_copy.with_suffix(".json")
    data = json.loads(sidecar_path.read_text())
    edit(data)
    sidecar_path.write_text(json.dumps(data))
    with pytest.raises(ContractError) as caught:
        PolicyModel.load(model_copy)
    assert says in str(caught.value) and "\n" not in str(caught.value)


@pytest.mark.parametrize(
    ("edit", "says"),
    [
        (lambda d: d.pop("memory"), "memory must be an object with exactly"),
        (lambda d: d["memory"].pop("since_cap_s"), "memory must be an object with exactly"),
        (lambda d: d.update(state_names=list(STATE_NAMES)), "a memory object, but state_names"),
    ],
)
def test_the_shipped_fnn_moth_reads_m_and_its_sidecar_must_say_how(tmp_path, edit, says):
    for suffix in (".onnx", ".json"):
        shutil.copy(models_dir() / f"fnn-moth{suffix}", tmp_path / f"fnn-moth{suffix}")
    model = PolicyModel.load(tmp_path / "fnn-moth.onnx")
    assert model.state_size == 14 and model.memory == PARAMS
    sidecar_path = tmp_path / "fnn-moth.json"
    data = json.loads(sidecar_path.read_text())
    edit(data)
    sidecar_path.write_text(json.dumps(data))
    with pytest.raises(ContractError, match=None) as caught:
        PolicyModel.load(tmp_path / "fnn-moth.onnx")
    assert says in str(caught.value)
