"""Check README.md and docs/*.md against the code and the results they describe.

    python tools/check_docs.py            # check: one line per problem, exit status 1 if any
    python tools/check_docs.py --write    # regenerate the generated sections, then check

A generated section sits between two marker comments,

    <!-- begin generated: NAME (python tools/check_docs.py --write) -->
    ...
    <!-- end generated: NAME -->

and is rewritten from the code or from the JSON under results/ (GENERATORS says which);
by hand it is never edited. Each result renders its own table beside its definition (an
experiment's in osl_lite/experiment_tables.py, a bench group's in its osl_lite/bench/
module, a sweep's in osl_lite/sweep/run.py, a lab comparison's in osl_lite/lab/compare.py,
a plume's patchiness in osl_lite/sim/plume_stats.py, the behaviour table in
osl_lite/methods.py, the --config keys in osl_lite/params.py, behaviour shares in
tools/behaviour_time.py); this script only reads the
stored results, hands them over and splices what comes back, besides the command-line
table and docs/layout.md's module index, which it reads off the parser and the docstrings.
The check fails when a section differs from what the code or the results would write now.
Besides, it checks:

- every path in README.md's layout block exists (a name ending in / is a folder; `{a,b}.py`
  names two files) and every package and top-level module of osl_lite/ is named there;
- every backticked repository path (first segment one of REPO_ROOTS) in README.md and
  docs/*.md exists, and every backticked `osl_lite.x.y` names a module or its attribute;
- every `osl-lite SUBCOMMAND` is a real subcommand of `osl_lite.cli.build_parser()`, each
  `--option` after it is one of that subcommand's options, and a lower-case `--scenario`,
  `--method` or experiment name is one that exists;
- README.md shows the two set-up commands exactly, and .ci/run runs the test command's steps;
- every ```toml block is a valid `--config` file (the CLI's own loaders), or, with a
  [sweep] table, a valid sweep grid file, every cell checked (osl_lite/sweep/grid.py), or,
  with `walls`, a valid site file (osl_lite/site.py);
- every backticked `controller.*`, `robot.*` or `scenario.*` key is one a --config file
  may set;
- every "`a` and `b` columns" names columns of the step log (`osl_lite.steplog.COLUMNS`).

Nothing is run: no trial, no benchmark. The generated tables read the JSON files that
`osl-lite experiment ... --json` and `osl-lite bench --json` wrote.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import importlib
import importlib.util
import json
import re
import sys
import tomllib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = ROOT / "docs"

# A backticked token whose first segment is one of these is a path that must exist.
REPO_ROOTS = (
    "osl_lite",
    "tools",
    "tests",
    "results",
    "docs",
    "examples",
    "firmware_protocol",
    ".ci",
)

BEGIN = re.compile(r"<!-- begin generated: ([\w-]+) \(python tools/check_docs\.py --write\) -->")
END = "<!-- end generated: {name} -->"
FENCE = re.compile(r"^```(\w*)\s*$")
INLINE_CODE = re.compile(r"`([^`\n]+)`")
MD_BAR = "\\|"  # a bar inside a Markdown table cell
PLACEHOLDER = re.compile(r"^[A-Z][A-Z0-9_]*(\.\w+)?$|[<>*]|\.\.\.")


# ----------------------------------------------------------------------- generated sections
# Each section is rendered by the module that defines its result (a `markdown_table` or
# the like beside the code that writes the JSON); here the stored results are only read
# and handed over.
def _load(relative: str) -> dict[str, Any]:
    return json.loads((ROOT / relative).read_text())


def _tool(name: str) -> Any:
    """tools/NAME.py as a module (a tool renders the JSON it writes)."""
    path = Path(__file__).resolve().parent / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _usage(parser: argparse.ArgumentParser) -> str:
    parts = []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        if isinstance(action, argparse._SubParsersAction):  # `osl-lite site check FILE ...`
            nested = [f"{name} {_usage(sub)}".strip() for name, sub in action.choices.items()]
            parts.append(f"[{' | '.join(nested)}]")
            continue
        if not action.option_strings:
            parts.append(f"[{action.dest}]" if action.nargs == "?" else action.dest)
            continue
        flag = action.option_strings[0]
        if action.nargs == 0:
            text = flag
        else:
            text = f"{flag} {action.metavar or action.dest.upper()}"
        parts.append(text if action.required else f"[{text}]")
    return " ".join(parts)


def command_line() -> str:
    """Every subcommand of `osl-lite`, its options and its one-line help."""
    from osl_lite.cli import build_parser

    helps = {a.dest: a.help for a in _subparsers_action(build_parser())._choices_actions}
    lines = ["| command | what it does |", "|---|---|"]
    for name, sub in _subcommands().items():
        usage = _usage(sub)
        command = f"osl-lite {name} {usage}".rstrip()
        lines.append(f"| `{command.replace('|', MD_BAR)}` | {helps[name]} |")
    return "\n".join(lines)


def module_index() -> str:
    """Every module of osl_lite/ and tools/, with the first paragraph of its docstring."""
    lines = ["| module | what it holds |", "|---|---|"]
    for top in ("osl_lite", "tools"):
        for path in sorted((ROOT / top).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            doc = ast.get_docstring(tree) or ""
            first = " ".join(doc.split("\n\n")[0].split())
            if path.name == "__init__.py":
                relative = path.parent.relative_to(ROOT).as_posix() + "/"
            else:
                relative = path.relative_to(ROOT).as_posix()
            lines.append(f"| `{relative}` | {first.replace('|', MD_BAR)} |")
    return "\n".join(lines)


def _config_roots() -> dict[str, Any]:
    """What a --config file's `controller.*`, `robot.*` and `scenario.*` keys set."""
    from osl_lite.config import ControllerConfig
    from osl_lite.hw.params import RobotIoParams
    from osl_lite.sim.scenarios import get_scenario

    return {
        "controller": ControllerConfig(),
        "robot": RobotIoParams(),
        "scenario": get_scenario("fusion-turbulent-v1"),
    }


