"""The STL, URDF, USD and MJCF writers: each validates what it writes, refuses broken
models loudly, and the three robot descriptions agree with each other."""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest
import trimesh
import yourdfpy
from hypothesis import given
from hypothesis import strategies as st
from pxr import Gf, Usd, UsdGeom, UsdPhysics
from scipy.spatial.transform import Rotation

from are_design.catalogue import Shape, mount_rotation
from are_design.mjspec import robot_mjspec
from are_design.robot_model import (
    ConvexPiece,
    Inertial,
    Joint,
    Link,
    ModelError,
    OrganModel,
    RobotModel,
    SensorSite,
    Visual,
)
from exports import load_urdf_mujoco, write_mjcf, write_stl, write_stls, write_urdf, write_usd
from exports.mjcf import check_mjcf
from exports.stl import check_solids, check_stl, stl_bytes, unique_rows
from exports.urdf import check_urdf, rpy
from exports.usd import check_usd

HALF_PI = np.pi / 2
MESHES = "parts/{}.stl"


def _box(size: tuple[float, float, float], centre: tuple[float, float, float]) -> Shape:
    return Shape("box", centre, size=size)


def _solid(shape: Shape) -> trimesh.Trimesh:
    """The closed mesh of a primitive, in its link frame."""
    if shape.kind == "box":
        mesh = trimesh.creation.box(extents=shape.size)
    elif shape.kind == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=shape.radius)
    else:
        mesh = trimesh.creation.cylinder(radius=shape.radius, height=shape.length)
    mesh.apply_translation(shape.centre)
    return mesh


def _link(name: str, parts: list[tuple[str, Shape, float]],
          extra: tuple = ()) -> Link:
    """A link whose visuals are the solids of ``parts`` (name, shape, mass), which are
    also its collision primitives, plus ``extra`` collisions."""
    visuals = tuple(Visual(stem, _solid(shape), "PLA", True, (0.8, 0.5, 0.2, 1.0))
                    for stem, shape, _ in parts)
    inertial = Inertial.combine([Inertial.of_solid(v.mesh, mass)
                                 for v, (_, _, mass) in zip(visuals, parts, strict=True)])
    return Link(name, visuals, tuple(shape for _, shape, _ in parts) + tuple(extra), inertial)


def _mount(name: str, normal: tuple[int, int], origin: tuple[float, float, float]) -> Joint:
    return Joint(name, "fixed", "base", name, np.array(origin), mount_rotation(normal))


def _hinge(name: str, parent: str, kind: str, origin: tuple[float, float, float],
           axis: tuple[float, float, float], **limits: float) -> Joint:
    limb = kind == "revolute"  # else a wheel; the catalogue's motors
    return Joint(name, kind, parent, name, np.array(origin), np.eye(3), np.array(axis),
                 effort=0.742 if limb else 0.183, velocity=np.pi if limb else 6.0,
                 damping=0.05 if limb else 0.001, armature=0.001 if limb else 1e-4, **limits)


