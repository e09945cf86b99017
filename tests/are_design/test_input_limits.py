"""Inputs refused up front: voxel sizes the catalogue's robots cannot be made with, and
catalogue link names that would become unsafe file names."""

import json
import math
from importlib import resources

import numpy as np
import pytest

from are_design import Catalogue, FormatError, Genome, build, compose_design, decode, random_genome
from are_design.chassis import MountHoles, chassis_solid
from are_design.grid import BASE_RING

SHIPPED = resources.files("are_design").joinpath("data/components.json").read_text()
RANGE = "use a voxel size from 18.40 to 909.09 mm (the range of catalogue 'ARE default')"


@pytest.fixture(scope="module")
def genome() -> Genome:
    return random_genome(np.random.default_rng(1))


def test_the_shipped_range_is_the_mount_holes_and_the_corridors(catalogue):
    lo, hi = catalogue.voxel_size_range()
    assert lo == pytest.approx(0.0184) and lo == MountHoles().smallest_voxel
    assert hi == pytest.approx(10.0 / 11)  # the 11-voxel chassis under the 10 m corridor top
    assert (max(catalogue.head_size[:2]) + 2 * catalogue.head_clearance) / 5 < lo


@pytest.mark.parametrize("size, message", [
    (math.nan, "voxel size nan m is not a positive finite length"),
    (math.inf, "voxel size inf m is not a positive finite length"),
    (-0.0198, "is not a positive finite length"),
    (0.0, "is not a positive finite length"),
    (1e308, "voxel size 1e[+]308 m: the robot would reach above 10 m"),
    (0.95, "voxel size 0.95 m: the robot would reach above 10 m"),
    (0.0172, "voxel size 17.20 mm: a voxel face is too small for the mount holes"),
    (0.0175, "voxel size 17.50 mm: a voxel face is too small for the mount holes"),
    (0.0183999, "too small for the mount holes"),
    (0.015, "gives a 75.0 mm head column, too narrow for the 84 mm head"),
    ("0.0198", "voxel size '0.0198' is not a number of metres"),
    (True, "voxel size True is not a number of metres"),
])
def test_decode_refuses_a_voxel_size_it_cannot_make_in_one_line(genome, size, message):
    with pytest.raises(ValueError, match=message) as exc:
        decode(genome, voxel_size=size)
    assert str(exc.value).endswith(RANGE) and "\n" not in str(exc.value)
    with pytest.raises(ValueError, match=message):
        compose_design(BASE_RING, [], voxel_size=size)


@pytest.mark.parametrize("size", [0.0184, 0.0198, np.float64(0.02), 0.9, 10.0 / 11])
def test_sizes_inside_the_range_decode(genome, size):
    assert decode(genome, voxel_size=size).voxel_size == size


def test_the_smallest_voxel_builds_with_its_mounts(genome):
    design = decode(genome, voxel_size=0.0184)
    assert design.organs
    model = build(design)
    chassis = next(v.mesh for v in model.base.visuals if v.name == "chassis")
    assert chassis.is_watertight


def test_the_hole_check_and_the_smallest_voxel_agree():
    for hole in (MountHoles(), MountHoles(spacing=0.016), MountHoles(depth=0.02),
                 MountHoles(diameter=0.003, wall=0.002)):
        hole.check(hole.smallest_voxel)
        with pytest.raises(ValueError, match="leave walls"):
            hole.check(hole.smallest_voxel - 1e-6)
    design = decode(random_genome(np.random.default_rng(2)), voxel_size=0.0184)
    mounts = [(np.array(o.position), np.array(o.rotation)) for o in design.organs]
    assert chassis_solid(design.voxels, 0.0184, mounts).hole_count == 2 * len(mounts)


def _catalogue_doc() -> dict:
    return json.loads(SHIPPED)


def test_a_catalogue_with_a_wider_head_needs_larger_voxels(genome):
    doc = _catalogue_doc()
    doc["head"]["size"] = [0.1, 0.1, 0.11]
    doc["name"] = "wide head"
    wide = Catalogue.from_json(json.dumps(doc))
    assert wide.voxel_size_range()[0] == pytest.approx(0.0204)
    with pytest.raises(ValueError, match=r"too narrow for the 100 mm head.*from 20\.40 to "
                                         r"909\.09 mm \(the range of catalogue 'wide head'\)"):
        decode(genome, voxel_size=0.0198, catalogue=wide)
    assert decode(genome, voxel_size=0.0205, catalogue=wide).voxel_size == 0.0205


def test_a_catalogue_with_longer_organs_has_a_lower_ceiling():
    doc = _catalogue_doc()
    doc["components"]["castor"]["links"][0]["shapes"][0]["size"][1] = 2.0  # 1 m up
    tall = Catalogue.from_json(json.dumps(doc))
    hi = tall.voxel_size_range()[1]
    assert hi < 10.0 / 11 and hi == pytest.approx((10.0 - (1.0 - 0.0131)) / 10.5)
    with pytest.raises(ValueError, match="above 10 m"):
        tall.check_voxel_size(0.9)


# -- catalogue link names -------------------------------------------------------------------


def _with_link_name(name, component: str = "limb", k: int = 1) -> str:
    doc = _catalogue_doc()
    doc["components"][component]["links"][k]["name"] = name
    return json.dumps(doc)


UP = "../"  # a hostile name climbs: spelt with it, so that no file here names a real path


@pytest.mark.parametrize("name", [UP + "x", "a/b", "a\\b", "..", ".", "", "a\x00b", "x.stl",
                                  " upper", "up per", "upper\n", "C:x", "é", "a" * 65,
                                  "$HOME", "*", 3, None, ["upper"]])
def test_a_link_name_unsafe_as_a_file_name_is_refused(name):
    with pytest.raises(FormatError, match=r"^components\.limb\.links\[1\]\.name .*: a link "
                                          "name becomes a file name") as exc:
        Catalogue.from_json(_with_link_name(name))
    assert "\n" not in str(exc.value) and "1 to 64 ASCII letters, digits or '_'" in str(exc.value)


def test_link_names_of_one_component_must_differ_ignoring_case():
    with pytest.raises(FormatError, match=r"components\.limb\.links\[2\]\.name 'Upper': link 1 "
                                          "has the same name"):
        Catalogue.from_json(_with_link_name("Upper", k=2))


@pytest.mark.parametrize("name", ["upper", "Upper_2", "x", "a" * 64, "0"])
def test_safe_link_names_are_kept(name):
    catalogue = Catalogue.from_json(_with_link_name(name))
    assert catalogue.components["limb"].links[1].name == name


def test_a_missing_link_name_is_a_missing_field():
    doc = _catalogue_doc()
    del doc["components"]["wheel"]["links"][0]["name"]
    with pytest.raises(FormatError, match="missing field 'name'"):
        Catalogue.from_json(json.dumps(doc))
