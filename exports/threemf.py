"""3MF in millimetres (the unit declared in the file), checked by reading it back.

3MF is what slicers prefer: the unit is inside the file, the mesh is indexed (each
vertex once) and the package is zip-compressed, a fifth or so of the binary STL's size.
trimesh writes it (:func:`trimesh.exchange.threemf.export_3MF`: full-precision
coordinates, ``unit="millimeter"``); the check reads it back independently (zipfile and
lxml, following the package's relationship to its model part) and requires the
unit, one mesh object built once, and the solid of :func:`exports.stl.check_solid` with
the solid's volume and bounds.
"""

from __future__ import annotations

import posixpath
import zipfile
from pathlib import Path

import numpy as np
import trimesh
from lxml import etree

from are_design.robot_model import ModelError
from exports.files import atomic_write
from exports.stl import MM_PER_M, check_solid

CORE = "{http://schemas.microsoft.com/3dmanufacturing/core/2015/02}"
RELS = "{http://schemas.openxmlformats.org/package/2006/relationships}"
MODEL_TYPE = "http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"


_PARSER = etree.XMLParser(resolve_entities=False, no_network=True)
"""lxml (faster than ElementTree on a large model part), reading no entity and no network."""


def write_3mf(mesh: trimesh.Trimesh, path: str | Path) -> Path:
    """Write a solid as a 3MF file in millimetres and check the file.

    Args:
        mesh: a closed solid in metres.
        path: the ``.3mf`` file to write.

    Returns:
        the written path.

    Raises:
        ModelError: the file read back declares no millimetres, holds other than one
            mesh built once, is not one closed solid, or its volume or bounds differ from
            the solid's (in mm) by more than float32 rounding would.
    """
    path = Path(path)
    volume = float(mesh.volume) * MM_PER_M**3
    bounds = np.asarray(mesh.bounds) * MM_PER_M
    scaled = trimesh.Trimesh(np.asarray(mesh.vertices) * MM_PER_M, mesh.faces, process=False)
    return atomic_write(path, lambda temp: scaled.export(temp, file_type="3mf"),
                        lambda temp: check_3mf(temp, volume, bounds, name=path.name))


def check_3mf(path: str | Path, volume: float, bounds: np.ndarray, *,
              name: str | None = None) -> None:
    """Check a 3MF file holds one closed solid in millimetres of a volume and bounds.

    Args:
        path: the 3MF file.
        volume: the expected volume, mm^3.
        bounds: the expected (2, 3) lower and upper corners, mm.
        name: the name to report (default: the file's).

    Raises:
        ModelError: naming the file and what is wrong.
    """
    name = name or Path(path).name
    vertices, faces = read_3mf(path, name)
    check_solid(vertices, faces, volume, name=name, bounds=bounds)


def read_3mf(path: str | Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3, mm, as built) and faces (m, 3) of a 3MF file's one mesh.

    Vertices that coincide exactly are made one; the build item's transform is applied.

    Raises:
        ModelError: not a 3MF package, no millimetres declared, or other than one mesh
            object built once.
    """
    try:
        with zipfile.ZipFile(path) as package:
            rels = etree.fromstring(package.read("_rels/.rels"), _PARSER)
            targets = [r.get("Target", "") for r in rels.iter(f"{RELS}Relationship")
                       if r.get("Type") == MODEL_TYPE]
            if len(targets) != 1:
                raise ModelError(f"{name}: the package names {len(targets)} 3D models, not 1")
            model = etree.fromstring(package.read(posixpath.normpath(targets[0]).lstrip("/")),
                                     _PARSER)
    except (zipfile.BadZipFile, KeyError, etree.XMLSyntaxError) as exc:
        raise ModelError(f"{name}: not a 3MF package ({exc})") from None
    if model.get("unit") != "millimeter":
        raise ModelError(f"{name}: declares unit {model.get('unit')!r}, not 'millimeter'")
    meshes: dict[str | None, etree._Element] = {}
    for obj in model.iter(f"{CORE}object"):
        found = obj.find(f"{CORE}mesh")
        if found is not None:
            meshes[obj.get("id")] = found
    items = list(model.iter(f"{CORE}item"))
    if len(meshes) != 1 or len(items) != 1 or items[0].get("objectid") not in meshes:
        raise ModelError(f"{name}: holds {len(meshes)} meshes built {len(items)} times; "
                         "one mesh built once was written")
    mesh = meshes[items[0].get("objectid")]
    try:
        corners = np.array([[float(v.attrib[k]) for k in "xyz"]
                            for v in mesh.iter(f"{CORE}vertex")]).reshape(-1, 3)
        triangles = np.array([[int(t.attrib[k]) for k in ("v1", "v2", "v3")]
                              for t in mesh.iter(f"{CORE}triangle")],
                             dtype=np.int64).reshape(-1, 3)
    except (KeyError, ValueError) as exc:
        raise ModelError(f"{name}: a vertex or triangle lacks a number ({exc})") from None
    if triangles.size and not (0 <= triangles.min() and triangles.max() < len(corners)):
        raise ModelError(f"{name}: a triangle names a vertex the mesh does not have")
    transform = items[0].get("transform")
    if transform:  # 3MF's 4 x 3 row-vector matrix, m00 m01 m02 m10 ... m32
        matrix = np.array(transform.split(), dtype=float).reshape(4, 3)
        corners = corners @ matrix[:3] + matrix[3]
    vertices, index = np.unique(corners, axis=0, return_inverse=True)
    return vertices, index.reshape(-1)[triangles]


__all__ = ["check_3mf", "read_3mf", "write_3mf"]
