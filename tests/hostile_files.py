"""Files of every kind a user could hand over, made for the hostile-input tests.

Special files (FIFO, character device, socket, symlink loop), a huge sparse file, a
truncated copy, and ONNX bytes written with a tiny protobuf encoder (no `onnx`): a
model of N nested If subgraphs, a model whose tensor names external data."""

from __future__ import annotations

import os
import socket
import stat
from pathlib import Path


def varint(value: int) -> bytes:
    out = bytearray()
    while True:
        byte = value & 0x7F
        value >>= 7
        out.append(byte | (0x80 if value else 0))
        if not value:
            return bytes(out)


def field(number: int, payload: bytes) -> bytes:
    """A length-delimited protobuf field."""
    return varint(number << 3 | 2) + varint(len(payload)) + payload


def nested_if_model(depth: int) -> bytes:
    """A ModelProto whose graph is `depth` If nodes, each inside the previous one's
    then_branch (AttributeProto.g = 6)."""
    graph = field(1, field(4, b"Relu"))  # the innermost graph: one Relu node
    for _ in range(depth):
        node = field(4, b"If") + field(5, field(1, b"then_branch") + field(6, graph))
        graph = field(1, node)
    return field(8, field(1, b"")) + field(7, graph)


def fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def char_device(path: Path) -> Path:
    """A copy of /dev/null (needs root, as the tests' CI runs)."""
    os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    return path


def unix_socket(path: Path) -> tuple[Path, socket.socket]:
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(str(path))
    return path, server


def symlink_loop(path: Path) -> Path:
    other = path.with_name(path.name + ".loop")
    os.symlink(other.name, path)
    os.symlink(path.name, other)
    return path


def sparse(path: Path, size: int) -> Path:
    """A file of `size` bytes of zeros that takes no disk."""
    with open(path, "wb") as handle:
        handle.truncate(size)
    return path


def truncated(source: Path, path: Path, fraction: float = 0.5) -> Path:
    data = source.read_bytes()
    path.write_bytes(data[: int(len(data) * fraction)])
    return path
