"""The MuJoCo model of a ``RobotModel``, built with ``mujoco.MjSpec`` (never from text).

Both the MJCF export and the simulator use :func:`robot_mjspec`, so the robot that is
evaluated is the robot that is exported. What the MJCF shares with the URDF and USD
writers, and needs no MuJoCo, is elsewhere: primitive frames, rotations, quaternions,
convex hulls, mesh units and asset names in :mod:`are_design.geometry`, the servo gains
in :mod:`are_design.servos`. Importing this module does not choose MuJoCo's OpenGL
backend (:mod:`are_design.offscreen` does).

Conventions of the built model (units SI):

* one body per link, named as the link; the base body carries a free joint called
  ``<base>_free`` and sits at the world origin (floor at z = 0);
* collision geoms (group 3, which MuJoCo's viewer and renderer hide by default) are the
  link's primitives and convex pieces, named ``<link>_collision_<k>``; visual geoms
  (group 2, ``contype = conaffinity = 0``) are the link's solids, named
  ``<link>_<visual>``, using mesh assets named as the visual: MuJoCo Menagerie's
  convention, so that every picture shows the printed parts only;
* masses and inertias are taken as given (``inertiafromgeom`` false), with the full
  inertia about the centre of mass;
* one hinge per moving joint; one actuator per organ joint, named as the joint (wheels:
  velocity servo, limbs: position servo, gains from
  :func:`are_design.servos.actuator_gains`); sensors ``<joint>_pos`` / ``<joint>_vel``
  for every moving joint and a rangefinder ``<link>_range`` (site of the same name, +z
  along the sensing direction) per sensor organ;
* integrator ``implicitfast`` and the toolkit's physics step
  (:data:`are_design.physics.TIMESTEP`; the simulator may pass another); the servo gains
  are stable with an implicit integrator at that step.
"""

from __future__ import annotations

import ctypes
import logging
from collections.abc import Mapping
from functools import cache
from pathlib import Path

import mujoco
import numpy as np

from are_design.geometry import (
    MESH_SCALE,
    check_visual_names,
    convex_hull,
    convex_mesh_name,
    quaternion,
    rotation_between,
    shape_frame,
)
from are_design.physics import TIMESTEP, control_substeps
from are_design.robot_model import (
    Collision,
    ConvexPiece,
    Joint,
    Link,
    ModelError,
    RobotModel,
    SensorSite,
)
from are_design.servos import actuator_gains

VISUAL_GROUP = 2
"""MuJoCo geom group of the visual (printed) meshes (Menagerie's)."""
COLLISION_GROUP = 3
"""MuJoCo geom group of the collision geoms (Menagerie's; hidden in pictures by default)."""

XML_PRECISION = 17
"""Significant digits of the numbers in written XML (round-trips a double)."""
MUJOCO_XML_PRECISION = 6
"""Significant digits of MuJoCo's own XML writer (``spec.to_xml()``): what
:func:`spec_to_xml` falls back to where the precision hook is missing."""
PRECISION_HOOK = ("_mjPRIVATE__get_xml_precision", "_mjPRIVATE__set_xml_precision")
"""MuJoCo's private (get, set) functions of the XML writer's precision (a test hook of
its C library); tests/are_design/test_mjspec.py pins that they exist and work."""

_log = logging.getLogger(__name__)

_E = np.eye(3)


def robot_mjspec(model: RobotModel, *, mesh_files: Mapping[str, str] | None = None,
                 timestep: float = TIMESTEP) -> mujoco.MjSpec:
    """Build the MuJoCo spec of a robot.

    Args:
        model: the robot (validated here).
        mesh_files: visual name -> mesh file (millimetres; a path relative to the XML the
            spec will be saved as, or absolute). None embeds the visual meshes' vertices
            and faces in the spec instead.
        timestep: the physics step, s (checked by
            :func:`are_design.physics.control_substeps`).

    Returns:
        an uncompiled ``mujoco.MjSpec`` (see the module docstring for its conventions).

    Raises:
        ModelError: the model is invalid, two visuals share a name, a visual has no entry
            in ``mesh_files``, or a convex piece is degenerate.
        ValueError: a step that does not divide the control period.
    """
    control_substeps(timestep)
    model.validate()
    spec = mujoco.MjSpec()
    spec.modelname = model.name
    spec.compiler.degree = False  # MjSpec's default is degrees; everything here is radians
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.balanceinertia = False
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.timestep = timestep
    _add_meshes(spec, model, mesh_files)
    base = spec.worldbody.add_body(name=model.base.name)
    base.add_freejoint(name=f"{model.base.name}_free")
    bodies = {model.base.name: base}
    for joint in model.joints:
        body = bodies[joint.parent].add_body(name=joint.child, pos=joint.origin,
                                             quat=quaternion(joint.rotation))
        bodies[joint.child] = body
        if joint.kind != "fixed":
            _add_hinge(spec, body, joint)
    for link in model.links:
        _fill_body(bodies[link.name], link)
    _add_actuators(spec, model)
    for organ in model.organs:
        if organ.sensor is not None:
            _add_rangefinder(spec, bodies[organ.sensor.link], organ.sensor)
    return spec


