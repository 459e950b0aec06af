"""The detection memory M of a recorded trial (perception/memory.py computes it step by
step at run time): the same `DetectionMemory`, fed S's columns in order, so a dataset's M
is what the robot's Perception gives on the same states."""

from __future__ import annotations

import numpy as np

from osl_lite.perception.memory import MEMORY_SIZE, DetectionMemory, MemoryParams
from osl_lite.policy.state import STATE_NAMES

_COLUMNS = tuple(
    STATE_NAMES.index(name) for name in ("t_s", "rho_adc", "x_m", "y_m", "ux_mps", "uy_mps")
)


def memory_inputs(state: np.ndarray) -> tuple[np.float32, ...]:
    """The S components `DetectionMemory.update` reads, in its order: t, rho, x, y, u."""
    return tuple(state[column] for column in _COLUMNS)


def trial_memory(states: np.ndarray, params: MemoryParams) -> np.ndarray:
    """(n, 6) M of one trial's (n, 8) states, in order, as DetectionMemory gives them."""
    memory = DetectionMemory(params)
    out = np.empty((len(states), MEMORY_SIZE), dtype=np.float32)
    for i, state in enumerate(states):
        out[i] = memory.update(*memory_inputs(state))
    return out


def with_memory(states: np.ndarray, params: MemoryParams) -> np.ndarray:
    """(n, 14): one trial's S with its M beside it."""
    return np.concatenate((states, trial_memory(states, params)), axis=1)
