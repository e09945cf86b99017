"""MJCF: the simulator's own model (:func:`are_design.mjspec.robot_mjspec`) saved as XML.

MuJoCo's XML writer prints 6 significant digits, which would move masses by up to
1e-7 kg; the writer raises its precision to 17 digits while saving (MuJoCo's test hook
``_mjPRIVATE__set_xml_precision``, thread-local), so the file compiles to the very
masses of the builder. Where that hook is missing the check on write fails loudly.
"""

from __future__ import annotations

import ctypes
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from functools import cache
from pathlib import Path

import mujoco

from are_design.mjspec import robot_mjspec
from are_design.robot_model import ModelError, RobotModel
from exports.stl import atomic_write
from exports.urdf import check_mujoco

XML_PRECISION = 17
"""Significant digits of the numbers in the written XML (round-trips a double)."""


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
    with _full_precision():
        xml = spec.to_xml()
    return atomic_write(path, lambda temp: temp.write_text(xml),
                        lambda temp: check_mjcf(model, temp, name=path.name))


def check_mjcf(model: RobotModel, path: str | Path, *, name: str | None = None) -> None:
    """Check MuJoCo compiles an MJCF file to ``model`` (free base, joints, body masses).

    Raises:
        ModelError: naming the file and the problem.
    """
    name = name or Path(path).name
    try:
        compiled = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise ModelError(f"{name}: MuJoCo cannot compile it: {exc}") from None
    check_mujoco(model, compiled, name)


@cache
def _precision_hook() -> tuple | None:
    """MuJoCo's (get, set) XML precision functions, or None where this build lacks them."""
    folder = Path(mujoco.__file__).parent
    library = next((p for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco*.dll")
                    for p in sorted(folder.glob(pattern))), None)
    if library is None:
        return None
    lib = ctypes.CDLL(str(library))
    try:
        get, set_ = lib._mjPRIVATE__get_xml_precision, lib._mjPRIVATE__set_xml_precision
    except AttributeError:
        return None
    get.restype, set_.argtypes = ctypes.c_int, [ctypes.c_int]
    return (get, set_) if 1 <= get() <= XML_PRECISION else None


@contextmanager
def _full_precision() -> Iterator[None]:
    hook = _precision_hook()
    if hook is None:
        yield
        return
    get, set_ = hook
    before = get()
    set_(XML_PRECISION)
    try:
        yield
    finally:
        set_(before)
