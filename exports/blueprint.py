"""``blueprint.csv``: ARE's organ layout, one row per part, and its reader.

Format (ARE's blueprint): plain CSV without a header, one row per part, the head first::

    0,type,x,y,z,rx,ry,rz

* column 1 is always 0 (ARE's robot/skeleton field);
* ``type``: 0 head, 1 wheel, 2 sensor, 3 limb, 4 castor (ARE's type codes);
* ``x, y, z`` (metres): the origin of the part's mount frame (the centre of the chassis
  face it sits on; the head's centre for the head) in the *blueprint frame*: the robot
  frame (the ``RobotModel``'s axes: +z up, the head column on the z axis) moved to the
  head's centre, so the head row is ``0,0,0,0,0,0,0,0``;
* ``rx, ry, rz`` (radians): the orientation of the mount frame (+z the outward normal,
  +y up) as *extrinsic* rotations about the fixed x, then y, then z axes, i.e.
  ``R = Rz(rz) @ Ry(ry) @ Rx(rx)`` (URDF's rpy; ``scipy`` ``Rotation.from_euler("xyz")``).

The organ rows are in mounting order (:mod:`exports.mounting`); numbers are written
with Python's shortest round-trip repr, so reading gives back the poses exactly (to
the rounding of the Euler conversion, about 1e-16).
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from are_design.build import build
from are_design.catalogue import NORMALS, ORGAN_CODES, Catalogue, mount_rotation
from are_design.design import Design
from are_design.grid import DEFAULT_VOXEL_SIZE, GRID_X, GRID_Y, GRID_Z, HALF, N
from are_design.organs import make_organ
from are_design.robot_model import RobotModel
from are_design.tuples import int2, int3
from exports.files import write_text_atomic
from exports.mounting import HEAD, MountingPlan
from exports.stl import MM_PER_M

HEAD_CODE = 0
EULER = "xyz"
"""scipy's name for extrinsic x, then y, then z."""
TYPES = {code: name for name, code in ORGAN_CODES.items()}
POSE_TOLERANCE = 1e-6
"""How far (m, or rotation entries) a row may sit from a voxel face's mount frame."""
VOLUME_TOLERANCE = 1e-5
"""Largest relative volume difference between the STL and the rebuilt chassis."""
_PROBES = np.array([[-0.1, -0.1, -0.25], [-0.1, 0.1, -0.25], [0.1, -0.1, -0.25],
                    [0.1, 0.1, -0.25]])
"""Probe points (in voxels from a cell's centre) inside a voxel, outside any support: the
support rises at 45 degrees from the cell's walls, so it covers a point at height h above
the cell's floor only within h of a wall (here h = 0.25, distance 0.4); the mount holes are
6 mm deep, the probes 0.4 voxel (7.9 mm) in from the faces."""


def head_centre(catalogue: Catalogue, voxel_size: float) -> np.ndarray:
    """The head's centre in the robot frame (the blueprint frame's origin), metres."""
    lo, hi = catalogue.head_box(voxel_size)
    return (lo + hi) / 2


def blueprint_rows(model: RobotModel, *, plan: MountingPlan | None = None,
                   catalogue: Catalogue | None = None) -> list[tuple]:
    """The blueprint's rows: ``(0, type, x, y, z, rx, ry, rz)``, head first.

    Args:
        model: the robot (its organs' mount links give the poses).
        plan: the mounting order of the organ rows (default: the model's organ order).
        catalogue: the catalogue whose head box fixes the frame (default: shipped).

    Returns:
        one tuple per part, numbers as Python floats.
    """
    catalogue = catalogue or Catalogue.default()
    origin = head_centre(catalogue, model.voxel_size)
    poses = model.link_poses()
    organs = [p for p in plan.order if p != HEAD] if plan else range(len(model.organs))
    rows: list[tuple] = [(0, HEAD_CODE, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)]
    for k in organs:
        organ = model.organs[k]
        pose = poses[organ.links[0]]
        xyz = pose[:3, 3] - origin
        angles = Rotation.from_matrix(pose[:3, :3]).as_euler(EULER)
        rows.append((0, ORGAN_CODES[organ.type], *(float(v) for v in (*xyz, *angles))))
    return rows


