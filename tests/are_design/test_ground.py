"""are_design.ground: what a robot stands on, and whether it would drag on a real floor."""

import json
from dataclasses import replace
from importlib import resources

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from are_design import Catalogue, build, decode, random_genome, reference_design
from are_design.ground import TOUCHING, ground_contact, shape_points
from are_design.printability import check_design

LEAST = Catalogue.default().ground_clearance


def without(name: str, organ: str):
    """Reference robot ``name`` without its organs of type ``organ``."""
    design = reference_design(name)
    return replace(design, organs=tuple(o for o in design.organs if o.type != organ))


def test_the_least_clearance_is_a_print_tolerance_of_2_mm():
    assert LEAST == 0.002


@pytest.mark.parametrize("name", ["car", "car_sensors", "four_wheeler"])
def test_wheeled_reference_robots_stand_level_on_their_organs(name):
    """Wheels on layer -4 reach 33 mm below their face centre (1.5 voxels up), castor
    balls as far: every reference robot on wheels stands level, its chassis 3.3 mm up."""
    ground = ground_contact(build(reference_design(name)), LEAST)
    assert not ground.drags
    assert ground.clearance == pytest.approx(0.033 - 1.5 * 0.0198, abs=1e-6)
    assert ground.tilt == pytest.approx(0.0, abs=1e-9)
    assert ground.lowest == "base"
    assert all(link.startswith(("wheel", "castor")) for link in ground.touching)


def test_a_walker_rests_on_its_chassis():
    ground = ground_contact(build(reference_design("walker")), LEAST)
    assert ground.drags and ground.clearance == 0.0 and "base" in ground.touching


def test_a_car_without_castors_tips_onto_its_chassis():
    """Two wheels on one axle under the centre of mass do not hold a robot up: it tips
    forward or back onto the chassis, which drags."""
    ground = ground_contact(build(without("car", "castor")), LEAST)
    assert ground.drags and ground.lowest == "base" and "base" in ground.touching
    assert {"wheel0_wheel", "wheel1_wheel"} <= set(ground.touching)
    assert 0.01 < ground.tilt < 0.1  # 3.3 mm over the chassis' half length


def test_the_former_wheels_0_3_mm_below_the_chassis_drag():
    """The catalogue before the ground-clearance rule: axles at the face centre, so the
    tyres reached 0.3 mm below the chassis; that car is named as dragging."""
    doc = json.loads(resources.files("are_design").joinpath("data", "components.json")
                     .read_text())
    wheel = doc["components"]["wheel"]["links"][1]
    wheel["shapes"][0]["centre"][1] = wheel["joint"]["origin"][1] = 0.0
    old = Catalogue.from_json(json.dumps(doc))
    ground = ground_contact(build(without("car", "castor"), catalogue=old), LEAST)
    assert ground.drags
    four = ground_contact(build(reference_design("four_wheeler"), catalogue=old), LEAST)
    assert four.drags and four.clearance == pytest.approx(0.0003, abs=1e-6)


def test_the_printability_report_names_a_robot_that_drags():
    """It stays printable: dragging is about the floor, not the printer."""
    _, verdict = check_design(without("car", "castor"))
    assert verdict.printable and verdict.ground.drags
    assert "drags: base rests on the floor" in verdict.to_markdown()
    assert "DRAG ground clearance" in verdict.summary()
    doc = json.loads(verdict.to_json())["ground"]
    assert doc["drags"] and doc["clearance_mm"] == 0.0 and doc["least_mm"] == 2.0
    _, standing = check_design(reference_design("car"))
    assert not standing.ground.drags
    assert json.loads(standing.to_json())["ground"]["clearance_mm"] == pytest.approx(3.3)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1))
def test_the_rest_face_is_a_floor_the_robot_stands_on(seed):
    """Whatever the design: no point of any shape below the floor of the rest pose, the
    parts said to touch it within 0.1 mm of it, the clearance that of the lowest part not
    meant to touch the ground, and the centre of mass over the touching points."""
    model = build(decode(random_genome(np.random.default_rng(seed))))
    ground = ground_contact(model, LEAST)
    points, contact, owner = shape_points(model)
    normal, offset = np.array(ground.floor[:3]), ground.floor[3]
    heights = -(points @ normal + offset)
    assert heights.min() >= -1e-7
    names = [link.name for link in model.links]
    assert {names[i] for i in owner[heights < TOUCHING]} == set(ground.touching)
    low = heights[~contact].min()
    assert ground.clearance == (0.0 if low < TOUCHING else pytest.approx(low))
    assert names[owner[~contact][np.argmin(heights[~contact])]] == ground.lowest
    assert ground.tilt == pytest.approx(np.arccos(-normal[2]), abs=1e-9)
    # the centre of mass, projected on the floor along its normal, inside the touching
    # points' polygon (seen from below: a right-handed frame of the floor plane)
    centre = model.centre_of_mass()
    u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    touching = points[heights < TOUCHING]
    flat = np.stack([touching @ u, touching @ v], axis=1)
    hull = ConvexHull(flat)
    assert np.all(hull.equations[:, :2] @ [centre @ u, centre @ v] + hull.equations[:, 2]
                  <= 1e-9)
    assert ground.drags == (ground.clearance < LEAST)
