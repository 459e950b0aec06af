"""What an ONNX file holds, read from its protobuf bytes without the `onnx` package.

The robot installs onnxruntime, not onnx, and onnxruntime does not list a model's
nodes; the refusal policies (onnx/refusal.py) need them, and the external data a
model names. An ONNX file is a protobuf ModelProto: each field a varint key
`number << 3 | wire type`, type 0 a varint, 1 eight bytes, 2 a length-delimited payload
(strings and sub-messages), 5 four bytes (protobuf.dev/programming-guides/encoding).
The fields read, from onnx/onnx.proto3 (numbers are permanent in protobuf):

| message            | field (number)                                                  |
|--------------------|-----------------------------------------------------------------|
| ModelProto         | graph (7), opset_import (8), functions (25)                     |
| OperatorSetIdProto | domain (1)                                                      |
| GraphProto         | node (1), initializer (5), sparse_initializer (15)              |
| SparseTensorProto  | values (1), indices (2): TensorProtos                           |
| NodeProto          | input (1), op_type (4), attribute (5), domain (7)               |
| AttributeProto     | name (1), i (3), t (5), g (6), tensors (10), graphs (11)        |
| TensorProto        | dims (1), data_type (2), float_data (4), name (8), raw_data (9),|
|                    | external_data (13: key 1, value 2), data_location (14)          |
| FunctionProto      | node (7)                                                        |

Subgraphs (the bodies of If, Loop, Scan) nest: more than MAX_GRAPH_DEPTH levels is
refused (OnnxParseError), so a hostile file cannot exhaust Python's stack; every other
field is skipped by its length, unread (payloads are memoryviews, never copied).
`read_layers` gives the plain numpy forward pass (training/numpy_forward.py) the weights.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

MAX_GRAPH_DEPTH = 32  # subgraphs nested deeper than this are not a model of ours or YOLO's
_VARINT, _FIXED64, _BYTES, _FIXED32 = 0, 1, 2, 5
_EXTERNAL = 1  # TensorProto.DataLocation.EXTERNAL

Payload = memoryview | int


class OnnxParseError(ValueError):
    """The bytes are not an ONNX ModelProto (or nest deeper than we read)."""


@dataclass(frozen=True)
class OnnxModel:
    """(domain, op_type) of every node (subgraphs and local functions included), the
    opset domains, how many model-local functions, and the external data files named
    by its tensors (each `location` as written in the file)."""

    nodes: tuple[tuple[str, str], ...]
    opset_domains: tuple[str, ...]
    local_functions: int
    external_data: tuple[str, ...]


def _varint(data: memoryview, pos: int) -> tuple[int, int]:
    value = shift = 0
    while True:
        if pos >= len(data):
            raise OnnxParseError("truncated varint")
        byte = data[pos]
        pos += 1
        value |= (byte & 0x7F) << shift
        if not byte & 0x80:
            return value, pos
        shift += 7
        if shift > 63:
            raise OnnxParseError("varint longer than 64 bits")


def fields(data: memoryview) -> Iterator[tuple[int, int, Payload]]:
    """(field number, wire type, value) of one message's fields: a memoryview for a
    length-delimited field, else the integer."""
    pos, end = 0, len(data)
    while pos < end:
        key, pos = _varint(data, pos)
        number, wire = key >> 3, key & 7
        if wire == _VARINT:
            value, pos = _varint(data, pos)
            yield number, wire, value
        elif wire == _BYTES:
            length, pos = _varint(data, pos)
            if pos + length > end:
                raise OnnxParseError("a field runs past the end of the file")
            yield number, wire, data[pos : pos + length]
            pos += length
        elif wire == _FIXED64:
            pos += 8
        elif wire == _FIXED32:
            pos += 4
        else:
            raise OnnxParseError(f"wire type {wire} is not protobuf's")
    if pos != end:
        raise OnnxParseError("a field runs past the end of the file")


def _text(value: Payload) -> str:
    if not isinstance(value, memoryview):
        raise OnnxParseError("a string field holds a number")
    return bytes(value).decode("utf-8", errors="replace")


def _sub(number: int, wire: int, value: Payload, wanted: tuple[int, ...]) -> memoryview | None:
    return value if wire == _BYTES and number in wanted else None  # type: ignore[return-value]


class _Walk:
    """One pass over a model: nodes, domains, functions, external data."""

    def __init__(self) -> None:
        self.nodes: list[tuple[str, str]] = []
        self.external: list[str] = []

    def graph(self, graph: memoryview, depth: int) -> None:
        if depth > MAX_GRAPH_DEPTH:
            raise OnnxParseError(f"subgraphs nested more than {MAX_GRAPH_DEPTH} deep")
        for number, wire, value in fields(graph):
            if (node := _sub(number, wire, value, (1,))) is not None:
                self.node(node, depth)
            elif (tensor := _sub(number, wire, value, (5,))) is not None:
                self.tensor(tensor)
            elif (sparse := _sub(number, wire, value, (15,))) is not None:
                for s_number, s_wire, s_value in fields(sparse):
                    if (part := _sub(s_number, s_wire, s_value, (1, 2))) is not None:
                        self.tensor(part)

    def node(self, node: memoryview, depth: int) -> None:
        op_type = domain = ""
        for number, wire, value in fields(node):
            if wire != _BYTES:
                continue
            if number == 4:
                op_type = _text(value)
            elif number == 7:
                domain = _text(value)
            elif number == 5:
                for a_number, a_wire, a_value in fields(value):  # type: ignore[arg-type]
                    if (sub := _sub(a_number, a_wire, a_value, (6, 11))) is not None:
                        self.graph(sub, depth + 1)
                    elif (tensor := _sub(a_number, a_wire, a_value, (5, 10))) is not None:
                        self.tensor(tensor)
        self.nodes.append((domain, op_type))

    def tensor(self, tensor: memoryview) -> None:
        location, external = None, False
        for number, wire, value in fields(tensor):
            if number == 14 and wire == _VARINT:
                external = value == _EXTERNAL
            elif (entry := _sub(number, wire, value, (13,))) is not None:
                key = text = ""
                for e_number, e_wire, e_value in fields(entry):
                    if e_number == 1 and e_wire == _BYTES:
                        key = _text(e_value)
                    elif e_number == 2 and e_wire == _BYTES:
                        text = _text(e_value)
                if key == "location":
                    location = text
        if external:
            self.external.append(location or "")


def read_model(data: bytes | memoryview) -> OnnxModel:
    """What the model holds (OnnxModel); OnnxParseError if the bytes are not one."""
    view = memoryview(data)
    walk = _Walk()
    domains: list[str] = []
    functions = graphs = 0
    for number, wire, value in fields(view):
        if wire != _BYTES:
            continue
        if number == 7:
            graphs += 1
            walk.graph(value, 0)  # type: ignore[arg-type]
        elif number == 8:
            domain = ""
            for o_number, o_wire, o_value in fields(value):  # type: ignore[arg-type]
                if o_number == 1 and o_wire == _BYTES:
                    domain = _text(o_value)
            domains.append(domain)
        elif number == 25:
            functions += 1
            for f_number, f_wire, f_value in fields(value):  # type: ignore[arg-type]
                if (node := _sub(f_number, f_wire, f_value, (7,))) is not None:
                    walk.node(node, 1)
    if graphs != 1:
        raise OnnxParseError(f"expected one graph, found {graphs}")
    return OnnxModel(tuple(walk.nodes), tuple(domains), functions, tuple(walk.external))


@dataclass(frozen=True)
class Layer:
    """One node of the top graph that reads weights: its op, its initializer inputs (None
    for an input that is not an initializer), and its integer attributes."""

    op_type: str
    weights: tuple[np.ndarray | None, ...]
    int_attributes: dict[str, int] = field(default_factory=dict)


def _packed_ints(wire: int, value: Payload) -> list[int]:
    if wire == _VARINT:
        return [int(value)]  # type: ignore[arg-type]
    out, pos = [], 0
    while pos < len(value):  # type: ignore[arg-type]
        number, pos = _varint(value, pos)  # type: ignore[arg-type]
        out.append(number)
    return out


def _tensor(data: memoryview) -> tuple[str, np.ndarray]:
    name, dims, dtype, raw, floats = "", [], 0, None, []
    for number, wire, value in fields(data):
        if number == 1:
            dims += _packed_ints(wire, value)
        elif number == 2 and wire == _VARINT:
            dtype = int(value)  # type: ignore[arg-type]
        elif number == 8 and wire == _BYTES:
            name = _text(value)
        elif number == 9 and wire == _BYTES:
            raw = value
        elif number == 4 and wire == _BYTES:
            floats += struct.unpack(f"<{len(value) // 4}f", value)  # type: ignore[arg-type]
    if dtype != 1:
        return name, np.zeros(0, dtype=np.float32)  # not float32: not a weight we read
    array = np.frombuffer(raw, dtype="<f4") if raw is not None else np.asarray(floats, "<f4")
    return name, array.astype(np.float32).reshape(dims)


def read_layers(model: bytes, ops: tuple[str, ...] = ("Gemm", "LSTM", "Relu")) -> list[Layer]:
    """The top graph's nodes of the given ops, in graph order, with their weights."""
    view = memoryview(model)
    graph = next(v for n, w, v in fields(view) if n == 7 and w == _BYTES)
    initializers: dict[str, np.ndarray] = {}
    nodes: list[memoryview] = []
    for number, wire, value in fields(graph):  # type: ignore[arg-type]
        if number == 5 and wire == _BYTES:
            name, array = _tensor(value)  # type: ignore[arg-type]
            initializers[name] = array
        elif number == 1 and wire == _BYTES:
            nodes.append(value)  # type: ignore[arg-type]
    layers = []
    for node in nodes:
        op_type, inputs, attributes = "", [], {}
        for number, wire, value in fields(node):
            if number == 4 and wire == _BYTES:
                op_type = _text(value)
            elif number == 1 and wire == _BYTES:
                inputs.append(_text(value))
            elif number == 5 and wire == _BYTES:
                a_name, a_int = "", None
                for a_number, a_wire, a_value in fields(value):  # type: ignore[arg-type]
                    if a_number == 1 and a_wire == _BYTES:
                        a_name = _text(a_value)
                    elif a_number == 3 and a_wire == _VARINT:
                        a_int = int(a_value)  # type: ignore[arg-type]
                if a_int is not None:
                    attributes[a_name] = a_int
        if op_type in ops:
            weights = tuple(initializers.get(name) for name in inputs)
            layers.append(Layer(op_type, weights, attributes))
    return layers
