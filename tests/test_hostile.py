"""What a careful user or an attacker hands over: every case of the second audit, each a
test. Special files never hang a command nor get replaced, oversized or deep inputs are
refused before they are read whole, a model's numbers are bounded, and each refusal is
one line with exit status 2, before the work and before --out is made."""

import contextlib
import errno
import json
import math
import os
import shutil
import signal
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hostile_files import (
    char_device,
    fifo,
    nested_if_model,
    sparse,
    symlink_loop,
    truncated,
    unix_socket,
)

import osl_lite.bench.run
import osl_lite.training.demos  # bound to the real run_trials before any test patches it
import osl_lite.trials
from osl_lite.cli import main
from osl_lite.onnx.models import MODELS_DIR_ENV, detector_model, models_dir

ROOT = Path(__file__).resolve().parent.parent
SHORT = "[scenario]\ntime_limit_s = 0.5\n"
AS_ROOT = pytest.mark.skipif(os.geteuid() != 0, reason="os.mknod of a device needs root")


@pytest.fixture(autouse=True)
def no_hang():
    """A command that blocks (on a FIFO, a stream) fails the test after 30 s instead of
    hanging the suite."""

    def expire(signum, frame):
        raise TimeoutError("the command hung")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(30)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


@pytest.fixture
def no_work(monkeypatch):
    """Any trial or benchmark that starts fails the test: the refusal must come first."""

    def refuse(*args, **kwargs):
        raise AssertionError("the work started before the refusal")

    monkeypatch.setattr(osl_lite.trials, "run_trials", refuse)
    monkeypatch.setattr(osl_lite.trials, "run_trial", refuse)
    monkeypatch.setattr(osl_lite.trials, "run_trial_logged", refuse)
    monkeypatch.setattr(osl_lite.bench.run, "run_benchmarks", refuse)


@pytest.fixture
def short(tmp_path):
    path = tmp_path / "short.toml"
    path.write_text(SHORT)
    return str(path)


def refused(capsys, argv, *says):
    """main(argv) is exit 2 with one line naming each of `says`."""
    status = main([str(a) for a in argv])
    err = capsys.readouterr().err.strip()
    assert status == 2, (status, err)
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for text in says:
        assert text in err, err
    return err


# ------------------------------------------------------------------- 1. destinations
def destinations(tmp_path):
    """name -> (a destination that must be refused, what the refusal says)."""
    made = {
        "char device": (char_device(tmp_path / "null"), "is a character device"),
        "FIFO": (fifo(tmp_path / "pipe"), "is a FIFO"),
        "socket": (unix_socket(tmp_path / "sock")[0], "is a socket"),
        "/proc": (Path("/proc/osl-nope/x.json"), "cannot write under /proc"),
        "symlink loop": (symlink_loop(tmp_path / "loop.json"), "--"),
    }
    return made


JSON_COMMANDS = {
    "trials": ["trials", "--trials", "2", "--workers", "1", "--json"],
    "experiment": ["experiment", "--trials", "1", "--workers", "1", "--json"],
    "plume-stats": ["plume-stats", "--farrell", "--seeds", "1", "--json"],
    "bench": ["bench", "--json"],
}


@AS_ROOT
@pytest.mark.parametrize("command", sorted(JSON_COMMANDS))
@pytest.mark.parametrize("kind", ["char device", "FIFO", "socket", "/proc", "symlink loop"])
def test_a_json_onto_a_special_file_is_refused_before_the_work(
    capsys, tmp_path, no_work, monkeypatch, command, kind
):
    import osl_lite.sim.plume_stats

    monkeypatch.setattr(osl_lite.sim.plume_stats, "farrell_statistics", no_work_here)
    target, says = destinations(tmp_path)[kind]
    before = os.lstat(target).st_mode if os.path.lexists(target) else None
    refused(capsys, [*JSON_COMMANDS[command], target], "--json", says)
    if before is not None:  # the device, FIFO or socket is still what it was
        assert os.lstat(target).st_mode == before


def no_work_here(*args, **kwargs):
    raise AssertionError("the work started before the refusal")


