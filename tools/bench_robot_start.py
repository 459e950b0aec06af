"""How fast `osl-lite run` starts and how much memory it holds, against the emulator.

    python tools/bench_robot_start.py [--repeats 10] [--runs 3] [-- EXTRA RUN ARGS]

Three figures, each the median of its repeats (docs/benchmarks.md keeps them):

- `help_s`: wall time of `python -m osl_lite.cli run --help`, process start to exit;
- `first_packet_s`: from spawning `run` to the first bytes the emulated OpenCR receives
  (its PING: the imports, the configuration and the model loading are done);
- `first_command_s`: from spawning `python -m osl_lite.cli run` against an emulator
  (osl_lite/emulator/robot.py, in this process, on wall time) to the first velocity
  write the emulated OpenCR receives (the zero velocity written before torque on: the
  device checks are in it too, among them the wait for the sensor board's Hello, sent
  once a second);
- `max_rss_mib`: the run process's peak resident memory (wait4's rusage, whole run);
- `help_cpu_s`, `run_cpu_s`: their CPU seconds (user + system), which other load on the
  machine moves far less than the wall times;
- `startup_s`, `startup_cpu_s`, `startup_rss_mib`: `run` up to its first port, which does
  not exist (exit status 1): the start-up alone, its wall and CPU time and peak memory.

The run starts 1.5 m downwind of the source of fusion-turbulent-v1 and ends when it is
found (or at the scenario's time limit): `--scenario fusion-turbulent-v1 --start-pose
1.5,1.5,0`, or with `--site` that scenario's site file, commissioned (the robot's way,
issue 22). EXTRA RUN ARGS are added to the run's command line.
The module under test is the first `osl_lite` on PYTHONPATH.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from osl_lite.emulator.robot import RobotEmulator
from osl_lite.sim.scenarios import get_scenario
from osl_lite.types import Pose

OSL_LITE = [sys.executable, "-m", "osl_lite.cli"]
SCENARIO_ID = "fusion-turbulent-v1"
START_POSE = Pose(1.5, 1.5, 0.0)


def help_seconds() -> tuple[float, float]:
    """(wall, CPU) seconds of `run --help`; the CPU time (user + system, wait4) hardly
    moves with other load on the machine, the wall time does."""
    start_s = time.perf_counter()
    child = subprocess.Popen([*OSL_LITE, "run", "--help"], stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    assert child.returncode == 0
    return time.perf_counter() - start_s, usage.ru_utime + usage.ru_stime


SITE = """\
walls = [[-4.4, -1.0], [3.8, -1.0], [3.8, 2.3], [-4.4, 2.3]]
obstacles = [
  [[-1.0, 0.1], [-0.5, 0.1], [-0.5, 0.95], [-1.0, 0.95]],
  [[0.5, 1.3], [1.0, 1.3], [1.0, 2.3], [0.5, 2.3]],
  [[3.6, 1.3], [3.8, 1.3], [3.8, 1.7], [3.6, 1.7]],
  [[0.3, -1.0], [0.7, -1.0], [0.7, -0.8], [0.3, -0.8]],
]
start_pose = [1.5, 1.5, 0.0]
[end]
rule = "known-source"
source_xy_m = [3.0, 1.5]
radius_m = 0.9
[commissioned]
time_utc = "{now}"
clean_air_adc = 16.8
"""  # fusion-turbulent-v1's site (osl-lite site --from-scenario), commissioned now


def one_run(extra: list[str], site: bool) -> tuple[float, float, float, float]:
    """(seconds to the first packet the OpenCR receives, to its first velocity write,
    the child's max RSS [MiB], its CPU seconds) of one run."""
    emulator = RobotEmulator(get_scenario(SCENARIO_ID), seed=0, start_pose=START_POSE)
    emulator.open()
    thread, stop = emulator.start_thread()
    opencr_path, sensors_path = emulator.paths
    with tempfile.TemporaryDirectory() as out:
        where = ["--scenario", SCENARIO_ID, "--start-pose", "1.5,1.5,0"]
        if site:  # the robot's way: a site file, no simulator module
            path = os.path.join(out, "site.toml")
            with open(path, "w") as handle:
                now = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
                handle.write(SITE.format(now=now))
            where = ["--site", path]
        command = [
            *OSL_LITE,
            "run",
            "--opencr",
            opencr_path,
            "--sensors",
            sensors_path,
            *where,
            "--out",
            out,
            *extra,
        ]
        errors = open(os.path.join(out, "stderr.txt"), "w+b")
        start_s = time.perf_counter()
        child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=errors)
        first_s = None
        answer = emulator._answer
        first_packet: list[float] = []

        def timed_answer(data: bytes) -> None:  # the first bytes the OpenCR receives
            if data and not first_packet:
                first_packet.append(time.perf_counter() - start_s)
            answer(data)

        emulator._answer = timed_answer
        while True:  # wait4: this child's own rusage (its max RSS [KiB on Linux])
            pid, status, usage = os.wait4(child.pid, os.WNOHANG)
            if pid:
                break
            if first_s is None and emulator.velocity_writes > 0:
                first_s = time.perf_counter() - start_s
            time.sleep(0.001)
        child.returncode = os.waitstatus_to_exitcode(status)
        errors.seek(0)
        stderr = errors.read().decode(errors="replace")
        errors.close()
    stop.set()
    thread.join(timeout=5)
    emulator.close()
    if child.returncode != 0 or first_s is None:
        raise SystemExit(f"the run failed (exit {child.returncode}): {stderr.strip()[-500:]}")
    return first_packet[0], first_s, usage.ru_maxrss / 1024.0, usage.ru_utime + usage.ru_stime


