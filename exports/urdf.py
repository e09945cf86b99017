"""URDF written by the toolkit (xml.etree), checked with yourdfpy and MuJoCo.

The file references one STL per visual solid (millimetres, ``scale="0.001 0.001
0.001"``), which the caller writes first, and writes the convex collision pieces as small
STL files of its own under ``<mesh_dir>/collision/``. A ``<mujoco>`` extension tag lets
MuJoCo load it as it is: file paths kept as written (``strippath`` false, ``meshdir``
the URDF's folder), no fusing of fixed links, visuals kept, inertias as given.

Mesh file names are relative to the URDF by default; ROS tools resolve them as
``package://NAME/...`` or ``file:///...`` URIs instead, which ``mesh_uri`` writes (see
:func:`check_mesh_uri`). The checks read such a file with its URIs turned back into the
relative paths they stand for, so it is checked before it is installed where they point.

MuJoCo welds a URDF's root link to the world; :func:`load_urdf_mujoco` adds a free joint
to it, which is how the writer checks that the robot loads free-floating.
"""

from __future__ import annotations

import os
import re
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

import mujoco
import numpy as np
import yourdfpy

from are_design.catalogue import Shape
from are_design.geometry import (
    MESH_SCALE,
    check_visual_names,
    convex_hull,
    convex_mesh_name,
    shape_frame,
)
from are_design.robot_model import ConvexPiece, Joint, Link, ModelError, RobotModel
from exports.files import atomic_write
from exports.stl import write_stls

MASS_ATOL = 1e-9
"""kg: how closely a loaded file's masses must equal the model's."""
MUJOCO_COMPILER = {"meshdir": ".", "strippath": "false", "fusestatic": "false",
                   "discardvisual": "false", "balanceinertia": "false",
                   "inertiafromgeom": "false"}
"""Attributes of the ``<mujoco><compiler/></mujoco>`` extension tag."""
ROS_PACKAGE = re.compile(r"[a-z][a-z0-9_]+")
"""A ROS package name (REP 144): lower-case letters, digits and underscores, starting with
a letter, at least two characters; :func:`check_mesh_uri` also refuses two underscores in a
row."""


def check_mesh_uri(uri: str) -> str:
    """Check a mesh URI option: ``""`` (relative paths), ``package://NAME/`` or ``file://``.

    Args:
        uri: ``""``: mesh file names relative to the URDF; ``package://NAME/``: the URDF's
            folder is the root of the ROS package NAME (:data:`ROS_PACKAGE`);
            ``file://``: absolute ``file://`` URIs of where the URDF's folder is.

    Returns:
        ``uri``.

    Raises:
        ValueError: any other text, or NAME not a ROS package name.
    """
    name = uri.removeprefix("package://").removesuffix("/")
    if uri in ("", "file://") or (uri == f"package://{name}/" and "__" not in name
                                  and ROS_PACKAGE.fullmatch(name)):
        return uri
    raise ValueError(f"expected package://NAME/ (NAME a ROS package name: lower-case "
                     f"letters, digits and single underscores, starting with a letter) or "
                     f"file://, got {uri!r}")


def mesh_uri_prefix(uri: str, directory: str | Path) -> str:
    """What comes before the relative mesh paths in a URDF that will lie in ``directory``.

    Args:
        uri: as :func:`check_mesh_uri` takes it.
        directory: the folder where the URDF and its meshes will be (for ``file://``).

    Returns:
        ``""``, ``package://NAME/``, or the ``file:///...`` URI of ``directory`` with a
        slash at its end.

    Raises:
        ValueError: a bad ``uri`` (:func:`check_mesh_uri`).
    """
    if check_mesh_uri(uri) == "file://":
        return Path(os.path.abspath(directory)).as_uri() + "/"
    return uri


