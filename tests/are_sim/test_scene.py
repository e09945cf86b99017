"""Scenes: arena + robot, the start pose, and the MJCF round trip."""

import mujoco
import numpy as np
import pytest

from are_design import build, decode, random_genome
from are_design.mjspec import lowest_point
from are_sim import build_scene, get_task
from are_sim.scene import FLOOR_CONTACT, FLOOR_HULL


@pytest.fixture(scope="module")
def robot():
    return build(decode(random_genome(np.random.default_rng(3))))


@pytest.mark.parametrize("task", ["explore", "locomotion", "rough", "hill", "push"])
def test_scene_xml_reloads_to_the_same_model(robot, task):
    scene = build_scene(robot, get_task(task))
    again = mujoco.MjModel.from_xml_string(scene.to_xml())
    m = scene.model
    for attr in ("nq", "nv", "nu", "nbody", "ngeom", "nsensor", "nmesh", "nhfield"):
        assert getattr(again, attr) == getattr(m, attr), attr
    for attr in ("body_mass", "body_inertia", "body_ipos", "geom_size", "geom_pos",
                 "geom_friction", "jnt_range", "actuator_ctrlrange", "actuator_forcerange",
                 "actuator_gainprm", "actuator_biasprm", "opt.timestep"):
        obj_a, obj_b = m, again
        for part in attr.split("."):
            obj_a, obj_b = getattr(obj_a, part), getattr(obj_b, part)
        assert np.allclose(obj_a, obj_b, rtol=1e-9, atol=1e-12), attr


def test_the_robot_starts_resting_on_the_floor(robot):
    task = get_task("locomotion")
    scene = build_scene(robot, task)
    data = mujoco.MjData(scene.model)
    mujoco.mj_kinematics(scene.model, data)
    assert np.allclose(data.xpos[scene.base_body][:2], task.start)
    base = scene.model.body("base").id
    robot_geoms = scene.model.body_rootid[scene.model.geom_bodyid] == base
    robot_geoms[scene.model.geom(FLOOR_HULL).id] = False  # its bounding box is looser
    lowest = lowest_point(scene.model, geoms=robot_geoms)
    assert 0 < lowest - task.floor_height(*task.start) <= 0.0025


def test_the_castor_ball_slides_with_its_own_friction():
    """MuJoCo gives a contact the larger friction of its two geoms unless one has the
    higher priority: the castor ball (catalogue friction 0.02) must not take the floor's 1."""
    from are_design import reference_design

    scene = build_scene(build(reference_design("car")), get_task("locomotion"))
    model, data = scene.model, mujoco.MjData(scene.model)
    mujoco.mj_step(model, data, nstep=400)  # settle onto the floor
    names = [(model.geom(g1).name, model.geom(g2).name)
             for g1, g2 in zip(data.contact.geom1[:data.ncon], data.contact.geom2[:data.ncon],
                               strict=True)]
    castor = [k for k, pair in enumerate(names) if any("castor" in n for n in pair)]
    assert castor, names
    assert np.allclose(data.contact.friction[castor, 0], 0.02)


def _lowest_vertex(model: mujoco.MjModel, data: mujoco.MjData, geoms: np.ndarray) -> float:
    """The lowest z of the box corners and mesh vertices of ``geoms`` (ids), m."""
    lows = []
    for g in geoms:
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            mesh = model.geom_dataid[g]
            start = model.mesh_vertadr[mesh]
            local = model.mesh_vert[start:start + model.mesh_vertnum[mesh]]
        else:
            assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
            local = np.array(np.meshgrid(*[[-1, 1]] * 3)).reshape(3, -1).T * model.geom_size[g]
        lows.append((data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T)[:, 2].min())
    return float(min(lows))


