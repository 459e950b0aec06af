"""README.md and docs/ against the code and results/: `tools/check_docs.py`, and checks of
its checks (each one is shown to fail on a doc that is wrong). Nothing here runs a trial."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from osl_lite.arbiter import BEHAVIOURS
from osl_lite.cli import build_parser
from osl_lite.experiments import FUSION_TABLE3
from osl_lite.methods import METHOD_TABLES, METHODS

ROOT = Path(__file__).resolve().parent.parent
# the docs with generated sections (check_docs.GENERATORS names a generator for each)
GENERATED_DOCS = sorted(
    str(path.relative_to(ROOT))
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    if "<!-- begin generated: " in path.read_text()
)


@pytest.fixture(scope="module")
def check_docs(load_tool):
    """tools/check_docs.py as a module."""
    return load_tool("check_docs")


def section(text: str, name: str) -> str:
    """The body of a generated section."""
    begin = f"<!-- begin generated: {name} (python tools/check_docs.py --write) -->"
    end = f"<!-- end generated: {name} -->"
    assert begin in text and end in text, name
    return text.split(begin, 1)[1].split(end, 1)[0].strip()


def table_rows(markdown: str) -> list[list[str]]:
    """The body rows of a Markdown table, cells stripped (header and rule left out)."""
    rows = [line for line in markdown.splitlines() if line.startswith("|")]
    return [[cell.strip() for cell in re.split(r"(?<!\\)\|", row)[1:-1]] for row in rows[2:]]


# ------------------------------------------------------------------ the docs are current
@pytest.mark.parametrize("relative", GENERATED_DOCS)
def test_generated_sections_are_current(relative, check_docs):
    assert relative in {file for file, _ in check_docs.GENERATORS}
    problems = []
    text = (ROOT / relative).read_text()
    assert check_docs.regenerate(text, relative, problems) == text, (
        f"{relative} is stale: run python tools/check_docs.py --write"
    )
    assert problems == []


def test_layout_names_existing_paths_and_every_module(check_docs):
    problems = []
    check_docs.check_layout((ROOT / "README.md").read_text(), problems)
    assert not problems, "\n".join(problems)


def test_paths_commands_and_modules_named_in_the_docs_exist(check_docs):
    problems = []
    check_docs.check_paths_and_commands(problems)
    assert not problems, "\n".join(problems)


def test_setup_commands_are_shown_and_ci_runs_them(check_docs):
    problems = []
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    check_docs.check_setup_commands(readme, ci, problems)
    assert not problems, "\n".join(problems)
    check_docs.check_setup_commands(readme.replace("[plot]", "[plots]"), ci, problems)
    check_docs.check_setup_commands(readme, ci.replace("ruff format --check .", ""), problems)
    assert len(problems) == 2


def test_toml_blocks_are_valid_config_files(check_docs):
    problems = []
    check_docs.check_toml_blocks(problems)
    assert not problems, "\n".join(problems)


def test_the_command_reports_and_exits_1_or_0(check_docs):
    run = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "check_docs.py")], capture_output=True, text=True
    )
    problems = check_docs.check(write=False)
    assert run.returncode == (1 if problems else 0)
    assert run.stderr.splitlines() == problems


# ---------------------------------------------- the README's tables, read back independently
def test_readme_behaviour_table_is_the_arbiters():
    rows = table_rows(section((ROOT / "README.md").read_text(), "behaviour-table"))
    methods = [m.name for m in METHOD_TABLES]
    assert [int(r[0]) for r in rows] == [b.id for b in BEHAVIOURS]
    assert [r[1] for r in rows] == [b.name for b in BEHAVIOURS]
    assert [int(r[2]) for r in rows] == [b.priority for b in BEHAVIOURS]
    for column, method in enumerate(methods, start=5):
        placed = sorted((int(r[column]), int(r[0])) for r in rows if r[column])
        assert [row_id for _, row_id in placed] == [b.id for b in METHODS[method]], method


def test_readme_command_line_names_every_subcommand_and_option():
    rows = table_rows(section((ROOT / "README.md").read_text(), "command-line"))
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    assert [r[0].strip("`").split()[1] for r in rows] == list(sub.choices)
    for row, (name, subparser) in zip(rows, sub.choices.items(), strict=True):
        for action in subparser._actions:
            if action.option_strings and action.dest != "help":
                assert action.option_strings[0] in row[0], (name, action.option_strings)


def test_results_table3_matches_the_trials_in_its_json():
    """Recomputed from per_trial, not from the summary fields the generator reads."""
    text = (ROOT / "docs" / "results.md").read_text()
    rows = table_rows(section(text, "fusion-table3"))
    cells = json.loads((ROOT / "results" / "v1" / "fusion-table3.json").read_text())["cells"]
    by_cell = {(c["scenario"], c["method"]): c for c in cells}
    assert len(rows) == len(FUSION_TABLE3.cells)
    for row, cell in zip(rows, FUSION_TABLE3.cells, strict=True):
        trials = by_cell[cell]["per_trial"]
        limit = by_cell[cell]["time_limit_s"]
        found = [t for t in trials if t["outcome"] == "found"]
        times = [t["time_s"] if t["outcome"] == "found" else limit for t in trials]
        assert row[3] == f"{len(found)}/{len(trials)}"
        assert float(row[5]) == pytest.approx(sum(times) / len(times), abs=0.051)
        assert float(row[6]) == pytest.approx(
            sum(t["time_s"] for t in found) / len(found), abs=0.051
        )
        assert float(row[8]) == pytest.approx(
            sum(t["distance_m"] for t in trials) / len(trials), abs=0.051
        )
        paper = FUSION_TABLE3.paper[cell]
        assert row[2] == f"{paper.successes}/{paper.trials}"
        efficiency = sorted(t["path_efficiency"] for t in found if "path_efficiency" in t)
        if efficiency:  # a JSON from before the path metrics has none
            n = len(efficiency)
            median = (efficiency[(n - 1) // 2] + efficiency[n // 2]) / 2
            assert float(row[9]) == pytest.approx(median, abs=0.0051)


# ------------------------------------------------- the docs describe the system as it is
# how the work was organised is no part of the system: a doc names a model, a dataset or
# a commit, never the issue, session or (DAgger) round it came from
HISTORY = re.compile(r"\b(?:issue|session|round)s?[ -]?#?\d+", re.IGNORECASE)
DESCRIBED_DOCS = ("README.md", *sorted(f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md")))
DESCRIBED_DOCS += ("models_onnx/README.md",)


def history_mentions(text: str, where: str) -> list[str]:
    """'where:line: the words' for each "issue N", "session N" or "round N" in text."""
    return [
        f"{where}:{number}: {match.group(0)}"
        for number, line in enumerate(text.splitlines(), 1)
        for match in HISTORY.finditer(line)
    ]


def test_the_docs_name_no_issue_session_or_round():
    found = [m for rel in DESCRIBED_DOCS for m in history_mentions((ROOT / rel).read_text(), rel)]
    assert found == [], "\n".join(found)


def test_a_history_mention_is_found_in_every_spelling():
    text = "as issue 11 asks\nSession 8's networks; round-3 data\nissue #23, rounds 1-6\nround (x)"
    assert history_mentions(text, "d") == [
        "d:1: issue 11",
        "d:2: Session 8",
        "d:2: round-3",
        "d:3: issue #23",
        "d:3: rounds 1",
    ]


# ------------------------------------------------------- each check fails on a wrong doc
def test_a_hand_edited_generated_section_is_stale(check_docs):
    text = (ROOT / "README.md").read_text()
    edited = text.replace("| 1 | declare | 50 |", "| 1 | declare | 55 |")
    assert edited != text
    assert check_docs.regenerate(edited, "README.md", []) == text


def test_broken_or_unknown_markers_are_reported(check_docs):
    problems = []
    text = "<!-- begin generated: behaviour-table (python tools/check_docs.py --write) -->\n"
    check_docs.regenerate(text, "README.md", problems)
    assert any("has no" in p for p in problems)
    assert any("'command-line' is missing" in p for p in problems)
    problems = []
    text = (
        "<!-- begin generated: nowhere (python tools/check_docs.py --write) -->\n"
        "<!-- end generated: nowhere -->\n"
    )
    check_docs.regenerate(text, "docs/results.md", problems)
    assert any("no generator for section 'nowhere'" in p for p in problems)


def test_a_missing_results_file_is_a_problem_not_a_traceback(tmp_path, monkeypatch, check_docs):
    monkeypatch.setattr(check_docs, "ROOT", tmp_path)
    text = (ROOT / "docs" / "results.md").read_text()
    problems = []
    assert check_docs.regenerate(text, "docs/results.md", problems) == text
    assert any("'fusion-table3' cannot be generated" in p for p in problems)
    assert not any("missing" in p for p in problems)


def test_layout_parsing_nests_folders_and_expands_braces(check_docs):
    text = (
        "## Layout\n\n```\n"
        "osl_lite/        the package\n"
        "  hw/            devices\n"
        "    opencr/{dynamixel,master}.py   the OpenCR\n"
        "    transport.py the port\n"
        "  arbiter.py     the table\n"
        "tools/           scripts\n"
        "```\n"
    )
    assert [p for _, p in check_docs.layout_paths(text)] == [
        "osl_lite/",
        "osl_lite/hw/",
        "osl_lite/hw/opencr/dynamixel.py",
        "osl_lite/hw/opencr/master.py",
        "osl_lite/hw/transport.py",
        "osl_lite/arbiter.py",
        "tools/",
    ]


def test_layout_check_fails_on_a_missing_path_and_an_unnamed_module(check_docs):
    problems = []
    text = "## Layout\n\n```\nosl_lite/   x\n  nowhere.py   y\n```\n"
    check_docs.check_layout(text, problems)
    assert any("osl_lite/nowhere.py, which does not exist" in p for p in problems)
    assert any("does not name osl_lite/arbiter.py" in p for p in problems)


@pytest.mark.parametrize(
    ("token", "complaint"),
    [
        ("osl_lite/nowhere.py", "osl_lite/nowhere.py does not exist"),
        ("results/nowhere/NAME.toml", "results/nowhere/ does not exist"),
        ("tools/{plot_trials,nowhere}.py", "tools/nowhere.py does not exist"),
        ("planners/moth.py", "write planners/moth.py from the repository root"),
        ("osl_lite.perception.wind", "is no module or attribute"),
        ("osl_lite.sim.check.no_such_function", "is no module or attribute"),
        ("controller.moth.no_such_key", "is no --config key"),
        ("robot.nowhere", "is no --config key"),
    ],
)
def test_a_wrong_path_or_module_is_reported(token, complaint, check_docs):
    problems = []
    check_docs._check_token(token, "doc:1", problems, inline=True)
    assert len(problems) == 1 and complaint in problems[0]


@pytest.mark.parametrize(
    "token",
    [
        "osl_lite/arbiter.py",
        "results/v1/sensitivity/NAME.toml",
        "DIR/steps.csv",
        "runs/sim/",
        "osl_lite.sim.check.check_env",
        "tools/{plot_trials,plume_map}.py",
        "controller.obstacle.guard_side_m",
        "scenario.sensors.camera",
        "robot.safety.stale_laser_s",
    ],
)
def test_a_right_path_or_module_passes(token, check_docs):
    problems = []
    check_docs._check_token(token, "doc:1", problems, inline=True)
    assert problems == []


@pytest.mark.parametrize(
    ("code", "complaint"),
    [
        ("osl-lite simulate --seed 0", "osl-lite simulate is no subcommand"),
        ("osl-lite sim --speed 3", "osl-lite sim has no option --speed"),
        ("osl-lite emulate [--laser PATH]", "osl-lite emulate has no option --laser"),
        ("osl-lite sim --scenario nowhere-v1", "no scenario nowhere-v1"),
        ("osl-lite trials --method magic --trials 1", "no method magic"),
        ("osl-lite experiment table9 --trials 10", "no experiment table9"),
    ],
)
def test_a_wrong_command_is_reported(code, complaint, check_docs):
    problems = []
    check_docs._check_commands(code, "doc:1", check_docs._subcommands(), problems)
    assert len(problems) == 1 and complaint in problems[0]


def test_a_right_command_passes(check_docs):
    problems = []
    for code in (
        ".venv/bin/osl-lite sim --scenario fusion-turbulent-v1 --method fusion --seed 0",
        "osl-lite trials --scenario ID --method M --trials N --json out.json",
        "osl-lite experiment trace-table2 --trials 10 --json results/v1/trace-table2-10.json",
        "osl-lite run [--laser PATH] [--camera none\\|INDEX]  # a comment --nothing",
        "journalctl -u osl-lite -f",
    ):
        check_docs._check_commands(code, "doc:1", check_docs._subcommands(), problems)
    assert problems == []


def test_a_step_log_column_that_does_not_exist_is_reported(check_docs):
    problems = []
    text = "read the `behaviour` and\n`odour_colour` columns; the `t` column"
    check_docs.check_log_columns(text, "doc", problems)
    assert problems == ["doc:1: the step log has no column odour_colour"]


def test_a_wrong_toml_block_is_reported(tmp_path, monkeypatch, check_docs):
    (tmp_path / "docs").mkdir()
    (tmp_path / "README.md").write_text("```toml\n[controller.motion]\ncruise_mps = 9.0\n```\n")
    monkeypatch.setattr(check_docs, "README", tmp_path / "README.md")
    monkeypatch.setattr(check_docs, "DOCS", tmp_path / "docs")
    monkeypatch.setattr(check_docs, "ROOT", tmp_path)
    problems = []
    check_docs.check_toml_blocks(problems)
    assert len(problems) == 1 and "controller.motion.cruise_mps" in problems[0]


def test_a_wrong_grid_file_block_is_reported(tmp_path, monkeypatch, check_docs):
    """A block with a [sweep] table is checked as a sweep's grid file, every cell."""
    grid = '[sweep]\nscenarios = ["fusion-laminar-v1"]\nmethods = ["bayes"]\ntrials = 1\n'
    (tmp_path / "docs").mkdir()
    (tmp_path / "README.md").write_text(f"```toml\n{grid}```\n")
    (tmp_path / "docs" / "a.md").write_text(
        f'```toml\n{grid}[grid]\n"controller.bayes.cell_m" = [0.1, 9.0]\n```\n'
    )
    monkeypatch.setattr(check_docs, "README", tmp_path / "README.md")
    monkeypatch.setattr(check_docs, "DOCS", tmp_path / "docs")
    monkeypatch.setattr(check_docs, "ROOT", tmp_path)
    problems = []
    check_docs.check_toml_blocks(problems)
    assert len(problems) == 1 and problems[0].startswith("docs/a.md:1: ")
    assert "controller.bayes.cell_m = 9.0 is out of range" in problems[0]


