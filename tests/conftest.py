"""Shared fixtures (the host build of the sensor board's C code, the tools as modules), the
hypothesis profiles, and the suite on two processes where pytest-xdist is installed.

Hypothesis runs under one of two profiles:

| profile | chosen by                                       | examples                      |
|---------|-------------------------------------------------|-------------------------------|
| ci      | the default: `python -m pytest`                 | the same every run (CI_SEED)  |
| explore | `python -m pytest --hypothesis-profile=explore` | new every run, 10x as many    |

"ci" is repeatable without derandomize: every run seeds hypothesis with CI_SEED, as
`--hypothesis-seed=CI_SEED` does (pytest_configure below passes the seed to the plugin when
the command line names none), and it reads no example database, so what a test ran last
time does not change what it runs now. `--hypothesis-seed=N` runs another seed under
"ci". "explore" draws a fresh seed each run and keeps hypothesis's example database
(.hypothesis/), so a failure found locally is replayed first on the next run; it prints
the `@reproduce_failure` line to paste onto the failing test. A test that sets its own
`max_examples` (the costly ones) keeps that count under both profiles but still draws new
examples under "explore"; one whose settings say `derandomize=True` stays derandomized.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import settings

ROOT = Path(__file__).resolve().parent.parent
PROTOCOL_DIR = ROOT / "firmware_protocol"

CI_SEED = 20260101  # the seed of every hypothesis test under the "ci" profile
CI_EXAMPLES = 100  # examples per property test under "ci" (hypothesis's own default)

settings.register_profile("ci", max_examples=CI_EXAMPLES, deadline=None, database=None)
settings.register_profile("explore", max_examples=10 * CI_EXAMPLES, deadline=None, print_blob=True)
settings.load_profile("ci")


WORKERS = 2  # pytest-xdist's processes when the command line names none: the 2-core machine


@pytest.hookimpl(tryfirst=True)  # before xdist's own pytest_cmdline_main reads -n
def pytest_cmdline_main(config: pytest.Config) -> None:
    """Run on WORKERS processes when pytest-xdist is installed and the command line says
    nothing of it (no -n, no -p no:xdist); without xdist the suite runs in one process.
    Never in a worker: xdist runs this hook there too, with -n cleared."""
    if hasattr(config, "workerinput"):  # an xdist worker
        return
    if config.pluginmanager.hasplugin("xdist") and config.getoption("numprocesses") is None:
        config.option.numprocesses = WORKERS


@pytest.hookimpl(tryfirst=True)  # before hypothesis's own pytest_configure reads the seed
def pytest_configure(config: pytest.Config) -> None:
    """Under the "ci" profile, seed hypothesis with CI_SEED unless the command line names a
    seed; under "explore", leave it unseeded."""
    profile = config.getoption("hypothesis_profile") or settings.get_current_profile_name()
    if profile == "ci" and config.getoption("hypothesis_seed") is None:
        config.option.hypothesis_seed = str(CI_SEED)
    config.addinivalue_line(
        "markers",
        "realtime: drives the emulator or the robot command on the wall clock (a separate "
        "process cannot share the simulated one); kept to a few seconds",
    )
    config.addinivalue_line(
        "markers",
        "slow: downloads from the package registry (tests/test_robot_wheels.py); CI runs it, "
        "`-m 'not slow'` leaves it out",
    )


@pytest.fixture(scope="session")
def harness(tmp_path_factory):
    """tests/firmware_harness.c built with the system C compiler, warnings as errors."""
    compiler = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if compiler is None:
        pytest.skip("no C compiler (cc, gcc or clang) on PATH: the C codec is not checked")
    out_dir = tmp_path_factory.mktemp("harness")
    exe = out_dir / "harness"
    base = [
        compiler,
        "-std=c99",
        "-Wall",
        "-Wextra",
        "-Wpedantic",
        "-Wconversion",
        "-Werror",
        f"-I{PROTOCOL_DIR / 'sensor_board'}",
        str(ROOT / "tests" / "firmware_harness.c"),
        "-o",
        str(exe),
    ]
    sanitized = subprocess.run(
        base[:1] + ["-fsanitize=address,undefined"] + base[1:], capture_output=True, text=True
    )
    if sanitized.returncode != 0:  # a compiler without sanitizers: build plainly
        plain = subprocess.run(base, capture_output=True, text=True)
        assert plain.returncode == 0, plain.stderr
    return exe


def run_harness(exe: Path, commands: list[str]) -> list[str]:
    """Send the harness one command per line; its answer lines."""
    result = subprocess.run(
        [str(exe)], input="\n".join(commands) + "\n", capture_output=True, text=True, timeout=30
    )
    assert result.returncode == 0, result.stderr
    return result.stdout.splitlines()


@pytest.fixture(scope="session")
def load_tool():
    """A script of tools/ as a module, the one way tests load a tool:
    load_tool("input_reliance") -> tools/input_reliance.py, load_tool("protogen/schema")
    -> tools/protogen/schema.py."""
    import importlib.util

    def load(name: str):
        path = ROOT / "tools" / f"{name}.py"
        spec = importlib.util.spec_from_file_location(name.replace("/", "."), path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module  # dataclasses look their module up there
        spec.loader.exec_module(module)
        return module

    return load
