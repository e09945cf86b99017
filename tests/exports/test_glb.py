"""robot.glb: the visual meshes at rest, read back with trimesh, in every bundle."""

import io
import json
import os
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from are_design import build, decode, random_genome
from are_design.build import COLOURS
from are_design.robot_model import ModelError
from exports.bundle import export_bundle, foreign_entry
from exports.glb import Y_UP, check_glb, glb_bytes, linear_rgb, model_bounds, write_glb
from exports.raster import Triangles

SEEDS = [3, 7, 11]


def gltf_json(data: bytes) -> dict:
    """The JSON chunk of a GLB."""
    length = struct.unpack("<I", data[12:16])[0]
    return json.loads(data[20:20 + length])


@pytest.fixture(scope="module", params=SEEDS)
def bundle(request, tmp_path_factory):
    design = decode(random_genome(np.random.default_rng(request.param)))
    return export_bundle(design, tmp_path_factory.mktemp("glb") / "robot", formats=["bom"])


def test_every_bundle_holds_robot_glb_which_reads_back_as_the_robot(bundle):
    """Even a bundle of bom.csv alone: one mesh per visual solid, materials by part, the
    assembled robot's bounding box (glTF's +Y up is the robot's +z)."""
    model, path = bundle.model, bundle.directory / "robot.glb"
    assert "robot.glb" in bundle.files
    scene = trimesh.load(path, force="scene")
    visuals = {v.name: v for link in model.links for v in link.visuals}
    assert len(scene.graph.nodes_geometry) == len(visuals) == len(scene.geometry)
    materials = {}
    for node in scene.graph.nodes_geometry:
        mesh = scene.geometry[scene.graph[node][1]]
        materials[node] = mesh.visual.material.name
        assert len(mesh.faces) == len(visuals[node].mesh.faces)
    assert materials["chassis"] == "chassis" and materials["head"] == "head"
    organ_types = {organ.type for organ in model.organs}
    assert set(materials.values()) == {"chassis", "head"} | organ_types
    # the assembled robot: glTF (x, y, z) is the robot's (x, z, -y)
    low, high = scene.bounds
    corners = Triangles.of(model).corners.reshape(-1, 3)
    robot = np.stack([corners.min(axis=0), corners.max(axis=0)])
    assert np.allclose([low[0], -high[2], low[1]], robot[0], atol=1e-6)
    assert np.allclose([high[0], -low[2], high[1]], robot[1], atol=1e-6)
    assert np.allclose(model_bounds(model), robot)
    assert foreign_entry(bundle.directory) is None  # a bundle file, which overwrite may replace


def test_the_colours_are_the_toolkits_in_linear_light(bundle):
    """The previews' colours (COLOURS), exactly (not rounded to bytes), as glTF's linear
    baseColorFactor; each node names its link and part."""
    tree = gltf_json((bundle.directory / "robot.glb").read_bytes())
    assert tree["asset"]["version"] == "2.0"
    for material in tree["materials"]:
        rgba = COLOURS[material["name"]]
        pbr = material["pbrMetallicRoughness"]
        assert np.allclose(pbr["baseColorFactor"], [*linear_rgb(rgba[:3]), rgba[3]], atol=1e-6)
        assert pbr["metallicFactor"] == 0
    root = tree["nodes"][tree["scenes"][0]["nodes"][0]]
    assert root["name"] == bundle.model.name
    assert np.allclose(np.reshape(root["matrix"], (4, 4)).T, Y_UP)
    links = {link.name for link in bundle.model.links}
    for k in root["children"]:
        assert tree["nodes"][k]["extras"]["link"] in links


def test_linear_rgb_is_the_srgb_transfer_function():
    assert linear_rgb(np.array([0.0, 1.0]))[1] == pytest.approx(1.0)
    assert linear_rgb(0.5) == pytest.approx(0.21404, abs=1e-5)
    assert linear_rgb(0.04) == pytest.approx(0.04 / 12.92)


def test_the_same_design_is_the_same_bytes_in_another_process(tmp_path):
    """trimesh's GLB writer is deterministic here: the same bytes in a process with
    another hash seed (set and dict orders)."""
    model = build(decode(random_genome(np.random.default_rng(7))))
    data = write_glb(model, tmp_path / "robot.glb").read_bytes()
    assert data == glb_bytes(model)
    code = ("import sys, numpy as np; from are_design import build, decode, random_genome; "
            "from exports.glb import glb_bytes; sys.stdout.buffer.write(glb_bytes(build("
            "decode(random_genome(np.random.default_rng(7))))))")
    env = {**os.environ, "PYTHONHASHSEED": "12345",
           "PYTHONPATH": str(Path(__file__).parents[2])}
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, env=env,
                           check=True).stdout
    assert other == data


def test_a_file_that_is_not_the_robot_is_refused(tmp_path):
    model = build(decode(random_genome(np.random.default_rng(3))))
    other = build(decode(random_genome(np.random.default_rng(7))))
    path = tmp_path / "other.glb"
    path.write_bytes(glb_bytes(other))
    with pytest.raises(ModelError, match=r"other\.glb: holds the meshes"):
        check_glb(model, path)
    path.write_bytes(b"not a glb")
    with pytest.raises(ModelError, match="trimesh cannot read it"):
        check_glb(model, path)
    scene = trimesh.load(io.BytesIO(glb_bytes(model)), file_type="glb", force="scene")
    assert len(scene.geometry) == sum(len(link.visuals) for link in model.links)


def test_a_bundle_written_before_robot_glb_may_still_be_overwritten(tmp_path):
    design = decode(random_genome(np.random.default_rng(3)))
    target = tmp_path / "robot"
    export_bundle(design, target, formats=["bom"])
    (target / "robot.glb").unlink()
    assert foreign_entry(target) is None
    export_bundle(design, target, formats=["bom"], overwrite=True)
    assert (target / "robot.glb").is_file()