# --------------------------------------------------- every part documented, every result filed
def test_simulator_doc_names_every_module_of_the_simulator():
    """docs/simulator.md names each module (or package) of osl_lite/sim/ as
    `osl_lite.sim.NAME`, which check_docs resolves."""
    text = (ROOT / "docs" / "simulator.md").read_text()
    sim = ROOT / "osl_lite" / "sim"
    parts = sorted(
        p.stem if p.is_file() else p.name
        for p in sim.iterdir()
        if (p.suffix == ".py" and p.name != "__init__.py") or (p / "__init__.py").is_file()
    )
    assert len(parts) > 10
    missing = [name for name in parts if f"`osl_lite.sim.{name}`" not in text]
    assert missing == [], f"docs/simulator.md does not name {missing}"


def test_results_of_a_scenario_version_are_in_its_folder():
    """A JSON under results/vN/ names scenarios of version N only (a behaviour-share file
    names none); one directly under results/ names none (bench.json, Farrell's open field)."""
    checked = 0
    for path in sorted((ROOT / "results").rglob("*.json")):
        data = json.loads(path.read_text())
        cells = data.get("cells", [data]) if isinstance(data, dict) else []
        scenarios = {c["scenario"] for c in cells if isinstance(c, dict) and "scenario" in c}
        folder = path.relative_to(ROOT / "results").parts[0]
        if folder == path.name:
            assert scenarios == set(), path
        else:
            assert re.fullmatch(r"v\d+", folder), path
            assert all(s.endswith(f"-{folder}") for s in scenarios), path
            checked += bool(scenarios)
    assert checked > 20


def test_layout_names_packages_not_modules(check_docs):
    units = check_docs.package_units()
    assert "osl_lite/sim/" in units and "osl_lite/arbiter.py" in units
    assert not any(u.startswith("osl_lite/sim/") and u.endswith(".py") for u in units)
    problems = []
    text = "## Layout\n\n```\nosl_lite/   x\n  {arbiter,methods}.py   y\n```\n"
    check_docs.check_layout(text, problems)
    assert "README.md: the layout does not name osl_lite/sim/" in problems
    assert not any("arbiter.py" in p or "methods.py" in p for p in problems)


def test_module_index_names_every_module_with_its_docstring(check_docs):
    rows = table_rows(check_docs.module_index())
    named = {r[0].strip("`") for r in rows}
    for path in (ROOT / "osl_lite").rglob("*.py"):
        relative = path.relative_to(ROOT).as_posix()
        expected = relative.removesuffix("__init__.py") if path.name == "__init__.py" else relative
        assert expected in named
    assert all(r[1] for r in rows), "a module without a docstring"
