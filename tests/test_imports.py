"""Which package may import which: the one-way data flow, the layers of a method (the
arbiter, the planners, methods.py above both), training kept off the run path, the
device rooms and the command line's groups, as data; and no circle of imports between
packages.

Every module of osl_lite/ is parsed with `ast` (nothing is imported or run), and every
import in it counts: at module level, inside a function, under `if TYPE_CHECKING`,
relative or absolute. A new arrow that a rule forbids fails here, naming the file, the
line and the rule.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "osl_lite"

# What the robot's commands (osl_lite/cli/robot.py: run, commission, stop-motors, site) never
# load: checked in their imports (FORBIDDEN) and by running each of them (ROBOT_COMMANDS).
ROBOT_COMMANDS_NEVER_LOAD: tuple[tuple[str, str], ...] = (
    ("osl_lite.sim", "the simulator"),
    ("osl_lite.trials", "the trial runner"),
    ("osl_lite.experiments", "the papers' experiments"),
    ("osl_lite.emulator", "the emulated robot"),
    ("osl_lite.bench", "the benchmarks"),
    ("osl_lite.sweep", "the sweeps"),
    ("osl_lite.cluster", "Ray trials"),
    ("osl_lite.gym", "the Gymnasium environment"),
    ("osl_lite.plot", "pictures"),
    # the policies' training code
    ("osl_lite.training", "the policies' training code"),
    # and the optional extras, never installed on the robot
    ("matplotlib", "the plot extra"),
    ("ray", "the cluster extra"),
    ("gymnasium", "the gym extra"),
    ("torch", "the train extra"),
)

CLI_GROUPS = ("osl_lite.cli.robot", "osl_lite.cli.simulator", "osl_lite.cli.lab")

# (importer, forbidden, why): a module of package `importer` (dotted prefix) never
# imports a module of `forbidden` (dotted prefix).
FORBIDDEN: tuple[tuple[str, str, str], ...] = (
    ("osl_lite.perception", "osl_lite.hw", "sensing reads frames, not devices"),
    ("osl_lite.perception", "osl_lite.sim", "sensing is the same on the robot and in the sim"),
    ("osl_lite.planners", "osl_lite.hw", "a planner reads only the Percept"),
    ("osl_lite.planners", "osl_lite.sim", "a planner reads only the Percept"),
    ("osl_lite.hw", "osl_lite.sim", "the robot code never runs the simulator"),
    ("osl_lite.hw", "osl_lite.emulator", "the emulator drives hw's devices, not the reverse"),
    # the methods are wired above the arbiter and the planners (osl_lite/methods.py)
    ("osl_lite.arbiter", "osl_lite.methods", "the arbiter holds the rows and select() only"),
    ("osl_lite.arbiter", "osl_lite.planners", "the arbiter knows no planner"),
    ("osl_lite.arbiter", "osl_lite.policy", "the arbiter knows no model"),
    ("osl_lite.arbiter", "osl_lite.controller", "the controller runs the arbiter's select()"),
    ("osl_lite.planners", "osl_lite.methods", "methods.py wires the planners, not the reverse"),
    ("osl_lite.planners", "osl_lite.arbiter", "a planner publishes a Plan; rows read it"),
    ("osl_lite.planners", "osl_lite.controller", "the controller runs the planner"),
    (
        "osl_lite.policy",
        "osl_lite.planners",
        "the learned planner (planners/learned.py) uses policy/",
    ),
    ("osl_lite.policy", "osl_lite.methods", "methods.py wires the learned planner"),
    ("osl_lite.policy", "osl_lite.arbiter", "S, M and the model know no behaviour row"),
    ("osl_lite.perception", "osl_lite.planners", "a planner reads the Percept, not the reverse"),
    ("osl_lite.perception", "osl_lite.methods", "perception senses for any method"),
    ("osl_lite.perception", "osl_lite.arbiter", "perception's facts are read by the rows"),
    ("osl_lite.perception", "osl_lite.policy", "perception knows no model"),
    # training-only code stays off the robot's run path
    *(
        (runtime, "osl_lite.training", "training-only code is never on the robot's run path")
        for runtime in (
            "osl_lite.arbiter",
            "osl_lite.behaviours",
            "osl_lite.controller",
            "osl_lite.hw",
            "osl_lite.loop",
            "osl_lite.methods",
            "osl_lite.perception",
            "osl_lite.planners",
            "osl_lite.policy",
        )
    ),
    (
        "osl_lite.hw",
        "osl_lite.record",
        "the robot runs without foxglove-sdk: the recorder is handed in as a hook (--record)",
    ),
    # the ONNX layer reads, checks and opens models; the kinds that use it are above it
    ("osl_lite.onnx", "osl_lite.policy", "the ONNX layer is below the policy"),
    ("osl_lite.onnx", "osl_lite.perception", "the ONNX layer is below the detector"),
    ("osl_lite.onnx", "osl_lite.hw", "the ONNX layer reads files, not devices"),
    ("osl_lite.onnx", "osl_lite.sim", "the ONNX layer is the robot's as much as the sim's"),
    # the command line by audience (osl_lite/cli/): the robot's commands, and common.py that
    # every group shares, import nothing the robot's commands never load, nor the other
    # groups; the two options that reach the simulator or the plot extra are EXCEPTIONS
    *(
        (module, forbidden, f"the robot's commands run without {what}")
        for module in ("osl_lite.cli.robot", "osl_lite.cli.common")
        for forbidden, what in (
            ("osl_lite.cli.simulator", "the simulator's commands"),
            ("osl_lite.cli.lab", "the lab's commands"),
            ("osl_lite.cli.arenas", "the simulated arenas"),
            *ROBOT_COMMANDS_NEVER_LOAD,
        )
        if forbidden.startswith("osl_lite.")
    ),
    ("osl_lite.cli.simulator", "osl_lite.cli.lab", "the lab's commands use the simulator's"),
    *(
        (module, group, "every group takes its scenarios and shared options from here")
        for module in ("osl_lite.cli.arenas", "osl_lite.cli.common")
        for group in CLI_GROUPS
    ),
)

# (importer, imported, why): the only arrows that a FORBIDDEN rule lets through; each is an
# import inside the one function that needs it, never at module level (checked below), and
# what the commands load without the option is checked by running them (ROBOT_COMMANDS).
EXCEPTIONS: tuple[tuple[str, str, str], ...] = (
    (
        "osl_lite.cli.robot",
        "osl_lite.cli.arenas",
        "`run --scenario` and `site --from-scenario`, the emulator's shortcuts to a simulated "
        "arena's site, load the simulator when given, and only then "
        "(test_the_probe_sees_the_simulator_when_a_command_loads_it)",
    ),
    ("osl_lite.cli.robot", "osl_lite.plot", "`site check --png` draws the site, when asked"),
)

# (module, the only modules allowed to import it, why)
ONLY_FROM: tuple[tuple[str, frozenset[str], str], ...] = (
    ("serial", frozenset({"osl_lite.hw.transport"}), "one module alone imports pyserial"),
    (
        "cv2",
        frozenset(
            {
                "osl_lite.perception.detector",
                "osl_lite.hw.camera",
                "osl_lite.sim.camera_render",
                "osl_lite.emulator.camera_stream",
                "osl_lite.record.recorder",
                "osl_lite.record.replay",
            }
        ),
        "pixels are read, detected, rendered, streamed and recorded in these modules only",
    ),
    (
        "foxglove",
        frozenset(
            {
                "osl_lite.record.recorder",
                "osl_lite.record.scene",
                "osl_lite.record.sim",
                "osl_lite.record.layout",
            }
        ),
        "foxglove-sdk is an extra (foxglove): only the recorder imports it, only with --record",
    ),
    (
        "mcap",
        frozenset({"osl_lite.record.reader"}),
        "one module alone reads recordings with the mcap package",
    ),
    ("picamera2", frozenset({"osl_lite.hw.camera"}), "the Pi camera stack is the camera's"),
    ("ray", frozenset({"osl_lite.cluster"}), "one module alone imports ray (the cluster extra)"),
    (
        "onnxruntime",
        frozenset({"osl_lite.onnx.session"}),
        "one session factory (osl_lite/onnx/session.py) opens every model",
    ),
    (
        "onnx",
        frozenset({"osl_lite.bench.yolov8n_graph"}),
        "the runtime reads ONNX files without the onnx package (a dev extra); only the "
        "bench's graph builder writes one",
    ),
)


def module_name(path: Path) -> str:
    """osl_lite/hw/opencr/master.py -> osl_lite.hw.opencr.master (a package: its name)."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_in(source: str, name: str, is_package: bool = False) -> list[tuple[str, int]]:
    """Every module the code of module `name` imports, absolute, with its line;
    `from a import b` counts as both a and a.b (b may be a submodule)."""
    package = name if is_package else name.rpartition(".")[0]
    found: list[tuple[str, int]] = []
    for node in ast.walk(ast.parse(source, filename=name)):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: `from ..sim import x` inside osl_lite.hw.safety
                parts = package.split(".")
                base_parts = parts[: len(parts) - node.level + 1]
                base = ".".join(base_parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            found.append((base, node.lineno))
            found += [(f"{base}.{alias.name}", node.lineno) for alias in node.names]
    return found


def imports_of(path: Path) -> list[tuple[str, int]]:
    return imports_in(
        path.read_text(encoding="utf-8"), module_name(path), path.name == "__init__.py"
    )


def within(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


MODULES = sorted(PACKAGE.rglob("*.py"))
ARROWS = [
    (module_name(path), path, target, line) for path in MODULES for target, line in imports_of(path)
]


def violations(arrows=ARROWS) -> list[str]:
    """One line per forbidden import statement and rule (`from a import b` is one)."""
    found: dict[tuple[str, str], str] = {}
    for importer, path, target, line in arrows:
        where = f"{path.relative_to(ROOT)}:{line}"
        excepted = any(within(importer, a) and within(target, b) for a, b, _ in EXCEPTIONS)
        for source, forbidden, why in FORBIDDEN:
            if within(importer, source) and within(target, forbidden) and not excepted:
                rule = f"{source} never imports {forbidden}: {why}"
                found.setdefault((where, rule), f"{where}: {importer} imports {target} ({rule})")
        for module, allowed, why in ONLY_FROM:
            if within(target, module) and importer not in allowed:
                rule = f"only {sorted(allowed)} import {module}: {why}"
                found.setdefault((where, rule), f"{where}: {importer} imports {target} ({rule})")
    return sorted(found.values())


def at_module_level(source: str, name: str, imported: str) -> list[int]:
    """The lines where module `name` imports a module of `imported` outside every function
    (at import time, then, whatever the command)."""
    tree = ast.parse(source, filename=name)
    in_functions = {
        line
        for node in ast.walk(tree)
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
        for line in range(node.lineno, node.end_lineno + 1)
    }
    return sorted(
        {
            line
            for target, line in imports_in(source, name)
            if within(target, imported) and line not in in_functions
        }
    )


def unit_of(module: str) -> str | None:
    """The package or top-level module of osl_lite a module belongs to: osl_lite.hw.safety
    -> osl_lite.hw, osl_lite.arbiter -> osl_lite.arbiter (None outside osl_lite)."""
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "osl_lite" and len(parts) > 1 else None


def circles(arrows=ARROWS) -> list[str]:
    """Every circle of imports between osl_lite's packages and top-level modules, one
    line each ("a -> b -> a"); a package importing itself is no circle."""
    units = {unit_of(module_name(path)) for path in MODULES} - {None}
    graph: dict[str, set[str]] = {}
    for importer, _path, target, _line in arrows:
        source, sink = unit_of(importer), unit_of(target)
        if source and sink in units and sink != source:
            graph.setdefault(source, set()).add(sink)
    found: list[str] = []
    state: dict[str, str] = {}  # "open" while on the path, "done" after
    path: list[str] = []

    def visit(unit: str) -> None:
        state[unit] = "open"
        path.append(unit)
        for after in sorted(graph.get(unit, ())):
            if state.get(after) == "open":
                found.append(" -> ".join(path[path.index(after) :] + [after]))
            elif after not in state:
                visit(after)
        path.pop()
        state[unit] = "done"

    for unit in sorted(graph):
        if unit not in state:
            visit(unit)
    return found


def test_every_module_is_parsed():
    names = {module_name(path) for path in MODULES}
    # the packages the rules name exist, so a rule cannot pass by matching nothing
    rules = FORBIDDEN + EXCEPTIONS
    for package in {rule[0] for rule in rules} | {rule[1] for rule in rules}:
        assert package in names, package
    assert "osl_lite.hw.transport" in names


def test_no_circle_between_packages():
    assert circles() == []


def test_a_circle_is_caught():
    """The checker itself: two packages that import each other are a circle."""
    path = PACKAGE / "policy" / "runtime.py"
    arrows = [
        ("osl_lite.policy.runtime", path, "osl_lite.planners.learned", 1),
        ("osl_lite.planners.learned", path, "osl_lite.policy.runtime", 1),
    ]
    assert circles(arrows) == ["osl_lite.planners -> osl_lite.policy -> osl_lite.planners"]


def test_no_forbidden_arrow():
    assert violations() == []


def test_an_exception_is_an_import_inside_a_function_still_made():
    for importer, imported, _why in EXCEPTIONS:
        path = ROOT.joinpath(*importer.split(".")).with_suffix(".py")
        lines = [line for target, line in imports_of(path) if within(target, imported)]
        assert lines, f"{importer} no longer imports {imported}: the exception can go"
        source = path.read_text(encoding="utf-8")
        assert at_module_level(source, importer, imported) == [], (importer, imported)


def test_an_exception_at_module_level_is_caught():
    """The checker itself: the same import is excepted inside a function only."""
    code = "from osl_lite.cli.arenas import scenario_site\n"
    assert at_module_level(code, "osl_lite.cli.robot", "osl_lite.cli.arenas") == [1]
    lazy = "def f():\n    " + code
    assert at_module_level(lazy, "osl_lite.cli.robot", "osl_lite.cli.arenas") == []


def test_pyserial_and_onnx_are_imported_where_the_rules_allow():
    # the ONLY_FROM rule is not vacuous: transport really imports serial
    transport = PACKAGE / "hw" / "transport.py"
    assert "serial" in {target for target, _ in imports_of(transport)}
    builder = PACKAGE / "bench" / "yolov8n_graph.py"
    assert "onnx" in {target for target, _ in imports_of(builder)}
    session = PACKAGE / "onnx" / "session.py"
    assert "onnxruntime" in {target for target, _ in imports_of(session)}


@pytest.mark.parametrize(
    "importer, code, rule",
    [
        (
            "osl_lite.planners.moth",
            "from osl_lite.sim.arena import Arena",
            "osl_lite.planners never imports osl_lite.sim",
        ),
        (
            "osl_lite.perception.lidar",
            "def f():\n    import osl_lite.hw.transport",
            "osl_lite.perception never imports osl_lite.hw",
        ),
        ("osl_lite.hw.safety", "from ..sim import arena", "osl_lite.hw never imports osl_lite.sim"),
        (
            "osl_lite.hw.robot_run",
            "import serial.tools.list_ports",
            "only ['osl_lite.hw.transport']",
        ),
        ("osl_lite.arbiter", "from osl_lite import methods", "osl_lite.arbiter never imports"),
        (
            "osl_lite.controller",
            "from osl_lite.training.demos import record",
            "osl_lite.controller never imports osl_lite.training",
        ),
        (
            "osl_lite.hw.robot_run",
            "from osl_lite.record.recorder import Recorder",
            "osl_lite.hw never imports osl_lite.record",
        ),
        ("osl_lite.hw.camera", "import foxglove", "only ['osl_lite.record.layout'"),
        (
            "osl_lite.cli.robot",
            "def f():\n    from osl_lite.cli.lab import cmd_trials",
            "osl_lite.cli.robot never imports osl_lite.cli.lab",
        ),
        (
            "osl_lite.cli.robot",
            "def f():\n    from osl_lite.sim.site_scenario import emulator_site",
            "osl_lite.cli.robot never imports osl_lite.sim",
        ),
        (
            "osl_lite.cli.common",
            "from osl_lite.trials import resolve_scenario",
            "osl_lite.cli.common never imports osl_lite.trials",
        ),
        (
            "osl_lite.cli.simulator",
            "from osl_lite.cli import lab",
            "osl_lite.cli.simulator never imports osl_lite.cli.lab",
        ),
    ],
)
def test_a_new_arrow_is_caught(importer, code, rule):
    """The checker itself: a forbidden import written the ways Python allows is found."""
    path = ROOT.joinpath(*importer.split(".")).with_suffix(".py")
    arrows = [(importer, path, target, line) for target, line in imports_in(code, importer)]
    (message,) = violations(arrows)
    assert rule in message and str(path.relative_to(ROOT)) in message


# ---------------------------------------------------------------------------------------
# What the robot's commands load (ROBOT_COMMANDS_NEVER_LOAD, above): each command is run in
# a fresh interpreter, as far as it goes without a robot (its ports do not exist), and
# `sys.modules` is read after it. The rule is about module names, so a module that moves
# keeps its rule by its new name.
SITE = """\
walls = [[-4.4, -1.0], [3.8, -1.0], [3.8, 2.3], [-4.4, 2.3]]
obstacles = [[[-1.0, 0.1], [-0.5, 0.1], [-0.5, 0.95], [-1.0, 0.95]]]
start_pose = [1.5, 1.5, 0.0]
[end]
rule = "known-source"
source_xy_m = [3.0, 1.5]
[commissioned]
time_utc = "2999-01-01T00:00:00+00:00"
clean_air_adc = 17.0
"""

# each command and the exit status it ends with here (no robot: its first port is missing)
ROBOT_COMMANDS: tuple[tuple[str, tuple[str, ...], int], ...] = (
    ("run", ("run", "--site", "{site}", "--opencr", "/nonexistent/tty", "--sensors", "x",
             "--method", "fnn-moth", "--baseline-adc", "17", "--out", "{tmp}/runs"), 1),
    ("commission", ("commission", "--site", "{site}", "--opencr", "/nonexistent/tty",
                    "--sensors", "/nonexistent/board", "--seconds", "5"), 1),
    ("stop-motors", ("stop-motors", "--opencr", "/nonexistent/tty"), 1),
    ("site check", ("site", "check", "{site}"), 0),
)  # fmt: skip

PROBE = """\
import json, sys
from osl_lite.cli import main
status = main(json.loads(sys.argv[1]))
print(json.dumps({"status": status, "modules": sorted(sys.modules)}))
"""


def loaded_by(argv: list[str]) -> tuple[int, list[str]]:
    import json
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(argv)], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout.strip().splitlines()[-1])
    return report["status"], report["modules"]


