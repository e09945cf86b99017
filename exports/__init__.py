"""Writers for the fabricated robot: STL, URDF, USD, MJCF.

Each writer validates the ``RobotModel`` first, writes through a temporary file, reads
what it wrote back with an independent reader (trimesh, yourdfpy and MuJoCo, pxr
UsdValidation, MuJoCo) and replaces the target only when every check passes; any
failure raises ``are_design.robot_model.ModelError`` naming the file and the problem.
"""

from exports.mjcf import write_mjcf
from exports.stl import write_stl
from exports.urdf import load_urdf_mujoco, write_urdf
from exports.usd import write_usd

__all__ = ["load_urdf_mujoco", "write_mjcf", "write_stl", "write_urdf", "write_usd"]
