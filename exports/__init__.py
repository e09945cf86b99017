"""Writers for the fabricated robot: STL, URDF, USD, MJCF.

Each writer validates the ``RobotModel`` first, writes through a temporary file, reads
what it wrote back with an independent reader (trimesh, yourdfpy and MuJoCo, pxr
UsdValidation, MuJoCo) and replaces the target only when every check passes; any
failure raises ``are_design.robot_model.ModelError`` naming the file and the problem.
Beside them: the bill of materials (``bom``), the mounting order (``mounting``), ARE's
blueprint and its reader (``blueprint``); the assembly sheet is ``exports.assembly``.
"""

import are_design.offscreen  # noqa: F401  (first: EGL where there is no display, before MuJoCo)
from exports.blueprint import read_blueprint, write_blueprint
from exports.bom import BillOfMaterials, bill_of_materials, design_bill_of_materials
from exports.bundle import FORMATS, Bundle, ExportError, export_bundle
from exports.mjcf import write_mjcf
from exports.mounting import MountingPlan, mounting_plan
from exports.stl import write_stl
from exports.urdf import load_urdf_mujoco, write_urdf
from exports.usd import write_usd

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
    "write_mjcf",
    "write_stl",
    "write_urdf",
    "write_usd",
]
