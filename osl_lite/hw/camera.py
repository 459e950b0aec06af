"""The camera on the robot: frames captured in a worker thread, every n-th one through the
plume detector, the latest result published for the control step.

    worker thread:  open SOURCE -> read a frame -> stamp it clock() -> every
                    detect_every-th frame: detector.detect(frame) -> publish
                    (capture time, best plume box or None)
    control step:   take(origin_s) -> the newest publication not handed out yet, as a
                    VisionSample in search time (capture time - origin_s); None when
                    there is none, or when it is older than max_age_s (a stale
                    detection is no detection). Never waits: one lock, no I/O.

SOURCE is a device index ("0"), a video file, a URL OpenCV's FFmpeg reads (an IP
camera's MJPEG or RTSP stream, `osl-lite emulate --camera`), or "picamera2" for the Pi
camera through Raspberry Pi OS's own camera stack (imported only then; not on PyPI's
wheels). A source that fails to open, or stops delivering (read_failures_allowed reads
in a row fail, the end of a file), is reported once in the log and in `error`, the
thread ends, and the search goes on without vision: take() returns None from then on.

A path that exists must be a regular file or a device (`check_source`: a FIFO would
hang OpenCV's open). A video file is read at its own frame rate from the first take(),
the search's first step: a clip is the camera of that search, not decoded whole
while the ports open. A stream is opened and read with FFmpeg's timeouts
(open_timeout_s, read_timeout_s); a source that has delivered no frame for stall_s
(it stopped answering, a server SIGSTOP'd, one that accepts and never sends) is
reported once, in the log and in `error`, by the control side itself (take() never
waits on the worker), and vision ends: the search goes on without it.

The detection ORT runs releases the GIL (runtime.md section 2), so the control loop in
the main thread is not held up by it. Counters for run.json: frames_captured,
frames_detected, detections (boxes of every processed frame), frames_refused.
"""

from __future__ import annotations

import logging
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import cv2
import numpy as np

from osl_lite.inputs import check_regular
from osl_lite.params import Params, param
from osl_lite.perception.detector import Detection, FrameRefused, plume_box
from osl_lite.types import PlumeBox, VisionSample

log = logging.getLogger("osl_lite.robot")

PICAMERA2 = "picamera2"  # the SOURCE that selects the Pi camera stack


class Detects(Protocol):
    def detect(self, bgr_image: np.ndarray) -> list[Detection]: ...


@dataclass(frozen=True)
class CaptureParams(Params):
    """How the camera is read and its detections aged."""

    detect_every: int = param(30, "frames", 1, 1000, "[001] every 30th of 30 frames/s")
    max_age_s: float = param(1.5, "s", 0.05, 60.0, "[G] older than a second's detection + 0.5 s")
    plume_class: int = param(0, "", 0, 1000, "[G] the class id of the plume in the model")
    read_failures_allowed: int = param(5, "reads", 1, 1000, "[G] then the camera is gone")
    frame_width_px: int = param(640, "px", 16, 8192, "[001] 640x480 frames")
    frame_height_px: int = param(480, "px", 16, 8192, "[001] 640x480 frames")
    open_timeout_s: float = param(5.0, "s", 0.1, 60.0, "[G] FFmpeg's open timeout, a stream")
    read_timeout_s: float = param(2.0, "s", 0.1, 60.0, "[G] FFmpeg's read timeout, a stream")
    stall_s: float = param(3.0, "s", 0.2, 60.0, "[G] no frame this long: the camera is gone")


@dataclass(frozen=True, slots=True)
class Published:
    """One processed frame's result: its capture time [s, clock] and the plume box."""

    capture_s: float
    box: PlumeBox | None
    seq: int


def check_source(source: str) -> None:
    """InputError unless SOURCE is an index, picamera2, a URL, or a path naming a
    regular file or a device (a FIFO, a folder or a link loop is refused)."""
    if source.isdigit() or source == PICAMERA2 or "://" in source:
        return
    check_regular(Path(source), "video file", allow_devices=True)


