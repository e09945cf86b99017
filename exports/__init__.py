"""Writers for the fabricated robot: STL, URDF, USD, MJCF.

Each writer validates the ``RobotModel`` first, writes through a temporary file, reads
what it wrote back with an independent reader (trimesh, yourdfpy and MuJoCo, pxr
UsdValidation, MuJoCo) and replaces the target only when every check passes; any
failure raises ``are_design.robot_model.ModelError`` naming the file and the problem.
Beside them: the bill of materials (``bom``), the mounting order (``mounting``), ARE's
blueprint and its reader (``blueprint``), the robot as binary glTF (``glb``, read back
with trimesh); the assembly sheet is ``exports.assembly``, the offline 3D view it and the
report's gallery show ``exports.viewer``.

The public names, listed in ``__init__.pyi``, are imported on first use (``lazy_loader``),
so that a light module (``exports.files``) loads neither trimesh, MuJoCo nor pxr.
"""

import lazy_loader

import are_design.offscreen  # noqa: F401  (before any exporter: EGL where no display, for MuJoCo)

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
