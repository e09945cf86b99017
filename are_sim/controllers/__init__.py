"""Controllers that map sensor readings to motor commands."""

from are_sim.controllers.homeokinesis import Homeokinesis

__all__ = ["Homeokinesis"]
