"""3MF in millimetres (the unit declared in the file), checked by reading it back.

3MF is what slicers prefer: the unit is inside the file, the mesh is indexed (each
vertex once) and the package is zip-compressed, a fifth or so of the binary STL's size.
The package is written here (:func:`threemf_bytes`: the 3MF core specification's three
parts, full-precision coordinates, no production-extension UUIDs and fixed zip times, so
the same solid always gives the same bytes); the check reads it back independently
(zipfile and lxml, following the package's relationship to its model part) and requires
the unit, one mesh object built once, and the solid of :func:`exports.stl.check_solid`
with the solid's volume and bounds.
"""

from __future__ import annotations

import io
import posixpath
import zipfile
from pathlib import Path

import numpy as np
import trimesh
from lxml import etree

from are_design.robot_model import ModelError
from exports.files import atomic_write
from exports.stl import MM_PER_M, check_solid, unique_rows

CORE = "{http://schemas.microsoft.com/3dmanufacturing/core/2015/02}"
RELS = "{http://schemas.openxmlformats.org/package/2006/relationships}"
MODEL_TYPE = "http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"
MODEL_PART = "3D/3dmodel.model"

_CONTENT_TYPES = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
    '<Default Extension="rels" '
    'ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
    '<Default Extension="model" '
    'ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/></Types>')
_RELATIONSHIPS = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    f'<Relationships xmlns="{RELS[1:-1]}"><Relationship Id="rel0" '
    f'Target="/{MODEL_PART}" Type="{MODEL_TYPE}"/></Relationships>')
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
"""Every part's time in the zip: the earliest a zip can hold, so the bytes do not depend
on when the file was written."""


_NAMESPACES = {"m": CORE[1:-1]}
"""The 3MF core namespace under the prefix the XPath queries use."""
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
    data = threemf_bytes(np.asarray(mesh.vertices) * MM_PER_M, np.asarray(mesh.faces))
    return atomic_write(path, lambda temp: temp.write_bytes(data),
                        lambda temp: check_3mf(temp, volume, bounds, name=path.name))


def threemf_bytes(vertices: np.ndarray, faces: np.ndarray) -> bytes:
    """A 3MF package of one mesh object built once, in millimetres.

    Args:
        vertices: (n, 3) float coordinates, mm (written as Python writes a float: the
            shortest text that reads back as the same number).
        faces: (m, 3) vertex indices, counter-clockwise seen from outside.

    Returns:
        the bytes of the ``.3mf`` file: ``[Content_Types].xml``, ``_rels/.rels`` and the
        model part, deflated.
    """
    vertex = '<vertex x="{!r}" y="{!r}" z="{!r}"/>'
    triangle = '<triangle v1="{}" v2="{}" v3="{}"/>'
    model = "".join((
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<model unit="millimeter" xml:lang="en-US" xmlns="{CORE[1:-1]}">'
        '<resources><object id="1" type="model"><mesh><vertices>',
        (vertex * len(vertices)).format(*np.asarray(vertices, dtype=float).ravel().tolist()),
        "</vertices><triangles>",
        (triangle * len(faces)).format(*np.asarray(faces, dtype=np.int64).ravel().tolist()),
        '</triangles></mesh></object></resources><build>'
        '<item objectid="1" transform="1 0 0 0 1 0 0 0 1 0 0 0"/></build></model>'))
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as package:
        for name, text in (("[Content_Types].xml", _CONTENT_TYPES),
                           ("_rels/.rels", _RELATIONSHIPS), (MODEL_PART, model)):
            info = zipfile.ZipInfo(name, _ZIP_TIME)
            info.external_attr = 0o644 << 16  # rw-r--r-- when unzipped
            package.writestr(info, text.encode(), compress_type=zipfile.ZIP_DEFLATED,
                             compresslevel=5)  # level 6: 1.7 x the time, 2 % smaller
    return buffer.getvalue()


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
        ModelError: not a 3MF package, no millimetres declared, other than one mesh
            object built once, a vertex or triangle without its numbers, or a triangle
            naming a vertex the mesh lacks.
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
    corners = _attributes(mesh, "vertex", ("x", "y", "z"), np.float64, name)
    triangles = _attributes(mesh, "triangle", ("v1", "v2", "v3"), np.int64, name)
    if triangles.size and not (0 <= triangles.min() and triangles.max() < len(corners)):
        raise ModelError(f"{name}: a triangle names a vertex the mesh does not have")
    transform = items[0].get("transform")
    if transform:  # 3MF's 4 x 3 row-vector matrix, m00 m01 m02 m10 ... m32
        matrix = np.array(transform.split(), dtype=float).reshape(4, 3)
        corners = corners @ matrix[:3] + matrix[3]
    vertices, index = unique_rows(corners)
    return vertices, index[triangles]


def _attributes(mesh: etree._Element, tag: str, keys: tuple[str, ...],
                dtype: type[np.float64] | type[np.int64], name: str) -> np.ndarray:
    """The numbers ``keys`` of every ``tag`` element under ``mesh``.

    One XPath query per attribute, read by numpy: a loop over the elements costs more than
    the rest of the check on a chassis' few thousand triangles.

    Args:
        mesh: the ``<mesh>`` element.
        tag: the elements' local name (``vertex``, ``triangle``).
        keys: their attributes, in the order of the columns.
        dtype: ``np.float64`` for coordinates, ``np.int64`` for vertex indices.
        name: the file's name for the messages.

    Returns:
        (count, len(keys)) array of ``dtype``.

    Raises:
        ModelError: an element lacks one of the attributes, or holds other than a number
            (or, for indices, other than a whole number).
    """
    path = f".//m:{tag}"
    count = int(mesh.xpath(f"count({path})", namespaces=_NAMESPACES))
    columns = [mesh.xpath(f"{path}/@{key}", namespaces=_NAMESPACES, smart_strings=False)
               for key in keys]  # plain str, not lxml strings that keep their element
    missing = next((key for key, column in zip(keys, columns, strict=True)
                    if len(column) != count), None)
    if missing is not None:
        raise ModelError(f"{name}: a {tag} lacks its number {missing!r}")
    try:
        return np.array(columns, dtype=dtype).T.reshape(count, len(keys))
    except ValueError as exc:
        what = "a vertex index" if dtype is np.int64 else "a number"
        raise ModelError(f"{name}: a {tag} holds other than {what} ({exc})") from None


__all__ = ["check_3mf", "read_3mf", "threemf_bytes", "write_3mf"]
