"""Signals and dead streams: every long command ends on SIGINT (130) and SIGTERM (143)
within a second or two, writing nothing partial; a stalled camera is reported once and
the search goes on; an emulator stopped for 2 s is a clean stop, in one line each.

These run commands in their own processes on the wall clock (a signal needs a process
to land in), with margins of seconds."""

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from emulator_harness import OSL_LITE, ROOT, wait_for

from osl_lite.hw.camera import CameraVision, CaptureParams

pytestmark = pytest.mark.realtime

LONG = {
    "trials": ["trials", "--trials", "1000", "--workers", "2", "--json", "{out}/r.json"],
    "plume-stats": ["plume-stats", "--farrell", "--seeds", "1000", "--json", "{out}/r.json"],
    "sweep": ["sweep", "{grid}", "--out", "{out}", "--workers", "2"],
}
GRID = '[sweep]\nscenarios = ["fusion-turbulent-v1"]\nmethods = ["fusion", "bayes"]\ntrials = 500\n'


class Started:
    """A command run with stderr on a pseudo-terminal, so that it draws its progress
    line: the line's first appearance says the work has begun (imports and checks
    done, whatever the machine's load), and only then does the signal go."""

    def __init__(self, argv: list[str]) -> None:
        master, slave = os.openpty()
        self.proc = subprocess.Popen(
            argv,
            cwd=ROOT,
            stdout=subprocess.DEVNULL,
            stderr=slave,
            text=True,
            env={**os.environ, "COLUMNS": "200"},
        )
        os.close(slave)
        self.text = ""
        self._master = master
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        while True:
            try:
                chunk = os.read(self._master, 4096)
            except OSError:  # the other end closed
                return
            if not chunk:
                return
            self.text += chunk.decode(errors="replace")

    def wait_for_progress(self, what: str, timeout_s: float = 60.0) -> None:
        wait_for(lambda: what in self.text or self.proc.poll() is not None, timeout_s, what)
        assert self.proc.poll() is None, self.text

    def stop(self, signum: int) -> tuple[int, str, float]:
        sent = time.monotonic()
        self.proc.send_signal(signum)
        try:
            status = self.proc.wait(timeout=30)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
        took_s = time.monotonic() - sent
        self._reader.join(5)
        os.close(self._master)
        return status, self.text, took_s


@pytest.mark.parametrize(
    ("command", "signum"),
    [(name, signal.SIGTERM) for name in sorted(LONG)] + [("trials", signal.SIGINT)],
    ids=[f"{name}-TERM" for name in sorted(LONG)] + ["trials-INT"],
)
def test_a_long_command_ends_on_a_signal_writing_nothing(tmp_path, command, signum):
    out = tmp_path / "out"
    grid = tmp_path / "g.toml"
    grid.write_text(GRID)
    argv = [a.format(out=out, grid=grid) for a in LONG[command]]
    started = Started(OSL_LITE + argv)
    started.wait_for_progress("%")
    status, err, took_s = started.stop(signum)
    assert status == 128 + signum, err
    assert "Traceback" not in err and "interrupted" in err.strip().splitlines()[-1], err
    assert took_s < 5.0, f"{took_s:.1f} s to stop"  # "a second or two", with a margin
    written = sorted(p.name for p in out.rglob("*")) if out.exists() else []
    assert "r.json" not in written and "summary.json" not in written
    assert not [name for name in written if name.endswith(".tmp")]


BENCH_SERIAL_ONLY = """
import sys
import osl_lite.bench.run as run
from osl_lite.bench.serial import bench_loop_latency
from osl_lite.cli import main

def serial_only(announce):
    announce("serial")
    return {"serial": bench_loop_latency(search_s=60.0)}

run.run_benchmarks = serial_only
sys.exit(main(["bench", "--json", sys.argv[1]]))
"""


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["TERM", "INT"])
def test_bench_ends_on_a_signal_in_its_serial_group(tmp_path, signum):
    out = tmp_path / "bench.json"
    started = Started([sys.executable, "-c", BENCH_SERIAL_ONLY, str(out)])
    started.wait_for_progress("measuring serial")
    time.sleep(3.0)  # the emulator spawned and the search driving (or about to: either way)
    status, err, took_s = started.stop(signum)
    assert status == 128 + signum, err
    assert "Traceback" not in err, err
    assert "bench interrupted: nothing written" in err
    assert not out.exists()
    assert took_s < 5.0, f"{took_s:.1f} s to stop"