class _OpenCvSource:
    def __init__(self, source: str, p: CaptureParams) -> None:
        target: int | str = int(source) if source.isdigit() else source
        self.is_file = isinstance(target, str) and os.path.isfile(target)
        timeouts = [
            cv2.CAP_PROP_OPEN_TIMEOUT_MSEC,
            int(p.open_timeout_s * 1000),
            cv2.CAP_PROP_READ_TIMEOUT_MSEC,
            int(p.read_timeout_s * 1000),
        ]
        if isinstance(target, str) and "://" in target:
            self.capture = cv2.VideoCapture(target, cv2.CAP_FFMPEG, timeouts)
        else:
            self.capture = cv2.VideoCapture(target)
        if not self.capture.isOpened():
            self.capture.release()
            raise OSError("OpenCV cannot open it")
        if isinstance(target, int):  # a device: ask for the frame size; files keep theirs
            self.capture.set(cv2.CAP_PROP_FRAME_WIDTH, p.frame_width_px)
            self.capture.set(cv2.CAP_PROP_FRAME_HEIGHT, p.frame_height_px)
        fps = self.capture.get(cv2.CAP_PROP_FPS) if self.is_file else 0.0
        self.frame_period_s = 1.0 / fps if self.is_file and 1.0 <= fps <= 1000.0 else 1.0 / 30

    def read(self) -> np.ndarray | None:
        ok, frame = self.capture.read()
        return frame if ok else None

    def close(self) -> None:
        self.capture.release()


class _Picamera2Source:
    def __init__(self, p: CaptureParams) -> None:
        try:
            from picamera2 import Picamera2  # Raspberry Pi OS's python3-picamera2
        except ImportError:
            raise OSError(
                "picamera2 is not installed (Raspberry Pi OS: apt install python3-picamera2, "
                "and a venv made with --system-site-packages)"
            ) from None
        self.camera: Any = Picamera2()
        size = (p.frame_width_px, p.frame_height_px)
        # "RGB888" is libcamera's name for B, G, R bytes in memory: what OpenCV calls BGR
        self.camera.configure(
            self.camera.create_video_configuration(main={"size": size, "format": "RGB888"})
        )
        self.camera.start()

    def read(self) -> np.ndarray | None:
        return self.camera.capture_array()

    def close(self) -> None:
        self.camera.stop()
        self.camera.close()


def open_source(source: str, p: CaptureParams) -> _OpenCvSource | _Picamera2Source:
    """The frame source SOURCE names (module docstring); OSError saying why not."""
    if source == PICAMERA2:
        return _Picamera2Source(p)
    return _OpenCvSource(source, p)