@pytest.mark.parametrize("seed", [1, 4, 9])
def test_the_base_meets_the_floor_through_its_hull(seed):
    """The floor plane touches the base only through the hull of its pieces, which has the
    pieces' lowest point; every other part still reaches the floor, and the robot comes to
    rest near where it did when the pieces met the floor: within 0.25 mm and 0.1 degree
    where it stands on its organs or flat on its chassis (seeds 4 and 9), within 1.5 mm
    and 0.6 degree where it rests on an edge of its chassis and one wheel (seed 1): there
    the hull meets the floor in two contacts along the edge where the pieces make three,
    and the base creeps (0.7 mm and 0.3 degree in 3 s; docs/performance.md)."""
    scene = build_scene(build(decode(random_genome(np.random.default_rng(seed)))),
                        get_task("explore"))
    model = scene.model
    hull, floor = model.geom(FLOOR_HULL), model.geom("arena_floor")
    base_pieces = (model.geom_bodyid == scene.base_body) & (model.geom_contype > 0)
    base_pieces[hull.id] = False
    assert hull.rgba[3] == 0 and (floor.contype[0], floor.conaffinity[0]) == (0, FLOOR_CONTACT)
    assert not (model.geom_contype[base_pieces] & FLOOR_CONTACT).any()
    others = (model.geom_contype > 0) & ~base_pieces
    assert (model.geom_contype[others] & FLOOR_CONTACT).all()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    assert _lowest_vertex(model, data, [hull.id]) == pytest.approx(
        _lowest_vertex(model, data, np.flatnonzero(base_pieces)), abs=1e-6)  # float32 meshes

    pieces_on_floor = mujoco.MjModel.from_xml_string(scene.to_xml())
    pieces_on_floor.geom_contype[hull.id] = 0
    pieces_on_floor.geom_contype[floor.id] = pieces_on_floor.geom_conaffinity[floor.id] = 1
    rest = []
    for m in (model, pieces_on_floor):
        settled = mujoco.MjData(m)
        mujoco.mj_step(m, settled, nstep=round(3.0 / m.opt.timestep))  # 3 s to settle
        rest.append(settled.qpos[:7].copy())
        touching = set(settled.contact.geom[:settled.ncon].ravel().tolist())
        assert not touching & set(np.flatnonzero(base_pieces) if m is model else [hull.id])
    on_edge = seed == 1
    assert np.abs(rest[0][:3] - rest[1][:3]).max() < (1.5e-3 if on_edge else 0.25e-3)
    angle = 2 * np.degrees(np.arccos(min(1.0, abs(float(rest[0][3:] @ rest[1][3:])))))
    assert angle < (0.6 if on_edge else 0.1)


def _base_floor_load(robot, timestep: float) -> float:
    """The share of the floor's normal load on the robot's base after 2 s standing still."""
    from are_sim.episode import run_episode
    from are_sim.explorer import HeldCommand

    task = get_task("locomotion")
    scene = build_scene(robot, task, timestep=timestep)
    loads = []

    def sample(model, data):
        floor, force = model.geom("arena_floor").id, np.zeros(6)
        base = total = 0.0
        for i in range(data.ncon):
            geoms = data.contact[i].geom
            if floor in geoms:
                mujoco.mj_contactForce(model, data, i, force)
                total += force[0]
                other = geoms[1] if geoms[0] == floor else geoms[0]
                base += force[0] * (model.geom_bodyid[other] == scene.base_body)
        loads.append(base / total)

    run_episode(scene, task, HeldCommand(np.zeros(scene.io.n_outputs)), 2.0,
                on_control_step=sample)
    return float(np.mean(loads[-5:]))


@pytest.mark.parametrize("timestep", [0.02, 0.005])
def test_a_robot_that_would_drag_rests_on_its_chassis_in_simulation(timestep):
    """The printability report's ground clearance holds in the simulation, at any step:
    the car stands on its wheels and castors (no load on the chassis), the car without
    castors and the walker rest on their chassis, which carries part of the load."""
    from dataclasses import replace

    from are_design import reference_design
    from are_design.printability import check_design

    car = reference_design("car")
    tipped = replace(car, organs=tuple(o for o in car.organs if o.type != "castor"))
    for design, drags in ((car, False), (tipped, True), (reference_design("walker"), True)):
        robot, verdict = check_design(design)
        assert verdict.ground.drags == drags
        share = _base_floor_load(robot, timestep)
        assert (share > 1e-6) == drags, (design.traits.organ_counts, share)
