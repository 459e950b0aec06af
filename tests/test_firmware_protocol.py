"""The sensor-board protocol: one golden-vector file against the Python codec, the C codec
compiled on the host, and a slow reference; the schema model, its fingerprint and its SI
column; the generated files are up to date, and there is one copy of each."""

import json
import random
import shutil
import struct
import subprocess
import sys
import zlib
from dataclasses import replace
from pathlib import Path

import pytest
from conftest import run_harness
from hypothesis import given, settings
from hypothesis import strategies as st

from osl_lite.hw.sensor_board import framing
from osl_lite.hw.sensor_board import protocol as sp
from osl_lite.hw.sensor_board.framing import crc16_ccitt_bitwise

ROOT = Path(__file__).resolve().parent.parent
PROTOCOL_DIR = ROOT / "firmware_protocol"
GOLDEN = json.loads((PROTOCOL_DIR / "golden_vectors.json").read_text())
BY_NAME = {cls.NAME: cls for cls in sp.MESSAGE_TYPES}
SKETCH_DIR = PROTOCOL_DIR / "sensor_board"
GENERATED = [
    "firmware_protocol/sensor_board/osl_protocol.h",
    "osl_lite/hw/sensor_board/protocol.py",
]
SEEDED = settings(derandomize=True, max_examples=150, deadline=None)


@pytest.fixture(scope="module")
def protogen(load_tool):
    """tools/protogen/schema.py as a module."""
    return load_tool("protogen/schema")


def message_of(row: dict):
    return BY_NAME[row["message"]](**row["fields"])


# A slow reference encoder, written from the README's wire format only -----------------


def reference_frame(schema, message_name: str, fields: dict) -> bytes:
    (message,) = [m for m in schema.messages if m.name == message_name]
    payload = bytes([message.id])
    for f in message.fields:
        payload += fields[f.name].to_bytes(f.size, "little")
    raw = payload + crc16_ccitt_bitwise(payload).to_bytes(2, "little")
    # COBS, byte by byte: each block = (distance to the next zero) then the block's bytes.
    out, block = bytearray(), bytearray()
    for byte in raw:
        if byte == 0:
            out += bytes([len(block) + 1]) + block
            block.clear()
        else:
            block.append(byte)
            if len(block) == 254:
                out += b"\xff" + block
                block.clear()
    out += bytes([len(block) + 1]) + block
    return b"\x00" + bytes(out) + b"\x00"


# Golden vectors against Python ---------------------------------------------------------


def test_golden_file_matches_this_schema():
    assert GOLDEN["schema_fingerprint"] == f"0x{sp.SCHEMA_FINGERPRINT:08X}"


@pytest.mark.parametrize("row", GOLDEN["encode"], ids=lambda r: r["name"])
def test_golden_encode_python(row):
    assert sp.encode_message(message_of(row)).hex() == row["frame_hex"]


@pytest.mark.parametrize("row", GOLDEN["encode"], ids=lambda r: r["name"])
def test_golden_encode_reference(row, protogen):
    schema = protogen.load_schema()
    assert reference_frame(schema, row["message"], row["fields"]).hex() == row["frame_hex"]


@pytest.mark.parametrize("row", GOLDEN["encode"], ids=lambda r: r["name"])
def test_golden_decode_python(row):
    decoder = sp.SensorFrameDecoder()
    assert decoder.feed(bytes.fromhex(row["frame_hex"])) == [message_of(row)]
    assert decoder.bad_frames == 0


@pytest.mark.parametrize("row", GOLDEN["streams"], ids=lambda r: r["name"])
@pytest.mark.parametrize("piece_bytes", [1, 3, 1 << 20])
def test_golden_streams_python(row, piece_bytes):
    stream = bytes.fromhex(row["stream_hex"])
    decoder = sp.SensorFrameDecoder()
    out = []
    for i in range(0, len(stream), piece_bytes):
        out += decoder.feed(stream[i : i + piece_bytes])
    assert out == [message_of(m) for m in row["messages"]]
    assert decoder.bad_frames == row["bad_frames"]


# Golden vectors against C, compiled here -----------------------------------------------


def c_encode_command(row: dict) -> str:
    cls = BY_NAME[row["message"]]
    return " ".join(["E", str(cls.MESSAGE_ID)] + [str(row["fields"][n]) for n in cls.FIELDS])


