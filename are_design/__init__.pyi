"""Names re-exported by are_design, for type checkers; ``__init__.py`` loads them lazily."""

from .build import build
from .catalogue import ORGAN_CODES, ORGAN_TYPES, Catalogue, Component, Shape
from .decode import compose_design, decode, query_cppn
from .design import Design, Traits
from .errors import FormatError
from .genome import Genome, Neuron
from .organs import MAX_LIMBS, MAX_ORGANS, RULES, Organ, Rejection, Slot, find_slots
from .print_profiles import Material, Printer, load_profiles
from .printability import PrintabilityReport, check_design, report
from .reference_robots import REFERENCE_ROBOTS, reference_design
from .repress import RepressReport, repress
from .robot_file import load_robot, robot_from_json
from .robot_model import Inertial, Joint, Link, ModelError, RobotModel, Visual
from .variation import mutate, random_genome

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
    "mutate",
    "query_cppn",
    "random_genome",
    "reference_design",
    "report",
    "repress",
    "robot_from_json",
]