def _add_meshes(spec: mujoco.MjSpec, model: RobotModel,
                mesh_files: Mapping[str, str] | None) -> None:
    check_visual_names(model)
    for link in model.links:
        for visual in link.visuals:
            if mesh_files is None:
                spec.add_mesh(name=visual.name, uservert=visual.mesh.vertices.ravel(),
                              userface=visual.mesh.faces.ravel())
            elif visual.name not in mesh_files:
                raise ModelError(f"link {link.name!r}: no mesh file given for visual "
                                 f"{visual.name!r}")
            else:
                spec.add_mesh(name=visual.name, file=str(mesh_files[visual.name]),
                              scale=[MESH_SCALE] * 3)
        for k, piece in enumerate(link.collisions):
            if isinstance(piece, ConvexPiece):
                hull = convex_hull(piece, f"link {link.name!r} collision {k}")
                spec.add_mesh(name=convex_mesh_name(link.name, k), uservert=hull.vertices.ravel())


def _fill_body(body: mujoco.MjsBody, link: Link) -> None:
    inertial = link.inertial
    i = inertial.inertia
    body.mass = inertial.mass
    body.ipos = inertial.com
    body.fullinertia = [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]
    body.explicitinertial = True
    for k, collision in enumerate(link.collisions):
        _add_collision(body, f"{link.name}_collision_{k}", collision,
                       convex_mesh_name(link.name, k))
    for visual in link.visuals:
        body.add_geom(name=f"{link.name}_{visual.name}", type=mujoco.mjtGeom.mjGEOM_MESH,
                      meshname=visual.name, contype=0, conaffinity=0, group=VISUAL_GROUP,
                      rgba=visual.rgba)


_GEOM = {"box": mujoco.mjtGeom.mjGEOM_BOX, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
         "sphere": mujoco.mjtGeom.mjGEOM_SPHERE}


def _add_collision(body: mujoco.MjsBody, name: str, collision: Collision,
                   meshname: str) -> None:
    if isinstance(collision, ConvexPiece):
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=meshname,
                      group=COLLISION_GROUP)
        return
    centre, rotation = shape_frame(collision)
    if collision.kind == "box":
        size = np.asarray(collision.size) / 2
    elif collision.kind == "cylinder":
        size = np.array([collision.radius, collision.length / 2, 0.0])
    else:
        size = np.array([collision.radius, 0.0, 0.0])
    geom = body.add_geom(name=name, type=_GEOM[collision.kind], size=size, pos=centre,
                         quat=quaternion(rotation), group=COLLISION_GROUP)
    if collision.friction is not None:
        geom.friction = [collision.friction, *geom.friction[1:]]
        geom.priority = 1  # else MuJoCo takes the larger of the two geoms' friction


def _add_hinge(spec: mujoco.MjSpec, body: mujoco.MjsBody, joint: Joint) -> None:
    hinge = body.add_joint(name=joint.name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=joint.axis,
                           damping=joint.damping, armature=joint.armature)
    if joint.kind == "revolute":
        hinge.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        hinge.range = [joint.lower, joint.upper]
    else:
        hinge.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    for suffix, kind in (("pos", mujoco.mjtSensor.mjSENS_JOINTPOS),
                         ("vel", mujoco.mjtSensor.mjSENS_JOINTVEL)):
        spec.add_sensor(name=f"{joint.name}_{suffix}", type=kind,
                        objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=joint.name)


