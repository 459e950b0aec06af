"""A run.mcap read back with the `mcap` package: its metadata and messages, in order.

The file is read as a stream, record by record, so a recording cut short (a SIGKILL, a
power cut) is read up to its last whole chunk: `Recording.complete` is False then, and
the messages are those the chunks before the cut held. Messages keep their topic,
schema name, log time [ns] and raw bytes; `json_messages(topic)` decodes a JSON topic.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from osl_lite.record.topics import METADATA_NAME


class NotARecording(ValueError):
    """The file is not an MCAP recording of osl-lite; one line says why."""


@dataclass(frozen=True, slots=True)
class Recorded:
    topic: str
    schema: str
    log_time_ns: int
    data: bytes


@dataclass
class Recording:
    path: Path
    metadata: dict[str, str] = field(default_factory=dict)
    messages: list[Recorded] = field(default_factory=list)
    complete: bool = False  # the footer was read: the file was finished

    def topic(self, name: str) -> Iterator[Recorded]:
        return (m for m in self.messages if m.topic == name)

    def json_messages(self, name: str) -> list[tuple[int, dict[str, Any]]]:
        """(log time [ns], decoded message) of a JSON topic, in file order."""
        return [(m.log_time_ns, json.loads(m.data)) for m in self.topic(name)]

    def counts(self) -> dict[str, int]:
        found: dict[str, int] = {}
        for m in self.messages:
            found[m.topic] = found.get(m.topic, 0) + 1
        return found

    def schemas(self) -> dict[str, str]:
        return {m.topic: m.schema for m in self.messages}


def protobuf_bytes_field(message: bytes, number: int) -> bytes | None:
    """The bytes of field `number` (length-delimited) of a protobuf message, None when it
    has none: enough of the wire format to take a foxglove.CompressedImage's `data`
    (field 2) without a protobuf library. ValueError for a message that is not one."""
    position = 0

    def varint() -> int:
        nonlocal position
        value = shift = 0
        while True:
            if position >= len(message) or shift > 63:
                raise ValueError("truncated or overlong varint")
            byte = message[position]
            position += 1
            value |= (byte & 0x7F) << shift
            shift += 7
            if not byte & 0x80:
                return value

    while position < len(message):
        key = varint()
        field_number, wire_type = key >> 3, key & 7
        if wire_type == 0:
            varint()
        elif wire_type == 1:
            position += 8
        elif wire_type == 5:
            position += 4
        elif wire_type == 2:
            length = varint()
            if position + length > len(message):
                raise ValueError("a field runs past the message's end")
            if field_number == number:
                return message[position : position + length]
            position += length
        else:
            raise ValueError(f"wire type {wire_type} is not one protobuf writes")
    return None


IMAGE_DATA_FIELD = 2  # foxglove.CompressedImage: data = 2 (timestamp 1, format 3, frame_id 4)


def read_recording(path: str | Path) -> Recording:
    """Every record up to the end or the first damaged one; NotARecording when the file
    cannot be opened or does not start as an MCAP file."""
    path = Path(path)
    recording = Recording(path)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    try:
        handle = open(path, "rb")
    except OSError as exc:
        raise NotARecording(f"cannot read {path}: {exc.strerror or exc}") from None
    with handle:
        records = StreamReader(handle, skip_magic=False).records
        try:
            for record in records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    channel = channels[record.channel_id]
                    schema = schemas.get(channel.schema_id)
                    recording.messages.append(
                        Recorded(
                            channel.topic,
                            "" if schema is None else schema.name,
                            record.log_time,
                            record.data,
                        )
                    )
                elif isinstance(record, Metadata) and record.name == METADATA_NAME:
                    recording.metadata = dict(record.metadata)
                elif isinstance(record, Footer):
                    recording.complete = True
        except (McapError, struct.error, EOFError, KeyError, ValueError) as exc:
            if not recording.metadata and not recording.messages:
                raise NotARecording(f"{path} is not an MCAP recording: {exc}") from None
    if not recording.metadata:
        raise NotARecording(f"{path} has no {METADATA_NAME} metadata: not an osl-lite recording")
    return recording
