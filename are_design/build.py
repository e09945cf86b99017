"""``build``: Design -> RobotModel (the physical truth every export and simulation uses)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import trimesh

from are_design.catalogue import Catalogue, Shape
from are_design.chassis import CollisionBox, chassis_solid
from are_design.design import Design
from are_design.parts import link_solid
from are_design.print_profiles import Material, PrintSettings, load_profiles
from are_design.robot_model import (
    ConvexPiece,
    Inertial,
    Joint,
    Link,
    OrganModel,
    RobotModel,
    SensorSite,
    Visual,
)

COLOURS = {
    "chassis": (0.93, 0.55, 0.18, 1.0),
    "head": (0.35, 0.35, 0.38, 1.0),
    "wheel": (0.12, 0.12, 0.12, 1.0),
    "limb": (0.20, 0.40, 0.80, 1.0),
    "sensor": (0.20, 0.65, 0.30, 1.0),
    "castor": (0.60, 0.60, 0.62, 1.0),
}
BASE = "base"


def build(design: Design, *, catalogue: Catalogue | None = None, material: str | None = None,
          name: str = "are_robot") -> RobotModel:
    """The robot of a design: printed chassis + head as the base, a link chain per organ.

    Args:
        design: a decoded design.
        catalogue: the component catalogue the design was decoded with (default: shipped).
        material: a material of the profiles (default PLA) for the printed chassis.
        name: the robot's name in exported files.

    Returns:
        a validated RobotModel.
    """
    catalogue = catalogue or Catalogue.default()
    profiles = load_profiles()
    mat = profiles.material(material)
    links = [_base_link(design, catalogue, mat, profiles.print)]
    joints: list[Joint] = []
    organs: list[OrganModel] = []
    for k, organ in enumerate(design.organs):
        component = catalogue.components[organ.type]
        names, moving = [], []
        parent, parent_origin = BASE, np.zeros(3)
        for part in component.links:
            link_name = f"{organ.type}{k}_{part.name}"
            origin = np.zeros(3) if part.joint is None else np.array(part.joint.origin)
            mesh = link_solid(part.shapes, origin)
            links.append(Link(
                link_name,
                (Visual(link_name, mesh, organ.type, False, COLOURS[organ.type]),),
                tuple(replace(s, centre=tuple(np.array(s.centre) - origin)) for s in part.shapes),
                Inertial.of_solid(mesh, part.mass)))
            if part.joint is None:
                joints.append(Joint(f"{link_name}_fix", "fixed", BASE, link_name,
                                    np.array(organ.position), np.array(organ.rotation)))
            else:
                spec = part.joint
                joints.append(Joint(
                    f"{link_name}_joint", spec.kind, parent, link_name, origin - parent_origin,
                    np.eye(3), np.array(spec.axis), spec.lower, spec.upper, spec.effort,
                    spec.velocity, spec.damping, spec.armature))
                moving.append(f"{link_name}_joint")
            names.append(link_name)
            parent, parent_origin = link_name, origin
        sensor = None
        if component.sensor is not None:
            site = component.sensor
            sensor = SensorSite(names[0], np.array(site.origin), np.array([0.0, 0.0, 1.0]),
                                site.range, site.cone_angle, site.ir_radius)
        organs.append(OrganModel(k, organ.type, tuple(names), tuple(moving), sensor))
    model = RobotModel(name, tuple(links), tuple(joints), tuple(organs), mat.name,
                       design.voxel_size)
    model.validate()
    return model


def _base_link(design: Design, catalogue: Catalogue, material: Material,
               settings: PrintSettings) -> Link:
    """The base: the printed chassis (weighing what ``settings`` lay of ``material``, spread
    evenly over the solid) and the head."""
    mounts = [(np.array(o.position), np.array(o.rotation)) for o in design.organs]
    chassis = chassis_solid(design.voxels, design.voxel_size, mounts)
    head_lo, head_hi = catalogue.head_box(design.voxel_size)
    head_centre, head_size = (head_lo + head_hi) / 2, head_hi - head_lo
    head_mesh = trimesh.creation.box(extents=head_size)
    head_mesh.apply_translation(head_centre)
    collisions: list = [Shape("box", tuple(head_centre), tuple(head_size))]
    for piece in chassis.collision:
        if isinstance(piece, CollisionBox):
            collisions.append(Shape("box", tuple(piece.centre), tuple(piece.size)))
        else:
            collisions.append(ConvexPiece(np.asarray(piece.vertices)))
    inertial = Inertial.combine([
        Inertial.of_solid(chassis.mesh, settings.mass(chassis.mesh, material)),
        Inertial.of_solid(head_mesh, catalogue.head_mass),
    ])
    visuals = (Visual("chassis", chassis.mesh, material.name, True, COLOURS["chassis"]),
               Visual("head", head_mesh, "head", False, COLOURS["head"]))
    return Link(BASE, visuals, tuple(collisions), inertial)
