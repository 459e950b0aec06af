"""The simulator commands' option values that the command line's parser needs.

`osl-lite --help` and every command build one parser with every command's options, so
these live apart from `osl_lite.experiments` and `osl_lite.trials`: the robot's commands
(`run`, `commission`, `stop-motors`) parse their arguments without loading either
(tests/test_imports.py checks it).
"""

from __future__ import annotations

SCENARIO_VERSIONS = (1, 2)  # the versions every paper's arena has
DEFAULT_SCENARIO_VERSION = 2  # the meandering wind (docs/plume.md)
FUSION_VERSIONS = (1, 2, 3)  # 001's arena has a -v3 too: the lab's own (docs/lab.md)
MAX_TRIALS = 100_000  # trials in one run (osl_lite/trials.py)