def configuration_reference() -> str:
    """Every `--config` key: controller and robot defaults, and the scenario keys."""
    from osl_lite.params import reference_rows

    lines = ["| key | default | unit | bounds | source |", "|---|---|---|---|---|"]
    for section, obj in _config_roots().items():
        lines.extend(reference_rows(f"{section}.", obj))
    return "\n".join(lines)


def _variants(folder: str) -> list[tuple[str, str, dict[str, Any]]]:
    """(name, its settings, its results) of every NAME.toml with its NAME.json in `folder`."""
    from osl_lite.experiment_tables import settings_text

    return [
        (
            toml_path.stem,
            settings_text(tomllib.loads(toml_path.read_text())),
            _load(str(toml_path.with_suffix(".json").relative_to(ROOT))),
        )
        for toml_path in sorted((ROOT / folder).glob("*.toml"))
    ]


def fusion_bayes_behaviours() -> str:
    """tools/behaviour_time.py's shares of every JSON in results/v1/fusion-bayes-behaviours/,
    by airflow, fusion before fusion-bayes."""
    files = sorted(
        (ROOT / "results/v1/fusion-bayes-behaviours").glob("*.json"),
        key=lambda f: (f.stem.split("-")[0], len(f.stem)),
    )
    if not files:
        raise ValueError("results/v1/fusion-bayes-behaviours/ holds no JSON")
    runs = [(f.stem, json.loads(f.read_text())) for f in files]
    return _tool("behaviour_time").comparison_table(runs)


