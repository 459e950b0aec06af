"""000's learned policies: S and C, the window, the ONNX contract, the shipped models."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from osl_lite.config import ControllerConfig
from osl_lite.controller import Controller
from osl_lite.loop import SimBackend, run_loop
from osl_lite.methods import method_rows
from osl_lite.perception.memory import MEMORY_NAMES
from osl_lite.perception.percept import Percept
from osl_lite.planners.learned import PolicyPlanner
from osl_lite.policy.contract import ContractError
from osl_lite.policy.provenance import read_provenance
from osl_lite.policy.runtime import PolicyModel, models_dir
from osl_lite.policy.state import STATE_NAMES, StateFunction
from osl_lite.policy.window import StateWindow, trial_windows
from osl_lite.sim.env import OslEnv
from osl_lite.sim.scenarios import get_scenario
from osl_lite.training import demos
from osl_lite.training.numpy_forward import NumpyPolicy
from osl_lite.trials import controller_config_for
from osl_lite.types import Pose

MODELS = ("fnn-moth", "lstm-moth", "fnn-bayes", "lstm-bayes")
ROOT = Path(__file__).resolve().parent.parent
S_ONLY = "fnn-bayes"  # a shipped FNN that reads S alone (fnn-moth reads S and M)


def percept(t_s: float, x: float, y: float, yaw: float, air=None, adc: int = 400) -> Percept:
    from osl_lite.perception.lidar import NO_RETURNS

    return Percept(
        t_s=t_s,
        pose=Pose(x, y, yaw),
        at_source=False,
        obstacle_near=False,
        plume_visible=False,
        odour_detected=False,
        downwind_rad=None,
        wind_speed_mps=0.0,
        wind_new=False,
        mq3_adc=adc,
        threshold_adc=0.0,
        odour_hit=False,
        beams_m=NO_RETURNS,
        plume_box=None,
        plume_age_s=float("inf"),
        obstacle_threshold_m=0.3,
        turn_beams_m=NO_RETURNS,
        air_velocity_xy_mps=air,
    )


# ------------------------------------------------------------------------- S and window
def test_state_is_the_paper_s_with_running_time_and_signed_speed():
    f = StateFunction()
    s0 = f.update(percept(12.0, 1.0, 2.0, 0.0))
    assert s0.tolist() == [0.0, 0.0, 0.0, 400.0, 1.0, 2.0, 0.0, 0.0]  # t = 0, no air yet
    # 0.1 s later, 0.01 m backwards along a heading of 90 deg: v = -0.1 m/s
    s1 = f.update(percept(12.1, 1.0, 1.99, np.pi / 2, air=(0.3, -0.4), adc=512))
    assert s1[0] == pytest.approx(0.1)
    assert s1[1:4].tolist() == pytest.approx([0.3, -0.4, 512.0])
    assert s1[6] == pytest.approx(0.0, abs=1e-7) and s1[7] == pytest.approx(-0.1, rel=1e-4)
    f.reset()
    assert f.update(percept(30.0, 0.0, 0.0, 0.0))[0] == 0.0
    assert len(STATE_NAMES) == 8


def test_window_pads_with_the_first_state_then_slides_and_resets():
    states = np.arange(6 * 8, dtype=np.float32).reshape(6, 8)
    window = StateWindow(4)
    seen = [window.push(s).copy() for s in states]
    assert np.array_equal(np.stack(seen), trial_windows(states, 4))
    assert np.array_equal(seen[0], np.stack([states[0]] * 4))
    assert np.array_equal(seen[1], np.stack([states[0]] * 3 + [states[1]]))
    assert np.array_equal(seen[5], states[2:6])
    window.reset()
    assert np.array_equal(window.push(states[5]), np.stack([states[5]] * 4))


class RecordingModel:
    """A PolicyModel stand-in that keeps the windows it is given and steers straight."""

    def __init__(self, window_length: int, memory=None) -> None:
        self.window_length = window_length
        self.memory = memory
        self.state_size = 8 if memory is None else 14
        self.windows: list[np.ndarray] = []

    def command(self, window):
        self.windows.append(window.copy())
        return (0.15, 0.0)


def test_the_policy_sees_the_states_the_demonstrations_record(tmp_path):
    """One expert search recorded by the demonstrations' recorder; the same percepts fed
    through the policy's planner: the S rows are the same numbers."""
    scenario = get_scenario("trace-table2-v1")
    config = controller_config_for(scenario, {})
    log_path = tmp_path / "demo.csv"
    recorder = demos.DemoRecorder(str(log_path), config.motion)
    percepts: list[Percept] = []

    class Tee:
        def write(self, decision, step_us):
            percepts.append(decision.percept)
            recorder.write(decision, step_us)

        def close(self):
            recorder.close()

    backend = SimBackend(OslEnv(scenario), seed=3, start_index=0)
    run_loop(Controller(config, "moth"), backend, log=Tee(), max_steps=60)
    recorded = np.loadtxt(log_path, delimiter=",", usecols=range(1, 9), dtype=np.float32)
    planner = PolicyPlanner(RecordingModel(4))  # type: ignore[arg-type]
    for p in percepts:
        planner.update(p)
    fed = np.stack([w[-1] for w in planner.model.windows])
    assert len(recorded) == len(percepts) == 61
    assert np.array_equal(fed, recorded)