# ------------------------------------------------------------------- a stalled camera
class NoDetector:
    def detect(self, frame):
        return []


def test_a_stream_that_accepts_and_never_answers_is_reported_once(caplog):
    silent = socket.socket()
    silent.bind(("127.0.0.1", 0))
    silent.listen()
    url = f"http://127.0.0.1:{silent.getsockname()[1]}/stream.mjpg"
    params = CaptureParams(stall_s=0.5, open_timeout_s=10.0, read_timeout_s=10.0)
    camera = CameraVision(url, NoDetector(), params)
    try:
        camera.start()
        assert camera.take() is None  # the search's first step
        time.sleep(1.5)
        for _ in range(20):  # every step after the stall: no vision, one report
            assert camera.take() is None
        assert camera.error.startswith("stalled: no frame for")
        assert camera.counters()["camera_error"] == camera.error
        reports = [r for r in caplog.records if "without vision" in r.getMessage()]
        assert len(reports) == 1
    finally:
        camera.stop(timeout_s=0.5)
        silent.close()


class StallingSource:
    """Frames, then a read that blocks (a server SIGSTOP'd mid-stream)."""

    def __init__(self) -> None:
        self.reads = 0
        self.release = threading.Event()

    def read(self):
        self.reads += 1
        if self.reads > 5:
            self.release.wait(30)
            return None
        time.sleep(0.01)
        return np.zeros((48, 64, 3), dtype=np.uint8)

    def close(self) -> None:
        self.release.set()


def test_a_stream_that_stops_mid_run_is_reported_once(caplog):
    source = StallingSource()
    camera = CameraVision(
        "http://stalls/", NoDetector(), CaptureParams(stall_s=0.3), opener=lambda s, p: source
    )
    camera.start()
    try:
        wait_for(lambda: camera.frames_captured == 5, 10, "five frames")
        camera.take()
        time.sleep(1.0)
        camera.take()
        camera.take()
        assert camera.error.startswith("stalled: no frame for") and "after 5 frames" in camera.error
        assert sum("without vision" in r.getMessage() for r in caplog.records) == 1
    finally:
        source.release.set()
        camera.stop()


# ------------------------------------------------------------------- the emulator stopped
def test_an_emulator_stopped_for_2_s_is_a_clean_stop_in_one_line_each(tmp_path):
    emulate = subprocess.Popen(
        OSL_LITE + ["emulate", "--start", "4"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    out = tmp_path / "run"
    run = None
    try:
        paths = dict(emulate.stdout.readline().strip().split(": ") for _ in range(2))
        argv = ["run", "--opencr", paths["opencr"], "--sensors", paths["sensors"]]
        argv += ["--start", "4", "--camera", "none", "--out", str(out)]
        run = subprocess.Popen(
            OSL_LITE + argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        steps = out / "latest" / "steps.csv"
        wait_for(
            lambda: steps.exists() and len(steps.read_text().splitlines()) > 3, 20, "a few steps"
        )
        emulate.send_signal(signal.SIGSTOP)
        time.sleep(2.0)
        emulate.send_signal(signal.SIGCONT)
        _, err = run.communicate(timeout=20)
    finally:
        for proc in (emulate, run):
            if proc is not None and proc.poll() is None:
                proc.send_signal(signal.SIGCONT)
                proc.kill()
                proc.communicate()
    assert "Traceback" not in err, err
    assert run.returncode == 1, err  # a fault: the stale sensor board
    summary = json.loads((out / "latest" / "run.json").read_text())
    assert summary["outcome"] == "fault" and summary["reason"].startswith("no sensor-board sample")
    assert summary["motors_stopped"] is True, err  # confirmed once the OpenCR answered again
    assert "motors stopped" in err.strip().splitlines()[-1]


def test_the_camera_waits_are_bounded_parameters():
    with pytest.raises(ValueError, match="stall_s"):
        CaptureParams(stall_s=0.0)
    with pytest.raises(ValueError, match="read_timeout_s"):
        CaptureParams(read_timeout_s=1e9)
