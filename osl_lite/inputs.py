"""What the user hands over: a regular file, within its size cap, read without hanging.

Every file a command reads (a model, its sidecar, a --config, a grid, a demonstrations
dataset, a video) is checked here before a byte is parsed:

- it is a regular file (a link is followed): a FIFO, a socket, a device, a folder or a
  link loop is refused in one line, never opened for reading (a FIFO opened without
  O_NONBLOCK waits for a writer for ever; /dev/zero never ends);
- its size is within the cap of its kind (the table), checked with fstat on the open
  descriptor before reading, and at most cap + 1 bytes are ever read (a file that grows
  meanwhile is refused too);
- JSON is parsed with its nesting bounded (`read_json`): RecursionError becomes a line.

| kind                            | cap           | where it is set                       |
|---------------------------------|---------------|---------------------------------------|
| policy model (NAME.onnx)        | 64 MiB        | onnx/model_file.py POLICY             |
| detector model                  | 256 MiB       | onnx/model_file.py DETECTOR; `run --detector-max-mb` |
| a model's external data, total  | its model's cap | onnx/model_file.py                  |
| sidecar (NAME.json)             | 16 MiB        | SIDECAR_MAX_BYTES                     |
| --config, sweep grid (TOML)     | 1 MiB         | config.py MAX_CONFIG_BYTES            |
| sweep cell file (JSON)          | 64 MiB        | sweep/run.py CELL_MAX_BYTES           |
| demonstrations dataset (.npz)   | 4 GiB         | training/demos.py DATASET_MAX_BYTES     |

A video file for `run --camera` must be a regular file (or a character device, a
camera); it is read frame by frame, never whole, so it has no cap.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path
from typing import Any

SIDECAR_MAX_BYTES = 16 << 20  # the largest shipped sidecar (fnn-moth.json) is 0.9 MB


class InputError(ValueError):
    """A file that cannot be read as what it should be; one line says which and why."""


def size_text(n_bytes: int) -> str:
    """Bytes in the unit a person reads: 512 B, 3.2 MiB, 1.0 GiB."""
    for unit, shift in (("GiB", 30), ("MiB", 20), ("KiB", 10)):
        if n_bytes >= 1 << shift:
            return f"{n_bytes / (1 << shift):.1f} {unit}"
    return f"{n_bytes} B"


def kind_of(mode: int) -> str:
    """What kind of file a stat mode is, in words."""
    for test, name in (
        (stat.S_ISREG, "a regular file"),
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "a file of no known kind"


def reason(exc: OSError) -> str:
    """An OSError's reason, as a clause: "no space left on device"."""
    if exc.errno is not None and exc.strerror:
        return exc.strerror[0].lower() + exc.strerror[1:]
    return str(exc)


def check_regular(path: Path, what: str, allow_devices: bool = False) -> os.stat_result:
    """The file's stat if `path` names a regular file (a character device too with
    `allow_devices`: a camera); InputError otherwise. Nothing is opened."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"{path}: no such {what}") from None
    except OSError as exc:  # a link loop, a name too long, a folder we cannot search
        raise InputError(f"{path}: cannot read the {what}: {reason(exc)}") from None
    if stat.S_ISREG(info.st_mode) or (allow_devices and stat.S_ISCHR(info.st_mode)):
        return info
    raise InputError(f"{path} is {kind_of(info.st_mode)}, expected a regular {what}")


def read_bytes(path: str | Path, what: str, max_bytes: int) -> bytes:
    """The whole of a regular file of at most `max_bytes`; InputError saying why not."""
    path = Path(path)
    check_regular(path, what)  # before open: a FIFO is never opened
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise InputError(f"{path}: cannot read the {what}: {reason(exc)}") from None
    try:
        info = os.fstat(fd)  # the file opened, whatever the name points at now
        if not stat.S_ISREG(info.st_mode):
            raise InputError(f"{path} is {kind_of(info.st_mode)}, expected a regular {what}")
        if info.st_size > max_bytes:
            raise InputError(
                f"{path} is {size_text(info.st_size)}, over the {size_text(max_bytes)} cap of "
                f"a {what}"
            )
        os.set_blocking(fd, True)
        chunks, total = [], 0
        while total <= max_bytes:
            chunk = os.read(fd, min(1 << 20, max_bytes + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
    except OSError as exc:
        raise InputError(f"{path}: cannot read the {what}: {reason(exc)}") from None
    finally:
        os.close(fd)
    if total > max_bytes:
        raise InputError(
            f"{path} grew past the {size_text(max_bytes)} cap of a {what} as it was read"
        )
    return b"".join(chunks)


def parse_json(data: bytes, where: str) -> Any:
    """JSON text to Python; InputError (one line) for bytes that are not JSON, too deep
    a nesting, or a number Python will not convert."""
    try:
        return json.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise InputError(f"{where} is not UTF-8 text (offset {exc.start})") from None
    except RecursionError:
        raise InputError(f"{where} nests arrays or objects too deeply to be read") from None
    except ValueError as exc:  # JSONDecodeError, or an integer of thousands of digits
        raise InputError(f"{where} is not readable JSON: {exc}") from None


def read_json(path: str | Path, what: str, max_bytes: int = SIDECAR_MAX_BYTES) -> Any:
    """A JSON file, its size capped and its nesting bounded; InputError saying why not."""
    return parse_json(read_bytes(path, what, max_bytes), f"{path}: the {what}")
