"""The geometry every file of a robot shares: primitive frames, rotations, hulls, mesh units.

The MJCF builder (:mod:`are_design.mjspec`), the URDF writer and the USD writer
(:mod:`exports.urdf`, :mod:`exports.usd`) describe the same ``RobotModel`` in three
formats; what they must agree on lives here, with no simulator behind it (numpy, scipy
and trimesh only), so that a writer that does not need MuJoCo does not load it:

* where a primitive's own frame sits in its link (:func:`shape_frame`), the smallest
  rotation between two directions (:func:`rotation_between`) and the unit quaternion of
  a rotation (:func:`quaternion`);
* the closed hull mesh of a convex collision piece (:func:`convex_hull`) and the name of
  its mesh asset or file (:func:`convex_mesh_name`);
* the unit of mesh files (:data:`MESH_SCALE`) and the rule that each visual is one mesh
  asset, file and prim (:func:`check_visual_names`).

The servo gains the formats share are in :mod:`are_design.servos`. Units SI.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import trimesh
from scipy.spatial import ConvexHull, QhullError

from are_design.catalogue import Shape
from are_design.robot_model import ConvexPiece, ModelError, RobotModel

MESH_SCALE = 0.001
"""Mesh files are in millimetres; everything in memory is in metres."""

_E = np.eye(3)
_MIN_NORM = 1e-15  # MuJoCo's mjMINVAL: a quaternion this close to unit length is kept


def rotation_between(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The smallest rotation (3, 3) taking unit vector ``source`` onto unit vector ``target``.

    Args:
        source: unit vector (3,).
        target: unit vector (3,).

    Returns:
        R with ``R @ source == target`` (a half turn about a perpendicular axis when they
        are opposite).
    """
    source, target = np.asarray(source, float), np.asarray(target, float)
    cross, total = np.cross(source, target), source + target
    # 1 + cos as |source + target|^2 / 2: accurate near opposite, where 1 + source @ target
    # cancels and the division below would break the rotation's orthonormality
    one_plus_cos = 0.5 * float(total @ total)
    if one_plus_cos < 1e-8:
        perpendicular = np.cross(source, _E[np.abs(source).argmin()])
        perpendicular /= np.linalg.norm(perpendicular)
        half = 2 * np.outer(perpendicular, perpendicular) - _E
        if np.array_equal(-source, target):
            return half
        # nearly opposite: the half turn onto -source, then the small rest onto target
        return rotation_between(-source, target) @ half
    skew = np.array([[0, -cross[2], cross[1]], [cross[2], 0, -cross[0]],
                     [-cross[1], cross[0], 0]])
    return _E + skew + skew @ skew / one_plus_cos


def shape_frame(shape: Shape) -> tuple[np.ndarray, np.ndarray]:
    """Where a primitive's own frame sits in its link frame.

    Boxes and spheres keep the link's axes; a cylinder's own frame has +z along its axis
    (the convention of MuJoCo, URDF and a USD cylinder of axis Z).

    Returns:
        centre (3,) in metres and rotation (3, 3) whose columns are the primitive's axes.
    """
    rotation = rotation_between(_E[2], _E[shape.axis]) if shape.kind == "cylinder" else _E
    return np.asarray(shape.centre, float), rotation


def quaternion(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (3, 3).

    The branch on the largest component, then a normalisation: the arithmetic of
    MuJoCo's ``mju_mat2Quat``, in the same order, so that the MJCF, URDF and USD files
    carry the same numbers to the last bit as MuJoCo would compute (the tests compare
    the two).
    """
    m0, m1, m2, m3, m4, m5, m6, m7, m8 = np.asarray(rotation, float).ravel().tolist()
    if m0 + m4 + m8 > 0:
        w = 0.5 * math.sqrt(1 + m0 + m4 + m8)
        quat = [w, 0.25 * (m7 - m5) / w, 0.25 * (m2 - m6) / w, 0.25 * (m3 - m1) / w]
    elif m0 > m4 and m0 > m8:
        x = 0.5 * math.sqrt(1 + m0 - m4 - m8)
        quat = [0.25 * (m7 - m5) / x, x, 0.25 * (m1 + m3) / x, 0.25 * (m2 + m6) / x]
    elif m4 > m8:
        y = 0.5 * math.sqrt(1 - m0 + m4 - m8)
        quat = [0.25 * (m2 - m6) / y, 0.25 * (m1 + m3) / y, y, 0.25 * (m5 + m7) / y]
    else:
        z = 0.5 * math.sqrt(1 - m0 - m4 + m8)
        quat = [0.25 * (m3 - m1) / z, 0.25 * (m2 + m6) / z, 0.25 * (m5 + m7) / z, z]
    w, x, y, z = quat
    norm = math.sqrt((w * w + x * x) + (y * y + z * z))
    if norm < _MIN_NORM:
        return np.array([1.0, 0.0, 0.0, 0.0])
    if abs(norm - 1) > _MIN_NORM:
        inverse = 1 / norm
        quat = [q * inverse for q in quat]
    return np.array(quat)


def convex_hull(piece: ConvexPiece, where: str) -> trimesh.Trimesh:
    """The closed hull mesh of a convex collision piece (link frame, metres), outward wound.

    Every file of a robot (MJCF, URDF, USD) asks for the same pieces' hulls: they are
    computed once per set of vertices, and each call gets a mesh of its own arrays.

    Raises:
        ModelError: the piece has no volume (fewer than 4 points, or flat).
    """
    points = np.asarray(piece.vertices, float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 4:
        raise ModelError(f"{where}: a convex piece needs at least 4 points (k, 3)")
    hull = _outward_hull(points.tobytes())
    if hull is None:
        raise ModelError(f"{where}: convex piece is flat (no volume)")
    used, faces = hull
    return trimesh.Trimesh(points[used], faces.copy(), process=False)


@functools.lru_cache(maxsize=4096)
def _outward_hull(points_data: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    """The hull of points, cached by their bytes.

    Args:
        points_data: float64 (k, 3) points, as ``tobytes()`` gives them.

    Returns:
        which points the hull uses (u,) and its outward faces (f, 3) indexing those, both
        read-only (shared by every caller); None when the points are flat.
    """
    points = np.frombuffer(points_data).reshape(-1, 3)
    try:
        hull = ConvexHull(points)
    except QhullError:
        return None
    faces = hull.simplices.copy()
    a, b, c = (points[faces[:, k]] for k in range(3))
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), hull.equations[:, :3]) < 0
    faces[inward] = faces[inward, ::-1]
    used, faces = np.unique(faces, return_inverse=True)
    faces = faces.reshape(-1, 3)
    used.flags.writeable = faces.flags.writeable = False
    return used, faces


def convex_mesh_name(link: str, k: int) -> str:
    """Name of the mesh asset (and file stem) of collision piece ``k`` of ``link``."""
    return f"{link}_convex_{k}"


def check_visual_names(model: RobotModel) -> None:
    """Refuse two visuals of the same name: each is one mesh asset, file and prim.

    Raises:
        ModelError: naming the repeated visual.
    """
    seen: set[str] = set()
    for link in model.links:
        for visual in link.visuals:
            if visual.name in seen:
                raise ModelError(f"link {link.name!r}: visual name {visual.name!r} is used twice")
            seen.add(visual.name)