def make_robot() -> RobotModel:
    """A hand-made robot: chassis + head, one wheel, one two-joint limb, one sensor."""
    wedge = ConvexPiece(np.array([[0.04, -0.05, 0.05], [0.06, -0.05, 0.05],
                                  [0.06, -0.05, 0.07], [0.04, 0.05, 0.05],
                                  [0.06, 0.05, 0.05], [0.06, 0.05, 0.07]]))
    bumper = Shape("cylinder", (0.0, 0.0, 0.012), radius=0.01, length=0.1, axis=1)
    base = _link("base", [("chassis", _box((0.12, 0.10, 0.04), (0, 0, 0.03)), 0.2103456789),
                          ("head", _box((0.084, 0.084, 0.11), (0, 0, 0.065)), 0.503)],
                 (bumper, wedge))
    tyre = Shape("cylinder", (0.0, 0.0, 0.0), radius=0.03, length=0.008, floor_contact=True)
    foot = Shape("sphere", (0.0, 0.0, 0.062), radius=0.02, floor_contact=True, friction=0.9)
    links = (
        base,
        _link("wheel0_mount", [("wheel0_housing", _box((0.045, 0.035, 0.025),
                                                       (0, 0, 0.0435)), 0.1228)]),
        _link("wheel0_axle", [("wheel0_tyre", tyre, 0.0045)]),
        _link("limb1_mount", [("limb1_housing", _box((0.04, 0.03, 0.022), (0, 0, 0.042)),
                               0.1609)]),
        _link("limb1_hip", [("limb1_upper", _box((0.03, 0.03, 0.055), (0, 0, 0.0275)),
                             0.12)]),
        _link("limb1_knee", [("limb1_lower", _box((0.025, 0.025, 0.05), (0, 0, 0.025)), 0.06),
                             ("limb1_foot", foot, 0.02)]),
        _link("sensor2_mount", [("sensor2_housing", _box((0.045, 0.032, 0.021),
                                                         (0, 0, 0.0415)), 0.0958)]),
    )
    joints = (
        _mount("wheel0_mount", (1, 0), (0.06, 0.0, 0.03)),
        _hinge("wheel0_axle", "wheel0_mount", "continuous", (0, 0, 0.062), (0, 0, 1)),
        _mount("limb1_mount", (-1, 0), (-0.06, 0.0, 0.03)),
        _hinge("limb1_hip", "limb1_mount", "revolute", (0, 0, 0.053), (1, 0, 0),
               lower=-HALF_PI, upper=HALF_PI),
        _hinge("limb1_knee", "limb1_hip", "revolute", (0, 0, 0.055), (0, 1, 0),
               lower=-HALF_PI, upper=HALF_PI),
        _mount("sensor2_mount", (0, 1), (0.0, 0.05, 0.03)),
    )
    sensor = SensorSite("sensor2_mount", np.array([0, 0, 0.052]), np.array([0, 0, 1.0]),
                        1.0, 0.065, 0.3)
    organs = (OrganModel(0, "wheel", ("wheel0_mount", "wheel0_axle"), ("wheel0_axle",)),
              OrganModel(1, "limb", ("limb1_mount", "limb1_hip", "limb1_knee"),
                         ("limb1_hip", "limb1_knee")),
              OrganModel(2, "sensor", ("sensor2_mount",), (), sensor))
    model = RobotModel("testbot", links, joints, organs, "PLA", 0.0198)
    model.validate()
    return model


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return make_robot()