def test_demos_record_a_dataset_with_provenance(tmp_path):
    out = tmp_path / "moth.npz"
    provenance = demos.record("moth", 3, out, base_seed=5, workers=1)
    arrays, loaded = demos.load(out)
    assert loaded == provenance
    assert provenance["expert"] == "moth" and provenance["scenarios"] == list(demos.TRAIN_SCENARIOS)
    assert [s["seed"] for s in provenance["trial_seeds"]] == [5, 5, 5]
    assert set(provenance["plume_model"]) == set(demos.TRAIN_SCENARIOS)
    assert provenance["package_version"] and "git_commit" in provenance
    n = len(arrays["states"])
    assert arrays["commands"].shape == (n, 2) and set(np.unique(arrays["trial_index"])) == {0, 1, 2}
    has_c = np.isfinite(arrays["commands"]).all(axis=1)
    # C where a trace row chose, none where declare (1) or clear-path (11) did
    assert not has_c[np.isin(arrays["behaviour_ids"], (1, 11))].any()
    assert has_c[~np.isin(arrays["behaviour_ids"], (1, 11))].all()
    assert np.allclose(np.hypot(*arrays["commands"][has_c].T), 0.15, atol=1e-6)


# ------------------------------------------------------------------ the shipped models
@pytest.mark.parametrize("name", MODELS)
def test_golden_vectors_of_each_shipped_model(name):
    model = PolicyModel.load(models_dir() / f"{name}.onnx")
    golden = json.loads((models_dir() / f"{name}.golden.json").read_text())
    assert len(golden["vectors"]) >= 4
    for row in golden["vectors"]:
        command = model.command(np.asarray(row["window"], dtype=np.float32))
        assert command == pytest.approx(row["command"], abs=1e-5)


@pytest.mark.parametrize("name", MODELS)
def test_the_numpy_forward_pass_is_the_onnx_network(name):
    path = models_dir() / f"{name}.onnx"
    model = PolicyModel.load(path)
    shape = tuple(model.sidecar["input"]["shape"])
    z = np.random.default_rng(1).standard_normal((5, *shape)).astype(np.float32)
    for row in z:
        (ort,) = model.session.run(None, {"state": row})
        assert np.abs(NumpyPolicy(path).forward(row) - ort[0]).max() < 1e-5


@pytest.mark.parametrize("name", MODELS)
def test_onnx_agrees_with_torch_to_1e_5(name, load_tool):
    torch = pytest.importorskip("torch")
    train = load_tool("train_policy")
    path = models_dir() / f"{name}.onnx"
    model = PolicyModel.load(path)
    training = read_provenance(path)["training"]
    net = train.build_model(
        torch,
        model.sidecar["architecture"],
        training["layers"],
        training["hidden"],
        model.state_size,
    )
    numpy_policy = NumpyPolicy(path)
    with torch.no_grad():  # the ONNX weights into torch's layout (gates i,o,f,c -> i,f,g,o)
        if model.sidecar["architecture"] == "fnn":
            linears = [m for m in net.net if isinstance(m, torch.nn.Linear)]
        else:
            linears = [net.head]
            for layer, (w_t, r_t, bias) in enumerate(numpy_policy.lstm):
                h = r_t.shape[0]
                order = np.r_[0:h, 2 * h : 3 * h, 3 * h : 4 * h, h : 2 * h]
                getattr(net.lstm, f"weight_ih_l{layer}").copy_(torch.from_numpy(w_t.T[order]))
                getattr(net.lstm, f"weight_hh_l{layer}").copy_(torch.from_numpy(r_t.T[order]))
                getattr(net.lstm, f"bias_ih_l{layer}").copy_(torch.from_numpy(bias[order]))
                getattr(net.lstm, f"bias_hh_l{layer}").zero_()
        for linear, (w_t, bias) in zip(linears, numpy_policy.dense, strict=True):
            linear.weight.copy_(torch.from_numpy(w_t.T))
            linear.bias.copy_(torch.from_numpy(bias))
        shape = tuple(model.sidecar["input"]["shape"])
        z = np.random.default_rng(2).standard_normal((5, *shape)).astype(np.float32)
        for row in z:
            (ort,) = model.session.run(None, {"state": row})
            assert np.abs(net(torch.from_numpy(row)).numpy() - ort).max() < 1e-5


