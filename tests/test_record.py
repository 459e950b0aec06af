"""Recordings (osl_lite/record/): written by a simulated and an emulated robot run, read
back with the mcap package's reader topic by topic, and replayed through the controller."""

import itertools
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from emulator_harness import CONFIG, ROOT, SCENARIO, running_emulator, search

from osl_lite.cli import main
from osl_lite.record import topics
from osl_lite.record.frames import frame_from_json, frame_to_json
from osl_lite.record.reader import read_recording
from osl_lite.record.recorder import Recorder, RunInfo, Site
from osl_lite.record.replay import replay
from osl_lite.steplog import COLUMNS, read_log
from osl_lite.types import LaserScan, PlumeBox, Pose, SensorFrame, VisionSample, WindSample

SIM_SECONDS = 12.0  # the simulated run's time limit: 120 steps


def _frames_equal(a: SensorFrame, b: SensorFrame) -> bool:
    if (a.t_s, a.pose, a.mq3_adc, a.wind, a.vision) != (b.t_s, b.pose, b.mq3_adc, b.wind, b.vision):
        return False
    if (a.laser is None) != (b.laser is None):
        return False
    if a.laser is None:
        return True
    la, lb = a.laser, b.laser
    return (
        la.ranges_m.dtype == lb.ranges_m.dtype
        and np.array_equal(la.ranges_m, lb.ranges_m, equal_nan=True)
        and (la.angle_min_rad, la.angle_increment_rad, la.range_min_m, la.range_max_m)
        == (lb.angle_min_rad, lb.angle_increment_rad, lb.range_min_m, lb.range_max_m)
    )


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_a_frame_reads_back_bit_for_bit(dtype):
    rng = np.random.default_rng(25)
    for _ in range(50):
        ranges = rng.uniform(0.1, 3.5, 360).astype(dtype)
        ranges[rng.random(360) < 0.2] = np.nan
        frame = SensorFrame(
            t_s=float(rng.uniform(0, 200)),
            pose=Pose(*rng.normal(size=3).tolist()),
            mq3_adc=int(rng.integers(0, 1024)),
            wind=WindSample(float(rng.uniform(0, 2)), None if rng.random() < 0.3 else 17),
            laser=None if rng.random() < 0.3 else LaserScan(ranges, 0.0, math.radians(1), 0.1, 3.5),
            vision=VisionSample(
                float(rng.uniform(0, 200)),
                None if rng.random() < 0.5 else PlumeBox(float(rng.uniform(0, 640)), 33.25, 640),
            ),
        )
        message = json.loads(json.dumps(frame_to_json(frame), allow_nan=False))
        assert _frames_equal(frame_from_json(message), frame)
    bare = SensorFrame(1.0, Pose(0.0, 0.0, 0.0), 12)
    assert frame_from_json(frame_to_json(bare)) == bare


@pytest.fixture(scope="module")
def sim_run(tmp_path_factory):
    """`osl-lite sim --record` of fusion-bayes with the rendered camera: every topic."""
    out = tmp_path_factory.mktemp("sim")
    config = out / "short.toml"
    config.write_text(f"[scenario]\ntime_limit_s = {SIM_SECONDS}\n")
    argv = ["sim", "--method", "fusion-bayes", "--camera", "rendered", "--record"]
    assert main([*argv, "--config", str(config), "--out", str(out)]) == 0
    return out, read_recording(out / "run.mcap")


