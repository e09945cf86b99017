"""Controllers that map sensor readings to motor commands, and the glue to actuators.

Every controller has ``reset()`` and ``step(inputs) -> outputs`` with inputs and outputs
in [-1, 1]: :class:`Homeokinesis` (MEHK), :class:`FixedController` (the MEFC baseline as
the paper describes it), :class:`SharedWeightController` (as ARE's code runs it) and
:class:`Elman` (trained downstream by NCMA-ES).
"""

from are_sim.controllers.elman import Elman
from are_sim.controllers.fixed import FixedController, SharedWeightController
from are_sim.controllers.homeokinesis import Homeokinesis
from are_sim.controllers.mapping import (
    JointOscillator,
    MotorMap,
    Noise,
    denormalise,
    motor_scales,
    normalise,
    sensor_scales,
)

__all__ = [
    "Elman",
    "FixedController",
    "Homeokinesis",
    "JointOscillator",
    "MotorMap",
    "Noise",
    "SharedWeightController",
    "denormalise",
    "motor_scales",
    "normalise",
    "sensor_scales",
]
