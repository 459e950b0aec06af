"""Training-only code of the learned methods, never imported by the robot's run path:
the experts' demonstrations and DAgger's shadow labels (demos, dagger), the training
arenas (train_arenas), the mirror images (augment), and a numpy forward pass that checks
an exported network against its weights (numpy_forward). `tools/train_*.py`,
`tools/validate_policy.py` and `osl-lite demos` use it; the runtime side of a learned
method is osl_lite/policy/ (S, M, the window, the model and its contract) and
osl_lite/planners/learned.py."""