def test_a_simulated_run_records_every_topic_with_its_schema_and_count(sim_run):
    out, recording = sim_run
    assert recording.complete
    rows = read_log(out / "steps.csv")
    steps = len(rows)
    assert steps == round(SIM_SECONDS * 10) + 1  # every step and the final frame
    counts = recording.counts()
    schemas = recording.schemas()
    for topic in topics.TOPICS:
        assert counts.get(topic.name, 0) > 0, topic.name
        assert schemas[topic.name] == topic.schema, topic.name
    assert set(counts) == {t.name for t in topics.TOPICS}
    scenes = math.ceil(SIM_SECONDS / 5.0)  # at 0, 5, 10 s
    seconds = math.ceil(SIM_SECONDS + 0.1)  # 1 Hz at 0 .. 12 s
    assert counts[topics.FRAME] == counts[topics.STEP] == steps
    assert counts[topics.POSE] == steps + scenes  # world -> base_link; base_link -> laser
    assert counts[topics.SCENE] == counts[topics.TRUE_SOURCE] == scenes
    assert counts[topics.TRAJECTORY] == counts[topics.PLUME] == seconds
    frames = [frame_from_json(m) for _, m in recording.json_messages(topics.FRAME)]
    assert counts[topics.LASER] == sum(f.laser is not None for f in frames)
    # the rendered camera: one image per processed frame (1 Hz), its boxes beside it, and
    # every vision sample delivered has its frame (a last one may be captured, not delivered)
    assert counts[topics.IMAGE] == counts[topics.BOXES] >= SIM_SECONDS - 1
    images = {m.log_time_ns for m in recording.topic(topics.IMAGE)}
    delivered = {round(f.vision.t_s * 1e9) for f in frames if f.vision is not None}
    assert delivered <= images and len(images - delivered) <= 1
    # the prior at the first step, then each update, every bayes.period_s (1 s)
    assert counts[topics.BAYES_MAP] == 1 + math.floor(SIM_SECONDS + 0.1)
    changes = sum(a["behaviour"] != b["behaviour"] for a, b in itertools.pairwise(rows))
    assert counts[topics.LOG] == 1 + (1 + changes) + 1  # start, each behaviour, the end
    # the step messages are the step log's rows, unrounded
    for (_, message), row in zip(recording.json_messages(topics.STEP), rows):
        assert list(message) == list(COLUMNS)
        assert message["behaviour"] == row["behaviour"]
        assert f"{message['cmd_angular_radps']:.2f}" == row["cmd_angular_radps"]
        assert f"{message['x']:.4f}" == row["x"]
    metadata = recording.metadata
    assert (metadata["kind"], metadata["method"], metadata["seed"]) == ("sim", "fusion-bayes", "0")


