"""The one ONNX layer (osl_lite/onnx/): one wire reader with a depth limit, one refusal
policy per kind, one session factory, one models folder for both kinds."""

import shutil

import pytest
from hostile_files import nested_if_model

from osl_lite.onnx import refusal
from osl_lite.onnx.model_file import DETECTOR, POLICY, OnnxRefused, read_model_file
from osl_lite.onnx.models import DETECTOR_FILE, MODELS_DIR_ENV, detector_model, models_dir
from osl_lite.onnx.session import session_options
from osl_lite.onnx.wire import MAX_GRAPH_DEPTH, OnnxModel, OnnxParseError, read_model
from osl_lite.shipped_models import shipped_models_dir


def test_the_depth_limit_is_exact():
    read_model(nested_if_model(MAX_GRAPH_DEPTH))  # 32 nested subgraphs: read
    with pytest.raises(OnnxParseError, match="nested more than 32 deep"):
        read_model(nested_if_model(MAX_GRAPH_DEPTH + 1))


@pytest.mark.parametrize("data", [b"", b"\x80" * 20, b"\x3a\xff\xff\xff\x0f", b"\x0f"])
def test_bytes_that_are_no_model_are_a_parse_error(data):
    with pytest.raises(OnnxParseError):
        read_model(data)


def model(nodes=(), domains=("",), functions=0) -> OnnxModel:
    return OnnxModel(tuple(nodes), tuple(domains), functions, ())


@pytest.mark.parametrize(
    ("info", "policy_says", "detector_says"),
    [
        (model([("", "Bernoulli")]), "random-number op 'Bernoulli'", "random-number op"),
        (model([("", "RandomUniformLike")]), "random-number op", "random-number op"),
        (model([("TRT", "EfficientNMS_TRT")]), "TensorRT plugin", "TensorRT plugin"),
        (model([("com.microsoft", "Gelu")], ("", "com.microsoft")), "op domain", None),
        (model([("my.ops", "Plume")], ("", "my.ops")), "op domain 'my.ops'", "op domain 'my.ops'"),
        (model([("", "Relu")], functions=1), "model-local function", None),
        (model([("", "Relu")]), None, None),
    ],
)
def test_one_refusal_policy_per_kind(info, policy_says, detector_says):
    for rules, says in ((refusal.POLICY, policy_says), (refusal.DETECTOR, detector_says)):
        reason = refusal.refusal(info, rules)
        assert (reason is None) == (says is None), (rules.kind, reason)
        if says is not None:
            assert says in reason


def test_the_session_is_set_for_a_pi():
    options = session_options(3)
    assert options.intra_op_num_threads == 3 and options.inter_op_num_threads == 1
    assert options.execution_mode.name == "ORT_SEQUENTIAL"
    assert options.get_session_config_entry("session.intra_op.allow_spinning") == "0"


def test_the_models_folder_is_one_for_both_kinds(tmp_path, monkeypatch):
    monkeypatch.delenv(MODELS_DIR_ENV, raising=False)
    assert models_dir() == shipped_models_dir()
    assert detector_model() == shipped_models_dir() / DETECTOR_FILE
    monkeypatch.setenv(MODELS_DIR_ENV, str(tmp_path))
    assert models_dir() == tmp_path
    assert detector_model() == tmp_path / DETECTOR_FILE


def test_the_rendered_camera_finds_the_detector_through_the_variable(tmp_path, monkeypatch):
    from osl_lite.sim.camera_render import model_path
    from osl_lite.sim.sensors import CameraParams

    shutil.copy(shipped_models_dir() / DETECTOR_FILE, tmp_path / DETECTOR_FILE)
    monkeypatch.setenv(MODELS_DIR_ENV, str(tmp_path))
    assert model_path(CameraParams()) == tmp_path / DETECTOR_FILE


@pytest.mark.parametrize(("kind", "cap"), [(POLICY, "64.0 MiB"), (DETECTOR, "256.0 MiB")])
def test_each_kind_has_its_size_cap(tmp_path, kind, cap):
    path = tmp_path / "big.onnx"
    with open(path, "wb") as handle:
        handle.truncate(kind.max_bytes + 1)
    with pytest.raises(OnnxRefused, match=f"over the {cap} cap of a {kind.name}"):
        read_model_file(path, kind)


def test_the_shipped_models_pass_their_kinds():
    for name in ("fnn-moth", "lstm-moth", "fnn-bayes", "lstm-bayes"):
        read_model_file(shipped_models_dir() / f"{name}.onnx", POLICY)
    if (shipped_models_dir() / DETECTOR_FILE).is_file():
        read_model_file(shipped_models_dir() / DETECTOR_FILE, DETECTOR)