def c_message_line(row: dict) -> str:
    cls = BY_NAME[row["message"]]
    return " ".join(["M", str(cls.MESSAGE_ID)] + [str(row["fields"][n]) for n in cls.FIELDS])


def test_c_crc_check_value(harness):
    assert run_harness(harness, ["C " + b"123456789".hex()]) == [f"R {0x29B1}"]


def test_golden_encode_c(harness):
    rows = GOLDEN["encode"]
    lines = run_harness(harness, [c_encode_command(r) for r in rows])
    assert lines == [f"F {r['frame_hex']}" for r in rows]


def test_golden_decode_c(harness):
    rows = GOLDEN["encode"]
    lines = run_harness(harness, ["D " + r["frame_hex"] for r in rows])
    expected = []
    for r in rows:
        expected += [c_message_line(r), "B 0 1"]
    assert lines == expected


def test_golden_streams_c(harness):
    rows = GOLDEN["streams"]
    lines = run_harness(harness, ["D " + r["stream_hex"] for r in rows])
    expected = []
    for r in rows:
        expected += [c_message_line(m) for m in r["messages"]]
        expected.append(f"B {r['bad_frames']} {len(r['messages'])}")
    assert lines == expected


def test_c_refuses_values_that_do_not_fit(harness):
    sample = sp.Sample(1, 2, 3, 4, 5, 6, 7)
    values = [str(getattr(sample, n)) for n in sp.Sample.FIELDS]
    too_big = values[:-1] + ["256"]  # status_bits is a u8
    assert run_harness(harness, [" ".join(["E", "2"] + too_big)]) == ["X bad message"]


def test_c_and_python_agree_on_random_messages_and_noisy_streams(harness):
    rng = random.Random(7)
    messages = []
    for _ in range(200):
        cls = rng.choice(sp.MESSAGE_TYPES)
        values = [
            rng.choice([0, (1 << (8 * size)) - 1, rng.randrange(1 << (8 * size))])
            for size in cls.FIELD_BYTES
        ]
        messages.append(cls(*values))
    stream = bytearray()
    for message in messages:
        frame = bytearray(sp.encode_message(message))
        roll = rng.random()
        if roll < 0.1:
            frame[rng.randrange(len(frame))] ^= 1 << rng.randrange(8)
        elif roll < 0.2:
            frame = bytearray(rng.randrange(256) for _ in range(rng.randrange(1, 30))) + frame
        stream += frame
    decoder = sp.SensorFrameDecoder()
    python = decoder.feed(bytes(stream))
    lines = run_harness(harness, ["D " + stream.hex()])
    assert lines[-1] == f"B {decoder.bad_frames} {len(python)}"
    assert lines[:-1] == [
        " ".join(["M", str(m.MESSAGE_ID)] + [str(getattr(m, n)) for n in m.FIELDS]) for m in python
    ]
    assert decoder.bad_frames > 0 and len(python) > 150


# The decoder against noise -------------------------------------------------------------

message_strategy = st.one_of(
    *[
        st.builds(cls, *[st.integers(0, (1 << (8 * size)) - 1) for size in cls.FIELD_BYTES])
        for cls in sp.MESSAGE_TYPES
    ]
)


@SEEDED
@given(message_strategy)
def test_round_trip(message):
    assert sp.SensorFrameDecoder().feed(sp.encode_message(message)) == [message]


def feed_in_pieces(decoder, stream: bytes, cuts: list[int]) -> list:
    out = []
    previous = 0
    for cut in sorted({c % (len(stream) + 1) for c in cuts}) + [len(stream)]:
        out += decoder.feed(stream[previous:cut])
        previous = cut
    return out


@SEEDED
@given(
    st.lists(st.tuples(st.binary(max_size=40), message_strategy), min_size=1, max_size=10),
    st.lists(st.integers(0, 10_000), max_size=12),
)
def test_garbage_between_frames_and_split_reads_lose_nothing(items, cuts):
    stream = b"".join(garbage + sp.encode_message(m) for garbage, m in items)
    decoder = sp.SensorFrameDecoder()
    assert feed_in_pieces(decoder, stream, cuts) == [m for _, m in items]
    # each garbage run costs at most one bad frame per zero byte in it, plus one
    assert decoder.bad_frames <= sum(g.count(0) + 1 for g, _ in items if g)


