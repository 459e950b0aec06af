"""Each robot run's record in its own folder: nothing a later run writes touches it.

    OUT/20261216T142530Z/steps.csv, run.json     one folder per run, named by its UTC start
    OUT/20261216T142530Z-1/...                   a second run in the same second
    OUT/latest -> 20261216T142530Z               the newest run (a relative symlink)

The systemd unit restarts the search after a fault with the same --out, so the faulted
run's log, the one needed to diagnose it, must survive the next run. Old runs are removed
only past a limit: once more than `keep_runs` run folders exist ([robot.records]
keep_runs, 100 by default), the oldest go. Only folders named as above are counted or
removed; anything else under OUT is left alone.
"""

from __future__ import annotations

import logging
import os
import re
import shutil
import time
from pathlib import Path

from osl_lite.outputs import OutputError, check_writable_dir

log = logging.getLogger("osl_lite.robot")

LATEST = "latest"
RUN_NAME = re.compile(r"^\d{8}T\d{6}Z(-\d+)?$")  # 20261216T142530Z, -1, -2 ... after it


def _sort_key(name: str) -> tuple[str, int]:
    stamp, _, count = name.partition("-")
    return stamp, int(count or 0)


class RunRecords:
    """The run folders under `out_dir`; `new_run()` makes the next one."""

    def __init__(self, out_dir: Path, keep_runs: int) -> None:
        self.out_dir = out_dir
        self.keep_runs = keep_runs

    def check(self) -> None:
        """OutputError unless runs can be recorded under out_dir; creates nothing."""
        check_writable_dir(self.out_dir, "--out")
        latest = self.out_dir / LATEST
        if latest.exists() and not latest.is_symlink():
            raise OutputError(
                f"--out: {latest} exists and is not a link; it is where the newest run's "
                f"link goes: move it away or choose another --out"
            )

    def runs(self) -> list[Path]:
        """The run folders, oldest first."""
        if not self.out_dir.is_dir():
            return []
        names = [p.name for p in self.out_dir.iterdir() if p.is_dir() and RUN_NAME.match(p.name)]
        return [self.out_dir / name for name in sorted(names, key=_sort_key)]

    def new_run(self, now_s: float | None = None) -> Path:
        """Create the folder of a run starting now (UTC), point `latest` at it, then prune."""
        self.out_dir.mkdir(parents=True, exist_ok=True)
        stamp = time.strftime(
            "%Y%m%dT%H%M%SZ", time.gmtime(time.time() if now_s is None else now_s)
        )
        count = 0
        while True:
            run_dir = self.out_dir / (stamp if count == 0 else f"{stamp}-{count}")
            try:
                run_dir.mkdir()
                break
            except FileExistsError:
                count += 1
        try:
            self._point_latest(run_dir)
        except OSError as exc:  # a full disk: the run is recorded, `latest` is not moved
            log.error("run record: %s not pointed at %s: %s", LATEST, run_dir.name, exc.strerror)
        self._prune(keep=run_dir)
        return run_dir

    def _point_latest(self, run_dir: Path) -> None:
        """`latest` -> run_dir, replaced atomically (a reader never finds it missing)."""
        tmp = self.out_dir / f".{LATEST}.{os.getpid()}.tmp"
        tmp.unlink(missing_ok=True)
        tmp.symlink_to(run_dir.name, target_is_directory=True)
        os.replace(tmp, self.out_dir / LATEST)

    def _prune(self, keep: Path) -> None:
        runs = self.runs()
        for old in runs[: max(0, len(runs) - self.keep_runs)]:
            if old != keep:
                shutil.rmtree(old, ignore_errors=True)
