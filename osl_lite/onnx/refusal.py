"""Which operators a model of each kind may hold: one refusal policy per kind.

| rule                               | policy (policy/contract.py) | detector (perception/detector.py) |
|------------------------------------|-----------------------------|-----------------------------------|
| random-number op (RANDOM_OPS, Random*) | refused: C must repeat   | refused: the boxes would be random |
| op domains                         | the default ONNX domain     | also ai.onnx.ml, com.microsoft (onnxruntime's CPU provider runs them) |
| TensorRT plugin (…TRT…)            | refused (not a default op)  | refused, with how to export instead |
| model-local functions              | refused                     | allowed, their nodes checked      |

`refusal(model, rules)` is the reason a model is refused, in one line, or None.
"""

from __future__ import annotations

from dataclasses import dataclass

from osl_lite.onnx.wire import OnnxModel

# ops whose output is random: a model must give the same output for the same input
RANDOM_OPS: frozenset[str] = frozenset(
    {
        "RandomNormal",
        "RandomNormalLike",
        "RandomUniform",
        "RandomUniformLike",
        "Multinomial",
        "Bernoulli",
    }
)
TRT_ADVICE = (
    "export yolov7 with --grid (or --grid --end2end --max-wh 640 for ONNX Runtime NMS), "
    "ultralytics with format=onnx"
)


@dataclass(frozen=True)
class OpRules:
    """What one kind of model may hold."""

    kind: str  # "policy", "detector": named in the refusal
    domains: frozenset[str]  # op domains allowed
    local_functions: bool  # model-local functions allowed (their nodes are checked)
    random_advice: str  # what the refusal of a random op adds


POLICY = OpRules(
    "policy",
    frozenset({"", "ai.onnx"}),
    local_functions=False,
    random_advice="a policy must be deterministic",
)
DETECTOR = OpRules(
    "detector",
    frozenset({"", "ai.onnx", "ai.onnx.ml", "com.microsoft"}),
    local_functions=True,
    random_advice="the boxes would be random (a dynamo export of yolov7's TRT NMS does this); "
    "export with dynamo=False",
)


def is_random(op_type: str) -> bool:
    return op_type in RANDOM_OPS or op_type.startswith("Random")


def refusal(model: OnnxModel, rules: OpRules) -> str | None:
    """Why `model` may not run as a `rules.kind`, in one line; None when it may."""
    for domain, op_type in model.nodes:
        if "TRT" in op_type or domain.upper() == "TRT":
            return (
                f"op {domain}::{op_type} is a TensorRT plugin that only TensorRT runs; {TRT_ADVICE}"
            )
        if is_random(op_type):
            return (
                f"holds the random-number op {op_type!r}, which draws random numbers: "
                f"{rules.random_advice}"
            )
    allowed = ", ".join(repr(d) for d in sorted(rules.domains))
    for domain in model.opset_domains:
        if domain not in rules.domains:
            return (
                f"imports the non-standard op domain {domain!r} (a {rules.kind} may use {allowed})"
            )
    for domain, op_type in model.nodes:
        if domain not in rules.domains:
            return (
                f"node {op_type!r} is in the non-standard op domain {domain!r} "
                f"(a {rules.kind} may use {allowed})"
            )
    if model.local_functions and not rules.local_functions:
        return f"defines {model.local_functions} model-local function(s): a {rules.kind} may not"
    return None
