"""Names re-exported by exports, for type checkers; ``__init__.py`` loads them lazily."""

from .blueprint import read_blueprint, write_blueprint
from .bom import BillOfMaterials, bill_of_materials, design_bill_of_materials
from .bundle import FORMATS, Bundle, ExportError, export_bundle
from .glb import write_glb
from .mjcf import write_mjcf
from .mounting import MountingPlan, mounting_plan
from .stl import write_stl, write_stls
from .urdf import load_urdf_mujoco, write_urdf
from .usd import write_usd

__all__ = [
    "FORMATS",
    "BillOfMaterials",
    "Bundle",
    "ExportError",
    "MountingPlan",
    "bill_of_materials",
    "design_bill_of_materials",
    "export_bundle",
    "load_urdf_mujoco",
    "mounting_plan",
    "read_blueprint",
    "write_blueprint",
    "write_glb",
    "write_mjcf",
    "write_stl",
    "write_stls",
    "write_urdf",
    "write_usd",
]
