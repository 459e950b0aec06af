"""A hostile-input harness: hypothesis makes models, sidecars, configs, grids, cell files,
destinations and camera files, of every kind of file (regular with hostile content, FIFO,
character device, socket, symlink loop, dangling link, folder, /dev/zero, a 3 GB sparse
file, empty, truncated), and the command line is run on each in a subprocess under
RLIMIT_AS and a time limit: exit status 0, 1 or 2, never a traceback, never a hang.

The cases of one example run in one subprocess (tests/hostile_driver.py), each under its
own alarm, so a few hundred cases cost a few process starts. Seeded (derandomized): the
same cases every run; `--hypothesis-profile=explore` does not change that, since this test
pins its own settings. The counts of cases tried and held are printed (-s shows them)."""

import json
import math
import os
import resource
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from hostile_files import nested_if_model
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from osl_lite.onnx.models import DETECTOR_FILE, MODELS_DIR_ENV
from osl_lite.shipped_models import shipped_models_dir

ROOT = Path(__file__).resolve().parent.parent
DRIVER = ROOT / "tests" / "hostile_driver.py"
SHIPPED = shipped_models_dir()
POLICY = "fnn-bayes"
MEMORY_LIMIT_BYTES = 3 << 30  # RLIMIT_AS of the driver: the commands peak under 1 GiB
CASES_PER_EXAMPLE = 40
EXAMPLES = 6  # the first is hypothesis's simplest (40 empty policy models); then mixed
SHORT = "[scenario]\ntime_limit_s = 0.5\n"
COUNTS = {"tried": 0, "held": 0}

SPECIAL_KINDS = (
    "fifo",
    "chardev",
    "socket",
    "loop",
    "dangling",
    "folder",
    "devzero",
    "huge",
    "empty",
)
ROLES = (
    "policy-model",
    "policy-sidecar",
    "detector-model",
    "detector-sidecar",
    "config",
    "grid",
    "cell",
    "destination",
    "camera",
)

HOSTILE = st.one_of(
    st.sampled_from(
        [0, -1, 1e-300, 1e300, 1e308, -0.0, True, False, None, "", "0.3", [], {}, [1.0]]
        + [2**63, 10**400, "yolov9", [[[[[]]]]], {"a": {"b": {}}}]
    ),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.text(max_size=8),
)