def test_a_tiny_seeded_training_run_lowers_its_loss(tmp_path, load_tool):
    pytest.importorskip("torch")
    train = load_tool("train_policy")
    dataset = tmp_path / "moth.npz"
    demos.record("moth", 10, dataset, workers=1)
    out = tmp_path / "fnn-tiny.onnx"
    argv = ["--dataset", str(dataset), "--arch", "fnn", "--out", str(out), "--epochs", "4"]
    assert train.main([*argv, "--hidden", "16", "--layers", "2"]) == 0
    training = read_provenance(out)["training"]
    losses = training["train_mse_by_epoch"]
    assert len(losses) == 4 and losses[-1] < losses[0]
    PolicyModel.load(out)  # what it exported passes the contract
    # --mirror: the training trials again, reflected (train-c's x reflection dropped)
    mirrored = tmp_path / "fnn-mirrored.onnx"
    argv = ["--dataset", str(dataset), "--arch", "fnn", "--out", str(mirrored), "--epochs", "1"]
    assert train.main([*argv, "--hidden", "16", "--layers", "2", "--mirror"]) == 0
    with_mirrors = read_provenance(mirrored)["training"]
    plain, more = training["samples_train_val_test"], with_mirrors["samples_train_val_test"]
    assert more[1:] == plain[1:]  # validation and test are not reflected
    assert 3 * plain[0] < more[0] < 4 * plain[0] and with_mirrors["augmentation"]
    # --shift-m: the same samples, moved each epoch; the sidecar says by how much
    shifted = tmp_path / "fnn-shifted.onnx"
    argv = ["--dataset", str(dataset), "--arch", "fnn", "--out", str(shifted), "--epochs", "2"]
    assert train.main([*argv, "--hidden", "16", "--layers", "2", "--shift-m", "1.5"]) == 0
    with_shift = read_provenance(shifted)["training"]
    assert with_shift["translation_m"] == 1.5
    assert with_shift["samples_train_val_test"] == plain
    assert with_shift["train_mse_by_epoch"] != training["train_mse_by_epoch"][:2]
    # --memory: S and M in, the rule of M in the sidecar, and the model drives a planner
    remembering = tmp_path / "fnn-memory.onnx"
    argv = ["--dataset", str(dataset), "--arch", "fnn", "--out", str(remembering)]
    assert train.main([*argv, "--epochs", "1", "--hidden", "16", "--layers", "2", "--memory"]) == 0
    model = PolicyModel.load(remembering)
    assert model.sidecar["input"]["shape"] == [1, 14] and model.memory is not None
    assert model.sidecar["state_names"][8:] == list(MEMORY_NAMES)
    planner = PolicyPlanner(model)
    plan = planner.update(percept(0.0, 0.0, 4.0, 0.0, air=(0.0, -0.5)))
    assert plan.policy_command_xy_mps is not None and planner.window.filled == 1


# ------------------------------------------------------------------------ the contract
@pytest.fixture()
def model_copy(tmp_path):
    for suffix in (".onnx", ".json"):
        shutil.copy(models_dir() / f"{S_ONLY}{suffix}", tmp_path / f"{S_ONLY}{suffix}")
    return tmp_path / f"{S_ONLY}.onnx"


def _edit_sidecar(path: Path, edit) -> None:
    sidecar_path = path.with_suffix(".json")
    data = json.loads(sidecar_path.read_text())
    edit(data)
    sidecar_path.write_text(json.dumps(data))


