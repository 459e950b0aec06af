"""The recording's topics, as data: docs/robot.md's table is checked against it.

Every topic of a run.mcap (and of the live server) is here, with its schema, its rate
and what it carries. Times are search time: a message's log time is the step's (or the
camera frame's capture) time since the search began, in ns.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Topic:
    name: str
    schema: str
    rate: str
    what: str
    sim_only: bool = False  # written by `osl-lite sim` only
    optional: bool = False  # only when there is something to write (a camera, a map)


POSE = "/tf"
LASER = "/laser"
IMAGE = "/camera/image"
BOXES = "/camera/boxes"
SCENE = "/scene"
TRAJECTORY = "/trajectory"
BAYES_MAP = "/bayes/map"
PLUME = "/sim/plume"
TRUE_SOURCE = "/sim/source"
FRAME = "/osl/frame"
STEP = "/osl/step"
LOG = "/osl/log"

TOPICS: tuple[Topic, ...] = (
    Topic(
        POSE,
        "foxglove.FrameTransform",
        "every step",
        "the pose: world -> base_link; base_link -> laser with the scene",
    ),
    Topic(LASER, "foxglove.LaserScan", "each new scan (5 Hz)", "the scan, in the laser frame"),
    Topic(
        IMAGE,
        "foxglove.CompressedImage",
        "each frame the detector ran on",
        "the frame as JPEG (robot --camera, sim --camera rendered)",
        optional=True,
    ),
    Topic(
        BOXES,
        "foxglove.ImageAnnotations",
        "each detected frame; each vision sample",
        "the detector's boxes (the plume's in red); the oracle's box in the sim",
        optional=True,
    ),
    Topic(
        SCENE,
        "foxglove.SceneUpdate",
        "at the start, then every 5 s",
        "walls, obstacles, fans, the declared source and its success radius",
    ),
    Topic(TRAJECTORY, "foxglove.SceneUpdate", "1 Hz", "the path so far"),
    Topic(
        BAYES_MAP,
        "foxglove.Grid",
        "each map update",
        "the Bayesian planner's posterior P (bayes, fusion-bayes)",
        optional=True,
    ),
    Topic(
        PLUME,
        "foxglove.Grid",
        "1 Hz",
        "the plume's concentration [mg/m^3] at the MQ-3's height",
        sim_only=True,
    ),
    Topic(TRUE_SOURCE, "foxglove.SceneUpdate", "with the scene", "the true source", sim_only=True),
    Topic(
        FRAME,
        "osl.SensorFrame",
        "every step",
        "the raw sensor frame the controller read (JSON; what replay feeds it)",
    ),
    Topic(
        STEP,
        "osl.Step",
        "every step",
        "the step log's columns: Percept, flags, Plan, behaviour, command (JSON)",
    ),
    Topic(
        LOG,
        "foxglove.Log",
        "each behaviour change, fault, start and end",
        "what changed, in words",
    ),
)

METADATA_NAME = "osl.run"  # the MCAP metadata record replay rebuilds the controller from