@pytest.mark.parametrize(
    "argv",
    [
        ["sim", "--out", "/proc/osl-nope"],
        ["sweep", "GRID", "--out", "/proc/osl-nope"],
        ["demos", "--expert", "moth", "--out", "/proc/osl-nope/d.npz"],
        ["trials", "--trials", "2", "--logs", "/proc/osl-nope"],
        ["run", "--opencr", "/dev/null", "--sensors", "/dev/null", "--out", "/proc/osl-nope"],
    ],
    ids=["sim", "sweep", "demos", "trials-logs", "run"],
)
def test_a_folder_under_proc_is_refused_before_the_work(capsys, tmp_path, no_work, argv):
    grid = tmp_path / "g.toml"
    grid.write_text(
        '[sweep]\nscenarios = ["fusion-laminar-v1"]\nmethods = ["fusion"]\ntrials = 1\n'
    )
    argv = [str(grid) if a == "GRID" else a for a in argv]
    refused(capsys, argv, "cannot write under /proc")


@AS_ROOT
def test_sim_never_writes_its_log_into_a_fifo(capsys, tmp_path, short):
    out = tmp_path / "sim"
    out.mkdir()
    fifo(out / "steps.csv")
    refused(capsys, ["sim", "--config", short, "--out", out], "steps.csv is a FIFO")


@pytest.fixture
def read_only_folder(tmp_path):
    where = tmp_path / "ro"
    where.mkdir()
    import subprocess

    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "ro,size=16k", "osl-ro", str(where)], capture_output=True
    )
    if done.returncode != 0:
        pytest.skip("cannot mount a read-only tmpfs here")
    yield where
    subprocess.run(["umount", "-l", str(where)], capture_output=True)


def test_a_read_only_mount_is_refused_even_as_root(capsys, no_work, read_only_folder):
    refused(capsys, ["trials", "--trials", "2", "--json", read_only_folder / "t.json"], "--json")
    refused(capsys, ["sim", "--out", read_only_folder / "sim"], "read-only file system")


def test_no_probe_file_is_left_behind(capsys, tmp_path, no_work):
    from osl_lite.outputs import check_writable_dir, check_writable_file

    check_writable_file(tmp_path / "a" / "b.json")
    check_writable_dir(tmp_path / "c")
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------- 3. models and sidecars
POLICY = "fnn-bayes"


@pytest.fixture
def models(tmp_path, monkeypatch):
    """A models folder holding a copy of one policy (OSL_LITE_MODELS_DIR points at it)."""
    folder = tmp_path / "models"
    folder.mkdir()
    for suffix in (".onnx", ".json"):
        shutil.copy(models_dir() / f"{POLICY}{suffix}", folder / f"{POLICY}{suffix}")
    monkeypatch.setenv(MODELS_DIR_ENV, str(folder))
    return folder


def edit_sidecar(models, edit):
    path = models / f"{POLICY}.json"
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))


def sim_refuses(capsys, tmp_path, short, *says):
    out = tmp_path / "sim-out"
    refused(capsys, ["sim", "--method", POLICY, "--config", short, "--out", out], *says)
    assert not out.exists()  # a bad model leaves no empty --out folder behind


MEMORY = {"bout_threshold_cps": 10.0, "period_s": 0.1, "since_cap_s": 60.0}


@pytest.mark.parametrize("window_s", [1e7, 1e9, 1e-9, 1e300, -1.0, "0.5", True])
def test_a_sidecars_memory_is_bounded(capsys, tmp_path, short, models, window_s):
    def with_memory(data):
        from osl_lite.perception.memory import MEMORY_NAMES

        data["state_names"] += list(MEMORY_NAMES)
        data["input"]["shape"] = [1, len(data["state_names"])]
        for key in ("state_mean", "state_std"):
            data["normalisation"][key] += [1.0] * len(MEMORY_NAMES)
        data["memory"] = {**MEMORY, "bout_window_s": window_s}

    edit_sidecar(models, with_memory)
    sim_refuses(capsys, tmp_path, short, "memory.bout_window_s must be a number in [0.1, 10] s")


@pytest.mark.parametrize("std", [1e-300, 0.0, -1.0, 1e300, math.inf])
def test_a_sidecars_normalisation_is_bounded(capsys, tmp_path, short, models, std):
    edit_sidecar(models, lambda d: d["normalisation"]["state_std"].__setitem__(0, std))
    sim_refuses(capsys, tmp_path, short, "normalisation.state_std")