@pytest.mark.parametrize(
    ("edit", "says"),
    [
        (lambda d: d.update(format="other/9"), "format is 'other/9'"),
        (lambda d: d.update(architecture="cnn"), "architecture is 'cnn'"),
        (lambda d: d.update(window_length=4), "window_length of an FNN is 4"),
        (lambda d: d["state_names"].reverse(), "state_names is"),
        (lambda d: d.update(t_definition="wall clock"), "t_definition is 'wall clock'"),
        (lambda d: d["command_names"].pop(), "command_names is"),
        (lambda d: d["input"].update(shape=[1, 9]), "input shape is [1, 9]"),
        (lambda d: d["output"].update(dtype="float64"), "output dtype is 'float64'"),
        (lambda d: d["normalisation"]["state_std"].pop(), "state_std must be 8 finite"),
        (
            lambda d: d["normalisation"]["command_std"].__setitem__(0, 0.0),
            "must be in [1e-06, 1e+06]",
        ),
        (
            lambda d: d["input"].update(name="obs"),
            "the model's inputs are ['state'], the sidecar's ['obs']",
        ),
    ],
)
def test_a_sidecar_that_differs_is_refused_with_what_differs(model_copy, edit, says):
    _edit_sidecar(model_copy, edit)
    with pytest.raises(ContractError, match=None) as caught:
        PolicyModel.load(model_copy)
    message = str(caught.value)
    assert says in message and "\n" not in message


def test_a_missing_sidecar_or_model_is_refused(model_copy):
    with pytest.raises(ContractError, match="no such model file"):
        PolicyModel.load(model_copy.with_name("nothing.onnx"))
    model_copy.with_suffix(".json").unlink()
    with pytest.raises(ContractError, match="no sidecar"):
        PolicyModel.load(model_copy)


def _bad_model(tmp_path: Path, name: str, nodes, opset_domains=(("", 17),), shape=(1, 8)):
    onnx = pytest.importorskip("onnx")
    from onnx import TensorProto, helper

    graph = helper.make_graph(
        nodes,
        "bad",
        [helper.make_tensor_value_info("state", TensorProto.FLOAT, list(shape))],
        [helper.make_tensor_value_info("command", TensorProto.FLOAT, [1, 2])],
    )
    opsets = [helper.make_opsetid(domain, version) for domain, version in opset_domains]
    model = helper.make_model(graph, opset_imports=opsets)
    path = tmp_path / f"{name}.onnx"
    onnx.save(model, str(path))
    shutil.copy(models_dir() / f"{S_ONLY}.json", path.with_suffix(".json"))
    return path


def _slice_to_two(helper, source="state"):
    from onnx import TensorProto

    return [
        helper.make_node(
            "Constant", [], ["starts"], value=helper.make_tensor("s", TensorProto.INT64, [1], [0])
        ),
        helper.make_node(
            "Constant", [], ["ends"], value=helper.make_tensor("e", TensorProto.INT64, [1], [2])
        ),
        helper.make_node(
            "Constant", [], ["axes"], value=helper.make_tensor("a", TensorProto.INT64, [1], [1])
        ),
        helper.make_node("Slice", [source, "starts", "ends", "axes"], ["command"]),
    ]


def test_a_model_with_a_random_op_is_refused(tmp_path):
    pytest.importorskip("onnx")
    from onnx import helper

    nodes = [
        helper.make_node("RandomNormalLike", ["state"], ["noise"]),
        *_slice_to_two(helper, "noise"),
    ]
    path = _bad_model(tmp_path, "random", nodes)
    with pytest.raises(ContractError, match="random-number op 'RandomNormalLike'"):
        PolicyModel.load(path)


def test_a_model_with_a_non_standard_domain_is_refused(tmp_path):
    pytest.importorskip("onnx")
    from onnx import helper

    nodes = [helper.make_node("EfficientNMS_TRT", ["state"], ["command"], domain="TRT")]
    path = _bad_model(tmp_path, "trt", nodes, opset_domains=(("", 17), ("TRT", 1)))
    with pytest.raises(ContractError, match="TensorRT plugin"):
        PolicyModel.load(path)


def test_a_random_op_inside_a_subgraph_is_found(tmp_path):
    pytest.importorskip("onnx")
    from onnx import TensorProto, helper

    inner = helper.make_graph(
        [helper.make_node("RandomUniform", [], ["r"], shape=[1, 2])],
        "branch",
        [],
        [helper.make_tensor_value_info("r", TensorProto.FLOAT, [1, 2])],
    )
    nodes = [
        helper.make_node(
            "Constant", [], ["flag"], value=helper.make_tensor("f", TensorProto.BOOL, [], [True])
        ),
        helper.make_node("If", ["flag"], ["command"], then_branch=inner, else_branch=inner),
    ]
    path = _bad_model(tmp_path, "nested", nodes)
    with pytest.raises(ContractError, match="RandomUniform"):
        PolicyModel.load(path)


