"""``robot.glb``: the robot's visual meshes as binary glTF 2.0, assembled at rest.

Layout::

    scene
      <robot name>        root node: the robot frame turned to glTF's +Y up
        <visual name>     one node per visual solid: its mesh in its link frame, the
                          node's matrix the link's rest pose in the robot frame
                          (:meth:`RobotModel.link_poses`, as robot.usda and robot.xml)

glTF's axes are +Y up, metres: the root node maps the robot's (x, y, z) to glTF's
(x, z, -y) (:data:`Y_UP`), so that any glTF viewer stands the robot on its wheels.
Materials are by part: ``chassis``, ``head`` and one per organ type (``wheel``,
``limb``, ...), each a plain PBR material (not metallic) with the part's colour, the one
of the previews, robot.usda and robot.xml (:data:`are_design.build.COLOURS`), given in
linear light as glTF defines ``baseColorFactor`` (a viewer shows the same sRGB colour
as ``preview.png``). Each node's ``extras`` names its link and part. No normals are
written: glTF viewers shade flat, as the previews do.

Organs of one type have the same solids: their meshes share one buffer (trimesh writes
each distinct array once). The bytes depend only on the model: the same design gives
the same file.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from are_design.geometry import check_visual_names
from are_design.robot_model import ModelError, RobotModel, Visual
from exports.files import atomic_write

Y_UP = np.array([[1.0, 0.0, 0.0, 0.0],
                 [0.0, 0.0, 1.0, 0.0],
                 [0.0, -1.0, 0.0, 0.0],
                 [0.0, 0.0, 0.0, 1.0]])
"""The root node's matrix (4, 4): robot frame (+z up) to glTF's axes (+Y up)."""
GENERATOR = "ARE toolkit (exports.glb, written with trimesh)"
"""The file's ``asset.generator``."""
BOUNDS_TOLERANCE = 1e-6
"""How far (metres) the bounds read back may lie from the model's (float32 vertices)."""


def part_kind(visual: Visual) -> str:
    """The part a visual solid belongs to, which names its material: ``chassis``,
    ``head`` or the organ type (``wheel``, ``limb``, ``sensor``, ``castor``)."""
    return "chassis" if visual.name == "chassis" else visual.material


def linear_rgb(rgb: np.ndarray) -> np.ndarray:
    """sRGB colour components in [0, 1] (any shape) in linear light (glTF's colour
    factors), by the sRGB transfer function."""
    rgb = np.asarray(rgb, dtype=float)
    return np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)


def robot_scene(model: RobotModel) -> trimesh.Scene:
    """The robot at rest as a trimesh scene, laid out as the module says.

    Args:
        model: the robot.

    Returns:
        a scene with the root node ``model.name`` and one node per visual solid (named as
        the visual, mesh in metres in its link frame, transform the link's rest pose).

    Raises:
        ModelError: two visuals have the same name.
    """
    check_visual_names(model)
    scene = trimesh.Scene()
    scene.graph.update(frame_from=scene.graph.base_frame, frame_to=model.name, matrix=Y_UP)
    poses = model.link_poses()
    for link in model.links:
        for visual in link.visuals:
            mesh = trimesh.Trimesh(np.asarray(visual.mesh.vertices, dtype=float),
                                   np.asarray(visual.mesh.faces), process=False)
            mesh.visual = trimesh.visual.TextureVisuals(
                material=trimesh.visual.material.PBRMaterial(
                    name=part_kind(visual), baseColorFactor=np.asarray(visual.rgba),
                    metallicFactor=0.0, roughnessFactor=0.8))
            scene.add_geometry(mesh, geom_name=visual.name, node_name=visual.name,
                               parent_node_name=model.name, transform=poses[link.name])
    return scene


