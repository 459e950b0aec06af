"""The LSTM's input: the last k states S_{t-k+1} .. S_t (000 Fig. 5a, k = 4).

A trial starts with an empty window. On its first k-1 steps fewer than k states exist, so
the window is filled on the left with copies of the trial's first state: step 0 sees
(S_0, S_0, S_0, S_0), step 1 (S_0, S_0, S_0, S_1), and from step k-1 on the window is the
true last k states. Training builds its windows the same way (`trial_windows`), so the
network has seen those first steps. `reset()` (with the controller) empties the window.
"""

from __future__ import annotations

import numpy as np

from osl_lite.policy.state import STATE_SIZE


class StateWindow:
    """The last `length` states of a trial, oldest first, as one (length, width) array
    (width 8 for S, 14 for S and the detection memory M, perception/memory.py)."""

    def __init__(self, length: int, width: int = STATE_SIZE) -> None:
        if length < 1:
            raise ValueError(f"a window holds at least one state, got {length}")
        self.length = length
        self._window = np.zeros((length, width), dtype=np.float32)
        self.reset()

    def reset(self) -> None:
        self.filled = 0

    def push(self, state: np.ndarray) -> np.ndarray:
        """Add this step's S; the window the network reads now (a view: copy to keep)."""
        if self.filled == 0:
            self._window[:] = state  # the first state fills the window (module docstring)
        else:
            self._window[:-1] = self._window[1:]
            self._window[-1] = state
        self.filled = min(self.filled + 1, self.length)
        return self._window


def trial_windows(states: np.ndarray, length: int) -> np.ndarray:
    """Every step's window of one trial's (n, w) states: (n, length, w), as StateWindow."""
    n = len(states)
    # index of S_{i-length+1+j}, clipped at the trial's first state
    index = np.arange(n)[:, None] - (length - 1) + np.arange(length)[None, :]
    return states[np.clip(index, 0, None)]
