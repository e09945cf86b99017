"""chassis.3mf's writer: millimetres declared in the file, the solid checked on reading back,
and a file that is wrong in each way the check looks for refused."""

from __future__ import annotations

import io
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest
import trimesh

from are_design.robot_model import ModelError
from exports.threemf import check_3mf, read_3mf, write_3mf

MODEL = "3D/3dmodel.model"


def _box() -> trimesh.Trimesh:
    """A 10 x 20 x 30 mm box (in metres) off the origin."""
    return trimesh.creation.box(extents=(0.01, 0.02, 0.03),
                                transform=trimesh.transformations.translation_matrix(
                                    [0.1, 0.0, 0.015]))


def _edit(path: Path, edit) -> None:
    """Rewrite the model part of a 3MF package through ``edit(text) -> text``."""
    with zipfile.ZipFile(path) as package:
        parts = {name: package.read(name) for name in package.namelist()}
    parts[MODEL] = edit(parts[MODEL].decode()).encode()
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as package:
        for name, data in parts.items():
            package.writestr(name, data)
    path.write_bytes(buffer.getvalue())


def test_3mf_declares_millimetres_and_holds_the_solid(tmp_path: Path) -> None:
    box = _box()
    path = write_3mf(box, tmp_path / "box.3mf")
    with zipfile.ZipFile(path) as package:
        assert 'unit="millimeter"' in package.read(MODEL).decode()
    scene = trimesh.load(path, file_type="3mf")  # trimesh's own reader, beside ours
    assert scene.units == "millimeter"
    solid = scene.to_geometry()
    assert solid.is_watertight and solid.body_count == 1
    assert solid.volume == pytest.approx(box.volume * 1e9, rel=1e-9)
    assert np.allclose(solid.bounds, box.bounds * 1000, atol=1e-9)
    vertices, faces = read_3mf(path, "box.3mf")
    assert len(vertices) == 8 and len(faces) == 12
    assert list(tmp_path.iterdir()) == [path]


@pytest.mark.parametrize(("edit", "message"), [
    (lambda t: t.replace('unit="millimeter"', 'unit="meter"'), "declares unit 'meter'"),
    (lambda t: t.replace('<triangle ', '<skipped ', 1), "not watertight"),
    (lambda t: t.replace('<vertex x="', '<vertex x="1', 1), "volume .* differs"),
    (lambda t: re.sub(r'(<item [^>]*transform=")[^"]*', r"\g<1>1 0 0 0 1 0 0 0 1 5 0 0", t),
     "bounds .* differ"),  # moved 5 mm along x
    (lambda t: t.replace("</build>", t[t.index("<item "):t.index("</build>")] + "</build>"),
     "built 2 times"),
    (lambda t: t[:40], "not a 3MF package"),
    (lambda t: t.replace(' y="', ' w="', 1), "a vertex lacks its number 'y'"),
    (lambda t: t.replace('<vertex x="', '<vertex x="mm', 1), "a vertex holds other than a number"),
    (lambda t: re.sub(r'v2="\d+"', 'v2="1.5"', t, count=1), "a triangle holds other than a "
     "vertex index"),
    (lambda t: re.sub(r"<triangle [^>]*/>", "", t), "8 bodies, not 1"),  # no triangle at all
    (lambda t: re.sub(r'v3="\d+"', 'v3="99"', t, count=1), "names a vertex the mesh does not"),
])
def test_the_check_refuses_a_wrong_file(tmp_path: Path, edit, message: str) -> None:
    box = _box()
    path = write_3mf(box, tmp_path / "box.3mf")
    _edit(path, edit)
    with pytest.raises(ModelError, match=rf"box\.3mf: .*{message}"):
        check_3mf(path, box.volume * 1e9, box.bounds * 1000)


def test_a_bad_solid_leaves_no_file(tmp_path: Path) -> None:
    box = _box()
    holed = trimesh.Trimesh(box.vertices, box.faces[1:], process=False)
    with pytest.raises(ModelError, match=r"part\.3mf: .*not watertight"):
        write_3mf(holed, tmp_path / "part.3mf")
    assert list(tmp_path.iterdir()) == []