def _generators() -> dict[tuple[str, str], Callable[[], str]]:
    """(file relative to the repository root, section name) -> what writes its section."""
    from osl_lite import experiment_tables as et
    from osl_lite.bench import detector, planners, plume, policy, serial
    from osl_lite.bench import run as bench_run
    from osl_lite.lab import compare
    from osl_lite.methods import behaviour_table_markdown
    from osl_lite.sim.plume_stats import patchiness_table
    from osl_lite.sweep import run as sweep_run

    def at(version: int, name: str) -> dict[str, Any]:
        return _load(f"results/v{version}/{name}.json")

    def bench(render: Callable[[dict], str]) -> Callable[[], str]:
        return lambda: render(_load("results/bench.json"))

    def sweep_table(name: str) -> Callable[[], str]:
        return lambda: sweep_run.markdown_table(_load(f"results/v1/sweeps/{name}/summary.json"))

    def versioned(v: int, suffix: str) -> dict[tuple[str, str], Callable[[], str]]:
        return {
            ("docs/results.md", f"fusion-table3{suffix}"): lambda: et.fusion_table3(
                at(v, "fusion-table3"), v
            ),
            ("docs/results.md", f"fusion-targets{suffix}"): lambda: et.fusion_targets(
                at(v, "fusion-table3"), v
            ),
            ("docs/results.md", f"trace-table2{suffix}"): lambda: et.trace_table2(
                at(v, "trace-table2-10"), at(v, "trace-table2-100"), v
            ),
            ("docs/results.md", f"trace-unseen{suffix}"): lambda: et.trace_unseen(
                at(v, "trace-unseen-100"), v
            ),
            ("docs/fusion-bayes.md", f"fusion-bayes{suffix}"): lambda: et.fusion_bayes_table(
                at(v, "fusion-bayes"), v
            ),
            ("docs/fusion-bayes.md", f"fusion-bayes-targets{suffix}"): (
                lambda: et.fusion_bayes_targets(at(v, "fusion-bayes"), v)
            ),
            ("docs/policies.md", f"policy-results{suffix}"): lambda: et.policy_results(
                at(v, "trace-table2-10"), at(v, "trace-table2-100"), at(v, "trace-unseen-100"), v
            ),
        }

    generators: dict[tuple[str, str], Callable[[], str]] = {
        ("README.md", "behaviour-table"): behaviour_table_markdown,
        ("README.md", "command-line"): command_line,
        ("README.md", "results-by-plume"): lambda: et.results_by_plume(
            {v: at(v, "fusion-table3") for v in (1, 2, 3)},
            at(3, "lab-compare-one-fan"),
        ),
        ("README.md", "trace-by-plume"): lambda: et.trace_by_plume(
            {v: (at(v, "trace-table2-100"), at(v, "trace-unseen-100")) for v in (1, 2)}
        ),
        ("docs/lab.md", "lab-compare-one-fan"): lambda: compare.markdown_table(
            at(3, "lab-compare-one-fan")
        ),
        ("docs/plume.md", "arena-patchiness"): lambda: patchiness_table(
            [at(int(s[-1]), f"plume-stats-{s}") for s in ARENA_STATS]
        ),
        ("docs/results.md", "fusion-sensitivity"): lambda: et.fusion_sensitivity(
            at(1, "fusion-table3"), _variants("results/v1/sensitivity")
        ),
        ("docs/results.md", "trace-sensitivity"): lambda: et.trace_sensitivity(
            at(1, "trace-unseen-100"), _variants("results/v1/trace-sensitivity")
        ),
        ("docs/fusion-bayes.md", "fusion-bayes-behaviours"): fusion_bayes_behaviours,
        ("docs/configuration.md", "configuration-reference"): configuration_reference,
        ("docs/layout.md", "module-index"): module_index,
        ("docs/benchmarks.md", "bench-controller"): bench(bench_run.markdown_table),
        ("docs/benchmarks.md", "bench-planners"): bench(planners.markdown_table),
        ("docs/benchmarks.md", "bench-serial"): bench(serial.markdown_table),
        ("docs/benchmarks.md", "bench-plume"): bench(plume.markdown_table),
        ("docs/benchmarks.md", "bench-policy"): bench(policy.markdown_table),
        ("docs/benchmarks.md", "bench-detector"): bench(detector.markdown_table),
    }
    for name in ("fusion-bayes-parts", "fusion-bayes-map"):
        generators["docs/fusion-bayes.md", f"sweep-{name}"] = sweep_table(name)
    for v in (1, 2):  # the same tables of each scenario version; -v1's sections unsuffixed
        generators.update(versioned(v, "" if v == 1 else f"-v{v}"))
    # -v3, the lab's arena, has fusion-bayes's tables (its Table 3 is the README's column)
    generators["docs/fusion-bayes.md", "fusion-bayes-v3"] = lambda: et.fusion_bayes_table(
        at(3, "fusion-bayes"), 3
    )
    generators["docs/fusion-bayes.md", "fusion-bayes-targets-v3"] = lambda: et.fusion_bayes_targets(
        at(3, "fusion-bayes"), 3
    )
    return generators


# the arenas of docs/plume.md's patchiness table (results/vN/plume-stats-ID.json)
ARENA_STATS = (
    "fusion-laminar-v1",
    "fusion-laminar-v2",
    "fusion-turbulent-v1",
    "fusion-turbulent-v2",
    "trace-table2-v1",
    "trace-table2-v2",
)
GENERATORS = _generators()


