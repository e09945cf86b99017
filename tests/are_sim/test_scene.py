"""Scenes: arena + robot, the start pose, and the MJCF round trip."""

import mujoco
import numpy as np
import pytest

from are_design import Genome, build, decode
from are_sim import build_scene, get_task
from are_sim.scene import lowest_point


@pytest.fixture(scope="module")
def robot():
    return build(decode(Genome.random(np.random.default_rng(3))))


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
