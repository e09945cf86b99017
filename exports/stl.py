"""Binary STL in millimetres (the printing convention), checked by reading it back."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from are_design.robot_model import ModelError
from exports.files import atomic_write_all

MM_PER_M = 1000.0
FLOAT32_EPS = 2.0**-23
"""STL stores float32 coordinates: each is rounded by at most half this, relatively."""


def write_stl(mesh: trimesh.Trimesh, path: str | Path) -> Path:
    """Write a solid as a binary STL in millimetres and check the file.

    Args:
        mesh: a closed solid in metres.
        path: the ``.stl`` file to write.

    Returns:
        the written path.

    Raises:
        ModelError: the file read back is not watertight, not one body, or its volume
            differs from the solid's (x 1e9 mm^3/m^3) by more than float32 rounding allows.
    """
    return write_stls([mesh], [path])[0]


def write_stls(meshes: Sequence[trimesh.Trimesh], paths: Sequence[str | Path]) -> list[Path]:
    """Write solids as binary STLs in millimetres and check the files together.

    One check of many files read back (:func:`check_solids`) costs little more than the
    check of one: a robot's small convex collision pieces and parts are written this way.

    Args:
        meshes: closed solids in metres.
        paths: the ``.stl`` file of each.

    Returns:
        the written paths.

    Raises:
        ValueError: not one path per mesh.
        ModelError: as :func:`write_stl`, naming the first file that fails; no file is
            written then.
    """
    if len(meshes) != len(paths):
        raise ValueError(f"{len(meshes)} meshes and {len(paths)} paths: pass one path per mesh")
    names = [Path(path).name for path in paths]
    volumes = [float(mesh.volume) * MM_PER_M**3 for mesh in meshes]

    def write(i: int, temp: Path) -> None:
        temp.write_bytes(stl_bytes(np.asarray(meshes[i].vertices) * MM_PER_M, meshes[i].faces))

    def check(temps: list[Path]) -> None:
        check_solids([read_stl(temp, name) for temp, name in zip(temps, names, strict=True)],
                     volumes, names=names)

    return atomic_write_all(paths, write, check)


def stl_bytes(vertices: np.ndarray, faces: np.ndarray) -> bytes:
    """A binary STL of a mesh: the 80-byte header (zeros), the triangle count, then each
    triangle's unit normal and corners as float32, in the units of ``vertices``.

    The bytes trimesh's STL export writes for the mesh (its normals, zero for a degenerate
    triangle), without building a ``Trimesh`` and its caches, which cost more than the
    file for the dozens of small collision pieces and parts of a robot.

    Args:
        vertices: (n, 3) float coordinates.
        faces: (m, 3) vertex indices, counter-clockwise seen from outside.
    """
    corners = np.asarray(vertices, dtype=float)[np.asarray(faces)]
    normals, valid = trimesh.triangles.normals(corners, crosses=trimesh.triangles.cross(corners))
    records = np.zeros(len(corners), dtype=_RECORD)
    records["normal"][valid] = normals
    records["corners"] = corners
    return bytes(80) + np.uint32(len(corners)).astype("<u4").tobytes() + records.tobytes()


def check_stl(path: str | Path, volume: float, *, name: str | None = None) -> None:
    """Check a binary STL file holds one closed, consistently wound solid of a volume.

    The file is read independently of the writer (numpy): corners that coincide exactly
    are one vertex; then :func:`check_solid`.

    Args:
        path: the STL file.
        volume: the expected volume in mm^3.
        name: the name to report (default: the file's).

    Raises:
        ModelError: naming the file and what is wrong.
    """
    name = name or Path(path).name
    vertices, faces = read_stl(path, name)
    check_solid(vertices, faces, volume, name=name)


def check_solid(vertices: np.ndarray, faces: np.ndarray, volume: float, *, name: str,
                bounds: np.ndarray | None = None) -> None:
    """Check a triangle mesh read from a file is one closed, consistently wound solid of a
    volume and, when given, bounds (to the float32 rounding of its coordinates).

    Closed and consistently wound means every directed edge occurs once and its reverse
    once (vertices that coincide exactly must be one index).

    Args:
        vertices: (n, 3) coordinates, mm.
        faces: (m, 3) vertex indices.
        volume: the expected volume in mm^3.
        name: the file's name for the messages.
        bounds: the expected (2, 3) lower and upper corners, mm.

    Raises:
        ModelError: naming the file and what is wrong.
    """
    check_solids([(vertices, faces)], [volume], names=[name], bounds=[bounds])


def check_solids(meshes: Sequence[tuple[np.ndarray, np.ndarray]], volumes: Sequence[float],
                 *, names: Sequence[str],
                 bounds: Sequence[np.ndarray | None] | None = None) -> None:
    """:func:`check_solid` for several meshes at once: one graph and one pass over all
    their triangles instead of one per mesh.

    Args:
        meshes: (vertices (n, 3) mm, faces (m, 3)) of each mesh.
        volumes: the expected volume of each, mm^3.
        names: each file's name for the messages.
        bounds: the expected (2, 3) corners of each (None: not checked), mm.

    Raises:
        ModelError: naming the first mesh (in order) that fails and what is wrong.
    """
    k = len(meshes)
    if k == 0:
        return
    vertex_counts = np.array([len(v) for v, _ in meshes])
    face_counts = np.array([len(f) for _, f in meshes])
    starts = np.cumsum(vertex_counts) - vertex_counts
    vertices = np.concatenate([np.asarray(v, float).reshape(-1, 3) for v, _ in meshes])
    faces = np.concatenate([np.asarray(f).reshape(-1, 3) + start
                            for (_, f), start in zip(meshes, starts, strict=True)])
    face_mesh = np.repeat(np.arange(k), face_counts)
    # every directed edge once and its reverse once. A mesh's edges sort into one block,
    # the same place in both orders (its vertex indices are a block of their own)
    n = len(vertices)
    tail, head = faces.ravel(), np.roll(faces, -1, axis=1).ravel()
    edges = np.sort(tail * n + head)
    wrong = np.zeros(len(edges), dtype=bool)
    wrong[1:] = edges[1:] == edges[:-1]
    wrong |= edges != np.sort(head * n + tail)
    leaky = np.bincount(np.repeat(np.arange(k), 3 * face_counts)[wrong], minlength=k) > 0
    graph = coo_matrix((np.ones(edges.size), (tail, head)), shape=(n, n))
    labels = connected_components(graph, directed=False)[1]
    vertex_mesh = np.repeat(np.arange(k), vertex_counts)
    bodies = np.bincount(vertex_mesh[np.unique(labels, return_index=True)[1]], minlength=k)
    a, b, c = (vertices[faces[:, j]] for j in range(3))
    found = np.bincount(face_mesh, np.einsum("ij,ij->i", a, np.cross(b, c)) / 6, minlength=k)
    # moving every vertex by its rounding error changes the volume by at most area * error
    area = np.bincount(face_mesh, np.linalg.norm(np.cross(b - a, c - a), axis=1) / 2,
                       minlength=k)
    for i, (start, count) in enumerate(zip(starts, vertex_counts, strict=True)):
        name, mine = names[i], vertices[start:start + count]
        if leaky[i]:
            raise ModelError(f"{name}: the written solid is not watertight (or not "
                             "consistently wound)")
        if bodies[i] != 1:
            raise ModelError(f"{name}: the written solid has {bodies[i]} bodies, not 1")
        rounding = float(np.abs(mine).max()) * FLOAT32_EPS
        if abs(found[i] - volumes[i]) > 2 * area[i] * rounding:
            raise ModelError(f"{name}: the written volume {found[i]:.6g} mm^3 differs from "
                             f"the solid's {volumes[i]:.6g} mm^3")
        expected = None if bounds is None else bounds[i]
        if expected is not None:
            written = np.stack([mine.min(axis=0), mine.max(axis=0)])
            if np.abs(written - expected).max() > rounding:
                raise ModelError(f"{name}: the written bounds {np.round(written, 3).tolist()} "
                                 f"mm differ from the solid's {np.round(expected, 3).tolist()} mm")


_RECORD = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])


def read_stl(path: str | Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) and faces (m, 3) of a binary STL file, in its units.

    Raises:
        ModelError: the file is not a binary STL.
    """
    data = Path(path).read_bytes()
    count = int(np.frombuffer(data, "<u4", 1, 80)[0]) if len(data) >= 84 else -1
    if len(data) != 84 + _RECORD.itemsize * count:
        raise ModelError(f"{name}: not a binary STL file")
    corners = np.frombuffer(data, _RECORD, count, 84)["corners"].reshape(-1, 3)
    vertices, faces = unique_rows(corners)
    return vertices.astype(float), faces.reshape(-1, 3)


def unique_rows(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of a point array and where each row went.

    What ``np.unique(points, axis=0, return_inverse=True)`` gives, a few times faster: a
    lexicographic sort of the columns instead of a sort of the rows as records.

    Args:
        points: (n, d) array.

    Returns:
        the distinct rows (u, d), sorted lexicographically, and each row's index among
        them (n,).
    """
    order = np.lexsort(points.T[::-1])
    ordered = points[order]
    first = np.ones(len(ordered), dtype=bool)
    np.any(ordered[1:] != ordered[:-1], axis=1, out=first[1:])
    inverse = np.empty(len(ordered), dtype=np.intp)
    inverse[order] = np.cumsum(first) - 1
    return ordered[first], inverse