def write_urdf(model: RobotModel, path: str | Path, *, mesh_dir: str = "parts",
               mesh_files: Mapping[str, str] | None = None, mesh_uri: str = "") -> Path:
    """Write a robot as URDF and check it loads, in yourdfpy and in MuJoCo.

    Args:
        model: the robot (validated here).
        path: the ``.urdf`` file to write.
        mesh_dir: folder (relative to ``path``) of the visual STL files, named
            ``<visual>.stl``; the convex collision pieces are written under
            ``<mesh_dir>/collision/``.
        mesh_files: visual name -> STL path relative to ``path``, for files not named
            ``<mesh_dir>/<visual>.stl`` (the bundle keeps ``chassis.stl`` at its top).
        mesh_uri: written before every mesh file name (:func:`mesh_uri_prefix`:
            ``package://NAME/`` or a ``file:///.../`` folder); the files are still found
            relative to ``path`` for the checks.

    Returns:
        the written path.

    Raises:
        ModelError: the model is invalid, a visual STL file is missing, or the written
            file fails a check (yourdfpy validation and file names, link and joint sets,
            masses, MuJoCo compiling it free-floating with the model's masses).
    """
    model.validate()
    check_visual_names(model)
    path = Path(path)
    visuals = {v.name: (mesh_files or {}).get(v.name, f"{mesh_dir}/{v.name}.stl")
               for link in model.links for v in link.visuals}
    for name, file in visuals.items():
        if not (path.parent / file).is_file():
            raise ModelError(f"{path.name}: mesh file {file} of visual {name!r} is missing "
                             "(write the STL parts first)")
    collisions = _write_convex_pieces(model, path.parent, f"{mesh_dir}/collision")
    robot = _robot_element(model, {k: mesh_uri + v for k, v in visuals.items()},
                           {k: mesh_uri + v for k, v in collisions.items()})
    ET.indent(robot)
    return atomic_write(path, lambda temp: ET.ElementTree(robot).write(
        temp, encoding="utf-8", xml_declaration=True),
        lambda temp: check_urdf(model, temp, name=path.name, mesh_uri=mesh_uri))


def load_urdf_mujoco(path: str | Path) -> mujoco.MjModel:
    """Compile a URDF in MuJoCo as a free-floating robot (a free joint on the root link).

    Raises:
        ModelError: MuJoCo cannot compile it.
    """
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        root = spec.worldbody.first_body()
        root.add_freejoint(name=f"{root.name}_free")
        return spec.compile()
    except ValueError as exc:
        raise ModelError(f"{Path(path).name}: MuJoCo cannot load it: {exc}") from None


def check_urdf(model: RobotModel, path: str | Path, *, name: str | None = None,
               mesh_uri: str = "") -> None:
    """Check a URDF file describes ``model``: read back by yourdfpy and by MuJoCo.

    yourdfpy's own validation passes negative masses, cycles and missing files, so this
    also checks the file names resolve, the link and joint sets and the tree, the masses
    (to :data:`MASS_ATOL`), and that MuJoCo compiles it free-floating with the same
    masses.

    Args:
        model: the robot the file should describe.
        path: the URDF file.
        name: the file's name in messages (default: its own).
        mesh_uri: the prefix every mesh file name must start with (as
            :func:`write_urdf` writes it); the rest is checked relative to ``path``.

    Raises:
        ModelError: naming the file and the first problem found.
    """
    name = name or Path(path).name
    if mesh_uri:
        with _relative_copy(Path(path), mesh_uri, name) as relative:
            check_urdf(model, relative, name=name)
        return
    try:
        urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    except Exception as exc:  # yourdfpy raises whatever its XML parsing meets
        raise ModelError(f"{name}: yourdfpy cannot load it: {exc}") from None
    if not urdf.validate():
        raise ModelError(f"{name}: yourdfpy validation failed: {urdf.errors}")
    if not urdf.validate_filenames():
        raise ModelError(f"{name}: a mesh file it references does not exist")
    if len({link.name for link in urdf.robot.links}) != len(urdf.robot.links):
        raise ModelError(f"{name}: two links have the same name")
    masses = {link.name: link.inertial.mass if link.inertial else None
              for link in urdf.robot.links}
    _check_masses(name, model, masses)
    read = sorted((j.name, j.type, j.parent, j.child) for j in urdf.robot.joints)
    want = sorted((j.name, j.kind, j.parent, j.child) for j in model.joints)
    if read != want:  # the model is a tree, so the same joints make the same tree
        raise ModelError(f"{name}: joints {sorted(set(read) ^ set(want))} differ from the "
                         "model (or repeat)")
    compiled = load_urdf_mujoco(path)
    check_mujoco(model, compiled, name)


