"""Design pipeline of the ARE toolkit: CPPN genome -> repress rules -> ``Design``.

Pure functions and frozen data; imports nothing from the other packages.
"""

from are_design.catalogue import ORGAN_CODES, ORGAN_TYPES, Catalogue, Component, Shape
from are_design.decode import decode, query_cppn
from are_design.design import Design, Traits
from are_design.errors import FormatError
from are_design.genome import Genome, Link, Neuron
from are_design.organs import MAX_LIMBS, MAX_ORGANS, RULES, Organ, Rejection, Slot, find_slots
from are_design.repress import RepressReport, repress

__all__ = [
    "MAX_LIMBS",
    "MAX_ORGANS",
    "ORGAN_CODES",
    "ORGAN_TYPES",
    "RULES",
    "Catalogue",
    "Component",
    "Design",
    "FormatError",
    "Genome",
    "Link",
    "Neuron",
    "Organ",
    "Rejection",
    "RepressReport",
    "Shape",
    "Slot",
    "Traits",
    "decode",
    "find_slots",
    "query_cppn",
    "repress",
]
