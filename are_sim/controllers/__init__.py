"""Controllers that map sensor readings to motor commands, and the glue to actuators.

Every controller has ``reset()`` and ``step(inputs) -> outputs`` with inputs and outputs
in [-1, 1]: :class:`Homeokinesis` (MEHK), :class:`FixedController` (the MEFC baseline)
and :class:`Elman` (trained downstream by NCMA-ES).
"""

from are_sim.controllers.elman import Elman
from are_sim.controllers.fixed import FixedController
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
    "denormalise",
    "motor_scales",
    "normalise",
    "sensor_scales",
]
