"""`osl-lite replay RUN.mcap`: the recorded sensor frames through a fresh controller.

Open loop: each recorded frame (/osl/frame) is stepped through a controller built from
the recording's metadata (its method and its whole ControllerConfig, as recorded), in
order, and its decision (behaviour, command) is compared with the recorded one
(/osl/step) for exact equality. The robot does not move differently when a decision
differs, so past the first difference the frames are still what the robot sensed on
the path it really took. With the recording's own method and config every decision is
identical: the controller is deterministic given its frames.

- `method`: another method instead of the recording's.
- `controller_overrides`: a --config file's [controller] tables, applied over the
  recorded config.
- `detector`: each recorded camera frame (/camera/image, JPEG) goes through this model;
  a frame's vision sample takes the box of the image captured at its capture time (the
  image's log time). JPEG is lossy: even the recording's own model may see a frame a
  little differently.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from osl_lite.config import ControllerConfig
from osl_lite.controller import Controller
from osl_lite.params import ConfigError, override
from osl_lite.record import topics
from osl_lite.record.frames import frame_from_json
from osl_lite.record.reader import (
    IMAGE_DATA_FIELD,
    NotARecording,
    Recording,
    protobuf_bytes_field,
)
from osl_lite.types import SensorFrame, VisionSample


@dataclass
class Difference:
    """One step whose replayed decision is not the recorded one."""

    step: int
    t_s: float
    recorded_behaviour: str
    replayed_behaviour: str
    recorded_command: tuple[float, float]  # (linear [m/s], angular [rad/s])
    replayed_command: tuple[float, float]

    def line(self) -> str:
        def text(behaviour: str, command: tuple[float, float]) -> str:
            return f"{behaviour} ({command[0]:+.3f} m/s, {command[1]:+.3f} rad/s)"

        return (
            f"step {self.step} t {self.t_s:.1f} s: recorded "
            f"{text(self.recorded_behaviour, self.recorded_command)}, replayed "
            f"{text(self.replayed_behaviour, self.replayed_command)}"
        )


@dataclass
class ReplayReport:
    method: str
    recorded_method: str
    steps: int = 0
    differences: list[Difference] = field(default_factory=list)
    behaviour_differences: int = 0
    command_differences: int = 0
    complete: bool = True  # the recording was finished (not cut short)
    bad_messages: int = 0  # recorded steps whose frame or step message could not be read
    images: int = 0  # camera frames through --detector
    images_unreadable: int = 0  # recorded camera messages without a readable image
    vision_replaced: int = 0  # vision samples given the --detector's box
    vision_without_image: int = 0  # vision samples whose frame was not recorded

    @property
    def identical(self) -> bool:
        return not self.differences

    def summary(self) -> str:
        text = (
            f"replayed {self.steps} steps of a {self.recorded_method} recording with "
            f"{self.method}: "
        )
        if self.identical:
            text += "every decision identical"
        else:
            first = self.differences[0]
            text += (
                f"{len(self.differences)} steps differ ({self.behaviour_differences} in "
                f"behaviour, {self.command_differences} in command), the first at step "
                f"{first.step} (t {first.t_s:.1f} s)"
            )
        if self.images or self.images_unreadable:
            text += (
                f"; {self.images} camera frames through the detector ({self.images_unreadable} "
                f"unreadable), {self.vision_replaced} vision samples re-detected, "
                f"{self.vision_without_image} without their frame"
            )
        if self.bad_messages:
            text += f"; {self.bad_messages} unreadable steps skipped"
        if not self.complete:
            text += "; the recording was cut short: replayed up to its last whole chunk"
        return text

    def as_json(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "recorded_method": self.recorded_method,
            "steps": self.steps,
            "identical": self.identical,
            "differing_steps": len(self.differences),
            "behaviour_differences": self.behaviour_differences,
            "command_differences": self.command_differences,
            "complete": self.complete,
            "bad_messages": self.bad_messages,
            "images": self.images,
            "images_unreadable": self.images_unreadable,
            "vision_replaced": self.vision_replaced,
            "vision_without_image": self.vision_without_image,
            "differences": [vars(d) for d in self.differences],
        }


def recorded_config(recording: Recording) -> ControllerConfig:
    """The ControllerConfig the recording's controller ran with."""
    try:
        data = json.loads(recording.metadata["config_json"])
    except (KeyError, ValueError) as exc:
        raise NotARecording(f"{recording.path}: no usable recorded config ({exc})") from None
    try:
        return override(ControllerConfig(), data, "controller.")
    except ConfigError as exc:
        raise ConfigError(f"{recording.path}: the recorded config: {exc}") from None


