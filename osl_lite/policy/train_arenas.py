"""The arenas the networks may be trained on: 000's trace-train-{a,b,c} and our trace-train-d.

000 trains on three arenas whose wind blows along +-y; its unseen arena a blows along -x.
trace-train-d is ours (docs/departures.md): the same 4 x 9 m arena and fan, the wind
towards -x, so that the demonstrations hold a wind along x at all. Its source (0.5, 5.5)
was placed so that it and its mirror images (policy/augment.py) stand at least 1.5 m from
every held-out source with the same wind (trace-unseen-{a,b,c}, trace-table2); the starts
were drawn once, uniformly 1.5-2.5 m downwind and within 0.6 m across the jet
(numpy.random.default_rng(11): distance, offset, yaw in turn, 8 times), as 000's are "random downwind".

It is built from the scenario module's own constructors (`_trace` and `version_2`),
so it is the trace arena in every value but the source, the wind and the starts; it is
not in the scenario registry (`osl-lite experiment` does not run on it), only here.
"""

from __future__ import annotations

import math

from osl_lite.sim.scenarios import (
    V2_TRACE_NOISE_GAIN,
    Scenario,
    _trace,  # the trace arena's one constructor, reused, not copied
    get_scenario,
    version_2,
)

BASES: dict[str, str] = {
    "a": "trace-train-a",
    "b": "trace-train-b",
    "c": "trace-train-c",
    "d": "trace-train-d",
}
DEFAULT_ARENAS: tuple[str, ...] = ("a", "b", "c")  # 000's
HELD_OUT_PREFIXES: tuple[str, ...] = ("trace-unseen-", "trace-table2-")

TRACE_TRAIN_D_V1 = _trace(
    "trace-train-d-v1",
    "ours (policy/train_arenas.py): 4 x 9 m arena, source (0.5, 5.5), fan blowing towards -x",
    (0.5, 5.5),
    math.pi,
    (
        (-1.13, 5.5, 0.64),
        (-1.03, 5.08, 2.69),
        (-1.07, 5.06, 2.82),
        (-1.62, 5.34, 0.07),
        (-1.66, 5.23, -2.27),
        (-1.79, 5.7, 0.08),
        (-1.82, 5.56, 3.02),
        (-1.2, 5.56, -0.1),
    ),
)
TRACE_TRAIN_D_V2 = version_2(TRACE_TRAIN_D_V1, V2_TRACE_NOISE_GAIN)
_EXTRA: dict[str, Scenario] = {s.id: s for s in (TRACE_TRAIN_D_V1, TRACE_TRAIN_D_V2)}


def training_scenario(scenario_id: str) -> Scenario:
    """A training arena by id (trace-train-{a,b,c,d}-v{1,2}); ValueError for a held-out
    one (trace-unseen-*, trace-table2-*), which no dataset may hold."""
    if scenario_id.startswith(HELD_OUT_PREFIXES):
        raise ValueError(f"{scenario_id} is held out: the networks are never trained on it")
    if scenario_id in _EXTRA:
        return _EXTRA[scenario_id]
    return get_scenario(scenario_id)


def training_ids(arenas: tuple[str, ...], version: int) -> tuple[str, ...]:
    """The ids of the arenas named by letter (a, b, c, d) at scenario version `version`."""
    unknown = [a for a in arenas if a not in BASES]
    if unknown:
        raise ValueError(f"unknown training arenas {unknown}: valid are {', '.join(BASES)}")
    return tuple(f"{BASES[a]}-v{version}" for a in arenas)