@pytest.fixture(scope="module")
def bundle(robot: RobotModel, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with every file of the robot: parts/*.stl, robot.urdf, .usda, .xml."""
    out = tmp_path_factory.mktemp("bundle")
    (out / "parts").mkdir()
    for name, visual in _visuals(robot).items():
        write_stl(visual.mesh, out / MESHES.format(name))
    write_urdf(robot, out / "robot.urdf")
    write_usd(robot, out / "robot.usda")
    write_mjcf(robot, out / "robot.xml", mesh_files=_mesh_files(robot))
    return out


def _visuals(model: RobotModel) -> dict[str, Visual]:
    return {v.name: v for link in model.links for v in link.visuals}


def _mesh_files(model: RobotModel) -> dict[str, str]:
    return {name: MESHES.format(name) for name in _visuals(model)}


def _moving(model: RobotModel) -> list[Joint]:
    return [j for j in model.joints if j.kind != "fixed"]


def _rest_axes(model: RobotModel) -> dict[str, np.ndarray]:
    """Each moving joint's axis in the robot frame at rest, from the model."""
    poses = model.link_poses()
    return {j.name: poses[j.child][:3, :3] @ j.axis for j in _moving(model)}


def _mujoco_axes(compiled: mujoco.MjModel) -> dict[str, np.ndarray]:
    data = mujoco.MjData(compiled)
    mujoco.mj_forward(compiled, data)
    return {compiled.joint(j).name: data.xaxis[j].copy() for j in range(1, compiled.njnt)}


def _mujoco_masses(compiled: mujoco.MjModel) -> dict[str, float]:
    return {compiled.body(b).name: float(compiled.body_mass[b]) for b in range(1, compiled.nbody)}


def _usd_stage(bundle: Path) -> Usd.Stage:
    return Usd.Stage.Open(str(bundle / "robot.usda"))


def _usd_prim(stage: Usd.Stage, *names: str) -> Usd.Prim:
    path = stage.GetDefaultPrim().GetPath()
    for name in names:
        path = path.AppendChild(name)
    return stage.GetPrimAtPath(path)


# ---------------------------------------------------------------- each writer on its own

def test_stl_is_binary_millimetres_and_checked(robot: RobotModel, tmp_path: Path) -> None:
    head = _visuals(robot)["head"].mesh
    path = write_stl(head, tmp_path / "head.stl")
    assert path.stat().st_size == 84 + 50 * len(head.faces)  # binary STL
    solid = trimesh.load(str(path), file_type="stl")
    assert np.allclose(solid.extents, head.extents * 1000, atol=1e-4)
    assert solid.is_watertight and np.isclose(solid.volume, head.volume * 1e9, rtol=1e-6)


def _two_boxes() -> trimesh.Trimesh:
    apart = trimesh.transformations.translation_matrix([0.05, 0, 0])
    return trimesh.util.concatenate([trimesh.creation.box(extents=(0.01, 0.01, 0.01)),
                                     trimesh.creation.box(extents=(0.01, 0.01, 0.01),
                                                          transform=apart)])


def _holed_box() -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=(0.01, 0.02, 0.03))
    return trimesh.Trimesh(box.vertices, box.faces[1:], process=False)


@pytest.mark.parametrize(("solid", "message"), [(_holed_box, "not watertight"),
                                                (_two_boxes, "has 2 bodies, not 1")])
def test_stl_refuses_a_bad_solid(tmp_path: Path, solid, message: str) -> None:
    with pytest.raises(ModelError, match=rf"part\.stl: .*{message}"):
        write_stl(solid(), tmp_path / "part.stl")
    assert list(tmp_path.iterdir()) == []  # neither the file nor its temporary is left


@pytest.mark.parametrize(("solid", "message"), [(_holed_box, "not watertight"),
                                                (_two_boxes, "has 2 bodies, not 1")])
def test_stls_written_together_name_the_bad_one(tmp_path: Path, solid, message: str) -> None:
    good = trimesh.creation.box(extents=(0.01, 0.02, 0.03))
    meshes = [good, solid(), trimesh.creation.icosphere(radius=0.01)]
    with pytest.raises(ModelError, match=rf"^b\.stl: .*{message}"):
        write_stls(meshes, [tmp_path / f"{name}.stl" for name in "abc"])
    assert list(tmp_path.iterdir()) == []  # none of the files, no temporary
    paths = write_stls([good, meshes[2]], [tmp_path / "a.stl", tmp_path / "c.stl"])
    for path, mesh in zip(paths, [good, meshes[2]], strict=True):
        check_stl(path, mesh.volume * 1e9)  # each file on its own passes too


def test_solids_checked_together_find_a_wrong_volume_in_any() -> None:
    box = trimesh.creation.box(extents=(10.0, 20.0, 30.0))
    sphere = trimesh.creation.icosphere(radius=5.0)
    meshes = [(box.vertices, box.faces), (sphere.vertices, sphere.faces)]
    check_solids(meshes, [box.volume, sphere.volume], names=["box", "sphere"])
    with pytest.raises(ModelError, match=r"^sphere: the written volume"):
        check_solids(meshes, [box.volume, sphere.volume * 1.01], names=["box", "sphere"])
    with pytest.raises(ModelError, match=r"^box: the written bounds"):
        check_solids(meshes, [box.volume, sphere.volume], names=["box", "sphere"],
                     bounds=[box.bounds + 1.0, None])


@given(st.lists(st.tuples(*[st.sampled_from([-1.5, -0.0, 0.0, 0.25, 2.0])] * 3), min_size=0,
                max_size=40))
def test_unique_rows_is_numpys_unique_along_rows(rows: list) -> None:
    points = np.array(rows, dtype=np.float32).reshape(-1, 3)
    unique, inverse = unique_rows(points)
    want, want_inverse = np.unique(points, axis=0, return_inverse=True)
    assert np.array_equal(unique, want) and np.array_equal(inverse, want_inverse.ravel())


def test_every_file_is_written_and_rechecks(robot: RobotModel, bundle: Path) -> None:
    for name in ("robot.urdf", "robot.usda", "robot.xml", "parts/collision/base_convex_3.stl"):
        assert (bundle / name).is_file(), name
    assert sorted(p.name for p in bundle.iterdir() if p.name.startswith(".")) == []
    check_urdf(robot, bundle / "robot.urdf")
    check_usd(robot, bundle / "robot.usda")
    check_mjcf(robot, bundle / "robot.xml")


def test_mjcf_can_embed_the_meshes(robot: RobotModel, tmp_path: Path) -> None:
    path = write_mjcf(robot, tmp_path / "inline.xml", mesh_files=None)
    assert "file=" not in path.read_text()
    assert mujoco.MjModel.from_xml_path(str(path)).nmesh == len(_visuals(robot)) + 1


def test_urdf_carries_the_mujoco_tag_and_mesh_references(bundle: Path) -> None:
    root = ET.parse(bundle / "robot.urdf").getroot()
    compiler = root.find("mujoco/compiler")
    assert compiler is not None and compiler.get("fusestatic") == "false"
    assert compiler.get("discardvisual") == "false"
    meshes = {m.get("filename") for m in root.iter("mesh")}
    assert "parts/chassis.stl" in meshes and "parts/collision/base_convex_3.stl" in meshes
    assert {m.get("scale") for m in root.iter("mesh")} == {"0.001 0.001 0.001"}
    kinds = {j.get("name"): j.get("type") for j in root.iter("joint")}
    assert kinds["wheel0_axle"] == "continuous" and kinds["limb1_hip"] == "revolute"


def test_urdf_mesh_uri_prefixes_visuals_and_collisions(robot: RobotModel, bundle: Path,
                                                       tmp_path: Path) -> None:
    shutil.copytree(bundle / "parts", tmp_path / "parts")
    path = write_urdf(robot, tmp_path / "robot.urdf", mesh_uri="package://kit/")
    meshes = {m.get("filename") for m in ET.parse(path).getroot().iter("mesh")}
    plain = {m.get("filename") for m in ET.parse(bundle / "robot.urdf").getroot().iter("mesh")}
    assert meshes == {"package://kit/" + name for name in plain}
    assert "package://kit/parts/collision/base_convex_3.stl" in meshes
    check_urdf(robot, path, mesh_uri="package://kit/")
    with pytest.raises(ModelError, match="does not start with file:///"):
        check_urdf(robot, path, mesh_uri="file:///")


# ---------------------------------------------------------------- one robot, three files

def test_the_three_files_describe_the_same_bodies(robot: RobotModel, bundle: Path) -> None:
    masses = {link.name: link.inertial.mass for link in robot.links}
    urdf = yourdfpy.URDF.load(str(bundle / "robot.urdf"), load_meshes=False)
    from_urdf = {link.name: link.inertial.mass for link in urdf.robot.links}
    from_mjcf = _mujoco_masses(mujoco.MjModel.from_xml_path(str(bundle / "robot.xml")))
    from_urdf_mujoco = _mujoco_masses(load_urdf_mujoco(bundle / "robot.urdf"))
    stage = _usd_stage(bundle)
    from_usd = {name: UsdPhysics.MassAPI(_usd_prim(stage, name)).GetMassAttr().Get()
                for name in masses}
    for read in (from_urdf, from_mjcf, from_urdf_mujoco, from_usd):
        assert set(read) == set(masses)
    for name, mass in masses.items():
        assert abs(from_urdf[name] - mass) <= 1e-9
        assert abs(from_mjcf[name] - mass) <= 1e-9
        assert abs(from_urdf_mujoco[name] - mass) <= 1e-9
        assert from_usd[name] == np.float32(mass)  # UsdPhysics masses are 32-bit floats
    for read in (from_urdf, from_mjcf, from_urdf_mujoco):
        assert abs(sum(read.values()) - robot.total_mass) <= 1e-9
    for link in robot.links:
        mass = UsdPhysics.MassAPI(_usd_prim(stage, link.name))
        axes = np.array(Gf.Matrix3d(Gf.Rotation(Gf.Quatd(mass.GetPrincipalAxesAttr().Get())))).T
        inertia = axes @ np.diag(mass.GetDiagonalInertiaAttr().Get()) @ axes.T
        assert np.allclose(inertia, link.inertial.inertia, rtol=1e-6, atol=1e-12), link.name
        assert np.allclose(mass.GetCenterOfMassAttr().Get(), link.inertial.com, atol=1e-8)
    usd_bodies = [p.GetName() for p in stage.Traverse() if p.HasAPI(UsdPhysics.RigidBodyAPI)]
    assert sorted(usd_bodies) == sorted(masses)
    assert _usd_prim(stage, "base").HasAPI(UsdPhysics.ArticulationRootAPI)

def test_usd_attributes_have_their_schema_types(bundle: Path) -> None:
    """The layer is authored with Sdf directly: every attribute must carry the value type
    and variability its schema defines, and the transform ops must read back in order."""
    stage = _usd_stage(bundle)
    checked = 0
    for prim in stage.Traverse():
        definition = prim.GetPrimDefinition()
        for attr in prim.GetAuthoredAttributes():
            if attr.GetName().startswith("xformOp"):
                continue
            schema = definition.GetAttributeDefinition(attr.GetName())
            assert schema, f"{prim.GetPath()}.{attr.GetName()} is not a schema attribute"
            assert (attr.GetTypeName(), attr.GetVariability()) == (
                schema.GetTypeName(), schema.GetVariability()), attr.GetPath()
            checked += 1
        for rel in prim.GetAuthoredRelationships():
            assert definition.GetRelationshipDefinition(rel.GetName()), rel.GetPath()
        if prim.IsA(UsdGeom.Xformable) and prim.GetPath() != stage.GetDefaultPrim().GetPath():
            ops = [op.GetOpName() for op in UsdGeom.Xformable(prim).GetOrderedXformOps()]
            assert ops[:2] in ([], ["xformOp:translate", "xformOp:orient"]), prim.GetPath()
    assert checked > 100
    assert "custom " not in (bundle / "robot.usda").read_text()  # nothing beyond the schemas



def test_the_three_files_have_the_same_joints(robot: RobotModel, bundle: Path) -> None:
    want = _rest_axes(robot)
    urdf = yourdfpy.URDF.load(str(bundle / "robot.urdf"), load_meshes=False)
    mjcf = mujoco.MjModel.from_xml_path(str(bundle / "robot.xml"))
    stage = _usd_stage(bundle)
    for source in (_mujoco_axes(mjcf), _mujoco_axes(load_urdf_mujoco(bundle / "robot.urdf"))):
        assert set(source) == set(want)
        for name, axis in want.items():
            assert np.allclose(source[name], axis, atol=1e-9), name
    for joint in _moving(robot):
        read = urdf.joint_map[joint.name]
        child = urdf.get_transform(frame_to=joint.child, frame_from=robot.base.name)
        assert np.allclose(child[:3, :3] @ read.axis, want[joint.name], atol=1e-9)
        usd = UsdPhysics.RevoluteJoint(_usd_prim(stage, "joints", joint.name))
        body = UsdGeom.Xformable(_usd_prim(stage, joint.child))
        local = Gf.Rotation(Gf.Quatd(usd.GetLocalRot1Attr().Get())).TransformDir(Gf.Vec3d(1, 0, 0))
        world = body.ComputeLocalToWorldTransform(Usd.TimeCode.Default()).TransformDir(local)
        assert usd.GetAxisAttr().Get() == "X"
        assert np.allclose(world, want[joint.name], atol=1e-6), joint.name
        mj = mjcf.joint(joint.name)
        if joint.kind == "revolute":
            assert (read.limit.lower, read.limit.upper) == (joint.lower, joint.upper)
            assert mj.limited[0] and np.allclose(mj.range, [joint.lower, joint.upper])
            assert np.allclose([usd.GetLowerLimitAttr().Get(), usd.GetUpperLimitAttr().Get()],
                               np.degrees([joint.lower, joint.upper]))
        else:
            assert not mj.limited[0]
            assert not usd.GetLowerLimitAttr().HasAuthoredValue()
        drive = UsdPhysics.DriveAPI(usd.GetPrim(), "angular")
        assert np.isclose(drive.GetMaxForceAttr().Get(), joint.effort)


def test_mujoco_loads_urdf_and_mjcf_alike(robot: RobotModel, bundle: Path) -> None:
    from_urdf = load_urdf_mujoco(bundle / "robot.urdf")
    from_mjcf = mujoco.MjModel.from_xml_path(str(bundle / "robot.xml"))
    for compiled in (from_urdf, from_mjcf):
        assert compiled.nq == 7 + len(_moving(robot))
        assert compiled.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
        assert compiled.body(compiled.jnt_bodyid[0]).name == robot.base.name
        assert abs(compiled.body_mass.sum() - robot.total_mass) <= 1e-9
    poses = [_collision_geoms(m) for m in (from_urdf, from_mjcf)]
    assert poses[0].keys() == poses[1].keys()
    assert len(poses[0]) == sum(len(link.collisions) for link in robot.links)
    for name, (kind, size, pos, mat) in poses[0].items():
        other = poses[1][name]
        assert kind == other[0], name
        assert np.allclose(pos, other[2], atol=1e-6), name
        if kind != mujoco.mjtGeom.mjGEOM_MESH:  # mesh geoms sit in their inertial frame
            assert np.allclose(size, other[1]) and np.allclose(mat, other[3], atol=1e-9), name
    for b in range(1, from_mjcf.nbody):
        name = from_mjcf.body(b).name
        assert np.allclose(np.sort(from_mjcf.body_inertia[b]),
                           np.sort(from_urdf.body(name).inertia), rtol=1e-9)


def _collision_geoms(compiled: mujoco.MjModel) -> dict[str, tuple]:
    data = mujoco.MjData(compiled)
    mujoco.mj_forward(compiled, data)
    return {compiled.geom(g).name: (compiled.geom_type[g], compiled.geom_size[g].copy(),
                                    data.geom_xpos[g].copy(), data.geom_xmat[g].copy())
            for g in range(compiled.ngeom) if compiled.geom_contype[g]}


# ---------------------------------------------------------------- the MuJoCo builder

def test_mjspec_actuators_sensors_and_geoms(robot: RobotModel) -> None:
    compiled = robot_mjspec(robot).compile()
    wheel, hip = compiled.actuator("wheel0_axle"), compiled.actuator("limb1_hip")
    assert np.allclose(wheel.ctrlrange, [-6, 6]) and np.allclose(wheel.forcerange, [-0.183, 0.183])
    assert wheel.biasprm[1] == 0 and wheel.biasprm[2] < 0  # velocity servo
    assert np.allclose(hip.ctrlrange, [-HALF_PI, HALF_PI]) and hip.biasprm[1] < 0  # position
    assert np.allclose(hip.forcerange, [-0.742, 0.742])
    names = {compiled.sensor(s).name for s in range(compiled.nsensor)}
    assert names == {f"{j.name}_{q}" for j in _moving(robot) for q in ("pos", "vel")} | {
        "sensor2_mount_range"}
    assert compiled.sensor("sensor2_mount_range").cutoff == 1.0
    data = mujoco.MjData(compiled)
    mujoco.mj_forward(compiled, data)
    site = data.site("sensor2_mount_range")
    assert np.allclose(site.xmat.reshape(3, 3)[:, 2], [0, 1, 0])  # +z along the +y face normal
    assert np.allclose(site.xpos, [0, 0.05 + 0.052, 0.03])
    foot = compiled.geom("limb1_knee_collision_1")
    assert foot.friction[0] == 0.9 and compiled.geom("base_collision_0").friction[0] == 1.0
    chassis = compiled.geom("base_chassis")
    assert chassis.contype[0] == chassis.conaffinity[0] == 0 and chassis.group[0] == 2
    assert compiled.geom("base_collision_0").group[0] == 3  # Menagerie: visual 2, collision 3
    bumper = data.geom("base_collision_2")  # a cylinder along the link's y axis
    assert np.allclose(np.abs(bumper.xmat.reshape(3, 3)[:, 2]), [0, 1, 0])
    for link in robot.links:
        body = compiled.body(link.name)
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, body.iquat)
        rotation = rotation.reshape(3, 3)
        assert np.allclose(rotation @ np.diag(body.inertia) @ rotation.T, link.inertial.inertia,
                           rtol=1e-9, atol=1e-15)
        assert np.allclose(body.ipos, link.inertial.com, atol=1e-12)


def test_mjspec_steps_stably_at_full_command(robot: RobotModel) -> None:
    spec = robot_mjspec(robot)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2, 2, 0.1])
    compiled = spec.compile()
    data = mujoco.MjData(compiled)
    data.ctrl[:] = compiled.actuator_ctrlrange[:, 1]
    mujoco.mj_step(compiled, data, nstep=int(2.0 / compiled.opt.timestep))
    assert np.all(np.isfinite(data.qpos)) and not data.warning.number.any()
    wheel = compiled.joint("wheel0_axle").dofadr[0]
    hip = compiled.joint("limb1_hip").qposadr[0]
    assert data.qvel[wheel] > 4.0  # the wheel spins up towards 6 rad/s
    assert abs(data.qpos[hip] - HALF_PI) < 0.2  # the hip servo reaches its target


@given(st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
       st.sampled_from([None, HALF_PI, -HALF_PI]))
def test_rpy_rebuilds_the_rotation(angles: list[float], pitch: float | None) -> None:
    if pitch is not None:  # gimbal lock: only roll - yaw is defined
        angles[1] = pitch
    rotation = Rotation.from_euler("xyz", angles).as_matrix()
    assert np.allclose(Rotation.from_euler("xyz", rpy(rotation)).as_matrix(), rotation,
                       atol=1e-9)


# ---------------------------------------------------------------- broken models are refused

def _replace_link(model: RobotModel, name: str, **changes) -> RobotModel:
    links = tuple(replace(link, **changes) if link.name == name else link for link in model.links)
    return replace(model, links=links)


def _negative_mass(model: RobotModel) -> RobotModel:
    inertial = replace(model.link("limb1_hip").inertial, mass=-0.12)
    return _replace_link(model, "limb1_hip", inertial=inertial)


def _unlimited_revolute(model: RobotModel) -> RobotModel:
    joints = tuple(replace(j, lower=None) if j.name == "limb1_knee" else j for j in model.joints)
    return replace(model, joints=joints)


WRITERS = {
    "urdf": lambda model, out: write_urdf(model, out / "robot.urdf"),
    "usd": lambda model, out: write_usd(model, out / "robot.usda"),
    "mjcf": lambda model, out: write_mjcf(model, out / "robot.xml",
                                          mesh_files=_mesh_files(model)),
}


@pytest.mark.parametrize("writer", sorted(WRITERS))
@pytest.mark.parametrize(("breaks", "message"), [
    (_negative_mass, r"link 'limb1_hip': mass must be positive"),
    (_unlimited_revolute, r"joint 'limb1_knee': a revolute joint needs limits"),
])
def test_writers_refuse_a_broken_model(robot: RobotModel, bundle: Path, tmp_path: Path,
                                       writer: str, breaks, message: str) -> None:
    shutil.copytree(bundle / "parts", tmp_path / "parts")
    with pytest.raises(ModelError, match=message):
        WRITERS[writer](breaks(robot), tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["parts"]


@pytest.mark.parametrize("writer", ["urdf", "mjcf"])
def test_writers_refuse_a_missing_mesh_file(robot: RobotModel, bundle: Path, tmp_path: Path,
                                            writer: str) -> None:
    shutil.copytree(bundle / "parts", tmp_path / "parts")
    (tmp_path / "parts" / "limb1_foot.stl").unlink()
    with pytest.raises(ModelError, match=r"mesh file parts/limb1_foot\.stl .* is missing"):
        WRITERS[writer](robot, tmp_path)


def test_urdf_check_catches_what_yourdfpy_and_mujoco_let_through(robot: RobotModel,
                                                                 bundle: Path,
                                                                 tmp_path: Path) -> None:
    shutil.copytree(bundle, tmp_path, dirs_exist_ok=True)
    urdf = tmp_path / "robot.urdf"
    text = urdf.read_text()
    urdf.write_text(text.replace('<mass value="0.12" />', '<mass value="-0.12" />'))
    assert yourdfpy.URDF.load(str(urdf), load_meshes=False).validate()  # the trap
    with pytest.raises(ModelError, match=r"link 'limb1_hip' has mass -0\.12"):
        check_urdf(robot, urdf)
    urdf.write_text(text.replace("parts/limb1_foot.stl", "parts/nowhere.stl"))
    with pytest.raises(ModelError, match="does not exist"):
        check_urdf(robot, urdf)


def test_usd_check_runs_the_physics_validators(robot: RobotModel, bundle: Path,
                                               tmp_path: Path) -> None:
    usd = tmp_path / "robot.usda"
    text = (bundle / "robot.usda").read_text()
    usd.write_text(text.replace("float physics:mass = 0.12\n", "float physics:mass = -0.12\n"))
    with pytest.raises(ModelError, match=r"UsdValidation: .*Mass is negative"):
        check_usd(robot, usd)
    usd.write_text(text.replace("rel physics:body1 = </testbot/limb1_knee>",
                                "rel physics:body1 = </testbot/nothing>"))
    with pytest.raises(ModelError, match=r"UsdValidation: .*non existent prim"):
        check_usd(robot, usd)


def test_stl_bytes_are_trimeshs_binary_stl():
    """The writer's bytes are trimesh's export of the same mesh, a degenerate triangle's
    normal zero as there."""
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=12.5)
    faces = np.vstack([sphere.faces, [[0, 0, 1]]])  # one degenerate triangle
    mesh = trimesh.Trimesh(sphere.vertices, faces, process=False)
    data = stl_bytes(mesh.vertices, mesh.faces)
    assert data == mesh.export(file_type="stl")
    assert len(data) == 84 + 50 * len(faces)