def write_blueprint(model: RobotModel, path: str | Path, *, plan: MountingPlan | None = None,
                    catalogue: Catalogue | None = None) -> Path:
    """Write ``blueprint.csv`` (atomically) and check it reads back to the same rows.

    Args:
        model: the robot.
        path: the file to write.
        plan: the mounting order of the organ rows (default: the model's organ order).
        catalogue: the catalogue whose head box fixes the frame (default: shipped).

    Returns:
        the written path.

    Raises:
        ValueError: the file does not read back to the rows written.
    """
    rows = blueprint_rows(model, plan=plan, catalogue=catalogue)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    for row in rows:
        writer.writerow([repr(v) if isinstance(v, float) else v for v in row])
    text = buffer.getvalue()
    if [tuple(r) for r in parse_blueprint(text, source=str(path))] != rows:
        raise ValueError(f"{path}: the blueprint does not read back to the rows written")
    return write_text_atomic(path, text)


def parse_blueprint(text: str, *, source: str = "blueprint") -> list[tuple]:
    """Parse blueprint text into rows ``(0, type, x, y, z, rx, ry, rz)``.

    Args:
        text: the CSV text.
        source: the file name for messages.

    Returns:
        the rows, the head's first.

    Raises:
        ValueError: ``"SOURCE: line N: problem"`` for a malformed row, an unknown type,
            a non-finite number, a missing head row or a second one.
    """
    rows: list[tuple] = []
    for number, fields in enumerate(csv.reader(io.StringIO(text)), 1):
        if not fields:
            continue
        where = f"{source}: line {number}"
        if len(fields) != 8:
            raise ValueError(f"{where}: expected 8 fields 0,type,x,y,z,rx,ry,rz, got "
                             f"{len(fields)}")
        try:
            lead, code = int(fields[0]), int(fields[1])
            values = [float(v) for v in fields[2:]]
        except ValueError:
            raise ValueError(f"{where}: fields must be numbers, got {','.join(fields)}"
                             ) from None
        if lead != 0:
            raise ValueError(f"{where}: the first field must be 0, got {lead}")
        if code != HEAD_CODE and code not in TYPES:
            raise ValueError(f"{where}: unknown type {code}; use 0 head, 1 wheel, 2 sensor, "
                             "3 limb, 4 castor")
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"{where}: positions and angles must be finite")
        if (code == HEAD_CODE) != (not rows):
            raise ValueError(f"{where}: the head (type 0) must be the first row and only it")
        rows.append((0, code, *values))
    if not rows:
        raise ValueError(f"{source}: no rows; the head row 0,0,0,0,0,0,0,0 comes first")
    return rows


