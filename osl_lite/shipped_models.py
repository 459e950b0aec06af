"""Where the shipped ONNX models are: models_onnx/ of a checkout, or its installed copy.

A checkout, and an editable install of it (`pip install -e .`), has them beside the
package: `<checkout>/models_onnx/`. `pip install .`, the robot's install (docs/robot.md),
puts only the package in site-packages; the models go with it as the data files that
pyproject.toml names, into `<prefix>/share/osl-lite/models_onnx/` (the venv's prefix, or
the user scheme's, or --target's). The installed distribution's RECORD says where they
landed, so every install scheme is found the same way, whatever the working directory.
Only that distribution's record is read: the one whose osl_lite/__init__.py is the
package running now.
"""

from __future__ import annotations

import importlib.metadata
import sys
from pathlib import Path

FOLDER = "models_onnx"
INSTALLED_PARTS: tuple[str, ...] = ("share", "osl-lite", FOLDER)  # under the install prefix
DISTRIBUTION = "osl-lite"
_PACKAGE_INIT = Path(__file__).resolve().parent / "__init__.py"


def shipped_models_dir() -> Path:
    """The checkout's models_onnx/, else the installed copy's folder, else where
    `pip install .` would have put it (a missing file is then reported at that path)."""
    checkout = _PACKAGE_INIT.parent.parent / FOLDER
    if checkout.is_dir():
        return checkout
    installed = installed_models_dir()
    return installed if installed is not None else Path(sys.prefix).joinpath(*INSTALLED_PARTS)


def installed_models_dir() -> Path | None:
    """The folder of the installed copy, from the running package's distribution RECORD;
    None when this package was not installed with its models."""
    try:
        dist = importlib.metadata.distribution(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        return None
    if Path(dist.locate_file("osl_lite/__init__.py")).resolve() != _PACKAGE_INIT:
        return None  # another install of osl-lite, not the one running
    for file in dist.files or ():
        if tuple(file.parts[-4:-1]) == INSTALLED_PARTS:
            return Path(dist.locate_file(file)).resolve().parent
    return None
