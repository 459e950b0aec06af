"""osl-lite's plume step against pompy's, side by side in one process (the plume's speed check).

pompy (Graham's implementation of Farrell et al. 2002) is not a dependency: install it in a
scratch environment beside numpy, and run this file there with osl-lite on the path:

    python3 -m venv /tmp/pompyenv && /tmp/pompyenv/bin/pip install pompy==0.1.1 scipy numpy
    PYTHONPATH=. /tmp/pompyenv/bin/python tools/compare_pompy.py [--puffs 1000] [--reps 5]

Both models run Farrell's open field (sim/plume_stats.py: 1 m/s mean wind, Farrell's large
meander, dt 0.01 s for pompy's Euler scheme, the same dt for ours), held at the same number
of live puffs by the puff cap. Repetitions are interleaved (pompy, ours, pompy, ...) so a
change of machine load hits both. Each figure is the median over repetitions of the mean
wall time of one step, wind update included [us].
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from osl_lite.sim.plume_stats import FarrellSetting, developed_plume, holding

DT_S = 0.01  # Farrell's and pompy's step [s]
STEPS = 200  # steps per timed repetition


def _pompy_models(puffs: int, seed: int):
    from pompy import models

    rng = np.random.RandomState(seed)
    wind = models.WindModel(
        models.Rectangle(0.0, 100.0, -50.0, 50.0),
        21,
        21,
        u_av=1.0,
        v_av=0.0,
        k_x=10.0,
        k_y=10.0,
        noise_gain=20.0,
        noise_damp=0.1,
        noise_bandwidth=0.2,
        use_original_noise_updates=True,
        rng=rng,
    )

    def velocity_at_pos(self, x, y):  # pompy 0.1.1's float() of a 1x1 array fails on numpy 2
        if not self._interp_set:
            self._set_interpolators()
        return np.array([self._interp_u(x, y).item(), self._interp_v(x, y).item()])

    models.WindModel.velocity_at_pos = velocity_at_pos
    plume = models.PlumeModel(
        models.Rectangle(0.0, 50.0, -12.5, 12.5),
        (5.0, 0.0, 0.0),
        wind,
        centre_rel_diff_scale=2.0,
        puff_init_rad=0.001**0.5,
        puff_spread_rate=0.001,
        puff_release_rate=max(10.0, 2.0 * puffs / 40.0),
        init_num_puffs=10,
        max_num_puffs=puffs,
        rng=rng,
    )
    while len(plume.puffs) < puffs:
        wind.update(0.05)
        plume.update(0.05)

    def step() -> None:
        wind.update(DT_S)
        plume.update(DT_S)

    return step, lambda: len(plume.puffs)


def _osl_models(puffs: int, seed: int):
    setting = holding(FarrellSetting(), puffs)
    wind, plume, rng = developed_plume(setting, seed)
    while plume.n_puffs < puffs:
        wind.step(0.05, rng)
        plume.step(0.05, wind, setting.region, rng)

    def step() -> None:
        wind.step(DT_S, rng)
        plume.step(DT_S, wind, setting.region, rng)

    return step, lambda: plume.n_puffs


def _time_us(step) -> float:
    began = time.perf_counter()
    for _ in range(STEPS):
        step()
    return (time.perf_counter() - began) / STEPS * 1e6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--puffs", type=int, default=1000)
    parser.add_argument("--reps", type=int, default=5)
    args = parser.parse_args(argv)
    try:
        pompy_step, pompy_n = _pompy_models(args.puffs, 0)
    except ImportError:
        print(
            "compare_pompy: pompy is not installed here (see the module docstring)", file=sys.stderr
        )
        return 2
    osl_step, osl_n = _osl_models(args.puffs, 0)
    pompy_us, osl_us = [], []
    for _ in range(args.reps):
        pompy_us.append(_time_us(pompy_step))
        osl_us.append(_time_us(osl_step))
    p, o = statistics.median(pompy_us), statistics.median(osl_us)
    print(f"live puffs: pompy {pompy_n()}, osl-lite {osl_n()}")
    print(
        f"step [us], median of {args.reps} interleaved repetitions of {STEPS} steps: "
        f"pompy {p:.0f}, osl-lite {o:.0f}, ratio {p / o:.1f}x"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
