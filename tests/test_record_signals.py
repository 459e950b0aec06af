"""A recording ended by SIGTERM is finished whole; one cut by SIGKILL is readable up to its
last chunk (`osl-lite run --record` against the emulator, on the wall clock)."""

import signal
import subprocess

import pytest
from emulator_harness import OSL_LITE, ROOT, SCENARIO, running_emulator, wait_for

from osl_lite.record import topics
from osl_lite.record.reader import protobuf_bytes_field, read_recording
from osl_lite.record.replay import replay
from osl_lite.steplog import read_log

FAR_START = SCENARIO.starts[4]  # nothing found soon: the run goes on until it is stopped
LOG_MESSAGE_FIELD = 3  # foxglove.Log: message = 3


def start_run(emulator, out) -> subprocess.Popen:
    argv = ["run", "--opencr", emulator.paths[0], "--sensors", emulator.paths[1]]
    argv += ["--start", "4", "--camera", "none", "--out", str(out), "--record"]
    return subprocess.Popen(
        OSL_LITE + argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _stopped(proc: subprocess.Popen, signum: int) -> None:
    try:
        proc.send_signal(signum)
        proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def _frame_times(recording) -> list[float]:
    return [m["t_s"] for _, m in recording.json_messages(topics.FRAME)]


@pytest.mark.realtime
def test_a_recording_ended_by_sigterm_is_complete(tmp_path):
    out = tmp_path / "runs"
    with running_emulator(start_pose=FAR_START, realtime=True) as emulator:
        proc = start_run(emulator, out)
        wait_for(lambda: emulator.velocity_writes > 12, 30, "a few steps")
        _stopped(proc, signal.SIGTERM)
    assert proc.returncode == 143
    recording = read_recording(out / "latest" / "run.mcap")
    assert recording.complete
    rows = read_log(out / "latest" / "steps.csv")
    # every logged step's frame is there; the frame of the step the signal cut (recorded
    # as it arrived, before its decision) may be there without its row
    assert len(rows) >= 5 and len(rows) <= len(_frame_times(recording)) <= len(rows) + 1
    logs = [protobuf_bytes_field(m.data, LOG_MESSAGE_FIELD) for m in recording.topic(topics.LOG)]
    assert logs[-1] == b"stopped: SIGTERM received"
    assert replay(recording).identical


@pytest.mark.realtime
def test_a_recording_cut_by_sigkill_is_readable_up_to_its_last_chunk(tmp_path):
    out = tmp_path / "runs"
    with running_emulator(start_pose=FAR_START, realtime=True) as emulator:
        proc = start_run(emulator, out)
        # the chunk is written at least once a second: wait for 2.5 s of steps
        wait_for(lambda: emulator.velocity_writes > 25, 30, "2.5 s of steps")
        _stopped(proc, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    recording = read_recording(out / "latest" / "run.mcap")
    assert not recording.complete
    assert recording.metadata["method"] == "fusion"
    times = _frame_times(recording)
    rows = read_log(out / "latest" / "steps.csv")
    # the first steps, in order, no gap: what the chunks before the cut held
    assert len(times) >= 5 and times == sorted(times) and times[0] < 0.1
    # the step log is flushed on its own schedule: after a SIGKILL either may hold more
    # steps; where both hold a step, it is the same step
    both = min(len(times), len(rows))
    assert both >= 5
    assert [round(t, 2) for t in times[:both]] == [float(r["t"]) for r in rows[:both]]
    report = replay(recording)
    assert report.identical and not report.complete and report.steps == len(times)