Detect = Callable[[bytes], Any]  # JPEG bytes -> the PlumeBox of the frame, or None


def replay(
    recording: Recording,
    method: str | None = None,
    controller_overrides: dict[str, Any] | None = None,
    detect: Detect | None = None,
) -> ReplayReport:
    """Every recorded step through a fresh controller (module docstring)."""
    recorded_method = recording.metadata.get("method", "")
    method = method or recorded_method
    config = recorded_config(recording)
    if controller_overrides:
        config = override(config, controller_overrides, "controller.")
    controller = Controller(config, method)
    report = ReplayReport(method, recorded_method, complete=recording.complete)
    frames = list(recording.topic(topics.FRAME))
    steps = list(recording.topic(topics.STEP))
    boxes = _detected_boxes(recording, detect, report) if detect is not None else None
    for index, (frame_message, step_message) in enumerate(zip(frames, steps, strict=False)):
        try:
            frame = frame_from_json(json.loads(frame_message.data))
            recorded = json.loads(step_message.data)
            was = (float(recorded["cmd_linear_mps"]), float(recorded["cmd_angular_radps"]))
            recorded_behaviour = str(recorded["behaviour"])
        except (ValueError, KeyError, TypeError, IndexError):
            report.bad_messages += 1  # counted and skipped, as a malformed frame on the robot
            continue
        if boxes is not None:
            frame = _redetected(frame, boxes, report)
        decision = controller.step(frame)
        report.steps += 1
        command = (decision.command.linear_mps, decision.command.angular_radps)
        behaviour_differs = decision.behaviour_name != recorded_behaviour
        command_differs = command != was
        if behaviour_differs or command_differs:
            report.behaviour_differences += behaviour_differs
            report.command_differences += command_differs
            report.differences.append(
                Difference(
                    index, frame.t_s, recorded_behaviour, decision.behaviour_name, was, command
                )
            )
    return report


def _detected_boxes(recording: Recording, detect: Detect, report: ReplayReport) -> dict[int, Any]:
    """The new model's box of every recorded camera frame, by capture time [ns]."""
    boxes = {}
    for message in recording.topic(topics.IMAGE):
        try:
            jpeg = protobuf_bytes_field(message.data, IMAGE_DATA_FIELD)
        except ValueError:
            jpeg = None
        if jpeg is None:
            report.images_unreadable += 1
            continue
        boxes[message.log_time_ns] = detect(jpeg)
        report.images += 1
    return boxes


def _redetected(frame: SensorFrame, boxes: dict[int, Any], report: ReplayReport) -> SensorFrame:
    vision = frame.vision
    if vision is None:
        return frame
    key = max(0, round(vision.t_s * 1e9))
    if key not in boxes:
        report.vision_without_image += 1
        return frame
    report.vision_replaced += 1
    return SensorFrame(
        frame.t_s,
        frame.pose,
        frame.mq3_adc,
        frame.wind,
        frame.laser,
        VisionSample(vision.t_s, boxes[key]),
    )


def jpeg_detector(detector: Any, plume_class: int) -> Detect:
    """A Detect over a PlumeDetector: the JPEG decoded (OpenCV), then its plume box."""
    import cv2
    import numpy as np

    from osl_lite.perception.detector import plume_box

    def detect(jpeg: bytes) -> Any:
        image = cv2.imdecode(np.frombuffer(jpeg, dtype=np.uint8), cv2.IMREAD_COLOR)
        if image is None:  # not an image: no box, as a frame the detector refuses
            return None
        return plume_box(detector.detect(image), plume_class, int(image.shape[1]))

    return detect
