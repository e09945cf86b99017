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

The layer is authored with Sdf directly, each attribute with the value type and
variability its schema defines (:func:`_prim`); the stage API is used to read it back.
"""

from __future__ import annotations

import errno
import functools
import re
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
        OSError: the file cannot be written (a full disk), naming ``path``.
    """
    model.validate()
    path = Path(path)

    def write(temp: Path) -> None:
        layer = Sdf.Layer.CreateAnonymous(".usda")
        with Sdf.ChangeBlock():  # one change notice for the whole robot
            _build(layer, model)
        try:
            layer.Export(str(temp))
        except Tf.ErrorException as exc:  # a full disk among others: an OSError, one line
            reasons = _USD_REASON.findall(str(exc))
            raise OSError(errno.EIO, reasons[0] if reasons else "USD could not write it",
                          str(path)) from None

    return atomic_write(path, write, lambda temp: check_usd(model, temp, name=path.name))


_USD_REASON = re.compile(r" : '(?:Error occurred writing file: )?(.*)'$", re.MULTILINE)
"""The reason in each of the lines of USD's error when it cannot write a layer (``File too
large``, ``No space left on device``)."""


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


_SCHEMAS = Usd.SchemaRegistry()
_XFORM_OPS = {"translate": Sdf.ValueTypeNames.Double3, "orient": Sdf.ValueTypeNames.Quatd,
              "scale": Sdf.ValueTypeNames.Float3}
"""The value type of each transform op written (what ``UsdGeom.Xformable`` would add)."""


def _quat(rotation: np.ndarray) -> Gf.Quatf:
    return Gf.Quatf(*map(float, quaternion(rotation)))


def _vec(values: ArrayLike) -> Gf.Vec3f:
    return Gf.Vec3f(*np.asarray(values, dtype=float).tolist())


@functools.cache
def _definition(type_name: str, api_schemas: tuple[str, ...]) -> Usd.PrimDefinition:
    """The schema definition of a prim type with API schemas applied: its attributes'
    value types and variability."""
    if not api_schemas:
        return _SCHEMAS.FindConcretePrimDefinition(type_name)
    return _SCHEMAS.BuildComposedPrimDefinition(type_name, list(api_schemas))


def _prim(parent: Sdf.PrimSpec, name: str, type_name: str, attributes: dict[str, object],
          *, api_schemas: tuple[str, ...] = ()) -> Sdf.PrimSpec:
    """Define a prim in the layer with schema attributes (their value types and
    variability from the schema, as ``UsdGeom`` / ``UsdPhysics`` would author them).

    Authoring the layer directly costs less than half of what the stage API does (which
    recomposes after every call), and writes the same text.

    Raises:
        ModelError: an attribute that the prim's schemas do not define.
    """
    spec = Sdf.PrimSpec(parent, name, Sdf.SpecifierDef, type_name)
    if api_schemas:
        spec.SetInfo("apiSchemas", Sdf.TokenListOp.Create(prependedItems=list(api_schemas)))
    definition = _definition(type_name, api_schemas)
    for key, value in attributes.items():
        schema = definition.GetAttributeDefinition(key)
        if not schema:
            raise ModelError(f"USD: {type_name} {list(api_schemas)} has no attribute {key!r}")
        Sdf.AttributeSpec(spec, key, schema.GetTypeName(), schema.GetVariability()).default = value
    return spec


def _place(spec: Sdf.PrimSpec, origin: np.ndarray, rotation: np.ndarray,
           scale: ArrayLike | None = None) -> None:
    """Translate, orient (and scale) transform ops, in that order."""
    values = {"translate": Gf.Vec3d(*map(float, origin)),
              "orient": Gf.Quatd(*map(float, quaternion(rotation)))}
    if scale is not None:
        values["scale"] = _vec(scale)
    for op, value in values.items():
        Sdf.AttributeSpec(spec, f"xformOp:{op}", _XFORM_OPS[op]).default = value
    Sdf.AttributeSpec(spec, "xformOpOrder", Sdf.ValueTypeNames.TokenArray,
                      Sdf.VariabilityUniform).default = [f"xformOp:{op}" for op in values]


def _build(layer: Sdf.Layer, model: RobotModel) -> None:
    check_visual_names(model)
    names = [prim_name(link.name) for link in model.links] + ["joints"]
    if len(set(names)) != len(names):
        raise ModelError(f"link names {names[:-1]} are not distinct USD prim names (nor "
                         "'joints')")
    for key, value in (("metersPerUnit", 1.0), ("upAxis", UsdGeom.Tokens.z),
                       ("kilogramsPerUnit", 1.0)):
        layer.pseudoRoot.SetInfo(key, value)
    root = _prim(layer.pseudoRoot, prim_name(model.name), "Xform", {})
    layer.defaultPrim = root.name
    poses = model.link_poses()
    for link in model.links:
        _link_prim(root, link, poses[link.name], articulation_root=link is model.base)
    joints = _prim(root, "joints", "Scope", {})
    for joint in model.joints:
        _joint_prim(joints, model, joint)


