"""Controller profiles: how a controller sees and drives the body, and homeokinesis' settings.

A :class:`Profile` is the pair that decides how an episode's controller meets the robot:

* its :class:`Embodiment`: which value each input channel carries, in which order, and
  how limb outputs are read;
* the keywords of :class:`~are_sim.controllers.Homeokinesis` for ``controller="hk"``.

Two are shipped (:data:`PROFILES`); ``docs/homeokinesis.md`` says which explores better
and why. ``"are"`` reproduces ARE's own MEHK runs; ``"toolkit"``, the default, is the
setup that explored best in those experiments (ARE's wheel angles, the rest the
toolkit's first choices; the wheel velocity over its top speed is
``Embodiment(wheel_input="velocity")``):

======================  =================================  ==================================
aspect                  ``"toolkit"``                      ``"are"``
======================  =================================  ==================================
wheel input             wheel angle, rad, in [-pi, pi)     the same
proximity input         nearness ``1 - d / range``         distance ``d`` (m)
                        (0: nothing in range)              (0: nothing in range)
IR input                one bit per sensor                 none
input order             wheels, limb joints, sensors       sensors, limb joints, wheels
limb outputs under hk   position targets x pi/2            the joint oscillator (as MEFC's)
homeokinesis            MEHK profile, LpzRobots' order     MEHK profile, ARE's port's order
                                                           (learn, then act; C steps +-0.1;
                                                           b, h start with U[-1, 1] noise)
======================  =================================  ==================================

Outputs are always wheels first, then limb joints; limb joint inputs are always the angle
over its limit (pi/2). Trained controllers (the Elman networks of NCMA-ES, Gymnasium
policies) get the toolkit profile's embodiment with wheel velocities instead of angles:
a wrapped angle tells a policy nothing of how fast it goes, and NCMA-ES could not train
on it (``docs/homeokinesis.md``); under the ``"are"`` profile they get ARE's inputs.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from are_sim.controllers.homeokinesis import ARE_PROFILE, MEHK_PROFILE
from are_sim.names import DEFAULT_PROFILE
from are_sim.scene import RobotIO

__all__ = ["DEFAULT_PROFILE", "PROFILES", "Embodiment", "Profile", "get_profile"]

# Input channel kinds of the compiled sensing step (are_sim._kernels.sense).
IN_SCALED = 0  # reading / scale, clipped to [-1, 1]
IN_ANGLE = 1  # an angle wrapped to [-pi, pi)
IN_NEARNESS = 2  # 1 - distance / range, 0 when nothing is in range
IN_DISTANCE = 3  # distance, m, 0 when nothing is in range
IN_IR = 4  # the sensor's IR bit

WHEEL_INPUTS = ("velocity", "angle")
PROXIMITY_INPUTS = ("nearness", "distance", "none")
INPUT_ORDERS = ("toolkit", "are")
LIMB_OUTPUTS = ("position", "oscillator")


@dataclass(frozen=True, kw_only=True)
class Embodiment:
    """How the controller's inputs are read from the body and its limb outputs applied.

    Args:
        wheel_input: ``"angle"`` (the wheel's angle in radians, wrapped to [-pi, pi),
            ARE's) or ``"velocity"`` (joint velocity over the wheel's top speed, clipped to
            [-1, 1]).
        proximity_input: ``"nearness"`` (``1 - d / range``) or ``"distance"`` (``d`` in
            metres), both 0 when nothing lies within range; ``"none"``: the proximity
            readings are not inputs (the body keeps its sensors: an experiment's
            control).
        ir_input: whether each sensor adds its IR bit as an input.
        input_order: ``"toolkit"`` (wheels, limb joints, then per sensor proximity and
            IR) or ``"are"`` (sensors, limb joints, wheels).
        hk_limbs: how homeokinesis' limb outputs are read: ``"position"`` targets
            (``output x pi/2``) or the ``"oscillator"`` the fixed and Elman controllers
            drive (frequency ``1.5 (output + 1)``).

    Raises:
        ValueError: for a value that is not one of the choices (they are listed).
    """

    wheel_input: str = "angle"
    proximity_input: str = "nearness"
    ir_input: bool = True
    input_order: str = "toolkit"
    hk_limbs: str = "position"

    def __post_init__(self) -> None:
        for name, choices in (("wheel_input", WHEEL_INPUTS),
                              ("proximity_input", PROXIMITY_INPUTS),
                              ("input_order", INPUT_ORDERS), ("hk_limbs", LIMB_OUTPUTS)):
            if getattr(self, name) not in choices:
                raise ValueError(f"{name} must be one of {', '.join(choices)}, got "
                                 f"{getattr(self, name)!r}")
        if not isinstance(self.ir_input, bool):
            raise ValueError(f"ir_input must be True or False, got {self.ir_input!r}")

    def channels(self, io: RobotIO, wheel_angle_adr: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[str, ...]]:
        """The input channels of a robot, in order.

        Args:
            io: the robot's I/O map.
            wheel_angle_adr: ``data.sensordata`` addresses of the wheels' angles.

        Returns:
            ``(kind, address, scale, labels)``: per channel its kind (``IN_*``), the
            ``data.sensordata`` address it reads (for IR: the sensor's index), its scale
            (the top speed, the joint limit or the sensor's range) and a label.
        """
        wheels = [(IN_SCALED, adr, top, f"wheel {i} velocity")
                  for i, (adr, top) in enumerate(zip(io.wheel_vel, io.wheel_max, strict=True))]
        if self.wheel_input == "angle":
            wheels = [(IN_ANGLE, adr, 1.0, f"wheel {i} angle")
                      for i, adr in enumerate(wheel_angle_adr)]
        joints = [(IN_SCALED, adr, limit, f"joint {i} angle")
                  for i, (adr, limit) in enumerate(zip(io.limb_pos, io.limb_limit, strict=True))]
        proximity = IN_NEARNESS if self.proximity_input == "nearness" else IN_DISTANCE
        sensors = []
        for i, (adr, reach) in enumerate(zip(io.range_adr, io.range_max, strict=True)):
            if self.proximity_input != "none":
                sensors.append((proximity, adr, reach, f"sensor {i} {self.proximity_input}"))
            if self.ir_input:
                sensors.append((IN_IR, i, 1.0, f"sensor {i} IR"))
        rows = (wheels + joints + sensors if self.input_order == "toolkit"
                else sensors + joints + wheels)
        kind = np.array([r[0] for r in rows], dtype=np.int64)
        address = np.array([r[1] for r in rows], dtype=np.int64)
        scale = np.array([r[2] for r in rows], dtype=np.float64)
        return kind, address, scale, tuple(r[3] for r in rows)

    def bounds(self, io: RobotIO, margin: float) -> tuple[np.ndarray, np.ndarray]:
        """The lowest and highest value of each input channel, widened by ``margin`` (the
        noise): [-1, 1] for scaled readings, nearness and IR; [-pi, pi] for angles;
        [0, range] for distances."""
        kind, _, scale, _ = self.channels(io, io.wheel_pos)
        high = np.where(kind == IN_ANGLE, np.pi, np.where(kind == IN_DISTANCE, scale, 1.0))
        low = np.where(kind == IN_DISTANCE, 0.0, -high)
        return low - margin, high + margin

    def limb_mode(self, controller: str) -> str:
        """How ``controller``'s limb outputs are read: ``"frequency"`` (the oscillator)
        or ``"position"``. The fixed controllers (the paper's, ARE's) and Elman always drive
        the oscillator; homeokinesis as :attr:`hk_limbs` says; any other controller gives
        positions."""
        if controller in ("fixed", "fixed-are", "elman"):
            return "frequency"
        if controller == "hk" and self.hk_limbs == "oscillator":
            return "frequency"
        return "position"


@dataclass(frozen=True)
class Profile:
    """The embodiments and the homeokinesis keywords of a profile (see the module).

    ``embodiment`` is what the evolution's controllers (homeokinesis, the fixed one) get;
    ``trained`` what trained controllers get (the Elman networks of NCMA-ES, any other
    controller object, a Gymnasium policy); None: the same.
    """

    name: str
    embodiment: Embodiment
    homeokinesis: Mapping[str, Any] = field(default_factory=dict)
    trained: Embodiment | None = None

    def embodiment_for(self, controller: str) -> Embodiment:
        """The embodiment of ``controller`` (``hk``, ``fixed``, ``fixed-are``, ``elman`` or
        another)."""
        if controller in ("hk", "fixed", "fixed-are") or self.trained is None:
            return self.embodiment
        return self.trained


PROFILES: dict[str, Profile] = {
    "toolkit": Profile("toolkit", Embodiment(), dict(MEHK_PROFILE),
                       trained=Embodiment(wheel_input="velocity")),
    "are": Profile("are", Embodiment(proximity_input="distance", ir_input=False,
                                     input_order="are", hk_limbs="oscillator"),
                   dict(ARE_PROFILE)),
}
"""The shipped profiles by name."""


def get_profile(profile: str | Profile) -> Profile:
    """The profile called ``profile`` (or ``profile`` itself).

    Raises:
        ValueError: for an unknown name (the message lists the shipped ones).
    """
    if isinstance(profile, Profile):
        return profile
    if profile not in PROFILES:
        raise ValueError(f"unknown profile {profile!r}; use one of {', '.join(PROFILES)}")
    return PROFILES[profile]
