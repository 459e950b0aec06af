"""The stop path never raises: a full disk costs the record, never the stop.

Against the emulator (on simulated time): the motors are stopped first, then each
record is written best-effort, each failure one line in the log; run.json is written
with `record_errors`, or a line says why it could not be; the exit status is 3
(EXIT_RECORD_INCOMPLETE). The disk fills three ways: a file object whose writes raise
ENOSPC after some bytes (always), and a real 16 KiB tmpfs, filled before the start or
during the run (where this process may mount one: root, outside a container that
forbids it)."""

import errno
import json
import logging
import subprocess
import uuid

import pytest
from emulator_harness import motors_stopped, running_emulator, search

import osl_lite.steplog
from osl_lite.hw import robot_run
from osl_lite.hw.robot_run import EXIT_RECORD_INCOMPLETE


class FullDiskFile:
    """A text file that takes `room` characters, then fails as a full disk does."""

    def __init__(self, real, room: int) -> None:
        self.real, self.room, self.pending = real, room, 0

    def write(self, text: str) -> int:
        self.pending += len(text)
        if self.pending > self.room:  # no buffer: the write itself fails
            raise OSError(errno.ENOSPC, "No space left on device")
        return len(text)

    def flush(self) -> None:
        if self.pending > self.room:
            raise OSError(errno.ENOSPC, "No space left on device")
        self.room -= self.pending
        self.pending = 0

    @property
    def closed(self) -> bool:
        return self.real.closed

    def close(self) -> None:
        try:
            self.flush()
        finally:
            self.real.close()


def no_space(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def assert_one_line_each(caplog):
    """Every message of the run is one line, none with a traceback."""
    for record in caplog.records:
        assert record.exc_info is None, record.getMessage()
        assert "\n" not in record.getMessage()


def test_a_disk_that_fills_mid_run_costs_the_record_not_the_stop(tmp_path, monkeypatch, caplog):
    real_open = open
    monkeypatch.setattr(
        osl_lite.steplog, "open", lambda *a, **k: FullDiskFile(real_open(*a, **k), 3000), False
    )
    monkeypatch.setattr(robot_run, "write_text_atomic", no_space)
    caplog.set_level(logging.INFO, "osl_lite")
    with running_emulator() as emulator:
        summary = search(emulator, tmp_path / "run", time_limit_s=5.0)
        assert motors_stopped(emulator)
    assert summary.motors_stopped and summary.exit_code == EXIT_RECORD_INCOMPLETE
    step_error, json_error = summary.record_errors
    assert "steps.csv: rows after" in step_error and "No space left on device" in step_error
    assert "run.json" in json_error and "No space left on device" in json_error
    messages = [r.getMessage() for r in caplog.records]
    assert sum(m.startswith("step log: ") for m in messages) == 1  # reported once
    assert sum(m.startswith("run.json not written: ") for m in messages) == 1
    stopped = next(i for i, m in enumerate(messages) if m.startswith("stopped ("))
    assert "motors stopped" in messages[stopped]
    assert_one_line_each(caplog)


def test_a_step_log_that_cannot_open_leaves_run_json_saying_so(tmp_path, monkeypatch, caplog):
    monkeypatch.setattr(osl_lite.steplog, "open", no_space, False)
    caplog.set_level(logging.INFO, "osl_lite")
    with running_emulator() as emulator:
        summary = search(emulator, tmp_path / "run", time_limit_s=3.0)
    assert summary.motors_stopped and summary.exit_code == EXIT_RECORD_INCOMPLETE
    written = json.loads((tmp_path / "run" / "latest" / "run.json").read_text())
    assert written["exit_code"] == EXIT_RECORD_INCOMPLETE
    (error,) = written["record_errors"]
    assert "steps.csv: not written: No space left on device" in error
    assert_one_line_each(caplog)


def test_no_run_folder_at_all_is_one_line_and_status_3(tmp_path, monkeypatch, caplog):
    monkeypatch.setattr(robot_run.RunRecords, "new_run", no_space)
    caplog.set_level(logging.INFO, "osl_lite")
    with running_emulator() as emulator:
        summary = search(emulator, tmp_path / "run", time_limit_s=3.0)
        assert motors_stopped(emulator)
    assert summary.motors_stopped and summary.exit_code == EXIT_RECORD_INCOMPLETE
    assert len(summary.record_errors) == 2  # the folder at the start, and for run.json
    messages = [r.getMessage() for r in caplog.records]
    assert any(m.startswith("run.json not written: no run folder") for m in messages)
    assert_one_line_each(caplog)


@pytest.fixture
def small_tmpfs(tmp_path):
    """A 16 KiB tmpfs, or a skip where this process may not mount one."""
    where = tmp_path / "disk"
    where.mkdir()
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=16k", f"osl-{uuid.uuid4().hex[:8]}", str(where)],
        capture_output=True,
    )
    if mounted.returncode != 0:
        pytest.skip("cannot mount a tmpfs here (not root, or not allowed)")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


@pytest.mark.parametrize("filled_first", [True, False], ids=["full-before", "fills-mid-run"])
def test_a_real_full_tmpfs(small_tmpfs, caplog, filled_first):
    caplog.set_level(logging.INFO, "osl_lite")
    if filled_first:  # every block taken before the run starts
        with open(small_tmpfs / "filler", "wb") as handle:
            try:
                handle.write(b"\0" * (1 << 20))
            except OSError:
                pass
    with running_emulator() as emulator:
        summary = search(emulator, small_tmpfs / "run", time_limit_s=8.0)
        assert motors_stopped(emulator)
    assert summary.motors_stopped and summary.exit_code == EXIT_RECORD_INCOMPLETE
    assert summary.record_errors and all("No space" in e for e in summary.record_errors)
    assert_one_line_each(caplog)
