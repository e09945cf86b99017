"""Time one :meth:`Homeokinesis.step` (learning included) for a few sizes.

Run from the repository root: ``python benchmarks/bench_homeokinesis.py``. Prints the
best-of-repeats mean microseconds per step for the Sox defaults and the MEHK profile,
in a closed short-circuit world (sensor i reads motor i mod m, plus small noise), and
what the first step of the process costs (numba loading the compiled step from its
cache, or compiling it where there is none).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from are_sim.controllers.homeokinesis import Homeokinesis


def time_step(ctrl: Homeokinesis, steps: int = 5000, repeats: int = 5, seed: int = 0) -> float:
    """Best mean wall time of one step over ``repeats`` runs of ``steps`` steps.

    Args:
        ctrl: The controller (reset before each run).
        steps: Steps per run (the first ten do not learn and are not timed).
        repeats: Number of runs.
        seed: Seed of the sensor noise.

    Returns:
        Microseconds per step, less the cost of the world loop itself (an add and a
        gather, well under a microsecond).
    """
    n, m = ctrl.n_sensors, ctrl.n_motors
    noise = np.random.default_rng(seed).uniform(-0.05, 0.05, (steps + 10, n))
    idx = np.arange(n) % m
    best = float("inf")
    for _ in range(repeats):
        ctrl.reset()
        x = np.zeros(n)
        for t in range(10):
            x = ctrl.step(x + noise[t])[idx]
        start = time.perf_counter()
        for t in range(10, steps + 10):
            x = ctrl.step(x + noise[t])[idx]
        best = min(best, (time.perf_counter() - start) / steps)
    # Subtract the world's own cost (an add and a gather per step).
    start = time.perf_counter()
    y = np.zeros(m)
    for t in range(steps):
        x = x + noise[t]
        x = y[idx]
    world = (time.perf_counter() - start) / steps
    return (best - world) * 1e6


def main() -> None:
    """Print microseconds per step for 4x4 and 12x8 (and 2x2), Sox and MEHK."""
    start = time.perf_counter()
    Homeokinesis(2, 2).step(np.zeros(2))
    print(f"first step of the process: {time.perf_counter() - start:.2f} s "
          "(numba kernel loaded from the cache, or compiled)")
    for n, m in ((2, 2), (4, 4), (12, 8)):
        sox = time_step(Homeokinesis(n, m))
        mehk = time_step(Homeokinesis.mehk(n, m, rng=np.random.default_rng(0)))
        print(f"{n:2d}x{m:<2d} sensors x motors: Sox {sox:6.1f} us/step, MEHK {mehk:6.1f} us/step")


if __name__ == "__main__":
    main()