def glb_bytes(model: RobotModel) -> bytes:
    """The robot as a binary glTF file (what :func:`write_glb` writes).

    Args:
        model: the robot.

    Returns:
        the GLB bytes: the same for the same model.

    Raises:
        ModelError: two visuals have the same name.
    """
    colours, parts = {}, {}
    for link in model.links:
        for visual in link.visuals:
            colours[part_kind(visual)] = visual.rgba
            parts[visual.name] = {"link": link.name, "part": part_kind(visual)}

    def finish(tree: dict[str, Any]) -> None:
        """The exact colours (trimesh rounds them to bytes), the generator, each node's
        link and part."""
        tree["asset"] = {"version": "2.0", "generator": GENERATOR}
        for material in tree.get("materials", []):
            rgba = colours[material["name"]]
            factor = [*linear_rgb(np.asarray(rgba[:3])).round(6).tolist(), float(rgba[3])]
            material["pbrMetallicRoughness"]["baseColorFactor"] = factor
        for node in tree["nodes"]:
            if node.get("name") in parts:
                node["extras"] = parts[node["name"]]
        for mesh in tree.get("meshes", []):
            mesh.pop("extras", None)

    exported = robot_scene(model).export(file_type="glb", include_normals=False,
                                         tree_postprocessor=finish)
    return bytes(exported)


def write_glb(model: RobotModel, path: str | Path) -> Path:
    """Write ``robot.glb`` atomically and check it (:func:`check_glb`).

    Args:
        model: the robot.
        path: the ``.glb`` file to write.

    Returns:
        the written path.

    Raises:
        ModelError: two visuals have the same name, or the file read back does not
            describe the model.
    """
    path = Path(path)
    data = glb_bytes(model)
    return atomic_write(path, lambda temp: temp.write_bytes(data),
                        lambda temp: check_glb(model, temp, name=path.name))


def check_glb(model: RobotModel, path: str | Path, *, name: str | None = None) -> None:
    """Check that a GLB file holds ``model``'s visuals at rest: read back with trimesh,
    one mesh per visual solid with its part's material and the visual's number of
    triangles, and the assembled robot's bounding box (robot frame, metres) within
    :data:`BOUNDS_TOLERANCE` of the model's.

    Args:
        model: the robot.
        path: the GLB file.
        name: the file's name in messages (default: ``path``'s).

    Raises:
        ModelError: naming the file and the first difference.
    """
    name = name or Path(path).name
    try:
        scene = trimesh.load(io.BytesIO(Path(path).read_bytes()), file_type="glb",
                             force="scene", process=False)
    except Exception as exc:
        raise ModelError(f"{name}: trimesh cannot read it ({exc})") from None
    if not isinstance(scene, trimesh.Scene):
        raise ModelError(f"{name}: trimesh reads no scene from it")
    visuals = {v.name: v for link in model.links for v in link.visuals}
    nodes = {node: scene.graph[node][1] for node in scene.graph.nodes_geometry}
    if sorted(nodes) != sorted(visuals):
        raise ModelError(f"{name}: holds the meshes {sorted(nodes)}, the model the visuals "
                         f"{sorted(visuals)}")
    for node, geometry in nodes.items():
        mesh, visual = scene.geometry[geometry], visuals[node]
        material = getattr(mesh.visual, "material", None)
        if getattr(material, "name", None) != part_kind(visual):
            raise ModelError(f"{name}: mesh {node!r} has the material "
                             f"{getattr(material, 'name', None)!r}, expected "
                             f"{part_kind(visual)!r}")
        if len(mesh.faces) != len(visual.mesh.faces):
            raise ModelError(f"{name}: mesh {node!r} has {len(mesh.faces)} triangles, the "
                             f"model {len(visual.mesh.faces)}")
    back = scene.bounds @ np.linalg.inv(Y_UP[:3, :3]).T  # glTF axes -> robot frame
    back = np.sort(back, axis=0)
    want = model_bounds(model)
    if not np.allclose(back, want, rtol=0, atol=BOUNDS_TOLERANCE):
        raise ModelError(f"{name}: the robot's bounds are {back.tolist()}, the model's "
                         f"{want.tolist()} (m)")


def model_bounds(model: RobotModel) -> np.ndarray:
    """The bounding box of every visual solid at rest, robot frame, metres: (2, 3), the
    lower corner then the upper."""
    poses = model.link_poses()
    points = np.concatenate([
        visual.mesh.vertices @ poses[link.name][:3, :3].T + poses[link.name][:3, 3]
        for link in model.links for visual in link.visuals])
    return np.stack([points.min(axis=0), points.max(axis=0)])


__all__ = ["BOUNDS_TOLERANCE", "GENERATOR", "Y_UP", "check_glb", "glb_bytes", "linear_rgb",
           "model_bounds", "part_kind", "robot_scene", "write_glb"]
