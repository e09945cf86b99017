"""The simulator's model against the exported files (docs/method/simulation.md, "The model")."""

import mujoco
import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull

from are_design import build, decode, random_genome
from are_design.mjspec import robot_mjspec
from exports.bundle import export_bundle
from exports.urdf import load_urdf_mujoco

SEEDS = [0, 3, 7, 12]


@pytest.fixture(scope="module", params=SEEDS)
def robot(request, tmp_path_factory):
    design = decode(random_genome(np.random.default_rng(request.param)))
    model = build(design)
    sim = robot_mjspec(model).compile()
    bundle = export_bundle(design, tmp_path_factory.mktemp("b") / "robot")
    return model, sim, bundle


def _chassis_geoms(sim):
    base = sim.body("base").id
    return [g for g in range(sim.ngeom) if sim.geom_bodyid[g] == base
            and (sim.geom_contype[g] | sim.geom_conaffinity[g])]


def _hull(sim, geom):
    mesh = sim.geom_dataid[geom]
    start, count = sim.mesh_vertadr[mesh], sim.mesh_vertnum[mesh]
    rot = sim.geom_quat[geom]
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, rot)
    return sim.mesh_vert[start:start + count] @ mat.reshape(3, 3).T + sim.geom_pos[geom]


def test_masses_equal_the_urdf(robot):
    model, sim, bundle = robot
    urdf = load_urdf_mujoco(bundle.directory / "robot.urdf")
    assert sim.body_mass.sum() == pytest.approx(urdf.body_mass.sum(), abs=1e-9)
    for link in model.links:
        assert sim.body(link.name).mass[0] == pytest.approx(urdf.body(link.name).mass[0],
                                                            abs=1e-9)


def test_chassis_collision_matches_the_printed_solid(robot):
    model, sim, _ = robot
    chassis = next(v.mesh for v in model.base.visuals if v.name == "chassis")
    head = next(v.mesh for v in model.base.visuals if v.name == "head")
    boxes, hulls = [], []
    for g in _chassis_geoms(sim):
        if sim.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
            boxes.append((sim.geom_pos[g], sim.geom_size[g]))
        elif sim.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            hulls.append(_hull(sim, g))
    head_box = [b for b in boxes if np.allclose(2 * b[1], head.extents)]
    assert len(head_box) == 1
    chassis_boxes = [b for b in boxes if b is not head_box[0]]
    volume = sum(8 * np.prod(size) for _, size in chassis_boxes) + sum(
        ConvexHull(h).volume for h in hulls)
    assert volume == pytest.approx(chassis.volume, rel=0.01)

    points, _ = trimesh.sample.sample_surface(chassis, 400, seed=1)
    distance = np.full(len(points), np.inf)
    for centre, half in chassis_boxes:
        gap = np.maximum(np.abs(points - centre) - half, 0.0)
        distance = np.minimum(distance, np.linalg.norm(gap, axis=1))
    for h in hulls:
        hull = trimesh.Trimesh(h, ConvexHull(h).simplices).convex_hull
        inside = hull.contains(points)
        _, d, _ = trimesh.proximity.closest_point(hull, points)
        distance = np.minimum(distance, np.where(inside, 0.0, d))
    assert distance.max() < 0.0005


def test_no_collision_geom_is_a_non_convex_mesh(robot):
    _, sim, _ = robot
    for g in range(sim.ngeom):
        if sim.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH and sim.geom_contype[g]:
            vertices = _hull(sim, g)
            hull = ConvexHull(vertices)
            assert len(hull.vertices) == len(np.unique(vertices.round(9), axis=0))
