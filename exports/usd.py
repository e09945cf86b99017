"""USD (``.usda``) with UsdGeom meshes and UsdPhysics bodies, joints and drives.

Layout (``R`` = the robot's name made a valid identifier)::

    /R                      Xform, the default prim
    /R/<link>               Xform at the link's rest pose in the robot frame:
                            RigidBodyAPI + MassAPI (ArticulationRootAPI on the base)
    /R/<link>/visuals/<v>   Mesh of a solid, in the link frame
    /R/<link>/collisions/c<k>  Cube / Cylinder / Sphere / Mesh (convexHull) + CollisionAPI,
                            purpose "guide" so renderers hide them
    /R/joints/<joint>       RevoluteJoint (+ angular DriveAPI) or FixedJoint

Units: metres (stage metersPerUnit 1, meshes in metres, no scale op), kilograms
(kilogramsPerUnit 1), up axis Z; angles in degrees as UsdPhysics wants (joint limits,
drive gains per degree). Rigid bodies are siblings (not nested), each placed in the robot
frame, as articulation importers expect. A revolute joint's frame has its X axis along
the joint axis. Drive gains are :func:`are_design.servos.actuator_gains` converted to
degrees: wheels a velocity drive (stiffness 0), limbs a position drive.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import ArrayLike
from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdPhysics, UsdValidation, Vt

from are_design.catalogue import Shape
from are_design.geometry import (
    check_visual_names,
    convex_hull,
    quaternion,
    rotation_between,
    shape_frame,
)
from are_design.robot_model import Collision, ConvexPiece, Joint, Link, ModelError, RobotModel
from are_design.servos import actuator_gains
from exports.files import atomic_write

VALIDATOR_KEYWORDS = ("UsdPhysicsValidators", "UsdCoreValidators")
"""Keywords of the ``pxr.UsdValidation`` validators run on the written stage."""
VALIDATORS = ("usdGeomValidators:StageMetadataChecker",)
"""Further validators run by name."""
_RAD = np.pi / 180  # radians per degree


def write_usd(model: RobotModel, path: str | Path) -> Path:
    """Write a robot as a ``.usda`` stage and check it.

    Args:
        model: the robot (validated here).
        path: the ``.usda`` file to write.

    Returns:
        the written path.

    Raises:
        ModelError: the model is invalid, two links or visuals have the same prim name,
            or the stage read back fails a check (any UsdValidation error, stage
            metadata, rigid bodies and masses, joints and their bodies).
    """
    model.validate()
    path = Path(path)

    def write(temp: Path) -> None:
        stage = Usd.Stage.CreateInMemory()
        _build(stage, model)
        stage.GetRootLayer().Export(str(temp))

    return atomic_write(path, write, lambda temp: check_usd(model, temp, name=path.name))


def prim_name(name: str) -> str:
    """The USD prim name used for a link, joint or visual called ``name``."""
    return Tf.MakeValidIdentifier(name)


def check_usd(model: RobotModel, path: str | Path, *, name: str | None = None) -> None:
    """Check a ``.usda`` file describes ``model``.

    Runs the UsdPhysics and core validators (:data:`VALIDATOR_KEYWORDS`,
    :data:`VALIDATORS`) and fails on any error, then checks the stage units, that every
    link is a rigid body with the model's mass (to float precision: UsdPhysics masses are
    32-bit floats), and that every joint exists with the right kind and both its bodies.

    Raises:
        ModelError: naming the file and the first problem found.
    """
    name = name or Path(path).name
    stage = Usd.Stage.Open(str(path))
    if stage is None:
        raise ModelError(f"{name}: USD cannot open it")
    errors = [e.GetErrorAsString() for e in _validation_context().Validate(stage)
              if e.GetType() == UsdValidation.ValidationErrorType.Error]
    if errors:
        raise ModelError(f"{name}: UsdValidation: {'; '.join(errors)}")
    if UsdGeom.GetStageMetersPerUnit(stage) != 1.0 or UsdGeom.GetStageUpAxis(stage) != "Z":
        raise ModelError(f"{name}: the stage must be in metres with Z up")
    root = stage.GetDefaultPrim().GetPath()
    for link in model.links:
        prim = stage.GetPrimAtPath(root.AppendChild(prim_name(link.name)))
        if not prim or not prim.HasAPI(UsdPhysics.RigidBodyAPI):
            raise ModelError(f"{name}: link {link.name!r} is not a rigid body")
        mass = UsdPhysics.MassAPI(prim).GetMassAttr().Get()
        if mass != np.float32(link.inertial.mass):
            raise ModelError(f"{name}: link {link.name!r} has mass {mass}, the model "
                             f"{link.inertial.mass} kg")
    for joint in model.joints:
        _check_joint(stage, root, joint, name)


def _check_joint(stage: Usd.Stage, root: Sdf.Path, joint: Joint, name: str) -> None:
    prim = stage.GetPrimAtPath(root.AppendChild("joints").AppendChild(prim_name(joint.name)))
    kind = UsdPhysics.FixedJoint if joint.kind == "fixed" else UsdPhysics.RevoluteJoint
    if not prim or not prim.IsA(kind):
        raise ModelError(f"{name}: joint {joint.name!r} is missing or not a {kind.__name__}")
    usd = UsdPhysics.Joint(prim)
    for rel, link in ((usd.GetBody0Rel(), joint.parent), (usd.GetBody1Rel(), joint.child)):
        targets = rel.GetTargets()
        want = root.AppendChild(prim_name(link))
        if targets != [want] or not stage.GetPrimAtPath(want).HasAPI(UsdPhysics.RigidBodyAPI):
            raise ModelError(f"{name}: joint {joint.name!r} body {rel.GetName()} is "
                             f"{targets}, expected the rigid body {want}")


def _validation_context() -> UsdValidation.ValidationContext:
    registry = UsdValidation.ValidationRegistry()
    names = {m.name for keyword in VALIDATOR_KEYWORDS
             for m in registry.GetValidatorMetadataForKeyword(keyword)} | set(VALIDATORS)
    return UsdValidation.ValidationContext(registry.GetOrLoadValidatorsByName(sorted(names)))


def _quat(rotation: np.ndarray) -> Gf.Quatf:
    return Gf.Quatf(*map(float, quaternion(rotation)))


def _vec(values: ArrayLike) -> Gf.Vec3f:
    return Gf.Vec3f(*np.asarray(values, dtype=float).tolist())


def _place(xformable: UsdGeom.Xformable, origin: np.ndarray, rotation: np.ndarray) -> None:
    xformable.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*map(float, origin)))
    xformable.AddOrientOp(UsdGeom.XformOp.PrecisionDouble).Set(
        Gf.Quatd(*map(float, quaternion(rotation))))


def _build(stage: Usd.Stage, model: RobotModel) -> None:
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdPhysics.SetStageKilogramsPerUnit(stage, 1.0)
    root = UsdGeom.Xform.Define(stage, Sdf.Path.absoluteRootPath.AppendChild(
        prim_name(model.name)))
    stage.SetDefaultPrim(root.GetPrim())
    check_visual_names(model)
    names = [prim_name(link.name) for link in model.links] + ["joints"]
    if len(set(names)) != len(names):
        raise ModelError(f"link names {names[:-1]} are not distinct USD prim names (nor "
                         "'joints')")
    poses = model.link_poses()
    for link in model.links:
        prim = _link_prim(stage, root.GetPath(), link, poses[link.name])
        if link is model.base:
            UsdPhysics.ArticulationRootAPI.Apply(prim)
    UsdGeom.Scope.Define(stage, root.GetPath().AppendChild("joints"))
    for joint in model.joints:
        _joint_prim(stage, root.GetPath(), model, joint)


def _link_prim(stage: Usd.Stage, root: Sdf.Path, link: Link, pose: np.ndarray) -> Usd.Prim:
    path = root.AppendChild(prim_name(link.name))
    xform = UsdGeom.Xform.Define(stage, path)
    _place(xform, pose[:3, 3], pose[:3, :3])
    prim = xform.GetPrim()
    UsdPhysics.RigidBodyAPI.Apply(prim)
    _mass(UsdPhysics.MassAPI.Apply(prim), link)
    UsdGeom.Scope.Define(stage, path.AppendChild("visuals"))
    for visual in link.visuals:
        mesh = _mesh(stage, path.AppendChild("visuals").AppendChild(prim_name(visual.name)),
                     visual.mesh)
        mesh.CreateDisplayColorAttr([Gf.Vec3f(*visual.rgba[:3])])
        mesh.CreateDisplayOpacityAttr([float(visual.rgba[3])])
    UsdGeom.Scope.Define(stage, path.AppendChild("collisions"))
    for k, collision in enumerate(link.collisions):
        where = f"link {link.name!r} collision {k}"
        geom = _collider(stage, path.AppendChild("collisions").AppendChild(f"c{k}"),
                         collision, where)
        geom.CreatePurposeAttr(UsdGeom.Tokens.guide)
        UsdPhysics.CollisionAPI.Apply(geom.GetPrim())
    return prim


def _mass(mass: UsdPhysics.MassAPI, link: Link) -> None:
    """Mass, centre of mass and the principal inertia (eigen-decomposition) of a link."""
    moments, axes = np.linalg.eigh(link.inertial.inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1
    mass.CreateMassAttr(float(link.inertial.mass))
    mass.CreateCenterOfMassAttr(_vec(link.inertial.com))
    mass.CreateDiagonalInertiaAttr(_vec(moments))
    mass.CreatePrincipalAxesAttr(_quat(axes))


def _mesh(stage: Usd.Stage, path: Sdf.Path, solid: trimesh.Trimesh) -> UsdGeom.Mesh:
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.asarray(solid.vertices, np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(solid.faces), 3,
                                                                  np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(
        np.asarray(solid.faces, np.int32).ravel()))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    mesh.CreateExtentAttr([_vec(solid.bounds[0]), _vec(solid.bounds[1])])
    return mesh


def _collider(stage: Usd.Stage, path: Sdf.Path, collision: Collision,
              where: str) -> UsdGeom.Gprim:
    if isinstance(collision, ConvexPiece):
        mesh = _mesh(stage, path, convex_hull(collision, where))
        UsdPhysics.MeshCollisionAPI.Apply(mesh.GetPrim()).CreateApproximationAttr(
            UsdPhysics.Tokens.convexHull)
        return mesh
    geom = _primitive(stage, path, collision)
    _place(geom, *shape_frame(collision))
    if collision.kind == "box":
        geom.AddScaleOp().Set(_vec(collision.size))
    geom.CreateExtentAttr(UsdGeom.Boundable.ComputeExtentFromPlugins(geom,
                                                                    Usd.TimeCode.Default()))
    return geom


def _primitive(stage: Usd.Stage, path: Sdf.Path, shape: Shape) -> UsdGeom.Gprim:
    if shape.kind == "box":
        cube = UsdGeom.Cube.Define(stage, path)
        cube.CreateSizeAttr(1.0)
        return cube
    if shape.kind == "cylinder":
        cylinder = UsdGeom.Cylinder.Define(stage, path)
        cylinder.CreateRadiusAttr(float(shape.radius))
        cylinder.CreateHeightAttr(float(shape.length))
        cylinder.CreateAxisAttr(UsdGeom.Tokens.z)
        return cylinder
    sphere = UsdGeom.Sphere.Define(stage, path)
    sphere.CreateRadiusAttr(float(shape.radius))
    return sphere


def _joint_prim(stage: Usd.Stage, root: Sdf.Path, model: RobotModel, joint: Joint) -> None:
    path = root.AppendChild("joints").AppendChild(prim_name(joint.name))
    # the joint frame's X axis is the joint axis (child frame); fixed joints keep the child's
    frame = np.eye(3) if joint.kind == "fixed" else rotation_between(np.eye(3)[0], joint.axis)
    usd = (UsdPhysics.FixedJoint if joint.kind == "fixed" else UsdPhysics.RevoluteJoint).Define(
        stage, path)
    usd.CreateBody0Rel().SetTargets([root.AppendChild(prim_name(joint.parent))])
    usd.CreateBody1Rel().SetTargets([root.AppendChild(prim_name(joint.child))])
    usd.CreateLocalPos0Attr(_vec(joint.origin))
    usd.CreateLocalRot0Attr(_quat(joint.rotation @ frame))
    usd.CreateLocalPos1Attr(Gf.Vec3f(0.0))
    usd.CreateLocalRot1Attr(_quat(frame))
    if joint.kind == "fixed":
        return
    usd.CreateAxisAttr(UsdPhysics.Tokens.x)
    if joint.kind == "revolute":
        lower, upper = joint.limits
        usd.CreateLowerLimitAttr(float(np.degrees(lower)))
        usd.CreateUpperLimitAttr(float(np.degrees(upper)))
    kp, kv = actuator_gains(model, joint)
    drive = UsdPhysics.DriveAPI.Apply(usd.GetPrim(), UsdPhysics.Tokens.angular)
    drive.CreateTypeAttr(UsdPhysics.Tokens.force)
    drive.CreateMaxForceAttr(float(joint.effort))
    drive.CreateStiffnessAttr(float(kp * _RAD))
    drive.CreateDampingAttr(float(kv * _RAD))
    if joint.kind == "continuous":
        drive.CreateTargetVelocityAttr(0.0)
    else:
        drive.CreateTargetPositionAttr(0.0)
