"""An ONNX file read as a model of one kind: capped, parsed, its ops and data checked.

`read_model_file(path, kind)`, in this order, each failure one line (OnnxRefused):

1. a regular file within the kind's size cap (osl_lite/inputs.py), read whole;
2. parsed by the wire reader (onnx/wire.py, subgraphs nested at most 32 deep);
3. its ops allowed by the kind's refusal policy (onnx/refusal.py);
4. every external data file it names resolved from the model's own folder, and
   confined to it: an absolute location, `..`, or a link out of the folder is refused,
   and so is anything but a regular file; their sizes add up within the kind's cap.

| kind     | cap (MAX_BYTES)  | rules             |
|----------|------------------|-------------------|
| POLICY   | 64 MiB           | refusal.POLICY    |
| DETECTOR | 256 MiB          | refusal.DETECTOR  |

The policies shipped are 0.2 to 0.4 MB, the detector 1.4 MB, a yolov7 export 150 MB;
a detector of more is given with `run --detector-max-mb`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from osl_lite.inputs import InputError, check_regular, read_bytes, size_text
from osl_lite.onnx import refusal
from osl_lite.onnx.wire import OnnxModel, OnnxParseError, read_model


class OnnxRefused(ValueError):
    """A model file that may not be loaded; the message names it and says why."""


@dataclass(frozen=True)
class ModelKind:
    """What a kind of model may be: its size cap and its op rules."""

    name: str  # "policy model", "detector model": how a refusal names the file
    max_bytes: int
    rules: refusal.OpRules


POLICY = ModelKind("policy model", 64 << 20, refusal.POLICY)
DETECTOR = ModelKind("detector model", 256 << 20, refusal.DETECTOR)


@dataclass(frozen=True)
class ModelFile:
    """A model's bytes and what they hold, every check passed."""

    path: Path
    data: bytes
    info: OnnxModel


def read_model_file(path: str | Path, kind: ModelKind) -> ModelFile:
    """The model at `path`, checked as a `kind` (module docstring); OnnxRefused if not."""
    path = Path(path)
    try:
        data = read_bytes(path, kind.name, kind.max_bytes)
    except InputError as exc:
        raise OnnxRefused(str(exc)) from None
    try:
        info = read_model(data)
    except OnnxParseError as exc:
        raise OnnxRefused(f"{path}: not an ONNX model: {exc}") from None
    reason = refusal.refusal(info, kind.rules)
    if reason is not None:
        raise OnnxRefused(f"{path}: {reason}")
    _check_external_data(path, info, kind)
    return ModelFile(path, data, info)


def _check_external_data(path: Path, info: OnnxModel, kind: ModelKind) -> None:
    folder = os.path.realpath(path.parent)
    total = 0
    for location in dict.fromkeys(info.external_data):  # each file once, in order
        where = f"{path}: its external data {location!r}"
        if not location or os.path.isabs(location):
            raise OnnxRefused(f"{where} is not a name inside the model's folder")
        target = os.path.realpath(os.path.join(folder, location))
        if os.path.commonpath([folder, target]) != folder:
            raise OnnxRefused(f"{where} lies outside the model's folder {folder}")
        try:
            total += check_regular(Path(target), "external data file").st_size
        except InputError as exc:
            raise OnnxRefused(f"{where}: {exc}") from None
        if total > kind.max_bytes:
            raise OnnxRefused(
                f"{where}: the model's external data pass the {size_text(kind.max_bytes)} cap "
                f"of a {kind.name}"
            )