def regenerate(text: str, relative: str, problems: list[str]) -> str:
    """`text` with every generated section rewritten; a broken marker is a problem."""
    out = []
    position = 0
    seen = set()
    for match in BEGIN.finditer(text):
        name = match.group(1)
        end_marker = END.format(name=name)
        end = text.find(end_marker, match.end())
        if end < 0:
            problems.append(f"{relative}: section {name!r} has no {end_marker!r}")
            continue
        generator = GENERATORS.get((relative, name))
        if generator is None:
            problems.append(f"{relative}: no generator for section {name!r}")
            continue
        seen.add(name)
        try:
            body = generator()
        except (OSError, KeyError, ValueError) as exc:  # a results file missing or changed
            problems.append(f"{relative}: section {name!r} cannot be generated: {exc!r}")
            continue
        out.append(text[position : match.end()])
        out.append("\n" + body + "\n")
        position = end
    out.append(text[position:])
    for file, name in GENERATORS:
        if file == relative and name not in seen:
            problems.append(f"{relative}: generated section {name!r} is missing")
    return "".join(out)


# ------------------------------------------------------------------------------ the checks
def _subparsers_action(parser: argparse.ArgumentParser) -> argparse._SubParsersAction:
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    from osl_lite.cli import build_parser

    return dict(_subparsers_action(build_parser()).choices)


def documents() -> list[Path]:
    return [README, *sorted(DOCS.glob("*.md"))]


def code_spans(text: str) -> Iterator[tuple[int, str, str]]:
    """(line number, language, code) for every inline span and every fenced-block line."""
    language = None
    for number, line in enumerate(text.splitlines(), 1):
        fence = FENCE.match(line)
        if fence:
            language = None if language is not None else fence.group(1)
            continue
        if language is not None:
            yield number, language or "text", line
        else:
            for match in INLINE_CODE.finditer(line):
                yield number, "inline", match.group(1)


def layout_paths(text: str) -> list[tuple[int, str]]:
    """(line number, path) of every entry in the first code block under '## Layout'.

    Each line is one entry: its name first, then what it holds; two more spaces of indent
    than a folder's line put an entry inside that folder."""
    lines = text.splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if line.strip() == "## Layout")
        fence = next(i for i in range(start, len(lines)) if FENCE.match(lines[i]))
    except StopIteration:
        return []
    stack: list[tuple[int, str]] = []  # (indent, folder path)
    paths = []
    for i in range(fence + 1, len(lines)):
        line = lines[i]
        if FENCE.match(line):
            break
        if not line.strip():
            continue
        indent = len(line) - len(line.lstrip())
        name = line.split()[0]
        while stack and stack[-1][0] >= indent:
            stack.pop()
        parent = stack[-1][1] if stack else ""
        for expanded in _expand_braces(name):
            paths.append((i + 1, parent + expanded))
        if name.endswith("/"):
            stack.append((indent, parent + name))
    return paths


def _expand_braces(name: str) -> list[str]:
    match = re.search(r"\{([^{}]*)\}", name)
    if not match:
        return [name]
    head, tail = name[: match.start()], name[match.end() :]
    return [e for part in match.group(1).split(",") for e in _expand_braces(head + part + tail)]


def check_layout(text: str, problems: list[str]) -> None:
    """Every path in the layout block exists, and every package and top-level module of
    osl_lite/ is in it (docs/layout.md's generated index names every module)."""
    paths = layout_paths(text)
    if not paths:
        problems.append("README.md: no '## Layout' section with a code block")
        return
    for number, path in paths:
        target = ROOT / path
        ok = target.is_dir() if path.endswith("/") else target.is_file()
        if not ok:
            problems.append(f"README.md:{number}: layout names {path}, which does not exist")
    named = {p for _, p in paths}
    for unit in package_units():
        if unit not in named:
            problems.append(f"README.md: the layout does not name {unit}")


def package_units() -> list[str]:
    """Each package of osl_lite/ (`osl_lite/sim/`) and each module at its top level
    (`osl_lite/arbiter.py`): what the README's layout names, one line each or in braces."""
    units = []
    for entry in sorted((ROOT / "osl_lite").iterdir()):
        relative = entry.relative_to(ROOT).as_posix()
        if entry.is_dir() and (entry / "__init__.py").is_file():
            units.append(relative + "/")
        elif entry.suffix == ".py" and entry.name != "__init__.py":
            units.append(relative)
    return units


def _is_repo_path(token: str) -> bool:
    return "/" in token and token.split("/")[0] in REPO_ROOTS