def _add_actuators(spec: mujoco.MjSpec, model: RobotModel) -> None:
    joints = {joint.name: joint for joint in model.joints}
    for organ in model.organs:
        for name in organ.joints:
            joint = joints.get(name)
            if joint is None or joint.kind == "fixed":
                raise ModelError(f"organ {organ.index} ({organ.type}): joint {name!r} is "
                                 "not a moving joint of the model")
            kp, kv = actuator_gains(model, joint)
            actuator = spec.add_actuator(name=name, target=name,
                                         trntype=mujoco.mjtTrn.mjTRN_JOINT)
            if joint.kind == "continuous":
                actuator.set_to_velocity(kv=kv)
                actuator.ctrlrange = [-joint.velocity, joint.velocity]
            else:
                actuator.set_to_position(kp=kp, kv=kv)
                actuator.ctrlrange = [joint.lower, joint.upper]
            actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            actuator.forcerange = [-joint.effort, joint.effort]


def _add_rangefinder(spec: mujoco.MjSpec, body: mujoco.MjsBody, sensor: SensorSite) -> None:
    name = f"{sensor.link}_range"
    body.add_site(name=name, pos=sensor.position,
                  quat=quaternion(rotation_between(_E[2], sensor.direction)))
    spec.add_sensor(name=name, type=mujoco.mjtSensor.mjSENS_RANGEFINDER,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=name, cutoff=sensor.range,
                    intprm=[1 << int(mujoco.mjtRayDataField.mjRAYDATA_DIST), 0, 0])


def spec_to_xml(spec: mujoco.MjSpec) -> str:
    """``spec.to_xml()`` with every number at full precision where MuJoCo allows it.

    MuJoCo's XML writer prints :data:`MUJOCO_XML_PRECISION` significant digits, which
    would move masses by up to 1e-7 kg; this raises its precision to
    :data:`XML_PRECISION` while saving (MuJoCo's private test hook
    :data:`PRECISION_HOOK`, thread-local). Where a MuJoCo release lacks the hook, the
    public ``spec.to_xml()`` is used as it is and a warning says the numbers are rounded
    (:func:`full_precision` tells which).

    Args:
        spec: the model to save.

    Returns:
        the MJCF text.
    """
    hook = _precision_hook()
    if hook is None:
        _log.warning("this MuJoCo (%s) lacks %s: the XML is written with its %d significant "
                     "digits, so masses and inertias are rounded", mujoco.__version__,
                     PRECISION_HOOK[1], MUJOCO_XML_PRECISION)
        return spec.to_xml()
    get, set_ = hook
    before = get()
    set_(XML_PRECISION)
    try:
        return spec.to_xml()
    finally:
        set_(before)


def full_precision() -> bool:
    """Whether :func:`spec_to_xml` writes every number at full precision (the hook is
    there) or falls back to MuJoCo's :data:`MUJOCO_XML_PRECISION` digits."""
    return _precision_hook() is not None


@cache
def _precision_hook() -> tuple | None:
    """MuJoCo's (get, set) XML precision functions, or None where this build lacks them."""
    folder = Path(mujoco.__file__).parent
    library = next((p for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco*.dll")
                    for p in sorted(folder.glob(pattern))), None)
    if library is None:
        return None
    lib = ctypes.CDLL(str(library))
    try:
        get, set_ = (getattr(lib, name) for name in PRECISION_HOOK)
    except AttributeError:
        return None
    get.restype, set_.argtypes = ctypes.c_int, [ctypes.c_int]
    return (get, set_) if 1 <= get() <= XML_PRECISION else None


def lowest_point(model: mujoco.MjModel, *, geoms: np.ndarray | None = None) -> float:
    """The lowest z (m) of the collision geoms (all, or those where ``geoms`` is True) of a
    model in its initial pose.

    Each geom's local bounding box is rotated into the world: for rotation R, local box
    centre c and half sizes h, the lowest point is ``z + (R c)_z - sum_j |R_zj| h_j``.
    """
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rot = data.geom_xmat.reshape(-1, 3, 3)
    centre = data.geom_xpos[:, 2] + np.einsum("nj,nj->n", rot[:, 2, :], model.geom_aabb[:, :3])
    lows = centre - np.einsum("nj,nj->n", np.abs(rot[:, 2, :]), model.geom_aabb[:, 3:])
    collide = (model.geom_contype | model.geom_conaffinity) > 0
    if geoms is not None:
        collide &= geoms
    return float(lows[collide].min())
