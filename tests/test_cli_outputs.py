"""Results: destinations checked before the work (nothing left behind when refused),
files written whole (a temporary name, then a rename), and progress on a terminal."""

import io
import json
import os
from pathlib import Path

import pytest

import osl_lite.bench.run
import osl_lite.trials
from osl_lite.cli import main

SHORT = "[scenario]\ntime_limit_s = 0.5\n"


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.fixture
def short_config(tmp_path):
    path = tmp_path / "short.toml"
    path.write_text(SHORT)
    return str(path)


@pytest.fixture
def no_work(monkeypatch):
    """Any trial or benchmark that starts fails the test: the refusal must come first."""

    def refuse(*args, **kwargs):
        raise AssertionError("the work started before the destination was checked")

    monkeypatch.setattr(osl_lite.trials, "run_trials", refuse)
    monkeypatch.setattr(osl_lite.trials, "run_trial", refuse)
    monkeypatch.setattr(osl_lite.bench.run, "run_benchmarks", refuse)


def tree(path):
    return sorted(str(p.relative_to(path)) for p in path.rglob("*"))


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["sim", "--out", "{blocker}/sim"], "--out"),
        (["trials", "--trials", "5", "--json", "{blocker}/a/t.json"], "--json"),
        (["trials", "--trials", "5", "--json", "{folder}"], "--json"),
        (["trials", "--trials", "5", "--logs", "{blocker}/logs"], "--logs"),
        (["trials", "--trials", "5", "--logs", "{blocker}"], "--logs"),
        (["experiment", "--trials", "2", "--json", "{blocker}/e.json"], "--json"),
        (["bench", "--json", "{blocker}/b/c.json"], "--json"),
        (["bench", "--json", "{folder}"], "--json"),
    ],
)
def test_an_unwritable_destination_is_refused_before_the_work(
    capsys, tmp_path, no_work, argv, option
):
    (tmp_path / "blocker").write_text("a file where a folder is needed\n")
    (tmp_path / "folder").mkdir()
    before = tree(tmp_path)
    argv = [a.format(blocker=tmp_path / "blocker", folder=tmp_path / "folder") for a in argv]
    status = main(argv)
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1 and option in err, err
    assert tree(tmp_path) == before  # nothing left behind


def test_trials_write_the_json_and_every_log_whole(capsys, tmp_path, short_config):
    out = tmp_path / "out"
    argv = ["trials", "--trials", "3", "--workers", "2", "--seed", "4", "--config", short_config]
    argv += ["--json", str(out / "t.json"), "--logs", str(out / "logs")]
    assert main(argv) == 0
    assert json.loads((out / "t.json").read_text())["trials"] == 3
    expected = ["seed0004-start0.csv", "seed0005-start1.csv", "seed0006-start2.csv"]
    assert sorted(p.name for p in (out / "logs").iterdir()) == expected  # no temporary left
    assert sorted(p.name for p in out.iterdir()) == ["logs", "t.json"]
    for name in expected:
        lines = (out / "logs" / name).read_text().splitlines()
        assert lines[0].startswith("t,x,y") and len(lines) == 1 + 6  # 0.5 s at 10 Hz + end


def test_a_reader_never_sees_half_a_log_or_json(capsys, monkeypatch, tmp_path, short_config):
    """Each log is complete under a temporary name before it gets its own (os.replace);
    the JSON is renamed into place as well."""
    real_run_trial = osl_lite.trials.run_trial
    logs = tmp_path / "logs"
    seen = []

    def watched(scenario, method, config, seed, start, log_path=None, *log_factory):
        outcome = real_run_trial(scenario, method, config, seed, start, log_path, *log_factory)
        final = logs / osl_lite.trials.log_name(seed, start)
        seen.append((final.exists(), Path(log_path).parent == logs, Path(log_path).name))
        return outcome

    renamed = []
    real_replace = os.replace
    monkeypatch.setattr(osl_lite.trials, "run_trial", watched)
    monkeypatch.setattr(
        "osl_lite.outputs.os.replace", lambda a, b: (renamed.append(Path(b)), real_replace(a, b))
    )
    argv = ["trials", "--trials", "2", "--workers", "1", "--config", short_config]
    assert main([*argv, "--logs", str(logs), "--json", str(tmp_path / "t.json")]) == 0
    assert [(exists, same_folder) for exists, same_folder, _ in seen] == [(False, True)] * 2
    assert all(name.startswith(".seed") and name.endswith(".tmp") for _, _, name in seen)
    logs_renamed = [logs / "seed0000-start0.csv", logs / "seed0001-start1.csv"]
    assert renamed == [*logs_renamed, tmp_path / "t.json"]  # os is one module: both seen