def check_paths_and_commands(problems: list[str]) -> None:
    subcommands = _subcommands()
    for document in documents():
        relative = document.relative_to(ROOT).as_posix()
        text = document.read_text()
        for match in re.finditer(r"!?\[[^\]]*\]\(([^)\s]+)\)", text):
            link = match.group(1)
            if "://" in link or link.startswith("#"):
                continue
            target = (document.parent / link.split("#")[0]).resolve()
            if not target.exists():
                number = text.count("\n", 0, match.start()) + 1
                problems.append(f"{relative}:{number}: link to {link}, which does not exist")
        check_log_columns(text, relative, problems)
        for number, language, code in code_spans(text):
            where = f"{relative}:{number}"
            if language == "toml":
                continue
            for token in re.split(r"[\s,;()'\"=]+", code):
                token = token.rstrip(".:")
                _check_token(token, where, problems, inline=language == "inline")
            _check_commands(code, where, subcommands, problems)


LOG_COLUMNS = re.compile(r"((?:`\w+`(?:,\s*|\s+and\s+))*`\w+`)\s+columns?\b")


def check_log_columns(text: str, relative: str, problems: list[str]) -> None:
    """Every `name` in "the `a` and `b` columns" is a column of the step log."""
    from osl_lite.steplog import COLUMNS

    for match in LOG_COLUMNS.finditer(text):
        number = text.count("\n", 0, match.start()) + 1
        for name in re.findall(r"`(\w+)`", match.group(1)):
            if name not in COLUMNS:
                problems.append(f"{relative}:{number}: the step log has no column {name}")


def _check_token(token: str, where: str, problems: list[str], inline: bool) -> None:
    if inline and re.fullmatch(r"(controller|robot|scenario)(\.\w+)+", token):
        if not _is_config_key(token):
            problems.append(f"{where}: {token} is no --config key")
        return
    if re.fullmatch(r"osl_lite(\.\w+)+", token):
        if not _resolves(token):
            problems.append(f"{where}: {token} is no module or attribute")
        return
    if not _is_repo_path(token):
        if inline and token.endswith(".py") and "/" in token and not token.startswith("/"):
            problems.append(f"{where}: write {token} from the repository root")
        return
    segments = token.rstrip("/").split("/")
    kept = []
    for segment in segments:
        if PLACEHOLDER.search(segment):
            break
        kept.append(segment)
    if len(kept) < len(segments):  # a pattern: its fixed part must exist
        if not (ROOT / "/".join(kept)).is_dir():
            problems.append(f"{where}: {'/'.join(kept)}/ does not exist")
        return
    for expanded in _expand_braces(token):
        target = ROOT / expanded
        ok = target.is_dir() if expanded.endswith("/") else target.exists()
        if not ok:
            problems.append(f"{where}: {expanded} does not exist")


def _is_config_key(dotted: str) -> bool:
    """A `controller.*`, `robot.*` or `scenario.*` key that a --config file may set."""
    section, *keys = dotted.split(".")
    obj: Any = _config_roots()[section]
    for key in keys:
        if not dataclasses.is_dataclass(obj) or key not in {
            f.name for f in dataclasses.fields(obj)
        }:
            return False
        obj = getattr(obj, key)
    return True


def _resolves(dotted: str) -> bool:
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj: Any = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attribute in parts[cut:]:
            if not hasattr(obj, attribute):
                return False
            obj = getattr(obj, attribute)
        return True
    return False


def _check_commands(
    code: str,
    where: str,
    subcommands: dict[str, argparse.ArgumentParser],
    problems: list[str],
) -> None:
    from osl_lite.experiments import EXPERIMENTS
    from osl_lite.methods import METHODS
    from osl_lite.sim.scenarios import SCENARIOS

    for match in re.finditer(r"(?:^|[\s/])osl-lite\s+([a-z][\w-]*)(.*)", code):
        name, rest = match.group(1), match.group(2)
        if name not in subcommands:
            problems.append(f"{where}: osl-lite {name} is no subcommand")
            continue
        rest = re.split(r"&&|;|(?<!\\)\|(?!\|)|\s#", rest)[0]
        parser = subcommands[name]
        options = {s for a in parser._actions for s in a.option_strings}
        tokens = rest.split()
        for action in parser._actions:  # a nested action (`osl-lite site check`): its options
            if isinstance(action, argparse._SubParsersAction):
                for word in tokens:
                    nested = action.choices.get(word.lstrip("["))
                    if nested is not None:
                        options |= {s for a in nested._actions for s in a.option_strings}
        for i, token in enumerate(tokens):
            option = re.match(r"\[?(--?[a-z][\w-]*)", token)
            if option and option.group(1) not in options:
                problems.append(f"{where}: osl-lite {name} has no option {option.group(1)}")
            value = tokens[i + 1] if i + 1 < len(tokens) else ""
            if not re.fullmatch(r"[a-z][\w.-]*", value):
                continue
            if token == "--scenario" and value not in SCENARIOS:
                problems.append(f"{where}: no scenario {value}")
            if token == "--method" and value not in METHODS:
                problems.append(f"{where}: no method {value}")
        experiment = tokens[0] if name == "experiment" and tokens else ""
        if re.fullmatch(r"[a-z][\w-]*", experiment) and experiment not in EXPERIMENTS:
            problems.append(f"{where}: no experiment {experiment}")


