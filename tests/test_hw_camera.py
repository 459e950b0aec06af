"""The camera thread (osl_lite/hw/camera.py): a file source through a real detector,
every n-th frame, the stale rule, a source that never opens and one that dies."""

from __future__ import annotations

import time

import cv2
import numpy as np
import pytest

from osl_lite.hw.camera import CameraVision, CaptureParams, open_source
from osl_lite.perception.detector import Detection, FrameRefused, plume_box
from osl_lite.types import PlumeBox, VisionSample


class FakeClock:
    def __init__(self, now_s: float = 100.0) -> None:
        self.now_s = now_s

    def __call__(self) -> float:
        return self.now_s


def write_video(path, frames: int, size=(160, 120)) -> None:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, size)
    assert writer.isOpened()
    for i in range(frames):
        image = np.full((size[1], size[0], 3), 40, dtype=np.uint8)
        cv2.rectangle(image, (10 + 5 * i, 20), (40 + 5 * i, 80), (255, 255, 255), -1)
        writer.write(image)
    writer.release()


class CountingDetector:
    """Reports the bright rectangle's columns as a plume box (class 0) and a class 1."""

    def __init__(self) -> None:
        self.calls = 0

    def detect(self, bgr_image):
        self.calls += 1
        xs = np.nonzero(bgr_image[:, :, 0].max(axis=0) > 200)[0]
        return [
            Detection(float(xs.min()), 20.0, float(xs.max() + 1), 80.0, 0.9, 0),
            Detection(0.0, 0.0, 5.0, 5.0, 0.95, 1),
        ]


def test_file_source_every_nth_frame_then_reported_once(tmp_path, caplog):
    video = tmp_path / "plume.avi"
    write_video(video, frames=10)
    detector = CountingDetector()
    camera = CameraVision(str(video), detector, CaptureParams(detect_every=3))
    camera.start()
    time.sleep(0.3)
    assert camera.frames_captured == 0  # a clip waits for the search's first step
    assert camera.take() is None  # the first step: the clip plays, at its frame rate
    camera._thread.join(10.0)
    assert not camera.running
    assert camera.frames_captured == 10
    assert camera.frames_detected == detector.calls == 4  # frames 1, 4, 7, 10
    assert camera.detections == 8
    assert camera.error.startswith("stopped delivering after 10 frames")
    assert sum("without vision" in r.message for r in caplog.records) == 1
    # the last processed frame is the 10th: its rectangle starts at 10 + 45 = 55 px
    sample = camera.take(origin_s=camera.clock() - 0.01)
    assert isinstance(sample, VisionSample) and sample.box is not None
    assert sample.box.image_width_px == 160
    assert abs(sample.box.x_centre_px - (55 + 85) / 2) <= 2.0  # JPEG edges blur a pixel
    assert camera.take() is None  # handed out once
    assert camera.counters()["camera_frames_captured"] == 10


def test_stale_detection_is_absent():
    clock = FakeClock(100.0)
    camera = CameraVision("unused", CountingDetector(), CaptureParams(max_age_s=1.5), clock=clock)
    frame = np.zeros((120, 160, 3), dtype=np.uint8)
    frame[:, 60:100] = 255
    camera._detect(frame, capture_s=100.0)
    clock.now_s = 101.4  # 1.4 s old: fresh
    assert camera.take(origin_s=90.0) == VisionSample(10.0, PlumeBox(80.0, 40.0, 160))
    camera._detect(frame, capture_s=101.5)
    clock.now_s = 103.1  # 1.6 s old: too old, and not handed out later either
    assert camera.take(origin_s=90.0) is None
    clock.now_s = 101.6
    assert camera.take(origin_s=90.0) is None


def test_no_plume_class_gives_a_box_of_none():
    assert plume_box([Detection(0, 0, 4, 4, 0.9, 1)], 0, 640) is None
    best = plume_box([Detection(0, 0, 4, 4, 0.5, 0), Detection(10, 0, 30, 4, 0.8, 0)], 0, 640)
    assert best == PlumeBox(20.0, 20.0, 640)


def test_a_source_that_never_opens(tmp_path):
    camera = CameraVision(str(tmp_path / "missing.avi"), CountingDetector())
    camera.start()
    camera._thread.join(10.0)
    assert camera.error.startswith("cannot open")
    assert camera.frames_captured == 0 and camera.take() is None


class DyingSource:
    """Three frames, then a refused frame, then nothing."""

    def __init__(self) -> None:
        self.reads = 0
        self.closed = False

    def read(self):
        self.reads += 1
        if self.reads <= 3:
            return np.zeros((48, 64, 3), dtype=np.uint8)
        if self.reads == 4:
            return np.zeros((48, 64, 3), dtype=np.float32)  # the detector refuses it
        return None

    def close(self) -> None:
        self.closed = True


class RefusingDetector(CountingDetector):
    def detect(self, bgr_image):
        if bgr_image.dtype != np.uint8:
            raise FrameRefused("a frame is 8-bit (uint8), got float32")
        self.calls += 1
        return []


def test_a_source_that_dies_mid_run():
    source = DyingSource()
    camera = CameraVision(
        "dying",
        RefusingDetector(),
        CaptureParams(detect_every=1, read_failures_allowed=3),
        clock=FakeClock(),
        opener=lambda s, p: source,
    )
    camera.start()
    camera._thread.join(10.0)
    assert (camera.frames_captured, camera.frames_detected, camera.frames_refused) == (4, 3, 1)
    assert camera.error == "stopped delivering after 4 frames (3 reads in a row failed)"
    assert source.closed and source.reads == 7
    sample = camera.take(origin_s=90.0)
    assert sample == VisionSample(10.0, None)  # processed, no plume in black frames


def test_picamera2_missing_is_a_clear_error():
    try:
        import picamera2  # noqa: F401
    except ImportError:
        with pytest.raises(OSError, match="picamera2 is not installed"):
            open_source("picamera2", CaptureParams())
    else:
        pytest.skip("picamera2 is installed here")
