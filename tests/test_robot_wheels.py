"""The robot's install resolves from binary wheels alone on the Raspberry Pi's 64-bit OS.

Raspberry Pi OS (64-bit, Bookworm) is aarch64 with glibc 2.36 and Python 3.11; Trixie has
Python 3.13. The robot installs the package's runtime dependencies only (pyproject.toml's
[project] dependencies: docs/robot.md), and a Pi should never build numpy, onnxruntime or
OpenCV from source. `pip download --only-binary=:all:` for that platform, dependencies
resolved, fails when any of them has no such wheel.

Slow (it downloads about 70 MB a Python version, less from pip's cache): marked `slow`.
It needs the package registry: when a one-wheel probe cannot reach it, the test is skipped
and says why.
"""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PLATFORM = "manylinux_2_28_aarch64"  # glibc 2.28 wheels run on the Pi OS's 2.36
PYTHONS = ("3.11", "3.13")  # Raspberry Pi OS Bookworm, Trixie
PROBE = "pyserial==3.5"  # a pure-Python wheel of one of the dependencies


def runtime_dependencies() -> list[str]:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]


def pip_download(dest: Path, *args: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "pip", "download", "--only-binary=:all:", "-d", str(dest)]
    return subprocess.run([*command, *args], capture_output=True, text=True, timeout=900)


def test_the_runtime_dependencies_are_the_robots_four():
    names = [d.split(">")[0].split("=")[0].strip() for d in runtime_dependencies()]
    assert names == ["numpy", "onnxruntime", "opencv-python-headless", "pyserial"]


@pytest.mark.slow
@pytest.mark.parametrize("python", PYTHONS)
def test_the_robot_install_resolves_from_aarch64_wheels(tmp_path, python):
    probe = pip_download(tmp_path / "probe", "--no-deps", PROBE)
    if probe.returncode != 0:
        last = (probe.stderr.strip().splitlines() or ["no output"])[-1]
        pytest.skip(f"the package registry is unreachable ({PROBE} did not download: {last})")
    result = pip_download(
        tmp_path / "wheels",
        "--platform",
        PLATFORM,
        "--python-version",
        python,
        *runtime_dependencies(),
    )
    assert result.returncode == 0, result.stderr[-2000:]
    wheels = sorted(p.name for p in (tmp_path / "wheels").iterdir())
    for name in ("numpy", "onnxruntime", "opencv_python_headless", "pyserial"):
        assert any(w.startswith(name + "-") for w in wheels), wheels
    assert all(w.endswith(".whl") for w in wheels), wheels  # no sdist slipped through
    tag = f"cp{python.replace('.', '')}"
    compiled = [w for w in wheels if not w.endswith("-none-any.whl")]
    assert all("aarch64" in w and (tag in w or "abi3" in w) for w in compiled), compiled
