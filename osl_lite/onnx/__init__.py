"""The one ONNX layer: every model this package runs is read, checked and opened here.

| module        | what                                                              |
|---------------|-------------------------------------------------------------------|
| wire.py       | the protobuf wire reader (no `onnx` package), depth-limited       |
| refusal.py    | which ops each kind of model may hold (policy, detector)          |
| model_file.py | a file read as a model of a kind: size cap, parse, ops, external data |
| session.py    | the onnxruntime session factory                                   |
| models.py     | where the models are (OSL_LITE_MODELS_DIR), the detector's file name |

The policy's contract (policy/contract.py) and the detector (perception/detector.py)
build on it; neither reads a model's bytes itself.
"""