def test_a_model_whose_shape_differs_from_its_sidecar_is_refused(tmp_path):
    pytest.importorskip("onnx")
    from onnx import helper

    path = _bad_model(tmp_path, "wide", _slice_to_two(helper), shape=(1, 9))
    with pytest.raises(
        ContractError, match=r"the model's input shape is \[1, 9\], expected \[1, 8\]"
    ):
        PolicyModel.load(path)


def test_a_file_that_is_not_onnx_is_refused(model_copy):
    model_copy.write_bytes(b"\xff\xff\xff\xff not a model")
    with pytest.raises(ContractError, match="not an ONNX model"):
        PolicyModel.load(model_copy)


def test_the_op_reader_lists_what_onnx_lists():
    onnx = pytest.importorskip("onnx")
    from osl_lite.onnx.wire import read_model

    for name in MODELS:
        path = models_dir() / f"{name}.onnx"
        proto = onnx.load(str(path))
        ops = read_model(path.read_bytes())
        assert ops.nodes == tuple((n.domain, n.op_type) for n in proto.graph.node)


# ------------------------------------------------------------------- the methods' rows
def test_the_learned_methods_are_rows_under_declare_and_clear_path():
    for name in MODELS:
        assert [row.name for row in method_rows(name)] == ["declare", "clear-path", "imitate"]


def test_a_learned_method_searches_and_its_window_resets_with_the_controller():
    scenario = get_scenario("trace-table2-v1")
    config = controller_config_for(scenario, {})
    controller = Controller(config, "lstm-moth")
    backend = SimBackend(OslEnv(scenario), seed=0, start_index=0)
    report = run_loop(controller, backend, max_steps=30)
    planner = controller._planner
    assert isinstance(planner, PolicyPlanner) and planner.window.filled == 4
    assert report.behaviour_steps.get("imitate", 0) > 0
    controller.reset()
    assert planner.window.filled == 0


def test_a_learned_method_runs_against_the_emulator(tmp_path):
    """run_robot as `osl-lite run --method fnn-moth` calls it: the method by name."""
    from emulator_harness import CONFIG, NEAR_SOURCE, SCENARIO, running_emulator

    from osl_lite.hw.robot_run import run_robot
    from osl_lite.hw.task import SearchTask

    with running_emulator() as emulator:
        opencr_path, sensors_path = emulator.paths
        summary = run_robot(
            opencr_path,
            sensors_path,
            SearchTask.from_scenario(SCENARIO),
            "fnn-moth",
            CONFIG,
            NEAR_SOURCE,
            tmp_path / "run",
            time_limit_s=3.0,
            clock=emulator.clock,
        )
    assert summary.steps >= 20 and summary.motors_stopped
    rows = (tmp_path / "run" / "latest" / "steps.csv").read_text().splitlines()
    behaviour = rows[0].split(",").index("behaviour")
    chosen = [r.split(",")[behaviour] for r in rows[1:]]
    assert set(chosen) <= {"imitate", "clear-path", "declare"} and "imitate" in chosen


def test_a_missing_model_is_one_line_when_the_controller_is_built(monkeypatch, tmp_path):
    monkeypatch.setenv("OSL_LITE_MODELS_DIR", str(tmp_path))
    with pytest.raises(ContractError, match="fnn-moth.onnx: no such model file"):
        Controller(ControllerConfig(), "fnn-moth")


def test_a_missing_model_is_one_line_on_the_command_line(monkeypatch, tmp_path, capsys):
    from osl_lite.cli import main

    monkeypatch.setenv("OSL_LITE_MODELS_DIR", str(tmp_path))
    argv = ["sim", "--scenario", "trace-table2-v1", "--method", "fnn-moth", "--out", str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "fnn-moth.onnx: no such model file" in err


def test_osl_lite_demos_writes_the_dataset_and_refuses_too_few_trials(tmp_path, capsys):
    from osl_lite.cli import main

    out = tmp_path / "bayes.npz"
    argv = ["demos", "--expert", "bayes", "--out", str(out), "--workers", "1", "--quiet"]
    assert main([*argv, "--trials", "3"]) == 0
    arrays, provenance = demos.load(out)
    assert provenance["expert"] == "bayes" and provenance["trials"] == 3
    assert len(arrays["trial_outcome"]) == 3
    assert main([*argv, "--trials", "2"]) == 2
    assert "--trials must be at least 3" in capsys.readouterr().err