def to_first_port(site: bool) -> tuple[float, float, float]:
    """(wall s, CPU s, max RSS MiB) of `run` up to its first port, which does not exist:
    the start-up alone (imports, configuration, the controller), no search."""
    with tempfile.TemporaryDirectory() as out:
        where = ["--scenario", SCENARIO_ID, "--start-pose", "1.5,1.5,0"]
        if site:
            path = os.path.join(out, "site.toml")
            with open(path, "w") as handle:
                now = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
                handle.write(SITE.format(now=now))
            where = ["--site", path]
        command = [*OSL_LITE, "run", *where, "--opencr", os.path.join(out, "none")]
        start_s = time.perf_counter()
        child = subprocess.Popen(
            [*command, "--sensors", "x", "--out", os.path.join(out, "runs")],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        _, status, usage = os.wait4(child.pid, 0)
        wall_s = time.perf_counter() - start_s
    assert os.waitstatus_to_exitcode(status) == 1  # at the missing port
    return wall_s, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=10, help="`run --help` timings")
    parser.add_argument("--runs", type=int, default=3, help="runs against the emulator")
    parser.add_argument(
        "--site",
        action="store_true",
        help="run --site FILE (fusion-turbulent-v1's site) "
        "instead of --scenario fusion-turbulent-v1 --start-pose 1.5,1.5,0",
    )
    parser.add_argument("extra", nargs="*", help="added to the run's command line (after --)")
    args = parser.parse_args()
    helps = [help_seconds() for _ in range(args.repeats)]
    runs = [one_run(args.extra, args.site) for _ in range(args.runs)]
    starts = [to_first_port(args.site) for _ in range(args.repeats)]
    figures = {
        "osl_lite": os.path.dirname(__import__("osl_lite").__file__),
        "help_s": round(statistics.median(h[0] for h in helps), 3),
        "help_s_all": [round(h[0], 3) for h in helps],
        "help_cpu_s": round(statistics.median(h[1] for h in helps), 3),
        "first_packet_s": round(statistics.median(r[0] for r in runs), 3),
        "first_packet_s_all": [round(r[0], 3) for r in runs],
        "first_command_s": round(statistics.median(r[1] for r in runs), 3),
        "first_command_s_all": [round(r[1], 3) for r in runs],
        "max_rss_mib": round(max(r[2] for r in runs), 1),
        "run_cpu_s": round(statistics.median(r[3] for r in runs), 3),
        "startup_s": round(statistics.median(r[0] for r in starts), 3),
        "startup_cpu_s": round(statistics.median(r[1] for r in starts), 3),
        "startup_rss_mib": round(statistics.median(r[2] for r in starts), 1),
    }
    print(json.dumps(figures, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
