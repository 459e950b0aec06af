"""The per-step message: the step log's columns (steplog.COLUMNS) as JSON values.

Values are unrounded, in the columns' units (steplog.step_values); a non-finite number
(a beam with no return, +inf) is null, as JSON has no infinity. `step_schema()` is its
JSON Schema: `behaviour` a string, every other column a number or null.
"""

from __future__ import annotations

import math
from typing import Any

from osl_lite.steplog import COLUMNS, step_values

STEP_SCHEMA_NAME = "osl.Step"


def step_json(decision: Any, step_us: float) -> dict[str, Any]:
    """One step's message."""
    values = step_values(decision, step_us)
    for name, value in values.items():
        if isinstance(value, float) and not math.isfinite(value):
            values[name] = None
    return values


def step_schema() -> dict[str, Any]:
    properties = {
        name: {"type": "string"} if name == "behaviour" else {"type": ["number", "null"]}
        for name in COLUMNS
    }
    return {"title": STEP_SCHEMA_NAME, "type": "object", "properties": properties}