def test_a_model_of_2000_nested_subgraphs_is_refused(capsys, tmp_path, short, models):
    (models / f"{POLICY}.onnx").write_bytes(nested_if_model(2000))
    sim_refuses(capsys, tmp_path, short, "subgraphs nested more than 32 deep")


def test_a_detector_of_1200_nested_ifs_is_refused(tmp_path):
    from osl_lite.perception.detector import ModelRefused, PlumeDetector

    path = tmp_path / "deep.onnx"
    path.write_bytes(nested_if_model(1200))
    with pytest.raises(ModelRefused, match="nested more than 32 deep"):
        PlumeDetector(path)


@pytest.mark.parametrize("size", [200 << 20, 2 << 30], ids=["200MB", "2GB"])
def test_a_huge_model_is_refused_before_it_is_read(capsys, tmp_path, short, models, size):
    sparse(models / f"{POLICY}.onnx", size)
    began = time.monotonic()
    sim_refuses(capsys, tmp_path, short, "over the 64.0 MiB cap of a policy model")
    assert time.monotonic() - began < 20  # refused by its size, not read (70 s before)


@pytest.mark.parametrize("which", [".onnx", ".json"])
@pytest.mark.parametrize("special", ["/dev/zero", "FIFO", "loop", "folder", "truncated"])
def test_a_model_or_sidecar_that_is_no_regular_file(
    capsys, tmp_path, short, models, which, special
):
    path = models / f"{POLICY}{which}"
    original = tmp_path / f"original{which}"
    shutil.move(path, original)
    if special == "/dev/zero":
        os.symlink("/dev/zero", path)
        says = "is a character device"
    elif special == "FIFO":
        fifo(path)
        says = "is a FIFO"
    elif special == "loop":
        symlink_loop(path)
        says = "symbolic links"
    elif special == "folder":
        path.mkdir()
        says = "is a directory"
    else:
        truncated(original, path)
        says = "not an ONNX model" if which == ".onnx" else "not readable JSON"
    sim_refuses(capsys, tmp_path, short, says)


@pytest.mark.parametrize("which", [".onnx", ".json"])
def test_run_refuses_a_fifo_model_with_status_2_not_1(capsys, models, which):
    """Exit status 2 (a usage error): the service's Restart=on-failure does not loop on it."""
    path = models / f"{POLICY}{which}"
    path.unlink()
    fifo(path)
    argv = ["run", "--opencr", "/dev/null", "--sensors", "/dev/null", "--method", POLICY]
    refused(capsys, argv, "is a FIFO")


def test_a_deep_sidecar_is_one_line(capsys, tmp_path, short, models):
    (models / f"{POLICY}.json").write_text("[" * 100_000 + "]" * 100_000)
    sim_refuses(capsys, tmp_path, short, "nests arrays or objects too deeply")