def test_sim_leaves_only_its_results(capsys, tmp_path, short_config):
    out = tmp_path / "sim"
    assert main(["sim", "--config", short_config, "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert "steps.csv" in names and not [n for n in names if n.startswith(".")]


def test_a_failing_trial_is_one_line_from_the_pool(capsys, monkeypatch, short_config):
    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug in a worker")

    monkeypatch.setattr(osl_lite.trials, "run_trial", broken)  # the fork inherits it
    status = main(["trials", "--trials", "4", "--workers", "2", "--config", short_config])
    err = capsys.readouterr().err.strip()
    assert status == 1 and len(err.splitlines()) == 1, err
    assert "failed: ZeroDivisionError: a bug in a worker" in err and "Traceback" not in err


def test_trials_draw_progress_on_a_terminal_and_not_when_quiet(capsys, monkeypatch, short_config):
    terminal = FakeTerminal()
    monkeypatch.setenv("COLUMNS", "200")  # the whole line, whatever runs the tests
    monkeypatch.setattr("sys.stderr", terminal)
    argv = ["trials", "--trials", "3", "--workers", "1", "--config", short_config]
    assert main(argv) == 0
    drawn = terminal.getvalue()
    assert "\r" in drawn and "fusion-turbulent-v1 / fusion 3/3 100%" in drawn
    assert "found 0 (0 %)" in drawn and "elapsed" in drawn
    quiet = FakeTerminal()
    monkeypatch.setattr("sys.stderr", quiet)
    assert main([*argv, "--quiet"]) == 0
    assert quiet.getvalue() == ""


def test_no_progress_when_stderr_is_not_a_terminal(capsys, short_config):
    assert main(["trials", "--trials", "2", "--workers", "1", "--config", short_config]) == 0
    assert capsys.readouterr().err == ""


def test_experiment_progress_names_the_cell(capsys, monkeypatch, tmp_path, short_config):
    terminal = FakeTerminal()
    monkeypatch.setenv("COLUMNS", "200")  # the whole line, whatever runs the tests
    monkeypatch.setattr("sys.stderr", terminal)
    path = tmp_path / "e.json"
    argv = ["experiment", "trace-table2", "--trials", "2", "--workers", "1"]
    assert main([*argv, "--config", short_config, "--json", str(path)]) == 0
    drawn = terminal.getvalue()
    methods = ["moth", "bayes", "fnn-moth", "lstm-moth", "fnn-bayes", "lstm-bayes"]
    for number, method in enumerate(methods, 1):
        assert f"cell {number}/6 trace-table2-v2 / {method}" in drawn  # -v2 by default
    assert "12/12 " in drawn
    written = json.loads(path.read_text())
    assert [c["method"] for c in written["cells"]] == methods
    assert written["scenario_version"] == 2
    assert {c["scenario"] for c in written["cells"]} == {"trace-table2-v2"}


def test_bench_names_each_figure_prints_them_and_writes_the_json(capsys, monkeypatch, tmp_path):
    from osl_lite.bench.run import BENCH_GROUPS

    def fake_benchmarks(announce):  # the figures' names, not their (minutes long) timing
        for name in BENCH_GROUPS:
            announce(name)
        return {"machine": {"cores": 2}, "controller_step_us": {"p50": 12.5, "p99": 40.0}}

    monkeypatch.setattr(osl_lite.bench.run, "run_benchmarks", fake_benchmarks)
    monkeypatch.setenv("COLUMNS", "200")  # the whole line, names included
    terminal = FakeTerminal()
    monkeypatch.setenv("COLUMNS", "200")  # the whole line, whatever runs the tests
    monkeypatch.setattr("sys.stderr", terminal)
    path = tmp_path / "bench.json"
    assert main(["bench", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    assert "controller_step_us.p50: 12.5" in out and "machine.cores: 2" in out
    assert json.loads(path.read_text())["controller_step_us"]["p99"] == 40.0
    drawn = terminal.getvalue()
    for name in BENCH_GROUPS:
        assert f"| measuring {name}" in drawn


def test_bench_announces_every_group_it_measures(monkeypatch):
    """run_benchmarks' announcements are BENCH_GROUPS, in order (measurements stubbed)."""
    import osl_lite.bench.detector
    import osl_lite.bench.planners
    import osl_lite.bench.plume
    import osl_lite.bench.record
    import osl_lite.bench.serial
    from osl_lite.bench.run import BENCH_GROUPS, run_benchmarks

    monkeypatch.setattr(osl_lite.bench.run, "bench_fusion_trials", dict)
    monkeypatch.setattr(osl_lite.bench.planners, "bench_grid", lambda spec, n: {})
    monkeypatch.setattr(
        osl_lite.bench.planners, "bench_grid_memory", lambda spec: {"traced_growth_bytes": 0}
    )
    monkeypatch.setattr(osl_lite.bench.planners, "bench_controller_steps", lambda method: {})
    monkeypatch.setattr(osl_lite.bench.serial, "bench_serial", dict)
    monkeypatch.setattr(osl_lite.bench.plume, "bench_plume", dict)
    monkeypatch.setattr(osl_lite.bench.detector, "bench_detector", list)
    monkeypatch.setattr(osl_lite.bench.record, "bench_record", dict)
    names: list[str] = []
    run_benchmarks(names.append)
    assert [n.split(" (")[0] for n in names] == list(BENCH_GROUPS)
