"""Organ slots and the acceptance rules on hand-made chassis."""

import numpy as np
import pytest

from are_design import Catalogue, find_slots
from are_design.catalogue import ORGAN_TYPES
from are_design.grid import BASE_RING
from are_design.organs import MAX_LIMBS, accept_organs

N = 11
S = 0.0198


def block(z_top):
    """A solid block around the head column, from the floor up to layer z_top."""
    g = np.zeros((N, N, N), dtype=bool)
    g[:, :, : z_top + 6] = True
    g[3:8, 3:8, :] = False
    return g | BASE_RING


def types_of(name):
    return np.full((N, N, N), ORGAN_TYPES.index(name))


def flat():
    return np.zeros((N, N, N))


def test_slots_are_side_faces_with_empty_neighbours_lowest_first():
    g = block(-3)
    slots = find_slots(g, flat())
    zs = [s.voxel[2] for s in slots]
    assert zs == sorted(zs)
    for s in slots:
        x, y, z = (v + 5 for v in s.voxel)
        nx, ny = s.normal
        assert g[x, y, z]
        inside = 0 <= x + nx < N and 0 <= y + ny < N
        assert not inside or not g[x + nx, y + ny, z]
    assert find_slots(g, flat()) == slots  # deterministic


def test_bottom_layer_organs_reach_below_the_floor_and_wheels_fit_one_layer_up(catalogue):
    organs, rejected = accept_organs(block(-3), types_of("wheel"), flat(), catalogue=catalogue,
                                     voxel_size=S)
    assert organs and all(o.voxel[2] >= -4 for o in organs)
    assert {r.rule for r in rejected if r.voxel[2] == -5} <= {"below_floor", "intersects_head"}
    assert all(o.type == "wheel" for o in organs)
    assert len(organs) <= 8


def test_at_most_four_limbs(catalogue):
    organs, rejected = accept_organs(block(5), types_of("limb"), flat(), catalogue=catalogue,
                                     voxel_size=S)
    assert sum(o.type == "limb" for o in organs) == MAX_LIMBS
    assert any(r.rule == "limb_limit" for r in rejected)


def test_an_organ_under_an_overhang_is_not_accessible(catalogue):
    g = np.zeros((N, N, N), dtype=bool)
    g[2:9, 2:9, 0:5] = True  # the ring extruded up to layer z = -1
    g[3:8, 3:8, :] = False
    g[2:9, 1, 4] = True  # a step out over the -y face at z = -1 (support under it at -2)
    organs, rejected = accept_organs(g, types_of("sensor"), flat(), catalogue=catalogue,
                                     voxel_size=S)
    under = [r for r in rejected if r.normal == (0, -1) and r.voxel[1] == -3
             and r.voxel[2] == -4]
    assert {r.rule for r in under} <= {"not_accessible", "intersects_organ"}
    assert sum(r.rule == "not_accessible" for r in under) >= 5
    assert not any(o.normal == (0, -1) and o.voxel[1] == -3 for o in organs)
    # the same chassis without the roof takes a sensor there
    g[2:9, 1, 4] = False
    organs, _ = accept_organs(g, types_of("sensor"), flat(), catalogue=catalogue, voxel_size=S)
    assert any(o.normal == (0, -1) and o.voxel[1] == -3 and o.voxel[2] == -4 for o in organs)


def test_a_voxel_too_small_for_the_head_is_refused(catalogue):
    with pytest.raises(ValueError, match="too narrow"):
        catalogue.check_voxel_size(0.015)
    catalogue.check_voxel_size(S)


def test_a_user_catalogue_with_a_bad_field_is_refused():
    from are_design import FormatError
    with pytest.raises(FormatError, match="missing field"):
        Catalogue.from_json('{"format": "are-catalogue", "version": 1, "components": {}}')


@pytest.mark.parametrize("change, moment", [
    (lambda wheel: wheel.update(mass=1e-30), "2.3e-34"),  # a mass MuJoCo cannot hold
    (lambda wheel: wheel["shapes"][0].update(radius=1e-9, length=1e-9), "1.5e-21"),
])
def test_a_catalogue_part_without_a_valid_inertia_is_refused_when_read(change, moment):
    """A part whose mass and solids give a moment of inertia a simulator refuses is refused
    with the catalogue, in one line, not when a robot carrying it is simulated."""
    import json
    from importlib import resources

    from are_design import FormatError
    from are_design.catalogue import MIN_PRINCIPAL_INERTIA, _smallest_principal_inertia

    doc = json.loads(resources.files("are_design").joinpath("data/components.json").read_text())
    change(doc["components"]["wheel"]["links"][1])
    with pytest.raises(FormatError, match=f"wheel link 1: .* give no valid inertia "
                                          f"\\(smallest principal moment {moment} kg m\\^2"):
        Catalogue.from_json(json.dumps(doc))
    shipped = Catalogue.default()
    wheel = shipped.components["wheel"].links[1]  # one cylinder: m (3 r^2 + l^2) / 12
    assert _smallest_principal_inertia(wheel.mass, wheel.shapes) == pytest.approx(
        0.0045 * (3 * 0.03**2 + 0.008**2) / 12)
    assert min(_smallest_principal_inertia(link.mass, link.shapes)
               for part in shipped.components.values() for link in part.links) \
        > 1e5 * MIN_PRINCIPAL_INERTIA