def test_a_policy_that_outputs_nan_is_refused_at_load(capsys, tmp_path, short, models):
    onnx = pytest.importorskip("onnx")
    from onnx import TensorProto, helper

    nan = helper.make_tensor("nan", TensorProto.FLOAT, [1, 2], [math.nan, math.nan])
    graph = helper.make_graph(
        [helper.make_node("Constant", [], ["command"], value=nan)],
        "nan",
        [helper.make_tensor_value_info("state", TensorProto.FLOAT, [1, 8])],
        [helper.make_tensor_value_info("command", TensorProto.FLOAT, [1, 2])],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    onnx.save(model, str(models / f"{POLICY}.onnx"))
    sim_refuses(capsys, tmp_path, short, "is not finite (for the mean state)")


def _external_data_model(folder: Path, location: str) -> Path:
    """A Gemm policy whose weight lives in the file `location`, named from `folder`."""
    pytest.importorskip("onnx")
    from onnx import TensorProto, helper, numpy_helper

    weight = numpy_helper.from_array(np.zeros((8, 2), dtype=np.float32), "w")
    weight.data_location = TensorProto.EXTERNAL
    entry = weight.external_data.add()
    entry.key, entry.value = "location", location
    weight.ClearField("raw_data")
    graph = helper.make_graph(
        [helper.make_node("MatMul", ["state", "w"], ["command"])],
        "ext",
        [helper.make_tensor_value_info("state", TensorProto.FLOAT, [1, 8])],
        [helper.make_tensor_value_info("command", TensorProto.FLOAT, [1, 2])],
        initializer=[weight],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    path = folder / f"{POLICY}.onnx"
    path.write_bytes(model.SerializeToString())
    return path


def test_external_data_is_read_from_the_models_folder(tmp_path, models, monkeypatch):
    from osl_lite.policy.runtime import PolicyModel

    path = _external_data_model(models, "weights.bin")
    (models / "weights.bin").write_bytes(np.zeros((8, 2), dtype=np.float32).tobytes())
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "weights.bin").write_bytes(np.ones((8, 2), dtype=np.float32).tobytes())
    monkeypatch.chdir(elsewhere)  # the working directory holds another weights.bin
    model = PolicyModel.load(path)
    mean = np.asarray(model.sidecar["normalisation"]["command_mean"])
    assert np.allclose(model.command(np.zeros((1, 8), dtype=np.float32)), mean)  # zeros: ours


@pytest.mark.parametrize(
    ("location", "says"),
    [
        ("../outside.bin", "lies outside the model's folder"),
        ("/dev/zero", "is not a name inside the model's folder"),
        ("zero.bin", "lies outside the model's folder"),  # a link to /dev/zero
        ("pipe.bin", "is a FIFO"),
        ("missing.bin", "no such external data file"),
    ],
)
def test_external_data_is_confined_to_the_models_folder(tmp_path, models, location, says):
    from osl_lite.policy.contract import ContractError
    from osl_lite.policy.runtime import PolicyModel

    (tmp_path / "outside.bin").write_bytes(bytes(64))
    os.symlink("/dev/zero", models / "zero.bin")
    fifo(models / "pipe.bin")
    path = _external_data_model(models, location)
    with pytest.raises(ContractError, match=says):
        PolicyModel.load(path)


# ------------------------------------------------------------------- the detector
def detector_copy(tmp_path, sidecar: dict | None = None) -> Path:
    model = tmp_path / "det.onnx"
    shutil.copy(detector_model(), model)
    if sidecar is not None:
        model.with_suffix(".json").write_text(json.dumps({"detector": sidecar}))
    return model


needs_detector = pytest.mark.skipif(not detector_model().is_file(), reason="no shipped detector")


@needs_detector
@pytest.mark.parametrize(
    ("table", "says"),
    [
        ({"conf": "0.3"}, "detector.conf must be a number"),
        ({"iou": None}, "detector.iou must be a number"),
        ({"conf": [0.3]}, "detector.conf must be a number"),
        ({"layout": "yolov9"}, "layout 'yolov9': valid are"),
        ({"layout": 5}, "detector.layout must be a string"),
        ({"resize": {"a": 1}}, "detector.resize must be a string"),
        ({"layout": "yolov5"}, "layout yolov5 does not fit the model's outputs"),
        ({"layout": "yolov8-nms"}, "layout yolov8-nms does not fit the model's outputs"),
    ],
)
def test_a_detector_sidecar_of_wrong_types_or_layout_is_one_line(tmp_path, table, says):
    from osl_lite.perception.detector import ModelRefused, PlumeDetector, sidecar_options

    model = detector_copy(tmp_path, table)
    with pytest.raises(ModelRefused, match=re_escape(says)) as caught:
        PlumeDetector(model, **sidecar_options(model))
    assert "\n" not in str(caught.value)


def re_escape(text: str) -> str:
    import re

    return re.escape(text)


@needs_detector
def test_run_refuses_a_layout_override_that_contradicts_the_model(capsys):
    argv = ["run", "--opencr", "/dev/null", "--sensors", "/dev/null", "--camera", "http://x/"]
    refused(capsys, [*argv, "--detector-layout", "yolov8-nms"], "does not fit the model's outputs")


@pytest.mark.parametrize("side_px", [8192, 24000])
def test_a_detector_input_too_big_is_refused(tmp_path, side_px):
    pytest.importorskip("onnx")
    from onnx_models import constant_model

    from osl_lite.perception.detector import ModelRefused, PlumeDetector

    out = np.array([[0, 10, 50, 60, 90, 0, 0.8]], dtype=np.float32)
    path = constant_model(
        tmp_path / "big.onnx", {"output": out}, input_shape=(1, 3, side_px, side_px)
    )
    with pytest.raises(ModelRefused, match="over 2048 px a side"):
        PlumeDetector(path)


def test_a_symbolic_output_with_layout_yolov8_is_refused(tmp_path):
    pytest.importorskip("onnx")
    from onnx_models import constant_model

    from osl_lite.perception.detector import ModelRefused, PlumeDetector

    path = constant_model(
        tmp_path / "sym.onnx",
        {"output": np.zeros((1, 5, 10), dtype=np.float32)},
        output_shapes={"output": (1, "rows", "cells")},
    )
    with pytest.raises(ModelRefused, match="layout yolov8 does not fit"):
        PlumeDetector(path, layout="yolov8")


@pytest.mark.parametrize("special", ["loop", "FIFO", "folder"])
def test_sim_with_a_detector_that_is_no_file_is_one_line(capsys, tmp_path, short, special):
    path = tmp_path / "det.onnx"
    {"loop": symlink_loop, "FIFO": fifo, "folder": lambda p: p.mkdir()}[special](path)
    out = tmp_path / "out"
    argv = ["sim", "--config", short, "--camera", "rendered", "--detector", path, "--out", out]
    refused(capsys, argv, "camera.detector_model")
    assert not out.exists()


@pytest.mark.parametrize("special", ["FIFO", "folder", "loop"])
def test_run_refuses_a_camera_file_that_is_no_regular_file(capsys, tmp_path, special):
    path = tmp_path / "clip.avi"
    {"loop": symlink_loop, "FIFO": fifo, "folder": lambda p: p.mkdir()}[special](path)
    argv = ["run", "--opencr", "/dev/null", "--sensors", "/dev/null", "--camera", path]
    refused(capsys, argv, "--camera")


# ------------------------------------------------------------------- configs, grids, sweeps
@pytest.mark.parametrize("special", ["FIFO", "/dev/zero", "loop", "huge"])
def test_a_config_that_is_no_regular_file_is_one_line(capsys, tmp_path, no_work, special):
    path = tmp_path / "c.toml"
    if special == "FIFO":
        fifo(path)
    elif special == "/dev/zero":
        os.symlink("/dev/zero", path)
    elif special == "loop":
        symlink_loop(path)
    else:
        sparse(path, 2 << 30)
    refused(capsys, ["trials", "--trials", "2", "--config", path], str(path))


GRID = """\
[sweep]
scenarios = ["fusion-laminar-v1"]
methods = ["fusion"]
trials = 2

[scenario]
time_limit_s = 0.5
"""


def grid_and_cell(tmp_path):
    """A grid, and the path its one cell's file takes in OUT."""
    from osl_lite.sweep.grid import check_cells, read_grid

    path = tmp_path / "g.toml"
    path.write_text(GRID)
    (checked,) = check_cells(read_grid(path))
    return path, checked.cell


@pytest.mark.parametrize(
    ("damage", "says"),
    [
        (lambda c: {**c, "per_trial": 1}, "per_trial must be a list"),
        (lambda c: {k: v for k, v in c.items() if k != "success_rate"}, "lacks success_rate"),
        (lambda c: {**c, "trials": "lots"}, "trials is 'lots'"),
        (lambda c: [c], "no cell definition"),
    ],
)
def test_a_damaged_cell_file_is_refused_before_any_trial(capsys, tmp_path, damage, says):
    grid, cell = grid_and_cell(tmp_path)
    out = tmp_path / "out"
    assert main(["sweep", str(grid), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    capsys.readouterr()
    path = out / cell.file_name
    path.write_text(json.dumps(damage(json.loads(path.read_text()))))
    refused(capsys, ["sweep", grid, "--out", out, "--workers", "1"], says)


def test_two_sweeps_on_one_folder(capsys, tmp_path, no_work):
    from osl_lite.sweep.run import sweep_lock

    grid, _ = grid_and_cell(tmp_path)
    out = tmp_path / "out"
    with sweep_lock(out):  # another sweep holds the folder
        refused(capsys, ["sweep", grid, "--out", out, "--workers", "1"], "another sweep is running")
    assert list(out.iterdir()) == []  # its lock is gone with it


def test_a_sweep_onto_a_full_disk_is_one_line(capsys, tmp_path, monkeypatch):
    import osl_lite.sweep.run

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(osl_lite.sweep.run, "write_json_atomic", full)
    grid, _ = grid_and_cell(tmp_path)
    status = main(["sweep", str(grid), "--out", str(tmp_path / "out"), "--workers", "1"])
    err = capsys.readouterr().err.strip()
    assert status == 1 and len(err.splitlines()) == 1 and "No space left on device" in err


# ------------------------------------------------------------------- demos and gym
def test_demos_into_a_new_folder(capsys, tmp_path, monkeypatch):
    import osl_lite.training.demos

    real = osl_lite.training.demos.run_trials

    def short_trials(scenario, *args, **kwargs):
        import dataclasses

        return real(dataclasses.replace(scenario, time_limit_s=0.5), *args, **kwargs)

    monkeypatch.setattr(osl_lite.training.demos, "run_trials", short_trials)
    out = tmp_path / "new" / "deeper" / "d.npz"
    argv = ["demos", "--expert", "moth", "--out", str(out), "--trials", "3", "--workers", "1"]
    assert main([*argv, "--quiet"]) == 0
    assert out.is_file()


def test_demos_with_an_arena_twice_is_one_line(capsys, tmp_path, no_work):
    out = tmp_path / "d.npz"
    refused(
        capsys, ["demos", "--expert", "moth", "--out", out, "--arenas", "a", "a"], "a given twice"
    )


@pytest.mark.parametrize(
    "damage", ["no model", "no sidecar", "corrupt", "no provenance", "/dev/zero"]
)
def test_demos_with_a_broken_driver_is_one_line(capsys, tmp_path, models, no_work, damage):
    from osl_lite.policy.provenance import provenance_path
    from osl_lite.shipped_models import shipped_models_dir

    driver = models / "fnn-moth.onnx"
    for suffix in (".onnx", ".json"):
        shutil.copy(shipped_models_dir() / f"fnn-moth{suffix}", driver.with_suffix(suffix))
    record = provenance_path(driver)
    record.parent.mkdir(exist_ok=True)
    shutil.copy(provenance_path(shipped_models_dir() / "fnn-moth.onnx"), record)
    sidecar = driver.with_suffix(".json")
    if damage == "no model":
        driver.unlink()
    elif damage == "no sidecar":
        sidecar.unlink()
    elif damage == "corrupt":
        driver.write_bytes(b"\xff" * 64)
    elif damage == "no provenance":
        record.unlink()
    else:
        driver.unlink()
        os.symlink("/dev/zero", driver)
    argv = ["demos", "--expert", "moth", "--driver", "fnn-moth", "--out", tmp_path / "d.npz"]
    refused(capsys, [*argv, "--workers", "1"], "fnn-moth")


def test_gym_takes_a_huge_action_and_refuses_bad_options():
    pytest.importorskip("gymnasium")
    from osl_lite.gym import OslGymEnv

    env = OslGymEnv("fusion-laminar-v1")
    env.reset(seed=0)
    for action in ([1e308, 0.0], [-1e308, 1e308], [math.inf, math.nan]):
        env.step(np.array(action))  # clamped or stopped, never an OverflowError
    with pytest.raises(ValueError, match="options must be a dict"):
        env.reset(options=[1])
    with pytest.raises(ValueError, match="two numbers"):
        env.step("fast")


# ------------------------------------------------------------------- the network
def test_a_ray_address_that_accepts_and_never_answers(capsys, tmp_path):
    pytest.importorskip("ray")
    silent = socket.socket()
    silent.bind(("127.0.0.1", 0))
    silent.listen()
    port = silent.getsockname()[1]
    grid, _ = grid_and_cell(tmp_path)
    began = time.monotonic()
    argv = ["sweep", grid, "--out", tmp_path / "out", "--executor", "ray"]
    try:
        refused(capsys, [*argv, "--address", f"127.0.0.1:{port}"], "did not answer as a Ray")
    finally:
        silent.close()
    assert time.monotonic() - began < 20  # the 5 s answer timeout, not Ray's minutes


def test_a_ray_address_that_is_another_server(capsys, tmp_path):
    pytest.importorskip("ray")
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    port = server.getsockname()[1]

    def answer():
        with contextlib.suppress(OSError):
            connection, _ = server.accept()
            connection.recv(100)
            connection.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n")
            connection.close()

    threading.Thread(target=answer, daemon=True).start()
    grid, _ = grid_and_cell(tmp_path)
    argv = ["sweep", grid, "--out", tmp_path / "out", "--executor", "ray"]
    try:
        refused(capsys, [*argv, "--address", f"127.0.0.1:{port}"], "does not speak gRPC")
    finally:
        server.close()