class CameraVision:
    """Capture + detection in a worker thread; `take(origin_s)` for the control step."""

    def __init__(
        self,
        source: str,
        detector: Detects,
        params: CaptureParams | None = None,
        clock: Callable[[], float] = time.monotonic,
        opener: Callable[[str, CaptureParams], Any] = open_source,
    ) -> None:
        self.source = source
        self.detector = detector
        self.params = params or CaptureParams()
        self.clock = clock
        self.opener = opener
        self.frames_captured = 0
        self.frames_detected = 0
        self.frames_refused = 0  # frames the detector refused (not an image)
        self.detections = 0
        self.error = ""  # why the camera stopped, once it did ("" while it runs)
        self._lock = threading.Lock()
        self._latest: Published | None = None
        self._taken_seq = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        # every detected frame: (capture time [s, clock], BGR image, its detections)
        self.on_detected: Callable[[float, np.ndarray, list[Detection]], None] | None = None
        self._taking = threading.Event()  # the search has begun: a file plays from here
        self._last_frame_s: float | None = None  # clock() of the last frame, or of start()

    # ---------------------------------------------------------------- control side
    def start(self) -> None:
        self._last_frame_s = time.monotonic()
        self._thread = threading.Thread(target=self._run, daemon=True, name="camera")
        self._thread.start()

    def stop(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        self._taking.set()  # a file waiting for the search's start wakes up to stop
        if self._thread is not None:
            self._thread.join(timeout_s)

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def take(self, origin_s: float = 0.0) -> VisionSample | None:
        """The newest result not handed out yet, in search time t = capture - origin_s;
        None when there is none or it is older than max_age_s."""
        if not self._taking.is_set():  # the search's first step: the stall timer restarts
            self._last_frame_s = time.monotonic()
            self._taking.set()
        self._check_stalled()
        with self._lock:
            latest = self._latest
            if latest is None or latest.seq == self._taken_seq:
                return None
            self._taken_seq = latest.seq
        if self.clock() - latest.capture_s > self.params.max_age_s:
            return None
        return VisionSample(latest.capture_s - origin_s, latest.box)

    def counters(self) -> dict[str, int | str]:
        return {
            "camera_frames_captured": self.frames_captured,
            "camera_frames_detected": self.frames_detected,
            "camera_detections": self.detections,
            "camera_frames_refused": self.frames_refused,
            "camera_error": self.error,
        }

    def _check_stalled(self) -> None:
        """Vision ends, reported once, when the source has delivered no frame for stall_s
        (wall time: the worker is blocked in a read, or the source never answered)."""
        last = self._last_frame_s
        if self.error or last is None or not self.running:
            return
        quiet_s = time.monotonic() - last
        if quiet_s > self.params.stall_s:
            self._fail(
                f"stalled: no frame for {quiet_s:.1f} s (limit {self.params.stall_s} s) after "
                f"{self.frames_captured} frames"
            )
            self._stop.set()

    # ---------------------------------------------------------------- worker side
    def _fail(self, reason: str) -> None:
        with self._lock:
            if self.error:  # reported once: the first reason stays
                return
            self.error = reason
        log.error("camera %s: %s; the search goes on without vision", self.source, reason)

    def _run(self) -> None:
        p = self.params
        try:
            source = self.opener(self.source, p)
        except Exception as exc:  # any library's failure to open is the same to the search
            self._fail(f"cannot open: {exc}")
            return
        failures = 0
        period_s = (
            getattr(source, "frame_period_s", 0.0) if getattr(source, "is_file", False) else 0.0
        )
        try:
            if period_s:  # a clip plays from the search's first step, at its own rate
                self._taking.wait()
                played_from_s = time.monotonic()
            while not self._stop.is_set():
                if period_s:
                    due_s = played_from_s + self.frames_captured * period_s
                    self._stop.wait(max(0.0, due_s - time.monotonic()))
                    self._last_frame_s = time.monotonic()
                frame = source.read()
                if frame is None:
                    failures += 1
                    if failures >= p.read_failures_allowed:
                        self._fail(
                            f"stopped delivering after {self.frames_captured} frames "
                            f"({failures} reads in a row failed)"
                        )
                        return
                    continue
                failures = 0
                capture_s = self.clock()
                self._last_frame_s = time.monotonic()
                self.frames_captured += 1
                if (self.frames_captured - 1) % p.detect_every == 0:
                    self._detect(frame, capture_s)
        except Exception as exc:  # a detector or driver fault ends vision, not the search
            self._fail(f"failed: {type(exc).__name__}: {exc}")
        finally:
            source.close()

    def _detect(self, frame: np.ndarray, capture_s: float) -> None:
        try:
            detections = self.detector.detect(frame)
        except FrameRefused as exc:
            self.frames_refused += 1
            if self.frames_refused == 1:
                log.warning("camera %s: frame refused: %s", self.source, exc)
            return
        self.frames_detected += 1
        self.detections += len(detections)
        if self.on_detected is not None:
            self.on_detected(capture_s, frame, detections)
        width = int(frame.shape[1])
        box = plume_box(detections, self.params.plume_class, width)
        with self._lock:
            seq = 1 if self._latest is None else self._latest.seq + 1
            self._latest = Published(capture_s, box, seq)
