"""The physics step and the control period: the one place that sets them.

The MuJoCo model of a robot (:mod:`are_design.mjspec`, so the exported ``robot.xml``
too), the simulator's scenes and episodes (:mod:`are_sim`), evolution's runs and the
trainings all take their step from here, and every step they are given is checked by
:func:`control_substeps`: the controller acts every :data:`CONTROL_PERIOD` seconds, so a
step must divide it (a step that did not would make the control period something else
than 0.1 s without a word). The choice of the step is measured in ``docs/simulation.md``
(``benchmarks/bench_convergence.py``). Units: seconds.
"""

from __future__ import annotations

import math
import numbers

TIMESTEP = 0.0025
"""The physics step (s) the toolkit ships: the robot's MJCF, the simulator, runs and
trainings use it unless told otherwise. It is the largest step whose figures have
converged (``benchmarks/bench_convergence.py``, docs/simulation.md, "The physics step"):
at 0.005 s the wheeled reference robots drive as at 0.00125 s, but random designs'
paths under homeokinesis come out 7 to 10 % short; at 0.0025 s every figure is within
5 % of the finest step's."""
TIMESTEP_HELP = "the physics step, s, a divisor of the 0.1 s control period ({default})"
"""What the physics step option of a run or a training is (its help sentence)."""
CONTROL_PERIOD = 0.1
"""Seconds between two controller steps (ARE's)."""
MIN_TIMESTEP = 1e-5
"""The smallest physics step accepted, s: 10000 steps per control period (a 1200 s
episode of 1.2e8 steps); anything smaller is a typing slip, not a simulation."""


def control_substeps(timestep: float, control_period: float = CONTROL_PERIOD) -> int:
    """Physics steps per control period, for a step that divides the control period.

    Args:
        timestep: the physics step, s: finite, at least :data:`MIN_TIMESTEP`, and a
            whole fraction of ``control_period`` (0.02, 0.01, 0.005, 0.0025 s... for
            0.1 s).
        control_period: the control period, s.

    Returns:
        ``control_period / timestep``, a whole number of at least 1.

    Raises:
        ValueError: a step that is not a finite positive number, is below
            :data:`MIN_TIMESTEP`, or does not divide the control period (``... got 0.03
            and 0.1``).
    """
    if (isinstance(timestep, bool) or not isinstance(timestep, numbers.Real)
            or not math.isfinite(timestep) or timestep <= 0):
        raise ValueError(f"the physics step must be a finite number of seconds above 0, "
                         f"got {timestep!r}")
    if timestep < MIN_TIMESTEP:
        raise ValueError(f"the physics step must be at least {MIN_TIMESTEP:g} s, got "
                         f"{timestep!r}")
    ratio = control_period / timestep
    substeps = round(ratio)
    if substeps < 1 or abs(ratio - substeps) > 1e-9 * ratio:
        raise ValueError("the physics step must divide the control period: got "
                         f"{timestep!r} and {control_period!r}")
    return substeps
