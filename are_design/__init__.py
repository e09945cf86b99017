"""Design pipeline of the ARE toolkit: CPPN genome -> repress rules -> ``Design``.

Pure functions and frozen data; imports nothing from the other packages.
"""

from are_design.build import build
from are_design.catalogue import ORGAN_CODES, ORGAN_TYPES, Catalogue, Component, Shape
from are_design.decode import compose_design, decode, query_cppn
from are_design.design import Design, Traits
from are_design.errors import FormatError
from are_design.genome import Genome, Neuron
from are_design.organs import MAX_LIMBS, MAX_ORGANS, RULES, Organ, Rejection, Slot, find_slots
from are_design.printability import PrintabilityReport, check_design, report
from are_design.profiles import Material, Printer, load_profiles
from are_design.reference import REFERENCE_ROBOTS, reference_design
from are_design.repress import RepressReport, repress
from are_design.robot_file import load_robot, robot_from_json
from are_design.robot_model import Inertial, Joint, Link, ModelError, RobotModel, Visual

__all__ = [
    "MAX_LIMBS",
    "MAX_ORGANS",
    "ORGAN_CODES",
    "ORGAN_TYPES",
    "REFERENCE_ROBOTS",
    "RULES",
    "Catalogue",
    "Component",
    "Design",
    "FormatError",
    "Genome",
    "Inertial",
    "Joint",
    "Link",
    "Material",
    "ModelError",
    "Neuron",
    "Organ",
    "PrintabilityReport",
    "Printer",
    "Rejection",
    "RepressReport",
    "RobotModel",
    "Shape",
    "Slot",
    "Traits",
    "Visual",
    "build",
    "check_design",
    "compose_design",
    "decode",
    "find_slots",
    "load_profiles",
    "load_robot",
    "query_cppn",
    "reference_design",
    "report",
    "repress",
    "robot_from_json",
]