@contextmanager
def _relative_copy(path: Path, mesh_uri: str, name: str) -> Iterator[Path]:
    """A copy of a URDF beside it, its mesh file names without ``mesh_uri`` (removed after).

    Raises:
        ModelError: the file cannot be read, or a mesh file name lacks the prefix.
    """
    try:
        tree = ET.parse(path)
    except ET.ParseError as exc:
        raise ModelError(f"{name}: not XML: {exc}") from None
    for mesh in tree.getroot().iter("mesh"):
        file = mesh.get("filename", "")
        if not file.startswith(mesh_uri):
            raise ModelError(f"{name}: mesh file {file} does not start with {mesh_uri}")
        mesh.set("filename", file.removeprefix(mesh_uri))
    # a name no sweep of exports.files takes for a killed writer's (not .are- and hex)
    handle, temp = tempfile.mkstemp(dir=path.parent, prefix=".are-check-", suffix=".urdf")
    os.close(handle)
    try:
        tree.write(temp, encoding="utf-8", xml_declaration=True)
        yield Path(temp)
    finally:
        os.unlink(temp)


def check_mujoco(model: RobotModel, compiled: mujoco.MjModel, name: str, *,
                 rtol: float = 0.0) -> None:
    """Check a compiled MuJoCo model is ``model`` free-floating: a free joint first, 7 + one
    coordinate per moving joint, and one body per link with the link's mass (to
    :data:`MASS_ATOL` plus ``rtol`` times the mass, for a file of rounded numbers).

    Raises:
        ModelError: naming ``name`` and the problem.
    """
    moving = sum(j.kind != "fixed" for j in model.joints)
    if compiled.nq != 7 + moving or compiled.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE:
        raise ModelError(f"{name}: MuJoCo loads {compiled.nq} coordinates, expected a free "
                         f"base (7) plus {moving} joints")
    masses = {compiled.body(b).name: float(compiled.body_mass[b])
              for b in range(1, compiled.nbody)}
    _check_masses(f"{name} (in MuJoCo)", model, masses, rtol=rtol)


def _check_masses(name: str, model: RobotModel, masses: Mapping[str, float | None], *,
                  rtol: float = 0.0) -> None:
    links = {link.name for link in model.links}
    if set(masses) != links:
        raise ModelError(f"{name}: links {sorted(set(masses) ^ links)} differ from the model")
    for link in model.links:
        mass = masses[link.name]
        if mass is None or not (abs(mass - link.inertial.mass)
                                <= MASS_ATOL + rtol * link.inertial.mass):
            raise ModelError(f"{name}: link {link.name!r} has mass {mass}, the model "
                             f"{link.inertial.mass} kg")


def _write_convex_pieces(model: RobotModel, folder: Path, subdir: str) -> dict[tuple, str]:
    """Write each convex collision piece as an STL; (link, k) -> path relative to folder."""
    files, hulls = {}, []
    for link in model.links:
        for k, piece in enumerate(link.collisions):
            if isinstance(piece, ConvexPiece):
                files[link.name, k] = f"{subdir}/{convex_mesh_name(link.name, k)}.stl"
                hulls.append(convex_hull(piece, f"link {link.name!r} collision {k}"))
    if files:
        (folder / subdir).mkdir(parents=True, exist_ok=True)
    write_stls(hulls, [folder / file for file in files.values()])
    return files


def _num(value: float) -> str:
    """A number as the shortest text that reads back as the same double."""
    return repr(float(value))


def _numbers(values) -> str:
    return " ".join(_num(v) for v in np.ravel(values))