def toml_value(value) -> str:
    """A value as TOML text (TOML has no null: an empty string stands for None)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"
    return json.dumps("" if value is None else value)


@st.composite
def model_bytes(draw, source: str) -> bytes:
    data = (SHIPPED / source).read_bytes()
    how = draw(st.sampled_from(["truncated", "flipped", "nested", "random"]))
    if how == "truncated":
        return data[: draw(st.integers(0, len(data) - 1))]
    if how == "flipped":
        out = bytearray(data)
        for position in draw(st.lists(st.integers(0, len(data) - 1), min_size=1, max_size=8)):
            out[position] ^= draw(st.integers(1, 255))
        return bytes(out)
    if how == "nested":
        return nested_if_model(draw(st.integers(0, 200)))
    return draw(st.binary(max_size=512))


POLICY_PATHS = (
    ("format",),
    ("architecture",),
    ("window_length",),
    ("state_names",),
    ("input", "shape"),
    ("input", "name"),
    ("output", "dtype"),
    ("normalisation", "state_std", 0),
    ("normalisation", "state_mean", 3),
    ("normalisation", "command_std", 1),
    ("normalisation",),
    ("memory",),
)


@st.composite
def policy_sidecar(draw) -> bytes:
    if draw(st.booleans()) and draw(st.booleans()):  # a quarter: not the sidecar at all
        return draw(st.sampled_from([b"[" * 50_000, b"{", b"\xff\xfe", b"null", b"1e999"]))
    data = json.loads((SHIPPED / f"{POLICY}.json").read_text())
    path = draw(st.sampled_from(POLICY_PATHS))
    target = data
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = draw(HOSTILE)
    return json.dumps(data).encode()


@st.composite
def detector_sidecar(draw) -> bytes:
    table = draw(
        st.dictionaries(st.sampled_from(["layout", "conf", "iou", "resize"]), HOSTILE, max_size=3)
    )
    return json.dumps(draw(st.sampled_from([{"detector": table}, table, [table]]))).encode()


CONFIG_KEYS = (
    ("controller.motion", "cruise_mps"),
    ("controller.bayes", "cell_m"),
    ("controller.moth", "bout_window_s"),
    ("scenario.arena", "boxes"),
    ("scenario", "starts"),
    ("scenario", "background_mps"),
    ("robot.opencr", "reply_timeout_s"),
)


@st.composite
def config_text(draw) -> bytes:
    if draw(st.integers(0, 4)) == 0:
        return draw(st.binary(max_size=200))
    table, key = draw(st.sampled_from(CONFIG_KEYS))
    return f"{SHORT}\n[{table}]\n{key} = {toml_value(draw(HOSTILE))}\n".encode()


@st.composite
def grid_text(draw) -> bytes:
    fields = {
        "scenarios": '["fusion-laminar-v1"]',
        "methods": '["fusion"]',
        "trials": "1",
    }
    key = draw(st.sampled_from(sorted(fields) + ["seed"]))
    value = draw(HOSTILE)
    if key == "trials" and isinstance(value, int) and not isinstance(value, bool) and value > 2:
        value = -value  # a large count is a long sweep, not a hostile one
    fields[key] = toml_value(value)
    body = "".join(f"{k} = {v}\n" for k, v in fields.items())
    return f"[sweep]\n{body}\n{SHORT}".encode()


@st.composite
def cell_text(draw) -> bytes:
    base = {"cell": {}, "per_trial": [], "trials": 1, "success_rate": 0.0}
    base[draw(st.sampled_from(sorted(base)))] = draw(HOSTILE)
    return draw(st.sampled_from([json.dumps(base).encode(), b"[" * 40_000, b"not json"]))


CONTENT = {
    "policy-model": model_bytes(f"{POLICY}.onnx"),
    "policy-sidecar": policy_sidecar(),
    "detector-model": model_bytes(DETECTOR_FILE),
    "detector-sidecar": detector_sidecar(),
    "config": config_text(),
    "grid": grid_text(),
    "cell": cell_text(),
    "destination": st.just(b"an old result\n"),
    "camera": st.binary(max_size=256),
}


@st.composite
def case(draw) -> tuple[str, str, bytes]:
    role = draw(st.sampled_from(ROLES))
    kind = draw(st.sampled_from(("regular",) * 4 + SPECIAL_KINDS))
    content = draw(CONTENT[role]) if kind == "regular" else b""
    return role, kind, content


def make_file(path: Path, kind: str, content: bytes) -> None:
    """`path` as a file of `kind` (regular: with `content`)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.exists() or path.is_symlink():
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()
    if kind == "regular":
        path.write_bytes(content)
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "chardev":
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    elif kind == "socket":
        import socket

        server = socket.socket(socket.AF_UNIX)
        server.bind(str(path))
        server.close()  # the socket file stays, no one listens
    elif kind == "loop":
        os.symlink(path.name + ".b", path)
        os.symlink(path.name, path.with_name(path.name + ".b"))
    elif kind == "dangling":
        os.symlink("nowhere", path)
    elif kind == "folder":
        path.mkdir()
    elif kind == "devzero":
        os.symlink("/dev/zero", path)
    elif kind == "huge":
        with open(path, "wb") as handle:
            handle.truncate(3 << 30)
    elif kind == "empty":
        path.write_bytes(b"")


