"""The controller step the loop runs at 10 Hz: frame -> percept -> plan -> behaviour -> command.

    percept   = perception.update(frame)          (all sensing, once; nothing else reads the frame)
    plan      = planner.update(percept)           (moth, bayes; NO_PLAN for a method without one)
    behaviour = first row of the method's table whose guard holds on flags_of(percept, plan)
    intent    = behaviour.act(percept, plan, motion)
    command   = apply_firmware_limits(resolve(intent, pose, motion), limits)

The command is limited here, so what the loop logs is what the robot does.
"""

from __future__ import annotations

from dataclasses import dataclass

from osl_lite.arbiter import select
from osl_lite.config import ControllerConfig
from osl_lite.heading import resolve
from osl_lite.limits import apply_firmware_limits
from osl_lite.methods import method_of, method_rows
from osl_lite.perception.percept import NO_PLAN, Flags, Percept, Perception, Plan, flags_of
from osl_lite.types import Command, SensorFrame


@dataclass(frozen=True, slots=True)
class Decision:
    """One step's outcome: the limited command, which behaviour made it, and why (what was
    sensed, what the planner published, and the flags the guards read)."""

    command: Command
    behaviour_id: int
    behaviour_name: str
    percept: Percept
    plan: Plan
    flags: Flags


class Controller:
    """A navigation method over the behaviour table. UnknownMethod for an unknown name."""

    def __init__(self, config: ControllerConfig, method: str) -> None:
        self.config = config
        self.method = method
        self._rows = method_rows(method)
        self._motion = config.motion
        self._limits = config.limits
        row = method_of(method)
        self._planner = None if row.planner is None else row.planner(config)
        # a learned planner whose model reads the detection memory names its rule
        # (planners/learned.py); Perception computes M with it, once per step
        memory = getattr(self._planner, "memory", None)
        self._perception = Perception(config, expert_senses=row.expert_senses, memory=memory)

    @property
    def planner(self):
        """The method's planner (None for a table-only method); read it, never step it
        (the recorder reads the Bayesian map from it)."""
        return self._planner

    def reset(self) -> None:
        """Forget everything sensed: as freshly built."""
        self._perception.reset()
        if self._planner is not None:
            self._planner.reset()

    def step(self, frame: SensorFrame) -> Decision:
        percept = self._perception.update(frame)
        plan = NO_PLAN if self._planner is None else self._planner.update(percept)
        flags = flags_of(percept, plan)
        row = select(self._rows, flags)
        intent = row.act(percept, plan, self._motion)
        command = apply_firmware_limits(resolve(intent, percept.pose, self._motion), self._limits)
        return Decision(command, row.id, row.name, percept, plan, flags)
