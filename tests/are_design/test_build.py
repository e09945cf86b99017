"""``build``: Design -> RobotModel, masses, kinematics, validation."""

import numpy as np
import pytest

from are_design import Catalogue, build, decode, random_genome
from are_design.print_profiles import load_profiles
from are_design.robot_model import ModelError

SEEDS = [0, 1, 2, 3, 5, 8, 13, 21]


@pytest.fixture(scope="module")
def robots():
    out = []
    for seed in SEEDS:
        design = decode(random_genome(np.random.default_rng(seed)))
        out.append((design, build(design)))
    return out


def test_links_joints_and_masses_follow_the_catalogue(robots):
    catalogue = Catalogue.default()
    profiles = load_profiles()
    for design, model in robots:
        chassis = next(v.mesh for v in model.base.visuals if v.name == "chassis")
        expected = profiles.print.mass(chassis, profiles.material("PLA")) + \
            catalogue.head_mass + sum(
            catalogue.components[o.type].mass for o in design.organs)
        assert model.total_mass == pytest.approx(expected, rel=1e-12)
        assert len(model.links) == 1 + sum(len(catalogue.components[o.type].links)
                                           for o in design.organs)
        for organ, om in zip(design.organs, model.organs, strict=True):
            kinds = [j.kind for j in model.joints if j.child in om.links]
            expect = {"wheel": ["fixed", "continuous"], "limb": ["fixed", "revolute", "revolute"],
                      "sensor": ["fixed"], "castor": ["fixed"]}[organ.type]
            assert kinds == expect
            assert (om.sensor is not None) == (organ.type == "sensor")


def test_every_solid_is_one_closed_body(robots):
    for _, model in robots:
        for link in model.links:
            for visual in link.visuals:
                assert visual.mesh.is_watertight and visual.mesh.body_count == 1, visual.name


def test_mount_frames_sit_on_the_organ_faces(robots):
    for design, model in robots:
        poses = model.link_poses()
        for organ, om in zip(design.organs, model.organs, strict=True):
            pose = poses[om.links[0]]
            assert np.allclose(pose[:3, 3], organ.position)
            assert np.allclose(pose[:3, :3], organ.rotation)


def test_limb_axes_are_horizontal_then_vertical(robots):
    for _, model in robots:
        poses = model.link_poses()
        for om in model.organs:
            if om.type != "limb":
                continue
            first, second = (next(j for j in model.joints if j.name == n) for n in om.joints)
            axis1 = poses[first.child][:3, :3] @ first.axis
            axis2 = poses[second.child][:3, :3] @ second.axis
            assert abs(axis1[2]) < 1e-12 and np.allclose(abs(axis2[2]), 1)


def test_the_chassis_weighs_what_the_print_settings_lay():
    """Walls on the upright faces, skins on the flat ones, infill inside: a 100 x 60 x 40 mm
    block by hand, and the chassis of the base link between its infill alone and solid."""
    import trimesh

    settings = load_profiles().print
    block = trimesh.creation.box(extents=[0.1, 0.06, 0.04])
    shells = settings.walls * 2 * (0.1 + 0.06) * 0.04 + (settings.top + settings.bottom) * 0.006
    assert settings.shell_volume(block) == pytest.approx(shells, rel=1e-9)
    assert settings.extruded_volume(block) == pytest.approx(
        shells + settings.infill * (block.volume - shells), rel=1e-9)
    pla = load_profiles().material("PLA")
    design = decode(random_genome(np.random.default_rng(0)))
    model = build(design)
    chassis = model.chassis
    mass = model.base.inertial.mass - Catalogue.default().head_mass
    assert mass == pytest.approx(settings.mass(chassis, pla), rel=1e-12)
    assert settings.infill * chassis.volume * pla.density < mass < chassis.volume * pla.density


def test_validate_refuses_broken_models(robots):
    from dataclasses import replace
    _, model = robots[0]
    link = model.links[1]
    bad = replace(model, links=(model.links[0], replace(link, inertial=replace(
        link.inertial, mass=-1.0)), *model.links[2:]))
    with pytest.raises(ModelError, match="mass must be positive"):
        bad.validate()
    moving = next(j for j in model.joints if j.kind != "fixed")
    limbless = replace(model, joints=tuple(replace(j, kind="revolute", lower=None)
                                           if j is moving else j for j in model.joints))
    with pytest.raises(ModelError, match="needs limits"):
        limbless.validate()


@pytest.mark.parametrize("inertia, message", [
    (np.diag([1e-6, 1e-6, np.inf]), "finite symmetric"),
    (np.array([[1e-6, 1e-7, 0], [0, 1e-6, 0], [0, 0, 1e-6]]), "finite symmetric"),
    (np.diag([1e-6, -1e-6, 1e-6]), "not positive definite"),
    (np.diag([1e-6, 1e-6, 3e-6]), "triangle inequality"),
])
def test_validate_names_the_link_whose_inertia_is_wrong(robots, inertia, message):
    from dataclasses import replace
    _, model = robots[1]
    k = len(model.links) - 1  # the last link: every link is checked, not the first only
    link = model.links[k]
    bad = replace(model, links=(*model.links[:k], replace(link, inertial=replace(
        link.inertial, inertia=inertia))))
    with pytest.raises(ModelError, match=rf"link '{link.name}': .*{message}"):
        bad.validate()


def test_validate_refuses_a_bent_axis_and_a_skewed_rotation(robots):
    from dataclasses import replace
    _, model = robots[1]
    moving = [j for j in model.joints if j.kind != "fixed"][-1]
    bent = replace(model, joints=tuple(replace(j, axis=np.array([0.0, 0.0, 1.1]))
                                       if j is moving else j for j in model.joints))
    with pytest.raises(ModelError, match=rf"joint '{moving.name}': axis .* not a unit"):
        bent.validate()
    last = model.joints[-1]
    skewed = replace(model, joints=(*model.joints[:-1], replace(
        last, rotation=np.array([[1.0, 0.1, 0], [0, 1, 0], [0, 0, 1]]))))
    with pytest.raises(ModelError, match=rf"joint '{last.name}': rotation is not orthonormal"):
        skewed.validate()
