"""The controller step the loop runs at 10 Hz: frame -> percept -> behaviour -> command.

    percept   = perception.update(frame)
    percept   = planner.update(frame, percept)     (methods with a planner: moth, bayes)
    behaviour = first row of the method's table whose guard holds (arbiter)
    intent    = behaviour.act(percept, motion)
    command   = apply_firmware_limits(resolve(intent, pose, motion), limits)

The command is limited here, so what the loop logs is what the robot does.
"""

from __future__ import annotations

from dataclasses import dataclass

from osl_lite.arbiter import first_match, method_planner, method_rows
from osl_lite.config import ControllerConfig
from osl_lite.heading import resolve
from osl_lite.limits import apply_firmware_limits
from osl_lite.perception.percept import Percept, Perception
from osl_lite.types import Command, SensorFrame


@dataclass(frozen=True, slots=True)
class Decision:
    """One step's outcome: the limited command, which behaviour made it, and why (percept)."""

    command: Command
    behaviour_id: int
    behaviour_name: str
    percept: Percept


class Controller:
    """A navigation method over the behaviour table. UnknownMethod for an unknown name."""

    def __init__(self, config: ControllerConfig, method: str) -> None:
        self.config = config
        self.method = method
        self._rows = method_rows(method)
        self._motion = config.motion
        self._limits = config.limits
        self._perception = Perception(config)
        factory = method_planner(method)
        self._planner = None if factory is None else factory(config)

    def reset(self) -> None:
        """Forget everything sensed: as freshly built."""
        self._perception.reset()
        if self._planner is not None:
            self._planner.reset()

    def step(self, frame: SensorFrame) -> Decision:
        percept = self._perception.update(frame)
        if self._planner is not None:
            percept = self._planner.update(frame, percept)
        row = first_match(self._rows, percept.flags)
        intent = row.act(percept, self._motion)
        command = apply_firmware_limits(resolve(intent, percept.pose, self._motion), self._limits)
        return Decision(command, row.id, row.name, percept)
