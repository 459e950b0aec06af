"""A lab's own robot runs beside simulated ones: `osl-lite lab-compare` (docs/lab.md).

runs.py reads a data folder's trajectories.csv, metrics.py computes every figure (one
function for the lab's runs and the simulator's), simulate.py runs the simulated side,
compare.py puts the two side by side, picture.py draws them (the `plot` extra).
"""