def check_toml_blocks(problems: list[str]) -> None:
    from osl_lite.config import ConfigError, load_controller_config, split_sections
    from osl_lite.hw.params import RobotIoParams
    from osl_lite.params import override
    from osl_lite.site import site_from_dict
    from osl_lite.sweep.grid import check_cells, parse_grid
    from osl_lite.trials import resolve_scenario

    for document in documents():
        relative = document.relative_to(ROOT).as_posix()
        block: list[str] | None = None
        start = 0
        for number, line in enumerate(document.read_text().splitlines(), 1):
            fence = FENCE.match(line)
            if fence and block is None and fence.group(1) == "toml":
                block, start = [], number
            elif fence and block is not None:
                try:
                    data = tomllib.loads("\n".join(block))
                    if "sweep" in data:
                        check_cells(parse_grid(data))
                        block = None
                        continue
                    if "walls" in data:  # a site file (osl_lite/site.py)
                        site_from_dict(data)
                        block = None
                        continue
                    robot = data.pop("robot", {})
                    controller, scenario = split_sections(data)
                    load_controller_config(controller)
                    resolve_scenario("fusion-turbulent-v1", scenario)
                    override(RobotIoParams(), robot, "robot.")
                except (tomllib.TOMLDecodeError, ConfigError) as exc:
                    problems.append(f"{relative}:{start}: the toml block is no valid config: {exc}")
                block = None
            elif block is not None:
                block.append(line)


# The README's two set-up commands, exactly; CI's .ci/run runs the second one's steps.
SETUP_COMMANDS = (
    "python3 -m venv .venv && .venv/bin/pip install -e '.[plot]' && "
    ".venv/bin/osl-lite sim --scenario fusion-turbulent-v1 --method fusion --seed 0",
    "python3 -m venv .venv && .venv/bin/pip install -e '.[test,plot,lint,gym,cluster,foxglove]' && "
    ".venv/bin/ruff check . && .venv/bin/ruff format --check . && .venv/bin/python -m pytest",
)
CI_STEPS = (
    "pip install --quiet -e '.[test,plot,lint,gym,cluster,foxglove]'",
    "ruff check .",
    "ruff format --check .",
    "python -m pytest",
)


def check_setup_commands(text: str, ci_script: str, problems: list[str]) -> None:
    """The README shows both set-up commands as they are, and CI runs the test command."""
    lines = {line.strip() for line in text.splitlines()}
    for command in SETUP_COMMANDS:
        if command not in lines:
            problems.append(f"README.md: the set-up command is missing or changed: {command}")
    for step in CI_STEPS:
        if step not in ci_script:
            problems.append(f".ci/run does not run {step!r}, which the README's test command does")


def check(write: bool) -> list[str]:
    problems: list[str] = []
    for document in documents():
        relative = document.relative_to(ROOT).as_posix()
        text = document.read_text()
        fresh = regenerate(text, relative, problems)
        if fresh != text:
            if write:
                document.write_text(fresh)
            else:
                problems.append(
                    f"{relative}: generated sections are stale: python tools/check_docs.py --write"
                )
    for relative, _ in GENERATORS:
        if not (ROOT / relative).is_file():
            problems.append(f"{relative} is missing (it holds generated sections)")
    check_setup_commands(README.read_text(), (ROOT / ".ci" / "run").read_text(), problems)
    check_layout(README.read_text(), problems)
    check_paths_and_commands(problems)
    check_toml_blocks(problems)
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="regenerate the generated sections")
    args = parser.parse_args(argv)
    problems = check(args.write)
    for problem in problems:
        print(problem, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
