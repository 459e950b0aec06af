"""The planner of a learned method (fnn-moth, lstm-moth, fnn-bayes, lstm-bayes).

Each step: S from the Percept (policy/state.py, the function the demonstrations used),
and for a model that reads it the detection memory M beside it (the Percept's
`detection_memory`, computed in Perception by the rule the model's sidecar names:
`memory`, which the controller passes to Perception), pushed into the window of the last
k states (policy/window.py; k = 1 for an FNN), and C = F_theta(window) through
onnxruntime (policy/runtime.py), published as `Plan.policy_command_xy_mps` for the
method's `imitate` row. `reset()` (with the controller) restarts t, the robot-speed
difference and the window. The model is loaded and its contract checked once, when the
controller is built.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from osl_lite.config import ControllerConfig
from osl_lite.perception.percept import Percept, Plan
from osl_lite.policy.runtime import PolicyModel, models_dir
from osl_lite.policy.state import StateFunction
from osl_lite.policy.window import StateWindow


class PolicyPlanner:
    """S -> window -> C, for one loaded model."""

    def __init__(self, model: PolicyModel) -> None:
        self.model = model
        self._state = StateFunction()
        # the rule of M this model reads (None: S alone); Perception computes M with it
        self.memory = model.memory  # MemoryParams | None
        self.window = StateWindow(model.window_length, model.state_size)

    def reset(self) -> None:
        self._state.reset()
        self.window.reset()

    def update(self, percept: Percept) -> Plan:
        state = self._state.update(percept)
        if self.memory is not None:
            if percept.detection_memory is None:
                raise ValueError("this model reads M: build Perception with its memory rule")
            state = np.concatenate((state, percept.detection_memory.as_array()))
        window = self.window.push(state)
        return Plan(policy_command_xy_mps=self.model.command(window))


@dataclass(frozen=True)
class PolicyPlannerFactory:
    """`Method.planner` of a learned method: loads models_onnx/NAME.onnx when the
    controller is built (not at import), so the table costs nothing until it is used."""

    model_name: str

    def path(self) -> Path:
        return models_dir() / f"{self.model_name}.onnx"

    def __call__(self, config: ControllerConfig) -> PolicyPlanner:
        return PolicyPlanner(PolicyModel.load(self.path()))