@SEEDED
@given(
    st.lists(message_strategy, min_size=2, max_size=8),
    st.data(),
    st.lists(st.integers(0, 10_000), max_size=8),
)
def test_single_bit_flip_rejects_that_frame_and_keeps_the_others(messages, data, cuts):
    frames = [bytearray(sp.encode_message(m)) for m in messages]
    victim = data.draw(st.integers(0, len(frames) - 1))
    bit = data.draw(st.integers(0, 8 * len(frames[victim]) - 1))
    frames[victim][bit // 8] ^= 1 << (bit % 8)
    decoder = sp.SensorFrameDecoder()
    decoded = feed_in_pieces(decoder, b"".join(bytes(f) for f in frames), cuts)
    assert decoded == [m for i, m in enumerate(messages) if i != victim]


def test_every_single_bit_flip_of_every_golden_frame_is_rejected():
    follower = sp.Sample(1, 2, 3, 4, 5, 6, 7)
    for row in GOLDEN["encode"]:
        clean = bytes.fromhex(row["frame_hex"])
        for bit in range(8 * len(clean)):
            flipped = bytearray(clean)
            flipped[bit // 8] ^= 1 << (bit % 8)
            decoder = sp.SensorFrameDecoder()
            out = decoder.feed(bytes(flipped) + sp.encode_message(follower))
            assert out == [follower], (row["name"], bit)
            # a flipped leading delimiter merges into nothing: the frame itself is still bad
            assert decoder.bad_frames >= 1, (row["name"], bit)


def test_a_frame_longer_than_any_message_is_dropped_without_growing_the_buffer():
    decoder = sp.SensorFrameDecoder()
    for _ in range(100):
        assert decoder.feed(b"\x55" * 1000) == []
    assert decoder.feed(sp.encode_message(sp.Sample(0, 1, 2, 3, 4, 5, 6))) == [
        sp.Sample(0, 1, 2, 3, 4, 5, 6)
    ]
    assert decoder.bad_reasons == {"overflow": 1}


def test_encoding_a_value_that_does_not_fit_names_the_field():
    with pytest.raises(ValueError, match=r"sample\.mq3_adc = 65536 does not fit u16"):
        sp.encode_message(sp.Sample(0, 65536, 0, 0, 0, 0, 0))


# The schema fingerprint ---------------------------------------------------------------


def test_fingerprint_is_crc32_of_the_canonical_definitions(protogen):
    schema = protogen.load_schema()
    text = protogen.canonical_text(schema)
    assert sp.SCHEMA_FINGERPRINT == zlib.crc32(text.encode("utf-8"))
    assert "field wind_speed_cmps u16 cm/s" in text


def test_fingerprint_changes_with_a_field_type_but_not_with_a_description(protogen):
    schema = protogen.load_schema()
    sample = schema.messages[1]
    retyped = replace(sample, fields=(replace(sample.fields[0], type="u16"),) + sample.fields[1:])
    reworded = replace(
        sample, fields=(replace(sample.fields[0], description="x"),) + sample.fields[1:]
    )
    others = schema.messages[:1] + schema.messages[2:]
    assert protogen.fingerprint(replace(schema, messages=others + (retyped,))) != (
        protogen.fingerprint(replace(schema, messages=others + (sample,)))
    )
    assert (
        protogen.fingerprint(
            replace(schema, messages=schema.messages[:1] + (reworded,) + schema.messages[2:])
        )
        == sp.SCHEMA_FINGERPRINT
    )


def test_a_board_with_our_fingerprint_is_accepted():
    sp.check_hello(sp.Hello(sp.SCHEMA_FINGERPRINT, 3))


def test_a_board_with_another_fingerprint_is_refused_saying_so():
    other = sp.SCHEMA_FINGERPRINT ^ 0x1
    with pytest.raises(sp.SchemaMismatchError) as info:
        sp.check_hello(sp.Hello(other, 3))
    text = str(info.value)
    assert f"0x{other:08X}" in text and f"0x{sp.SCHEMA_FINGERPRINT:08X}" in text
    assert "refused" in text and "messages.toml" in text


def test_c_header_carries_the_same_fingerprint():
    header = (SKETCH_DIR / "osl_protocol.h").read_text()
    assert f"#define OSL_SCHEMA_FINGERPRINT 0x{sp.SCHEMA_FINGERPRINT:08X}UL" in header


# The generated files are up to date ----------------------------------------------------


def test_generator_output_equals_the_committed_files(tmp_path):
    subprocess.run(
        [sys.executable, str(ROOT / "tools" / "gen_protocol.py"), "--out-dir", str(tmp_path)],
        check=True,
        capture_output=True,
    )
    for relative in GENERATED:
        generated, committed = tmp_path / relative, ROOT / relative
        assert generated.read_bytes() == committed.read_bytes(), (
            f"{committed.relative_to(ROOT)} differs from the generator's output: "
            "run python tools/gen_protocol.py"
        )


def test_both_generated_files_are_marked_generated():
    for relative in GENERATED:
        assert "GENERATED by tools/gen_protocol.py" in (ROOT / relative).read_text().splitlines()[0]


def test_the_sketch_uses_the_generated_header():
    sketch = (PROTOCOL_DIR / "sensor_board" / "sensor_board.ino").read_text()
    assert '#include "osl_protocol.h"' in sketch
    assert "osl_encode_sample" in sketch and "osl_encode_hello" in sketch


def test_sample_layout_is_little_endian_after_the_id():
    payload = sp.encode_payload(sp.Sample(0x04030201, 0x0605, 0x0807, 0x0A09, 0x0B, 0x0C, 0x0D))
    assert payload == bytes([2]) + bytes(range(1, 14))
    assert struct.calcsize("<IHHHBBB") + 1 == sp.MAX_PAYLOAD_BYTES


# One copy of the generated header; the framing is a hand-written header ----------------


def test_there_is_one_generated_header_where_the_sketch_is():
    copies = sorted(p.relative_to(ROOT) for p in PROTOCOL_DIR.rglob("osl_protocol.h"))
    assert copies == [Path("firmware_protocol/sensor_board/osl_protocol.h")]


def test_the_framing_header_is_hand_written_and_knows_no_message():
    framing_h = (SKETCH_DIR / "osl_framing.h").read_text()
    assert "GENERATED" not in framing_h
    assert "OSL_MSG_" not in framing_h and "OSL_MAX_PAYLOAD_BYTES" not in framing_h
    protocol_h = (SKETCH_DIR / "osl_protocol.h").read_text()
    assert '#include "osl_framing.h"' in protocol_h
    # the CRC and COBS are defined once, in the hand-written header
    for definition in (
        "uint16_t osl_crc16_ccitt(",
        "size_t osl_cobs_encode(",
        "size_t osl_cobs_decode(",
        "size_t osl_frame_payload(",
    ):
        assert (framing_h.count(definition), protocol_h.count(definition)) == (1, 0), definition


def test_the_framing_header_compiles_on_its_own(tmp_path):
    compiler = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if compiler is None:
        pytest.skip("no C compiler (cc, gcc or clang) on PATH")
    flags = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Werror"]
    build = subprocess.run(
        [compiler, *flags, "-fsyntax-only", "-x", "c", str(SKETCH_DIR / "osl_framing.h")],
        capture_output=True,
        text=True,
    )
    assert build.returncode == 0, build.stderr


def test_the_schema_and_the_framing_agree_on_the_framing_sizes(protogen):
    schema = protogen.load_schema()
    assert protogen.CRC_BYTES == framing.CRC_BYTES
    assert protogen.COBS_MAX_BLOCK == framing.COBS_MAX_BLOCK
    assert schema.max_encoded_bytes == framing.cobs_encoded_max(
        schema.max_payload_bytes + framing.CRC_BYTES
    )


# The SI column ---------------------------------------------------------------------------


def test_sample_gives_the_wind_speed_in_si_exactly_as_a_division():
    assert sp.Sample(0, 0, 274, 0, 0, 0, 0).wind_speed_mps == 2.74
    # a division, not a product with 0.01: every u16 value is the float nearest value / 100
    assert all(sp.Sample(0, 0, v, 0, 0, 0, 0).wind_speed_mps == v / 100 for v in range(1 << 16))


def test_the_si_column_is_read_from_messages_toml(protogen):
    schema = protogen.load_schema()
    (sample,) = [m for m in schema.messages if m.name == "sample"]
    scaled = {f.name: f.si for f in sample.fields if f.si is not None}
    assert scaled == {"wind_speed_cmps": protogen.SiScale("wind_speed_mps", "m/s", 100)}


def test_the_si_column_is_not_wire_content_so_the_fingerprint_ignores_it(protogen):
    schema = protogen.load_schema()
    assert "wind_speed_mps" not in protogen.canonical_text(schema)
    unscaled = replace(
        schema,
        messages=tuple(
            replace(m, fields=tuple(replace(f, si=None) for f in m.fields)) for m in schema.messages
        ),
    )
    assert protogen.fingerprint(unscaled) == sp.SCHEMA_FINGERPRINT == 0x43F23F68


# Schema errors name the entry, in one line ----------------------------------------------

SCHEMA_TEXT = (PROTOCOL_DIR / "messages.toml").read_text()
SI_LINE = '  si = { name = "wind_speed_mps", unit = "m/s", divisor = 100 }'


@pytest.mark.parametrize(
    ("old", "new", "error"),
    [
        ('type = "u8"', 'type = "f32"', r"sample\.wind_seq: type 'f32', valid are"),
        ('type = "u8"', "type = 8", r"sample\.wind_seq: type = 8 must be str"),
        ('  name = "mq3_adc"\n', '  nmae = "mq3_adc"\n', r"sample\.field 2: missing name"),
        ('  unit = "ADC counts"', '  units = "ADC counts"', r"sample\.mq3_adc: unknown key units"),
        ("id = 3", "id = 2", r"message ids must be unique and in 1\.\.255, got \[1, 2, 2\]"),
        ("id = 3", "id = 0", r"message ids must be unique and in 1\.\.255"),
        (SI_LINE, SI_LINE.replace("100", "0"), r"sample\.wind_speed_cmps\.si: divisor = 0"),
        (SI_LINE, SI_LINE.replace("100", '"100"'), r"wind_speed_cmps\.si: divisor = '100' must"),
        (SI_LINE, SI_LINE.replace("wind_speed_mps", "mq3_adc"), r"\.si: name 'mq3_adc' must"),
        (SI_LINE, SI_LINE.replace(', unit = "m/s"', ""), r"wind_speed_cmps\.si: missing unit"),
        ("value = 0xFFFF", "value = -1", r"constant WIND_FROM_BLANK: UPPER_CASE name and a u32"),
        ("baud = 115200", "baud = true", r"\[protocol\]: baud = True must be int"),
        ("[protocol]", "[protocl]", r"messages\.toml: missing protocol"),
    ],
)
def test_schema_errors_name_the_entry(tmp_path, old, new, error, protogen):
    assert old in SCHEMA_TEXT
    path = tmp_path / "messages.toml"
    path.write_text(SCHEMA_TEXT.replace(old, new, 1))
    with pytest.raises(protogen.SchemaError, match=error):
        protogen.load_schema(path)


def run_generator(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(ROOT / "tools" / "gen_protocol.py"), *args],
        capture_output=True,
        text=True,
    )


def test_the_generator_refuses_a_bad_schema_in_one_line_without_a_traceback(tmp_path):
    path = tmp_path / "messages.toml"
    path.write_text(SCHEMA_TEXT.replace('type = "u8"', 'type = "f32"', 1))
    result = run_generator("--schema", str(path), "--out-dir", str(tmp_path / "out"))
    assert result.returncode == 2
    assert result.stderr.splitlines() == [
        "gen_protocol: sample.wind_seq: type 'f32', valid are ['u8', 'u16', 'u32']"
    ]
    assert not (tmp_path / "out").exists()
    missing = run_generator("--schema", str(tmp_path / "nowhere.toml"))
    assert missing.returncode == 2 and len(missing.stderr.splitlines()) == 1
    assert "cannot read the schema" in missing.stderr


def test_check_passes_on_the_committed_files_and_names_the_stale_ones(tmp_path):
    assert run_generator("--check").returncode == 0
    # a reworded description: the same fingerprint, other comments in both files
    path = tmp_path / "messages.toml"
    path.write_text(SCHEMA_TEXT.replace("millis() on the board", "the board's millis()", 1))
    result = run_generator("--schema", str(path), "--check")
    assert result.returncode == 1
    assert result.stderr.splitlines() == [
        f"{relative} is out of date: run python tools/gen_protocol.py" for relative in GENERATED
    ]