def _link_prim(root: Sdf.PrimSpec, link: Link, pose: np.ndarray, *,
               articulation_root: bool) -> None:
    apis = ("PhysicsRigidBodyAPI", "PhysicsMassAPI") + (
        ("PhysicsArticulationRootAPI",) if articulation_root else ())
    prim = _prim(root, prim_name(link.name), "Xform", _mass(link), api_schemas=apis)
    _place(prim, pose[:3, 3], pose[:3, :3])
    visuals = _prim(prim, "visuals", "Scope", {})
    for visual in link.visuals:
        _prim(visuals, prim_name(visual.name), "Mesh", {
            **_mesh(visual.mesh), "primvars:displayColor": [Gf.Vec3f(*visual.rgba[:3])],
            "primvars:displayOpacity": [float(visual.rgba[3])]})
    collisions = _prim(prim, "collisions", "Scope", {})
    for k, collision in enumerate(link.collisions):
        _collider(collisions, f"c{k}", collision, f"link {link.name!r} collision {k}")


def _mass(link: Link) -> dict[str, object]:
    """Mass, centre of mass and the principal inertia (eigen-decomposition) of a link."""
    moments, axes = np.linalg.eigh(link.inertial.inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1
    return {"physics:mass": float(link.inertial.mass),
            "physics:centerOfMass": _vec(link.inertial.com),
            "physics:diagonalInertia": _vec(moments), "physics:principalAxes": _quat(axes)}


def _mesh(solid: trimesh.Trimesh) -> dict[str, object]:
    """A triangle mesh's attributes, in its units."""
    return {"points": Vt.Vec3fArray.FromNumpy(np.asarray(solid.vertices, np.float32)),
            "faceVertexCounts": Vt.IntArray.FromNumpy(np.full(len(solid.faces), 3, np.int32)),
            "faceVertexIndices": Vt.IntArray.FromNumpy(np.asarray(solid.faces,
                                                                  np.int32).ravel()),
            "subdivisionScheme": UsdGeom.Tokens.none,
            "extent": [_vec(solid.bounds[0]), _vec(solid.bounds[1])]}


def _collider(parent: Sdf.PrimSpec, name: str, collision: Collision, where: str) -> None:
    """A collision shape, hidden from renderers (purpose "guide")."""
    guide = {"purpose": UsdGeom.Tokens.guide}
    if isinstance(collision, ConvexPiece):
        _prim(parent, name, "Mesh", {**_mesh(convex_hull(collision, where)), **guide,
                                     "physics:approximation": UsdPhysics.Tokens.convexHull},
              api_schemas=("PhysicsMeshCollisionAPI", "PhysicsCollisionAPI"))
        return
    type_name, attributes, half = _primitive(collision)
    geom = _prim(parent, name, type_name, {**attributes, **guide,
                                           "extent": [_vec(-half), _vec(half)]},
                 api_schemas=("PhysicsCollisionAPI",))
    _place(geom, *shape_frame(collision), collision.size if collision.kind == "box" else None)


def _primitive(shape: Shape) -> tuple[str, dict[str, object], np.ndarray]:
    """A shape's USD prim type, attributes and half extent (3,) before scaling: a box is a
    unit cube scaled to its size, a cylinder's axis is Z."""
    if shape.kind == "box":
        return "Cube", {"size": 1.0}, np.full(3, 0.5)
    radius = float(shape.radius)
    if shape.kind == "cylinder":
        return ("Cylinder", {"radius": radius, "height": float(shape.length),
                             "axis": UsdGeom.Tokens.z},
                np.array([radius, radius, shape.length / 2]))
    return "Sphere", {"radius": radius}, np.full(3, radius)


def _joint_prim(parent: Sdf.PrimSpec, model: RobotModel, joint: Joint) -> None:
    root = parent.nameParent.path
    # the joint frame's X axis is the joint axis (child frame); fixed joints keep the child's
    frame = np.eye(3) if joint.kind == "fixed" else rotation_between(np.eye(3)[0], joint.axis)
    attributes: dict[str, object] = {
        "physics:localPos0": _vec(joint.origin), "physics:localRot0": _quat(joint.rotation @ frame),
        "physics:localPos1": Gf.Vec3f(0.0), "physics:localRot1": _quat(frame)}
    if joint.kind == "fixed":
        usd = _prim(parent, prim_name(joint.name), "PhysicsFixedJoint", attributes)
    else:
        attributes["physics:axis"] = UsdPhysics.Tokens.x
        if joint.kind == "revolute":
            lower, upper = joint.limits
            attributes["physics:lowerLimit"] = float(np.degrees(lower))
            attributes["physics:upperLimit"] = float(np.degrees(upper))
        kp, kv = actuator_gains(model, joint)
        drive = "drive:angular:physics:"
        attributes |= {f"{drive}type": UsdPhysics.Tokens.force,
                       f"{drive}maxForce": float(joint.effort),
                       f"{drive}stiffness": float(kp * _RAD), f"{drive}damping": float(kv * _RAD),
                       f"{drive}targetVelocity" if joint.kind == "continuous"
                       else f"{drive}targetPosition": 0.0}
        usd = _prim(parent, prim_name(joint.name), "PhysicsRevoluteJoint", attributes,
                    api_schemas=("PhysicsDriveAPI:angular",))
    for rel, link in (("physics:body0", joint.parent), ("physics:body1", joint.child)):
        Sdf.RelationshipSpec(usd, rel, custom=False).targetPathList.explicitItems = [
            root.AppendChild(prim_name(link))]