@pytest.mark.parametrize("name, argv, status", ROBOT_COMMANDS, ids=[c[0] for c in ROBOT_COMMANDS])
def test_a_robot_command_loads_only_the_robot(tmp_path, name, argv, status):
    site = tmp_path / "site.toml"
    site.write_text(SITE)
    argv = [a.format(site=site, tmp=tmp_path) for a in argv]
    got_status, modules = loaded_by(argv)
    assert got_status == status
    loaded = [
        (module, what)
        for module in modules
        for package, what in ROBOT_COMMANDS_NEVER_LOAD
        if within(module, package)
    ]
    assert loaded == [], f"osl-lite {name} loaded {loaded}"
    assert "osl_lite.cli" in modules  # the probe probed
    if name != "stop-motors":
        assert "osl_lite.site" in modules  # the site was read
    if name == "run":  # it got as far as the controller: the learned model is loaded
        assert "osl_lite.policy.runtime" in modules and "onnxruntime" in modules


def test_the_probe_sees_the_simulator_when_a_command_loads_it(tmp_path):
    """The check is not vacuous: `run --scenario` (the emulator's shortcut) loads sim."""
    argv = ["run", "--scenario", "fusion-turbulent-v1", "--opencr", "/nonexistent/tty"]
    status, modules = loaded_by([*argv, "--sensors", "x", "--out", str(tmp_path / "runs")])
    assert status == 1 and "osl_lite.sim.scenarios" in modules
