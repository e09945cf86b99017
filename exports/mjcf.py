"""MJCF: the simulator's own model (:func:`are_design.mjspec.robot_mjspec`) saved as XML.

Saved with :func:`are_design.mjspec.spec_to_xml` (full precision), so the file compiles
to the very masses of the builder; the check on write fails loudly otherwise. Where a
MuJoCo release lacks the private hook that writes full precision, the file has MuJoCo's
own rounded numbers (a warning says so) and the check allows that rounding.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import mujoco

from are_design.mjspec import MUJOCO_XML_PRECISION, full_precision, robot_mjspec, spec_to_xml
from are_design.robot_model import ModelError, RobotModel
from exports.files import atomic_write
from exports.urdf import check_mujoco

ROUNDED_RTOL = 0.5 * 10.0 ** (1 - MUJOCO_XML_PRECISION)
"""Relative error of a number rounded to MuJoCo's own significant digits."""


def write_mjcf(model: RobotModel, path: str | Path, *,
               mesh_files: Mapping[str, str] | None) -> Path:
    """Write the robot's MuJoCo model as MJCF and check MuJoCo compiles it back.

    Args:
        model: the robot (validated by the builder).
        path: the ``.xml`` file to write.
        mesh_files: visual name -> STL file (millimetres) relative to ``path``; None embeds
            the meshes in the XML.

    Returns:
        the written path.

    Raises:
        ModelError: the model is invalid, a mesh file is missing, or the written file
            does not compile to a free-floating model with the model's body masses.
    """
    path = Path(path)
    spec = robot_mjspec(model, mesh_files=mesh_files)
    for name, file in (mesh_files or {}).items():
        if not (path.parent / file).is_file():
            raise ModelError(f"{path.name}: mesh file {file} of visual {name!r} is missing "
                             "(write the STL parts first)")
    spec.modelfiledir = str(path.parent.resolve())  # to_xml compiles: find the meshes
    xml = spec_to_xml(spec)
    rtol = 0.0 if full_precision() else ROUNDED_RTOL
    return atomic_write(path, lambda temp: temp.write_text(xml),
                        lambda temp: check_mjcf(model, temp, name=path.name, rtol=rtol))


def check_mjcf(model: RobotModel, path: str | Path, *, name: str | None = None,
               rtol: float = 0.0) -> None:
    """Check MuJoCo compiles an MJCF file to ``model`` (free base, joints, body masses).

    Args:
        model: the robot the file should describe.
        path: the MJCF file.
        name: the file's name in messages (default: its own).
        rtol: relative tolerance of the masses beyond :data:`exports.urdf.MASS_ATOL`
            (:data:`ROUNDED_RTOL` for a file written without full precision).

    Raises:
        ModelError: naming the file and the problem.
    """
    name = name or Path(path).name
    try:
        compiled = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise ModelError(f"{name}: MuJoCo cannot compile it: {exc}") from None
    check_mujoco(model, compiled, name, rtol=rtol)
