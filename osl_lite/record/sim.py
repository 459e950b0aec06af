"""`osl-lite sim --record / --foxglove`: the simulated run's recorder, with the truth.

Besides what every run records (recorder.py), the simulator's recording carries what
only a simulator knows: the plume's concentration at the MQ-3's inlet height as a Grid
(/sim/plume, PLUME_CELL_M cells over the arena, every PLUME_PERIOD_S of search time) and
the true source (/sim/source). With `--camera rendered` every processed frame is recorded
as the robot's are (sim/camera_render.py hands them over).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from foxglove.channels import GridChannel, SceneUpdateChannel
from foxglove.messages import LogLevel

from osl_lite.record import topics
from osl_lite.record.recorder import Recorder, float_grid
from osl_lite.record.scene import true_source_update

PLUME_CELL_M = 0.1  # [m]
PLUME_PERIOD_S = 1.0  # [s, search time]


class SimRecorder(Recorder):
    """A Recorder that also draws the simulator's plume and true source."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.plume_channel = GridChannel(topics.PLUME, context=self.context)
        self.true_source = SceneUpdateChannel(topics.TRUE_SOURCE, context=self.context)
        self.env: Any = None
        self._next_plume_s = 0.0

    def watch(self, env: Any, controller: Any) -> Any:
        """trials.run_trial's hook: the episode's env, and the controller to record."""
        self.env = env
        self.started = True
        self.message(0.0, LogLevel.Info, f"search started: {self.run.method}")
        camera = env.camera
        if hasattr(camera, "on_detected"):  # a rendered camera hands over its frames
            camera.on_detected = self.camera_frame
            self.has_camera = True
        return self.wrap(controller)

    def publish_scene(self, t_s: float) -> None:
        super().publish_scene(t_s)
        self.true_source.log(
            true_source_update(self.env.scenario.source_xy_m, t_s), log_time=round(t_s * 1e9)
        )

    def after_step(self, frame: Any, t_s: float) -> None:
        if t_s < self._next_plume_s:
            return
        self._next_plume_s = t_s + PLUME_PERIOD_S
        env = self.env
        arena = env.arena
        xs = np.arange(arena.x_min_m + PLUME_CELL_M / 2, arena.x_max_m, PLUME_CELL_M)
        ys = np.arange(arena.y_min_m + PLUME_CELL_M / 2, arena.y_max_m, PLUME_CELL_M)
        grid_x, grid_y = np.meshgrid(xs, ys)
        height_m = env.scenario.sensors.mq3.inlet_height_m
        field = env.plume.concentration_field(grid_x, grid_y, height_m)
        self.plume_channel.log(
            float_grid(
                field, arena.x_min_m, arena.y_min_m, PLUME_CELL_M, "concentration_mg_per_m3", t_s
            ),
            log_time=round(t_s * 1e9),
        )