def argv_of(role: str, kind: str, content: bytes, where: Path) -> dict:
    """The command line (and environment) that hands the file over in this role."""
    short = where / "short.toml"
    short.write_text(SHORT)
    trials = ["trials", "--trials", "1", "--workers", "1", "--config", str(short)]
    if role in ("policy-model", "policy-sidecar"):
        models = where / "models"
        models.mkdir()
        for suffix in (".onnx", ".json"):
            shutil.copy(SHIPPED / f"{POLICY}{suffix}", models / f"{POLICY}{suffix}")
        suffix = ".onnx" if role == "policy-model" else ".json"
        make_file(models / f"{POLICY}{suffix}", kind, content)
        return {"argv": [*trials, "--method", POLICY], "env": {MODELS_DIR_ENV: str(models)}}
    if role in ("detector-model", "detector-sidecar"):
        model = where / "det.onnx"
        shutil.copy(SHIPPED / DETECTOR_FILE, model)
        target = model if role == "detector-model" else model.with_suffix(".json")
        make_file(target, kind, content)
        return {"argv": [*trials, "--camera", "rendered", "--detector", str(model)]}
    if role == "config":
        make_file(where / "c.toml", kind, content)
        return {"argv": [*trials[:-1], str(where / "c.toml")]}
    if role in ("grid", "cell"):
        grid = where / "g.toml"
        out = where / "out"
        if role == "grid":
            make_file(grid, kind, content)
        else:
            grid.write_text(
                f'[sweep]\nscenarios = ["fusion-laminar-v1"]\nmethods = ["fusion"]\ntrials = 1\n{SHORT}'
            )
            from osl_lite.sweep.grid import check_cells, read_grid

            (checked,) = check_cells(read_grid(grid))
            make_file(out / checked.cell.file_name, kind, content)
        return {"argv": ["sweep", str(grid), "--out", str(out), "--workers", "1", "--quiet"]}
    if role == "destination":
        make_file(where / "r.json", kind, content)
        return {"argv": [*trials, "--json", str(where / "r.json")]}
    make_file(where / "clip.avi", kind, content)  # camera
    argv = ["run", "--opencr", "/dev/null", "--sensors", "/dev/null", "--camera"]
    return {"argv": [*argv, str(where / "clip.avi")]}


def limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))


@pytest.mark.skipif(os.geteuid() != 0, reason="os.mknod of a character device needs root")
@pytest.mark.filterwarnings("ignore:The --hypothesis-seed=")  # derandomized: its own seed
@settings(
    max_examples=EXAMPLES,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(st.lists(case(), min_size=CASES_PER_EXAMPLE, max_size=CASES_PER_EXAMPLE))
def test_no_input_hangs_floods_or_breaks_a_command(cases):
    folder = Path(tempfile.mkdtemp(prefix="osl-hostile-"))
    try:
        batch = [
            argv_of(role, kind, content, _case_dir(folder, i))
            for i, (role, kind, content) in enumerate(cases)
        ]
        cases_file = folder / "cases.json"
        cases_file.write_text(json.dumps(batch))
        done = subprocess.run(
            [sys.executable, str(DRIVER), str(cases_file)],
            cwd=folder,
            capture_output=True,
            text=True,
            timeout=30 + 25 * len(batch),
            preexec_fn=limit_memory,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
        )
        results = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
        assert len(results) == len(batch), done.stderr[-2000:]
        failures = []
        for (role, kind, _), case_argv, result in zip(cases, batch, results, strict=True):
            COUNTS["tried"] += 1
            held = (
                result["status"] in (0, 1, 2)
                and not result["traceback"]
                and not result["timed_out"]
            )
            COUNTS["held"] += held
            if not held:
                failures.append((role, kind, case_argv["argv"], result))
        assert not failures, failures[:3]
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    print(f"hostile harness: {COUNTS['held']} of {COUNTS['tried']} cases held")


def _case_dir(folder: Path, index: int) -> Path:
    where = folder / f"case{index:03d}"
    where.mkdir()
    return where