def read_blueprint(path: str | Path, chassis_stl: str | Path, *,
                   voxel_size: float = DEFAULT_VOXEL_SIZE,
                   catalogue: Catalogue | None = None) -> tuple[Design, RobotModel]:
    """Import a robot from a blueprint and its chassis STL.

    The blueprint's convention is the module's (see above): head-centre origin, the
    RobotModel's axes, metres, extrinsic x-y-z Euler angles in radians. The chassis
    voxels are read from the STL (millimetres, robot frame, as ``are export`` writes it):
    a grid cell is a voxel when four probe points near its centre, a quarter voxel low,
    all lie inside the solid (the 45 degree support and the mount holes never reach them).
    Each organ row must be the mount frame of a voxel face of that grid (outward normal
    +-x or +-y, +y up). The
    robot is then built by :func:`are_design.build`, and its chassis must have the STL's
    volume (within float32 rounding), so what is returned is the robot the files describe.

    Args:
        path: the ``blueprint.csv``.
        chassis_stl: the ``chassis.stl``.
        voxel_size: the voxel edge in metres (the blueprint does not record it).
        catalogue: the component catalogue (default: shipped).

    Returns:
        the design (organs in blueprint order) and its robot model.

    Raises:
        ValueError: naming the file and the problem: a malformed row, an organ that is not
            on a voxel face of the STL's grid, or an STL that is not that chassis (pass the
            voxel size it was made with).
    """
    catalogue = catalogue or Catalogue.default()
    catalogue.check_voxel_size(voxel_size)
    path, chassis_stl = Path(path), Path(chassis_stl)
    rows = parse_blueprint(path.read_text(), source=str(path))
    mesh = _read_chassis(chassis_stl)
    voxels = _voxels_inside(mesh, voxel_size)
    origin = head_centre(catalogue, voxel_size)
    organs = []
    for number, row in enumerate(rows[1:], 2):
        where = f"{path}: line {number}"
        position = np.array(row[2:5]) + origin
        rotation = Rotation.from_euler(EULER, row[5:8]).as_matrix()
        normal = int2(np.rint(rotation[:2, 2]))
        if normal not in NORMALS or not np.allclose(rotation, mount_rotation(normal),
                                                    atol=POSE_TOLERANCE):
            raise ValueError(f"{where}: the orientation is not a mount frame of a side face "
                             "(z along +-x or +-y, y up)")
        centre = position - np.array([*normal, 0]) * voxel_size / 2
        grid = centre / voxel_size - np.array([0.0, 0.0, HALF + 0.5])
        voxel = int3(np.rint(grid))
        if (np.abs(grid - voxel).max() * voxel_size > POSE_TOLERANCE
                or max(abs(v) for v in voxel) > HALF or not voxels[tuple(np.add(voxel, HALF))]):
            raise ValueError(f"{where}: the organ is not on a voxel face of {chassis_stl.name} "
                             f"at {voxel_size * 1000:g} mm voxels")
        organs.append(make_organ(TYPES[row[1]], voxel, normal, voxel_size))
    moves = any(o.type in ("wheel", "limb") for o in organs)
    design = Design(voxels, tuple(organs), (), voxel_size, moves,
                    "" if moves else "no wheel and no limb", {})
    model = build(design, catalogue=catalogue)
    rebuilt = model.chassis.volume
    if not math.isclose(mesh.volume, rebuilt, rel_tol=VOLUME_TOLERANCE):
        raise ValueError(f"{chassis_stl}: not the chassis of these organs at "
                         f"{voxel_size * 1000:g} mm voxels (volume {mesh.volume * 1e6:.3f} cm3, "
                         f"rebuilt {rebuilt * 1e6:.3f} cm3); pass the voxel size it was made with")
    return design, model


def _read_chassis(path: Path) -> trimesh.Trimesh:
    try:
        mesh = trimesh.load_mesh(path, file_type="stl")
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: cannot read the STL ({exc})") from None
    if not isinstance(mesh, trimesh.Trimesh) or not mesh.is_watertight or mesh.volume <= 0:
        raise ValueError(f"{path}: not a closed solid")
    return trimesh.Trimesh(mesh.vertices / MM_PER_M, mesh.faces)


def _voxels_inside(mesh: trimesh.Trimesh, voxel_size: float) -> np.ndarray:
    """The grid cells (11, 11, 11) whose probe points all lie inside ``mesh``."""
    centres = np.stack([GRID_X, GRID_Y, GRID_Z + HALF + 0.5], -1).reshape(-1, 3) * voxel_size
    probes = centres[:, None] + _PROBES[None] * voxel_size
    inside = mesh.contains(probes.reshape(-1, 3)).reshape(len(centres), len(_PROBES))
    return inside.all(axis=1).reshape(N, N, N)


__all__ = ["EULER", "blueprint_rows", "head_centre", "parse_blueprint", "read_blueprint",
           "write_blueprint"]
