"""Binary STL in millimetres (the printing convention), checked by reading it back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from are_design.robot_model import ModelError
from exports.files import atomic_write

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
    path = Path(path)
    expected = float(mesh.volume) * MM_PER_M**3
    scaled = trimesh.Trimesh(np.asarray(mesh.vertices) * MM_PER_M, mesh.faces, process=False)
    return atomic_write(path, lambda temp: scaled.export(temp, file_type="stl"),
                        lambda temp: check_stl(temp, expected, name=path.name))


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
    n = len(vertices)
    tail, head = faces, np.roll(faces, -1, axis=1)
    edges = np.sort(tail.ravel() * n + head.ravel())
    if len(np.unique(edges)) != len(edges) or not np.array_equal(
            edges, np.sort(head.ravel() * n + tail.ravel())):
        raise ModelError(f"{name}: the written solid is not watertight (or not consistently "
                         "wound)")
    graph = coo_matrix((np.ones(edges.size), (tail.ravel(), head.ravel())), shape=(n, n))
    bodies = connected_components(graph, directed=False)[0]
    if bodies != 1:
        raise ModelError(f"{name}: the written solid has {bodies} bodies, not 1")
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    found = float(np.einsum("ij,ij->", a, np.cross(b, c))) / 6
    # moving every vertex by its rounding error changes the volume by at most area * error
    area = float(np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()) / 2
    rounding = float(np.abs(vertices).max()) * FLOAT32_EPS
    if abs(found - volume) > 2 * area * rounding:
        raise ModelError(f"{name}: the written volume {found:.6g} mm^3 differs from "
                         f"the solid's {volume:.6g} mm^3")
    if bounds is not None:
        written = np.stack([vertices.min(axis=0), vertices.max(axis=0)])
        if np.abs(written - bounds).max() > rounding:
            raise ModelError(f"{name}: the written bounds {np.round(written, 3).tolist()} mm "
                             f"differ from the solid's {np.round(bounds, 3).tolist()} mm")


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
