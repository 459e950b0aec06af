"""Where the models are: one folder for the policies and the detector.

`models_dir()` is `$OSL_LITE_MODELS_DIR` when it is set (a robot that keeps its models
outside the install), else the shipped models: models_onnx/ of the checkout, or the copy
`pip install .` installed (osl_lite/shipped_models.py). Both kinds are found there: a
policy as NAME.onnx beside NAME.json (`policy_model`), the plume detector as
DETECTOR_FILE (`detector_model`), read when it is asked for, so the variable counts
whenever it is set.
"""

from __future__ import annotations

import os
from pathlib import Path

from osl_lite.shipped_models import shipped_models_dir

MODELS_DIR_ENV = "OSL_LITE_MODELS_DIR"  # where a robot keeps models_onnx/, if not the checkout
DETECTOR_FILE = "plume_detector.onnx"  # the shipped plume detector (tools/train_detector.py)


def models_dir() -> Path:
    """`$OSL_LITE_MODELS_DIR`, else the shipped models' folder."""
    chosen = os.environ.get(MODELS_DIR_ENV)
    if chosen:
        return Path(chosen)
    return shipped_models_dir()


def policy_model(name: str) -> Path:
    """The ONNX file of the learned method `name` (fnn-moth, ...)."""
    return models_dir() / f"{name}.onnx"


def detector_model() -> Path:
    """The plume detector's ONNX file."""
    return models_dir() / DETECTOR_FILE