def test_a_simulated_recording_replays_identically_and_another_method_differs(sim_run, capsys):
    out, recording = sim_run
    report = replay(recording)
    assert report.identical and report.steps == len(read_log(out / "steps.csv"))
    other = replay(recording, method="moth")
    assert not other.identical and other.behaviour_differences > 0
    # the command line: a line per differing step, then the summary
    assert main(["replay", str(out / "run.mcap"), "--method", "moth"]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert len(printed) == len(other.differences) + 1
    assert printed[-1].startswith(f"replayed {report.steps} steps of a fusion-bayes recording")


def test_replay_puts_the_recorded_camera_frames_through_another_detector(sim_run):
    _, recording = sim_run
    frames = [frame_from_json(m) for _, m in recording.json_messages(topics.FRAME)]
    with_vision = sum(f.vision is not None for f in frames)
    seen = []

    def blind(jpeg: bytes) -> None:  # a model that never sees a plume
        seen.append(jpeg[:2])

    report = replay(recording, detect=blind)
    assert report.images == len(seen) == recording.counts()[topics.IMAGE]
    assert set(seen) == {b"\xff\xd8"}  # JPEG
    assert report.vision_replaced == with_vision and report.vision_without_image == 0
    boxes = sum(f.vision is not None and f.vision.box is not None for f in frames)
    if boxes:  # the recorded run saw the plume: blind, the controller must decide otherwise
        assert not report.identical


def test_replay_with_a_config_over_the_recorded_one(sim_run, tmp_path):
    _, recording = sim_run
    assert replay(recording, controller_overrides={"obstacle": {"threshold_m": 0.75}}).identical
    report = replay(recording, controller_overrides={"motion": {"cruise_mps": 0.05}})
    assert report.command_differences > 0


def test_an_emulated_robot_run_records_and_replays_identically(tmp_path):
    recorder = Recorder(RunInfo("robot", "fusion", CONFIG, SCENARIO.id), Site.of(SCENARIO))
    with running_emulator() as emulator:
        summary = search(emulator, tmp_path / "runs", laser=True, hook=recorder)
    assert summary.outcome == "found"
    recording = read_recording(tmp_path / "runs" / "latest" / "run.mcap")
    assert recording.complete
    rows = read_log(tmp_path / "runs" / "latest" / "steps.csv")
    counts = recording.counts()
    assert counts[topics.FRAME] == counts[topics.STEP] == len(rows) == summary.steps + 1
    assert counts[topics.LASER] > 0 and topics.PLUME not in counts
    assert recording.metadata["kind"] == "robot"
    report = replay(recording)
    assert report.identical and report.steps == len(rows)


def test_the_robot_run_path_imports_no_foxglove():
    code = (
        "import sys, osl_lite.cli, osl_lite.hw.robot_run, osl_lite.hw.camera; "
        "sys.exit(any(m.split('.')[0] in ('foxglove', 'mcap') or m.startswith('osl_lite.record')"
        " for m in sys.modules))"
    )
    assert subprocess.run([sys.executable, "-c", code], cwd=ROOT).returncode == 0


@pytest.mark.parametrize(
    "argv, text",
    [
        (["replay", "missing.mcap"], "cannot read missing.mcap"),
        (["replay", "README.md"], "README.md is not an MCAP recording"),
        (["replay", "x.mcap", "--method", "nope"], "unknown method 'nope'"),
        (["sim", "--foxglove", "host:port"], "--foxglove: expected [HOST:]PORT"),
        (["sim", "--foxglove", "70000"], "--foxglove: expected [HOST:]PORT"),
    ],
)
def test_bad_recording_options_fail_with_one_line(argv, text, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert text in err and err.count("\n") == 1


class _Frames:
    """A camera source of plain frames with a bright column, a few ms of wall time each."""

    def __init__(self) -> None:
        self.i = 0

    def read(self):
        import time

        time.sleep(0.003)
        self.i += 1
        image = np.full((120, 160, 3), 40, dtype=np.uint8)
        image[:, 20 + self.i % 20 : 40 + self.i % 20] = 255  # left of the middle, always
        return image

    def close(self) -> None:
        pass


class _ColumnDetector:
    """The bright column as a plume box (class 0)."""

    def detect(self, bgr_image):
        from osl_lite.perception.detector import Detection

        columns = np.nonzero(bgr_image[:, :, 0].max(axis=0) > 200)[0]
        if columns.size == 0:
            return []
        return [Detection(float(columns.min()), 0.0, float(columns.max() + 1), 120.0, 0.9, 0)]


def test_an_emulated_run_with_a_camera_records_each_detected_frame_at_its_capture_time(tmp_path):
    from osl_lite.hw.camera import CameraVision, CaptureParams
    from osl_lite.perception.detector import plume_box

    recorder = Recorder(RunInfo("robot", "fusion", CONFIG, SCENARIO.id), Site.of(SCENARIO))
    with running_emulator() as emulator:
        camera = CameraVision(
            "fake",
            _ColumnDetector(),
            CaptureParams(detect_every=3, max_age_s=60.0),
            clock=emulator.clock,
            opener=lambda source, params: _Frames(),
        )
        camera.on_detected = recorder.camera_clock_frame
        search(emulator, tmp_path / "runs", laser=True, hook=recorder, camera=camera)
    recording = read_recording(tmp_path / "runs" / "latest" / "run.mcap")
    counts = recording.counts()
    assert 0 < counts[topics.IMAGE] == counts[topics.BOXES] <= camera.frames_detected
    frames = [frame_from_json(m) for _, m in recording.json_messages(topics.FRAME)]
    delivered = [f.vision for f in frames if f.vision is not None]
    assert delivered and all(v.box is not None for v in delivered)
    # each vision sample the controller got has its frame, recorded at its capture time
    # (but for one the camera may have handed over before the recorder started)
    images = {m.log_time_ns for m in recording.topic(topics.IMAGE)}
    first_ns = min(images)
    assert {round(v.t_s * 1e9) for v in delivered if v.t_s * 1e9 >= first_ns} <= images
    assert replay(recording).identical

    def lossless_enough(jpeg: bytes):  # the same detector on the decoded JPEG
        import cv2

        image = cv2.imdecode(np.frombuffer(jpeg, dtype=np.uint8), cv2.IMREAD_COLOR)
        return plume_box(_ColumnDetector().detect(image), 0, image.shape[1])

    report = replay(recording, detect=lossless_enough)
    # the one capture that may precede the recorder may reach the controller at several
    # steps (a loaded machine delivers it twice): count the steps that carry it
    captures = [max(0, round(v.t_s * 1e9)) for v in delivered]
    unrecorded = {c for c in captures if c not in images}
    assert len(unrecorded) <= 1 and all(c < first_ns for c in unrecorded)
    assert report.vision_without_image == sum(c in unrecorded for c in captures)
    assert report.vision_replaced == len(delivered) - report.vision_without_image
    assert report.identical  # the column survives JPEG: the same boxes, the same decisions


def _rewrite(recording, path, corrupt_frame: int | None = None, metadata: bool = True) -> None:
    """The recording's messages written again with the mcap package's writer, frame
    message `corrupt_frame` cut in half."""
    from mcap.writer import Writer

    with open(path, "wb") as handle:
        writer = Writer(handle)
        writer.start()
        if metadata:
            writer.add_metadata(topics.METADATA_NAME, recording.metadata)
        channels = {}
        frame_index = 0
        for m in recording.messages:
            if m.topic not in channels:
                schema = writer.register_schema(m.schema, "jsonschema", b"{}")
                channels[m.topic] = writer.register_channel(m.topic, "json", schema)
            data = m.data
            if m.topic == topics.FRAME:
                if frame_index == corrupt_frame:
                    data = data[: len(data) // 2]
                frame_index += 1
            writer.add_message(channels[m.topic], m.log_time_ns, data, m.log_time_ns)
        writer.finish()


def test_a_malformed_recorded_frame_is_counted_and_skipped(sim_run, tmp_path):
    _, recording = sim_run
    path = tmp_path / "damaged.mcap"
    _rewrite(recording, path, corrupt_frame=40)
    damaged = read_recording(path)
    report = replay(damaged)
    assert report.bad_messages == 1 and report.steps == recording.counts()[topics.FRAME] - 1
    assert "1 unreadable steps skipped" in report.summary()


def test_an_mcap_without_the_run_metadata_is_refused_in_one_line(sim_run, tmp_path, capsys):
    _, recording = sim_run
    path = tmp_path / "foreign.mcap"
    _rewrite(recording, path, metadata=False)
    assert main(["replay", str(path)]) == 2
    err = capsys.readouterr().err
    assert "has no osl.run metadata: not an osl-lite recording" in err and err.count("\n") == 1


def test_replay_on_the_command_line_with_a_config_and_json(sim_run, tmp_path):
    out, recording = sim_run
    config = tmp_path / "slower.toml"
    config.write_text("[controller.motion]\ncruise_mps = 0.05\n")
    result = tmp_path / "replay.json"
    argv = ["replay", str(out / "run.mcap"), "--config", str(config), "--json", str(result)]
    assert main(argv) == 0
    data = json.loads(result.read_text())
    assert data["method"] == data["recorded_method"] == "fusion-bayes"
    assert data["command_differences"] > 0 and not data["identical"]
    assert data["steps"] == recording.counts()[topics.FRAME]
    assert len(data["differences"]) == data["differing_steps"]