def rpy(rotation: np.ndarray) -> np.ndarray:
    """URDF's roll, pitch, yaw (rad) of a rotation: ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``."""
    r = np.asarray(rotation, float)
    pitch = np.arctan2(-r[2, 0], np.hypot(r[0, 0], r[1, 0]))
    if np.hypot(r[0, 0], r[1, 0]) < 1e-12:  # pitch = +-pi/2: only roll - yaw is defined
        return np.array([0.0, pitch, np.arctan2(-r[0, 1], r[1, 1])])
    return np.array([np.arctan2(r[2, 1], r[2, 2]), pitch, np.arctan2(r[1, 0], r[0, 0])])


def _origin(parent: ET.Element, xyz: np.ndarray, rotation: np.ndarray) -> None:
    ET.SubElement(parent, "origin", xyz=_numbers(xyz), rpy=_numbers(rpy(rotation)))


def _mesh(parent: ET.Element, file: str) -> None:
    geometry = ET.SubElement(parent, "geometry")
    ET.SubElement(geometry, "mesh", filename=file, scale=_numbers([MESH_SCALE] * 3))


def _robot_element(model: RobotModel, visuals: Mapping[str, str],
                   collisions: Mapping[tuple, str]) -> ET.Element:
    robot = ET.Element("robot", name=model.name)
    ET.SubElement(ET.SubElement(robot, "mujoco"), "compiler", MUJOCO_COMPILER)
    for link in model.links:
        robot.append(_link_element(link, visuals, collisions))
    for joint in model.joints:
        robot.append(_joint_element(joint))
    return robot


def _link_element(link: Link, visuals: Mapping[str, str],
                  collisions: Mapping[tuple, str]) -> ET.Element:
    element = ET.Element("link", name=link.name)
    inertial, i = ET.SubElement(element, "inertial"), link.inertial.inertia
    _origin(inertial, link.inertial.com, np.eye(3))
    ET.SubElement(inertial, "mass", value=_num(link.inertial.mass))
    ET.SubElement(inertial, "inertia", ixx=_num(i[0, 0]), ixy=_num(i[0, 1]), ixz=_num(i[0, 2]),
                  iyy=_num(i[1, 1]), iyz=_num(i[1, 2]), izz=_num(i[2, 2]))
    for visual in link.visuals:
        item = ET.SubElement(element, "visual", name=visual.name)
        _origin(item, np.zeros(3), np.eye(3))
        _mesh(item, visuals[visual.name])
        material = ET.SubElement(item, "material", name=f"{visual.name}_{visual.material}")
        ET.SubElement(material, "color", rgba=_numbers(visual.rgba))
    for k, collision in enumerate(link.collisions):
        item = ET.SubElement(element, "collision", name=f"{link.name}_collision_{k}")
        if isinstance(collision, ConvexPiece):
            _origin(item, np.zeros(3), np.eye(3))
            _mesh(item, collisions[link.name, k])
        else:
            _origin(item, *shape_frame(collision))
            _primitive(ET.SubElement(item, "geometry"), collision)
    return element


def _primitive(geometry: ET.Element, shape: Shape) -> None:
    if shape.kind == "box":
        ET.SubElement(geometry, "box", size=_numbers(shape.size))
    elif shape.kind == "cylinder":
        ET.SubElement(geometry, "cylinder", radius=_num(shape.radius),
                      length=_num(shape.length))
    else:
        ET.SubElement(geometry, "sphere", radius=_num(shape.radius))


def _joint_element(joint: Joint) -> ET.Element:
    element = ET.Element("joint", name=joint.name, type=joint.kind)
    ET.SubElement(element, "parent", link=joint.parent)
    ET.SubElement(element, "child", link=joint.child)
    _origin(element, joint.origin, joint.rotation)
    if joint.kind == "fixed":
        return element
    ET.SubElement(element, "axis", xyz=_numbers(joint.axis))
    limit = {"effort": _num(joint.effort), "velocity": _num(joint.velocity)}
    if joint.kind == "revolute":
        lower, upper = joint.limits
        limit |= {"lower": _num(lower), "upper": _num(upper)}
    ET.SubElement(element, "limit", limit)
    ET.SubElement(element, "dynamics", damping=_num(joint.damping))
    return element
