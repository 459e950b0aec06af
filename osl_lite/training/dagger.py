"""DAgger's labels (Ross, Gordon & Bagnell 2011): the expert's command on the states a
network visits, for aggregation with the expert's own demonstrations (docs/departures.md).

A learned method (fnn-moth, ...) drives the trial; beside it a `ShadowExpert` runs the
expert's planner and method table on every Percept the driver's controller built, as if it
were driving: the moth's surge/cast state and the Bayesian map are stateful, so the
shadow must see every step, from the trial's first. Its row's heading is the label C of
that step (policy/state.py), and the states S are the driver's, built by the same
`StateFunction` as every dataset. Both methods have the experts' senses, so the Percept
the shadow reads is the one it would have built itself from the same frame.

A `ShadowRecorder` is a step log as `demos.DemoRecorder` is, one CSV row a step in the
same columns: the shadow's behaviour id, S, C (empty where the shadow's row had no C,
declare or clear-path). `demos.record(..., driver=...)` runs the trials with it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from osl_lite.arbiter import select
from osl_lite.behaviours import HeadingIntent
from osl_lite.config import ControllerConfig
from osl_lite.controller import Decision
from osl_lite.methods import method_of, method_rows
from osl_lite.perception.percept import NO_PLAN, Percept, flags_of
from osl_lite.policy.state import StateFunction, command_of


class ShadowExpert:
    """An expert method that decides on percepts it is given but never drives."""

    def __init__(self, config: ControllerConfig, expert: str) -> None:
        row = method_of(expert)
        if not row.expert_senses:
            raise ValueError(f"{expert!r} is not an expert: it reads other percepts")
        self._rows = method_rows(expert)
        self._motion = config.motion
        self._planner = None if row.planner is None else row.planner(config)

    def label(self, percept: Percept) -> tuple[int, tuple[float, float] | None]:
        """The expert's row this step and its C (None for a row without a heading)."""
        plan = NO_PLAN if self._planner is None else self._planner.update(percept)
        row = select(self._rows, flags_of(percept, plan))
        intent = row.act(percept, plan, self._motion)
        if isinstance(intent, HeadingIntent):
            # C = v_c (cos psi_c, sin psi_c), v_c the rows' cruise speed (policy/state.py)
            return row.id, command_of(self._motion.trace_cruise_mps, intent.heading_rad)
        return row.id, None


class ShadowRecorder:
    """A step log (write(decision, step_us), close()): S of the driver's step and the
    shadow expert's label, in `demos.DemoRecorder`'s columns."""

    def __init__(self, path: str, config: ControllerConfig, expert: str) -> None:
        self._shadow = ShadowExpert(config, expert)
        self._state = StateFunction()
        self._handle = open(path, "w", encoding="utf-8")

    def write(self, decision: Decision, step_us: float) -> None:
        state = self._state.update(decision.percept)
        behaviour_id, command = self._shadow.label(decision.percept)
        cells = [str(behaviour_id), *(repr(float(v)) for v in np.asarray(state))]
        cells += ["", ""] if command is None else [repr(v) for v in command]
        self._handle.write(",".join(cells) + "\n")

    def close(self) -> None:
        self._handle.close()


@dataclasses.dataclass(frozen=True)
class ShadowRecorderFactory:
    """Picklable `log_factory` for the trial runner's worker processes."""

    config: ControllerConfig
    expert: str

    def __call__(self, path: str) -> ShadowRecorder:
        return ShadowRecorder(path, self.config, self.expert)
