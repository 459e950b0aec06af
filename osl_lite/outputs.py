"""Where results go: checked before the work starts, written whole.

Every command that writes a result checks its destination first (`check_writable_file`,
`check_writable_dir`), so that a mistyped path is refused in a second, not after an hour
of trials, and a refusal leaves nothing behind: no folder is created to find out. A
destination is a regular file or a new name; its folder (or the nearest one that exists)
must take a probe file, created and removed at once: permission bits say nothing when
the commands run as root, nor on /proc or a read-only mount.

Every JSON and CSV result is written by `write_text_atomic`: to a temporary file in the
same directory, flushed and fsync'ed, then renamed over the destination (`os.replace`,
atomic on POSIX within one file system). A reader sees the old file or the new one,
never half of one. The rename is never done over a device, a FIFO, a socket or a
folder (`check_destination`, again just before it).
"""

from __future__ import annotations

import json
import os
import stat
import tempfile
from pathlib import Path
from typing import Any

from osl_lite.inputs import kind_of, reason


class OutputError(Exception):
    """A destination that cannot be written; the message names it and says why."""


PROBE_PREFIX = ".osl-lite-probe-"  # the file a check makes and removes at once


def _nearest_existing(path: Path) -> Path:
    """The path itself, or its closest ancestor that exists (a dangling link counts)."""
    probe = path.absolute()
    while not os.path.lexists(probe) and probe != probe.parent:
        probe = probe.parent
    return probe


def _probe(directory: Path, what: str) -> None:
    """Create and remove a file in `directory`: the one test that is true as root, on
    /proc and on a read-only mount (os.access says yes to root whatever the folder)."""
    try:
        fd, name = tempfile.mkstemp(prefix=PROBE_PREFIX, dir=directory)
    except OSError as exc:
        raise OutputError(f"{what}: cannot write under {directory}: {reason(exc)}") from None
    os.close(fd)
    try:
        os.unlink(name)
    except OSError:
        pass


def _check_creatable_dir(directory: Path, what: str) -> None:
    """`directory` exists as a writable folder, or could be created under its nearest
    existing ancestor; nothing is left behind."""
    existing = _nearest_existing(directory)
    try:
        mode = existing.stat().st_mode
    except OSError as exc:  # a dangling link or a link loop
        raise OutputError(f"{what}: cannot write under {existing}: {reason(exc)}") from None
    if not stat.S_ISDIR(mode):
        raise OutputError(
            f"{what}: cannot write under {existing}: it is not a directory ({kind_of(mode)})"
        )
    _probe(existing, what)


def check_destination(path: Path, what: str = "output") -> None:
    """OutputError unless `path` is absent or a regular file: a rename over a device, a
    FIFO, a socket or a folder is never done."""
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        return
    except OSError as exc:  # a link loop, a name too long, a folder we cannot search
        raise OutputError(f"{what}: {path}: {reason(exc)}") from None
    if not stat.S_ISREG(mode):
        raise OutputError(f"{what}: {path} is {kind_of(mode)}, expected a regular file name")


def check_writable_file(path: Path, what: str = "output") -> None:
    """Raise OutputError unless `path` can be written as a file (creating its folders):
    it is a regular file or a new name, and a probe file can be made beside it."""
    check_destination(path, what)
    _check_creatable_dir(path.parent, what)


def check_writable_dir(path: Path, what: str = "output folder") -> None:
    """Raise OutputError unless `path` is, or can be made, a writable folder."""
    if os.path.lexists(path):
        try:
            mode = path.stat().st_mode
        except OSError as exc:
            raise OutputError(f"{what}: {path}: {reason(exc)}") from None
        if not stat.S_ISDIR(mode):
            raise OutputError(f"{what}: {path} exists and is not a directory ({kind_of(mode)})")
    _check_creatable_dir(path, what)


def write_text_atomic(path: Path, text: str) -> None:
    """Write `text` to `path` through a temporary file in the same folder and a rename."""
    check_destination(path, str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        # mkstemp makes the file 0600; give it the mode an ordinary open() would
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        check_destination(path, str(path))  # nothing became a device meanwhile
        os.replace(tmp_name, path)
    except BaseException:
        try:
            os.unlink(tmp_name)
        except FileNotFoundError:
            pass
        raise


def write_json_atomic(path: Path, data: Any) -> None:
    """`data` as indented JSON (one trailing newline), written atomically."""
    write_text_atomic(path, json.dumps(data, indent=2) + "\n")
