"""A run recorded as MCAP and/or served live to Foxglove, from the controller's steps.

    Recorder(run, site, live=...)    channels on its own foxglove.Context; the live
                                     server (if any) listens from here on
    .open(path)                      run.mcap: the metadata record replay reads, the scene
    .wrap(controller)                a controller whose every step is recorded
    .camera_frame(t_s, image, dets)  a frame the detector ran on (any thread)
    .close(t_s, outcome, reason, fault)   a Log line, the file finished, the server stopped

The topics are topics.TOPICS. The file is written in chunks of at most CHUNK_BYTES and
flushed (the current chunk ended and written) every FLUSH_PERIOD_S of wall time, so a
run killed without warning leaves a file readable up to its last chunk (reader.py), at
most about a second short. The robot's run path (hw/robot_run.py) sees this only as the
hook it is handed with --record or --foxglove: `start(run_dir, controller, origin_s)`
and `finish(summary)`.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import foxglove
import numpy as np
from foxglove import Channel
from foxglove.channels import (
    CompressedImageChannel,
    FrameTransformChannel,
    GridChannel,
    ImageAnnotationsChannel,
    LaserScanChannel,
    LogChannel,
    SceneUpdateChannel,
)
from foxglove.mcap import MCAPWriteOptions
from foxglove.messages import (
    Color,
    CompressedImage,
    FrameTransform,
    Grid,
    ImageAnnotations,
    LaserScan,
    Log,
    LogLevel,
    PackedElementField,
    PackedElementFieldNumericType,
    Point2,
    PointsAnnotation,
    PointsAnnotationType,
    Pose,
    Quaternion,
    Vector2,
    Vector3,
)

from osl_lite.outputs import OutputError
from osl_lite.record import topics
from osl_lite.record.frames import frame_schema, frame_to_json
from osl_lite.record.scene import WORLD, scene_update, timestamp, trajectory_update
from osl_lite.record.steps import step_json, step_schema

log = logging.getLogger("osl_lite.record")

BASE = "base_link"
LASER_FRAME = "laser"
CAMERA_FRAME = "camera"
MCAP_NAME = "run.mcap"  # in the run's folder, beside steps.csv
CHUNK_BYTES = 256 * 1024  # a chunk at most this big before compression
FLUSH_PERIOD_S = 1.0  # the current chunk is written at least this often [s, wall]
SCENE_PERIOD_S = 5.0  # the scene again, for a viewer that joins late [s, search time]
TRAJECTORY_PERIOD_S = 1.0  # [s, search time]
TRAJECTORY_STEP_M = 0.05  # a trajectory point where the robot moved this far [m]
JPEG_QUALITY = 90
PLUME_COLOUR = Color(r=1.0, g=0.1, b=0.1, a=1.0)
OTHER_COLOUR = Color(r=1.0, g=0.85, b=0.1, a=1.0)


class RecordError(OutputError):
    """The recording or the live server could not start; one line says why (a usage
    error on the command line, exit status 2)."""


@dataclass(frozen=True)
class RunInfo:
    """What replay needs to rebuild the controller, and what the run was."""

    kind: str  # "sim" or "robot"
    method: str
    config: Any  # ControllerConfig
    scenario: str
    seed: int | None = None
    start: int | None = None
    start_pose: tuple[float, float, float] | None = None
    detector: str = ""  # the camera's model file ("" without one)
    plume_class: int = 0

    def metadata(self) -> dict[str, str]:
        """The MCAP metadata record (every value a string, JSON where structured)."""
        return {
            "kind": self.kind,
            "method": self.method,
            "config_json": json.dumps(dataclasses.asdict(self.config), allow_nan=False),
            "scenario": self.scenario,
            "seed": json.dumps(self.seed),
            "start": json.dumps(self.start),
            "start_pose": json.dumps(self.start_pose),
            "detector": self.detector,
            "plume_class": str(self.plume_class),
            "rate_hz": repr(self.config.loop.rate_hz),
        }


@dataclass(frozen=True)
class Site:
    """The arena as the scene draws it (a Scenario has these fields)."""

    arena: Any
    fans: Sequence[Any]
    source_xy_m: tuple[float, float]
    success_radius_m: float

    @classmethod
    def of(cls, scenario: Any) -> Site:
        return cls(scenario.arena, scenario.fans, scenario.source_xy_m, scenario.success_radius_m)

    @classmethod
    def of_site(cls, site: Any) -> Site:
        """A robot's site file (osl_lite/site.py): its walls and obstacles, no fans; the
        source circle where the search ends at a known source."""
        end = site.end
        known = hasattr(end, "source_xy_m")
        source = tuple(end.source_xy_m) if known else site.walls.vertices_m[0]
        return cls(site, (), source, end.radius_m if known else 0.0)

    def metadata(self) -> dict[str, str]:
        a = self.arena
        return {
            "walls_m": json.dumps(a.wall_polygon().as_lists()),
            "obstacles_m": json.dumps([o.as_lists() for o in a.obstacle_polygons()]),
            "source_xy_m": json.dumps(list(self.source_xy_m)),
            "success_radius_m": repr(self.success_radius_m),
        }


def _ns(t_s: float) -> int:
    """Search time [s] as a message log time [ns] (never before 0)."""
    return max(0, round(t_s * 1e9))


def _json_channel(topic: str, schema: dict[str, Any], context: foxglove.Context) -> Channel:
    return Channel(topic, schema=schema, context=context)


def _quaternion(yaw_rad: float) -> Quaternion:
    return Quaternion(z=math.sin(yaw_rad / 2), w=math.cos(yaw_rad / 2))


@dataclass
class _Counts:
    steps: int = 0
    images: int = 0
    logs: int = 0
    by_topic: dict[str, int] = field(default_factory=dict)


class Recorder:
    """One run's channels and sinks (module docstring)."""

    def __init__(
        self,
        run: RunInfo,
        site: Site,
        live: tuple[str, int] | None = None,
        record: bool = True,
        laser_x_m: float = 0.0,
    ) -> None:
        self.run = run
        self.record = record  # False: live only (--foxglove without --record)
        self.site = site
        self.laser_x_m = laser_x_m
        self.context = ctx = foxglove.Context()
        self.pose = FrameTransformChannel(topics.POSE, context=ctx)
        self.laser = LaserScanChannel(topics.LASER, context=ctx)
        self.image = CompressedImageChannel(topics.IMAGE, context=ctx)
        self.boxes = ImageAnnotationsChannel(topics.BOXES, context=ctx)
        self.scene = SceneUpdateChannel(topics.SCENE, context=ctx)
        self.trajectory = SceneUpdateChannel(topics.TRAJECTORY, context=ctx)
        self.bayes_map = GridChannel(topics.BAYES_MAP, context=ctx)
        self.frame = _json_channel(topics.FRAME, frame_schema(), ctx)
        self.step_channel = _json_channel(topics.STEP, step_schema(), ctx)
        self.log = LogChannel(topics.LOG, context=ctx)
        self.path: Path | None = None
        self.origin_s = 0.0  # the camera clock's time at search time 0
        self.last_t_s = 0.0  # the newest step's search time [s]
        self.started = False  # camera frames are recorded from the search's start on
        self.has_camera = False  # a camera hands over its frames (camera_clock_frame)
        self.counts = _Counts()
        self._writer: Any = None
        self._server: Any = None
        self._flushed_s = time.monotonic()
        self._behaviour: str | None = None
        self._next_scene_s = 0.0
        self._next_trajectory_s = 0.0
        self._trajectory: list[tuple[float, float]] = []
        self._map_updates = -1
        self._open = True
        self._camera_lock = threading.Lock()  # a frame is written whole, or not at all
        if live is not None:
            host, port = live
            try:
                self._server = foxglove.start_server(
                    name="osl-lite", host=host, port=port, context=ctx
                )
            except Exception as exc:  # the SDK's reason: a port in use, a bad host
                raise RecordError(f"--foxglove {host}:{port}: cannot serve there: {exc}") from None

    # ------------------------------------------------------------------ sinks
    @property
    def live_port(self) -> int | None:
        """The live server's port (None without one)."""
        return None if self._server is None else self._server.port

    def open(self, path: Path, overwrite: bool = False) -> None:
        """Start writing `path` (which must not exist, unless `overwrite`): the metadata
        record first, flushed at once."""
        options = MCAPWriteOptions(chunk_size=CHUNK_BYTES, compression_threads=0)
        try:
            self._writer = foxglove.open_mcap(
                path, allow_overwrite=overwrite, context=self.context, writer_options=options
            )
        except Exception as exc:
            raise RecordError(f"cannot write the recording {path}: {exc}") from None
        self.path = path
        self._writer.write_metadata(
            topics.METADATA_NAME, {**self.run.metadata(), **self.site.metadata()}
        )
        self._writer.flush()

    # ------------------------------------------------------------------ the robot's hook
    def start(self, run_dir: Path, controller: Any, origin_s: float) -> RecordingController:
        """hw/robot_run.py's hook: the search begins; run.mcap in `run_dir` if recording."""
        self.origin_s = origin_s
        self.started = True
        if self.record:
            self.open(run_dir / MCAP_NAME)
        self.message(0.0, LogLevel.Info, f"search started: {self.run.method}")
        return self.wrap(controller)

    def finish(self, summary: Any) -> None:
        """hw/robot_run.py's hook: how the run ended (never raises: the robot stops)."""
        try:
            self.close(summary.time_s, summary.outcome, summary.reason, summary.exit_code != 0)
        except Exception:
            log.exception("recording: could not finish %s", self.path)

    # ------------------------------------------------------------------ steps
    def wrap(self, controller: Any) -> RecordingController:
        return RecordingController(controller, self)

    def record_step(self, frame: Any, decision: Any, step_us: float, planner: Any) -> None:
        """Everything of one controller step (topics.TOPICS)."""
        t_s = self.last_t_s = frame.t_s
        ns = _ns(t_s)
        pose = frame.pose
        if t_s >= self._next_scene_s:
            self._next_scene_s = t_s + SCENE_PERIOD_S
            self.publish_scene(t_s)
        self.pose.log(
            FrameTransform(
                timestamp=timestamp(t_s),
                parent_frame_id=WORLD,
                child_frame_id=BASE,
                translation=Vector3(x=pose.x_m, y=pose.y_m, z=0.0),
                rotation=_quaternion(pose.yaw_rad),
            ),
            log_time=ns,
        )
        if frame.laser is not None:
            self._record_laser(frame.laser, t_s, ns)
        if frame.vision is not None and not self.has_camera and frame.vision.box is not None:
            self._oracle_box(frame.vision)  # no camera frames (the sim's oracle): the box alone
        self.frame.log(_dumps(frame_to_json(frame)), log_time=ns)
        self.step_channel.log(_dumps(step_json(decision, step_us)), log_time=ns)
        self.counts.steps += 1
        name = decision.behaviour_name
        if name != self._behaviour:
            before = "start" if self._behaviour is None else self._behaviour
            self.message(t_s, LogLevel.Info, f"behaviour {before} -> {name}")
            self._behaviour = name
        self._record_trajectory(pose, t_s)
        grid = getattr(planner, "grid", None)
        if grid is not None and grid.updates != self._map_updates:
            self._map_updates = grid.updates
            self._record_map(grid, t_s)
        self.after_step(frame, t_s)
        now_s = time.monotonic()
        if self._writer is not None and now_s - self._flushed_s >= FLUSH_PERIOD_S:
            self._writer.flush()
            self._flushed_s = now_s

    def after_step(self, frame: Any, t_s: float) -> None:
        """What a subclass adds to each step (sim.py: the plume)."""

    def publish_scene(self, t_s: float) -> None:
        s = self.site
        self.scene.log(
            scene_update(s.arena, s.fans, s.source_xy_m, s.success_radius_m, t_s),
            log_time=_ns(t_s),
        )
        self.pose.log(
            FrameTransform(
                timestamp=timestamp(t_s),
                parent_frame_id=BASE,
                child_frame_id=LASER_FRAME,
                translation=Vector3(x=self.laser_x_m, y=0.0, z=0.0),
                rotation=Quaternion(w=1.0),
            ),
            log_time=_ns(t_s),
        )

    def _record_laser(self, scan: Any, t_s: float, ns: int) -> None:
        ranges = np.asarray(scan.ranges_m, dtype=float)
        n = len(ranges)
        self.laser.log(
            LaserScan(
                timestamp=timestamp(t_s),
                frame_id=LASER_FRAME,
                start_angle=scan.angle_min_rad,
                end_angle=scan.angle_min_rad + scan.angle_increment_rad * max(n - 1, 0),
                ranges=ranges.tolist(),
            ),
            log_time=ns,
        )

    def _record_trajectory(self, pose: Any, t_s: float) -> None:
        point = (pose.x_m, pose.y_m)
        if not self._trajectory or math.dist(point, self._trajectory[-1]) >= TRAJECTORY_STEP_M:
            self._trajectory.append(point)
        if t_s >= self._next_trajectory_s:
            self._next_trajectory_s = t_s + TRAJECTORY_PERIOD_S
            self.trajectory.log(trajectory_update(self._trajectory, t_s), log_time=_ns(t_s))

    def _record_map(self, grid: Any, t_s: float) -> None:
        spec = grid.spec
        probability = np.ascontiguousarray(grid.posterior(), dtype=np.float32)
        self.bayes_map.log(
            float_grid(probability, spec.x_min_m, spec.y_min_m, spec.cell_m, "probability", t_s),
            log_time=_ns(t_s),
        )

    # ------------------------------------------------------------------ camera
    def camera_frame(self, t_s: float, image_bgr: np.ndarray, detections: Sequence[Any]) -> None:
        """A frame the detector ran on, captured at search time t_s, with its boxes.
        Called from the camera's thread; a frame before the search began is dropped."""
        if t_s < 0.0 or not (self._open and self.started):  # checked again, held, below
            return
        ok, jpeg = cv2.imencode(".jpg", image_bgr, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
        if not ok:
            return
        ns = _ns(t_s)
        stamp = timestamp(t_s)
        plume = self.run.plume_class
        boxes = [
            _rectangle(
                d.x0, d.y0, d.x1, d.y1, PLUME_COLOUR if d.cls == plume else OTHER_COLOUR, t_s
            )
            for d in detections
        ]
        image = CompressedImage(
            timestamp=stamp, frame_id=CAMERA_FRAME, data=jpeg.tobytes(), format="jpeg"
        )
        with self._camera_lock:
            if not (self._open and self.started):
                return
            self.image.log(image, log_time=ns)
            self.boxes.log(ImageAnnotations(timestamp=stamp, points=boxes), log_time=ns)
            self.counts.images += 1

    def camera_clock_frame(
        self, capture_s: float, image_bgr: np.ndarray, detections: Sequence[Any]
    ) -> None:
        """hw/camera.py's on_detected: a frame captured at capture_s [s, the camera's
        clock], in search time as CameraVision.take gives it."""
        self.has_camera = True
        self.camera_frame(capture_s - self.origin_s, image_bgr, detections)

    def _oracle_box(self, vision: Any) -> None:
        box = vision.box
        height_px = box.image_width_px * 3 / 4
        x0 = box.x_centre_px - box.width_px / 2
        x1 = box.x_centre_px + box.width_px / 2
        self.boxes.log(
            ImageAnnotations(
                timestamp=timestamp(vision.t_s),
                points=[_rectangle(x0, 0.0, x1, height_px, PLUME_COLOUR, vision.t_s)],
            ),
            log_time=_ns(vision.t_s),
        )

    # ------------------------------------------------------------------ words
    def message(self, t_s: float, level: LogLevel, text: str) -> None:
        self.log.log(
            Log(timestamp=timestamp(t_s), level=level, message=text, name="osl-lite"),
            log_time=_ns(t_s),
        )
        self.counts.logs += 1

    def close(self, t_s: float | None, outcome: str, reason: str, fault: bool) -> None:
        """The end, in words (at t_s, None: the last step's time); the file finished and
        the server stopped (once)."""
        with self._camera_lock:
            if not self._open:
                return
            self._open = False
        t_s = self.last_t_s if t_s is None else t_s
        level = LogLevel.Error if fault else LogLevel.Info
        self.message(t_s, level, f"{outcome}: {reason}")
        if self._writer is not None:
            self._writer.close()
        if self._server is not None:
            self._server.stop()


def float_grid(
    values: np.ndarray, x_min_m: float, y_min_m: float, cell_m: float, name: str, t_s: float
) -> Grid:
    """A (ny, nx) float32 array as a Grid in the world frame: row iy at y_min + iy cell."""
    nx = values.shape[1]
    return Grid(
        timestamp=timestamp(t_s),
        frame_id=WORLD,
        pose=Pose(position=Vector3(x=x_min_m, y=y_min_m, z=0.0), orientation=Quaternion(w=1.0)),
        column_count=nx,
        cell_size=Vector2(x=cell_m, y=cell_m),
        row_stride=4 * nx,
        cell_stride=4,
        fields=[
            PackedElementField(name=name, offset=0, type=PackedElementFieldNumericType.Float32)
        ],
        data=np.ascontiguousarray(values, dtype=np.float32).tobytes(),
    )


def _rectangle(x0: float, y0: float, x1: float, y1: float, colour: Color, t_s: float):
    return PointsAnnotation(
        timestamp=timestamp(t_s),
        type=PointsAnnotationType.LineLoop,
        points=[Point2(x=x0, y=y0), Point2(x=x1, y=y0), Point2(x=x1, y=y1), Point2(x=x0, y=y1)],
        outline_color=colour,
        thickness=2.0,
    )


def _dumps(message: dict[str, Any]) -> bytes:
    return json.dumps(message, allow_nan=False, separators=(",", ":")).encode()


class RecordingController:
    """A controller whose every step is recorded; otherwise the controller itself."""

    def __init__(self, inner: Any, recorder: Recorder) -> None:
        self.inner = inner
        self.recorder = recorder
        self.config = inner.config
        self.method = inner.method

    def reset(self) -> None:
        self.inner.reset()

    def step(self, frame: Any) -> Any:
        start_ns = time.perf_counter_ns()
        decision = self.inner.step(frame)
        step_us = (time.perf_counter_ns() - start_ns) / 1000.0
        self.recorder.record_step(frame, decision, step_us, self.inner.planner)
        return decision
