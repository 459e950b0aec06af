"""Each robot run in its own folder under --out, a `latest` link, pruning past keep_runs."""

import os

import pytest

from osl_lite.hw.run_records import LATEST, RunRecords
from osl_lite.outputs import OutputError

T0 = 1_797_000_000.0  # a fixed UTC time [s since the epoch]


def test_each_run_gets_its_own_folder_and_latest_follows(tmp_path):
    records = RunRecords(tmp_path / "out", keep_runs=10)
    first = records.new_run(T0)
    same_second = records.new_run(T0)
    later = records.new_run(T0 + 61)
    assert first.name == "20261211T144000Z"
    assert same_second.name == "20261211T144000Z-1"
    assert later.name == "20261211T144101Z"
    assert os.readlink(tmp_path / "out" / LATEST) == later.name  # relative: the tree moves
    assert records.runs() == [first, same_second, later]


def test_only_the_oldest_past_keep_runs_are_removed_and_nothing_else(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "analysis").mkdir()
    records = RunRecords(out, keep_runs=3)
    made = [records.new_run(T0 + k) for k in range(5)]
    assert records.runs() == made[2:]
    assert (out / "notes.txt").read_text() == "mine" and (out / "analysis").is_dir()


def test_check_refuses_a_file_or_a_latest_that_is_not_a_link_and_creates_nothing(tmp_path):
    a_file = tmp_path / "file"
    a_file.write_text("x")
    with pytest.raises(OutputError, match="exists and is not a directory"):
        RunRecords(a_file, keep_runs=3).check()
    with pytest.raises(OutputError, match="not a directory"):
        RunRecords(a_file / "out", keep_runs=3).check()
    out = tmp_path / "out"
    (out / LATEST).mkdir(parents=True)
    with pytest.raises(OutputError, match="is not a link"):
        RunRecords(out, keep_runs=3).check()
    RunRecords(tmp_path / "new" / "deeper", keep_runs=3).check()
    assert not (tmp_path / "new").exists()
