"""The shipped models are found outside a checkout: `pip install .` (the robot's install)
copies them as pyproject.toml's data files, and osl_lite/shipped_models.py finds the copy
through the installed distribution's RECORD, from any working directory."""

from __future__ import annotations

import glob
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

from osl_lite.shipped_models import FOLDER, INSTALLED_PARTS, shipped_models_dir

ROOT = Path(__file__).resolve().parent.parent


def test_a_checkout_reads_its_own_models_onnx():
    assert shipped_models_dir() == ROOT / FOLDER


def test_the_wheel_carries_every_shipped_model_and_its_sidecar():
    data_files = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "data-files"
    ]
    patterns = data_files["/".join(INSTALLED_PARTS)]
    carried = {Path(p).name for pattern in patterns for p in glob.glob(str(ROOT / pattern))}
    models = sorted(p.name for p in (ROOT / FOLDER).glob("*.onnx"))
    assert "fnn-moth.onnx" in models and "plume_detector.onnx" in models
    for model in models:
        assert {model, model.replace(".onnx", ".json")} <= carried


def fake_install(prefix: Path) -> Path:
    """The layout `pip install .` makes under a prefix, with a RECORD naming the files:
    the package in lib/site, two models in share/osl-lite/models_onnx. Its site folder."""
    site = prefix / "lib" / "site"
    shutil.copytree(
        ROOT / "osl_lite", site / "osl_lite", ignore=shutil.ignore_patterns("__pycache__")
    )
    models = prefix.joinpath(*INSTALLED_PARTS)
    models.mkdir(parents=True)
    record = ["osl_lite/__init__.py,,"]
    for name in ("fnn-moth.onnx", "fnn-moth.json", "plume_detector.onnx", "plume_detector.json"):
        shutil.copy(ROOT / FOLDER / name, models / name)
        record.append(f"../../{'/'.join(INSTALLED_PARTS)}/{name},,")
    info = site / "osl_lite-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: osl-lite\nVersion: 0.1.0\n")
    (info / "RECORD").write_text("\n".join(record) + "\n")
    return site


def test_an_installed_copy_is_found_from_another_folder(tmp_path):
    site = fake_install(tmp_path / "prefix")
    code = (
        "import osl_lite\n"
        "from osl_lite.perception.detector import SHIPPED_MODEL\n"
        "from osl_lite.policy.runtime import PolicyModel, models_dir\n"
        "PolicyModel.load(models_dir() / 'fnn-moth.onnx')\n"
        "print(osl_lite.__file__)\n"
        "print(models_dir())\n"
        "print(SHIPPED_MODEL)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "OSL_LITE_MODELS_DIR"}
    env["PYTHONPATH"] = str(site)
    work = tmp_path / "elsewhere"
    work.mkdir()
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=work, env=env, capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    package, models, detector = result.stdout.splitlines()
    installed = (tmp_path / "prefix").joinpath(*INSTALLED_PARTS).resolve()
    assert Path(package).parent == (site / "osl_lite").resolve()  # the copy, not the checkout
    assert Path(models) == installed
    assert Path(detector) == installed / "plume_detector.onnx"


def test_training_records_stay_in_the_repository():
    """Each policy model's training record is in models_onnx/provenance/, about its own
    ONNX file, and no data-files pattern carries it (the robot installs contracts only)."""
    import hashlib
    import json

    from osl_lite.policy.provenance import FOLDER as PROVENANCE
    from osl_lite.policy.provenance import provenance_path, read_provenance

    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "data-files"
    ]["/".join(INSTALLED_PARTS)]
    carried = {Path(p) for pattern in patterns for p in glob.glob(str(ROOT / pattern))}
    policies = sorted((ROOT / FOLDER).glob("*-*.onnx"))
    assert len(policies) == 4
    for model in policies:
        record = read_provenance(model)
        assert record["onnx_sha256"] == hashlib.sha256(model.read_bytes()).hexdigest()
        assert record["training"]["layers"] and record["provenance"]
        sidecar = json.loads(model.with_suffix(".json").read_text())
        assert "training" not in sidecar and "provenance" not in sidecar
        assert provenance_path(model) not in carried
    assert not any(PROVENANCE in p.parts for p in carried)
