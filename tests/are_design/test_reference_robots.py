"""The reference robots: shipped design files that obey the same rules as decoded ones."""

from __future__ import annotations

import numpy as np
import pytest

from are_design import REFERENCE_ROBOTS, compose_design, reference_design
from are_design.catalogue import Catalogue
from are_design.grid import N
from are_design.organs import place_organs

ORGANS = {
    "car": {"wheel": 2, "castor": 2},
    "car_sensors": {"wheel": 2, "castor": 2, "sensor": 2},
    "four_wheeler": {"wheel": 4},
    "walker": {"limb": 4},
    "hybrid": {"wheel": 2, "limb": 2},
}


@pytest.mark.parametrize("name", REFERENCE_ROBOTS)
def test_reference_robot_is_what_the_rules_compose(name: str) -> None:
    design = reference_design(name)
    assert design.viable and not design.rejected
    counts = {k: v for k, v in design.traits.organ_counts.items() if v}
    assert counts == ORGANS[name]
    again = compose_design(design.voxels,
                           [(o.type, o.voxel, o.normal) for o in design.organs],
                           voxel_size=design.voxel_size)
    assert again.to_json() == design.to_json()  # a hand edit that breaks a rule fails here


def test_unknown_reference_robot_lists_the_names() -> None:
    with pytest.raises(ValueError, match="car, car_sensors"):
        reference_design("tank")


def test_placements_go_through_the_organ_rules() -> None:
    car = reference_design("car")
    catalogue, size = Catalogue.default(), car.voxel_size
    # a wheel on the bottom layer would reach below the floor; two organs on one face clash
    organs, rejected = place_organs(car.voxels, [("wheel", (0, 3, -5), (0, 1)),
                                                 ("castor", (3, 0, -4), (1, 0)),
                                                 ("sensor", (3, 0, -4), (1, 0))],
                                    catalogue=catalogue, voxel_size=size)
    assert [o.type for o in organs] == ["castor"]
    assert [(r.type, r.rule) for r in rejected] == [("wheel", "below_floor"),
                                                    ("sensor", "intersects_organ")]


@pytest.mark.parametrize(("placement", "match"), [
    (("wheel", (0, 0, -4), (0, 1)), "not a slot"),  # inside the head column: no voxel
    (("wheel", (1, 3, -4), (1, 0)), "not a slot"),  # that face touches another voxel
    (("wheel", (0, 3, -4), (1, 1)), "not a slot"),  # not a side normal
    (("rocket", (0, 3, -4), (0, 1)), "unknown organ type"),
])
def test_bad_placements_are_refused(placement, match: str) -> None:
    car = reference_design("car")
    with pytest.raises(ValueError, match=match):
        place_organs(car.voxels, [placement], catalogue=Catalogue.default(),
                     voxel_size=car.voxel_size)


def test_compose_design_wants_the_grid_shape() -> None:
    with pytest.raises(ValueError, match=f"\\({N}, {N}, {N}\\)"):
        compose_design(np.zeros((5, 5, 5), dtype=bool), [])
