"""The URDF for ROS: mesh URIs (``--mesh-uri``) and ROS's own C++ parser, urdfdom.

urdfdom comes from the ``cmeel-urdfdom`` wheel of the test extra, which installs its
``check_urdf`` and ``urdf_to_graphviz`` programs beside the Python interpreter; they read
the exported file as ROS does (robot_state_publisher, RViz and MoveIt parse URDF with it).
"""

from __future__ import annotations

import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from are_design import decode, random_genome
from are_design.robot_model import ModelError
from exports.bundle import ExportError, export_bundle
from exports.urdf import check_mesh_uri, check_urdf, mesh_uri_prefix, rpy

URIS = ["", "package://are_robot/", "file://"]


def urdfdom(tool: str) -> str:
    """The path of one of urdfdom's programs, or a failure saying how to install it."""
    path = Path(sys.executable).with_name(tool)
    if not path.is_file():
        pytest.fail(f"{tool} (urdfdom, ROS's URDF parser) is missing beside {sys.executable}: "
                    "install the test extra, pip install '.[test]' (cmeel-urdfdom)")
    return str(path)


@pytest.fixture(scope="module", params=[3, 7])
def design(request):
    return decode(random_genome(np.random.default_rng(request.param)))


@pytest.fixture(scope="module", params=URIS, ids=["relative", "package", "file"])
def exported(request, design, tmp_path_factory):
    out = tmp_path_factory.mktemp("ros") / "are_robot"
    bundle = export_bundle(design, out, formats=("urdf",), mesh_uri=request.param)
    return bundle, request.param


def mesh_names(urdf: Path) -> list[str]:
    return [m.get("filename") for m in ET.parse(urdf).getroot().iter("mesh")]


def test_mesh_file_names_carry_the_uri(exported) -> None:
    bundle, uri = exported
    names = mesh_names(bundle.directory / "robot.urdf")
    prefix = {"": "", "file://": bundle.directory.resolve().as_uri() + "/"}.get(uri, uri)
    assert names and all(n.startswith(prefix) for n in names)
    relative = [n.removeprefix(prefix) for n in names]
    assert "chassis.stl" in relative
    for r in relative:  # what each URI stands for is in the bundle
        assert not r.startswith(("/", "package:", "file:")) and (bundle.directory / r).is_file()
    if uri == "file://":  # an absolute URI resolves without the URDF's folder
        for n in names:
            assert Path(n.removeprefix("file://")).is_file()
    assert sorted(p.name for p in bundle.directory.iterdir() if p.name.startswith(".")) == []


def test_urdfdom_parses_the_bundle_as_the_robot_model(exported, tmp_path) -> None:
    bundle, _ = exported
    urdf = bundle.directory / "robot.urdf"
    parsed = subprocess.run([urdfdom("check_urdf"), str(urdf)], capture_output=True,
                            text=True, check=False)
    assert parsed.returncode == 0 and "Successfully Parsed XML" in parsed.stdout, parsed
    root, parents = link_tree(parsed.stdout)
    model = bundle.model
    assert root == model.base.name
    assert parents == {j.child: j.parent for j in model.joints}
    assert set(parents) | {root} == {link.name for link in model.links}
    joints = graphviz_joints(urdf, tmp_path / "graph")
    assert set(joints) == {j.name for j in model.joints}
    for joint in model.joints:
        parent, child, xyz, angles = joints[joint.name]
        assert (parent, child) == (joint.parent, joint.child)
        assert xyz == pytest.approx(joint.origin, rel=1e-5, abs=1e-6)  # printed to 6 digits
        assert angles == pytest.approx(rpy(joint.rotation), rel=1e-5, abs=1e-5)


def link_tree(text: str) -> tuple[str, dict[str, str]]:
    """check_urdf's printed tree: the root link and child -> parent link."""
    root = re.search(r"^root Link: (\S+) has", text, re.M).group(1)
    parents, stack = {}, [root]
    for indent, name in re.findall(r"^( +)child\(\d+\):\s+(\S+)$", text, re.M):
        depth = len(indent) // 4
        del stack[depth:]
        parents[name] = stack[-1]
        stack.append(name)
    return root, parents


def graphviz_joints(urdf: Path, out: Path) -> dict[str, tuple]:
    """urdf_to_graphviz's joints: name -> (parent link, child link, xyz, rpy)."""
    subprocess.run([urdfdom("urdf_to_graphviz"), str(urdf), str(out)], capture_output=True,
                   check=True)  # it also calls graphviz' dot for a PDF, which may be missing
    text = out.with_suffix(".gv").read_text()
    origins = {joint: (parent, np.array(xyz.split(), float), np.array(angles.split(), float))
               for parent, joint, xyz, angles in re.findall(
                   r'^"([^"]+)" -> "([^"]+)" \[label="xyz: ([^\\]+) \\nrpy: ([^"]+)"\]', text,
                   re.M)}
    children = dict(re.findall(r'^"([^"]+)" -> "([^"]+)"$', text, re.M))
    assert children.keys() == origins.keys()
    return {j: (parent, children[j], xyz, angles) for j, (parent, xyz, angles) in origins.items()}


@pytest.mark.parametrize("uri", ["package://My_robot/", "package://a__b/", "package://r/",
                                 "package://robot", "package://robot/meshes/", "file:///tmp/",
                                 "http://x/", "robot/", "FILE://"])
def test_bad_mesh_uris_are_refused(uri: str, design, tmp_path) -> None:
    with pytest.raises(ValueError, match="expected package://NAME/"):
        check_mesh_uri(uri)
    with pytest.raises(ExportError, match="mesh URI: expected"):
        export_bundle(design, tmp_path / "out", formats=("urdf",), mesh_uri=uri)
    assert not (tmp_path / "out").exists()


def test_good_mesh_uris_and_their_prefix(tmp_path) -> None:
    for uri in ("", "package://are_robot/", "package://r2/", "file://"):
        assert check_mesh_uri(uri) == uri
    assert mesh_uri_prefix("package://r2/", tmp_path) == "package://r2/"
    spaced = tmp_path / "my robot"
    assert mesh_uri_prefix("file://", spaced) == spaced.as_uri() + "/"
    assert "%20" in mesh_uri_prefix("file://", spaced)


def test_a_package_urdf_is_checked_and_resolved(design, tmp_path) -> None:
    """check_urdf reads the meshes behind the prefix it is given, and yourdfpy (as
    ROS-less tools do) finds package://NAME/ files against the URDF's folder."""
    import yourdfpy

    bundle = export_bundle(design, tmp_path / "are_robot", formats=("urdf",),
                           mesh_uri="package://are_robot/")
    path, model = bundle.directory / "robot.urdf", bundle.model
    check_urdf(model, path, mesh_uri="package://are_robot/")
    with pytest.raises(ModelError, match=r"robot\.urdf: mesh file package://are_robot/"
                                         r"chassis\.stl does not start with package://other/"):
        check_urdf(model, path, mesh_uri="package://other/")
    assert sorted(p.name for p in bundle.directory.iterdir() if p.name.startswith(".")) == []
    urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    assert urdf.validate_filenames()
    assert {link.name for link in urdf.robot.links} == {link.name for link in model.links}
