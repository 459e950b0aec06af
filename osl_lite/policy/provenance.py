"""A model's training record, kept in the repository and not installed with the model.

`models_onnx/NAME.json` (the sidecar, osl_lite/policy/contract.py) holds what the runtime
checks and nothing more, so the robot's install stays small. How the network was trained
(`training`: epochs, split, losses, layers) and on what (`provenance`: the datasets,
their commits, scenarios and seeds, training/demos.py) go beside it in
`models_onnx/provenance/NAME.json`, with the SHA-256 of the ONNX file they describe.
pyproject.toml's data-files ship `models_onnx/*.json` only, never this folder.

| key             | what                                                  |
|-----------------|-------------------------------------------------------|
| name            | the model's name (NAME)                               |
| onnx_sha256     | SHA-256 of NAME.onnx: the file this record is about   |
| training        | how it was trained (tools/train_policy.py)            |
| provenance      | the dataset's provenance (training/demos.py)          |
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

FOLDER = "provenance"  # beside the models: models_onnx/provenance/NAME.json


def provenance_path(model_path: Path) -> Path:
    """models_onnx/NAME.onnx -> models_onnx/provenance/NAME.json."""
    return model_path.parent / FOLDER / f"{model_path.stem}.json"


def make_provenance(
    model_path: Path, training: dict[str, Any], provenance: dict[str, Any]
) -> dict[str, Any]:
    """The training record of the model written at model_path."""
    return {
        "name": model_path.stem,
        "onnx_sha256": hashlib.sha256(model_path.read_bytes()).hexdigest(),
        "training": training,
        "provenance": provenance,
    }


def read_provenance(model_path: Path) -> dict[str, Any]:
    """The training record of a model (FileNotFoundError when it has none, as in an
    installed copy)."""
    return json.loads(provenance_path(model_path).read_text(encoding="utf-8"))
