"""blueprint.csv: ARE's layout, its convention, and the write -> read round trip."""

import numpy as np
import pytest
from mounting_cases import hook_catalogue, hook_design

from are_design import Design, build, decode, random_genome
from exports.blueprint import parse_blueprint, read_blueprint, write_blueprint
from exports.mounting import mounting_plan
from exports.stl import write_stl


def export(design, tmp_path, catalogue=None):
    model = build(design, catalogue=catalogue)
    plan = mounting_plan(design, catalogue=catalogue)
    write_blueprint(model, tmp_path / "blueprint.csv", plan=plan, catalogue=catalogue)
    write_stl(model.base.visuals[0].mesh, tmp_path / "chassis.stl")
    return model, plan


def mount_poses(model):
    poses = model.link_poses()
    return [poses[organ.links[0]] for organ in model.organs]


@pytest.mark.parametrize("seed", [3, 7])
def test_round_trip_gives_the_same_robot(seed, tmp_path):
    design = decode(random_genome(np.random.default_rng(seed)))
    model, _ = export(design, tmp_path)
    back, rebuilt = read_blueprint(tmp_path / "blueprint.csv", tmp_path / "chassis.stl")
    assert np.array_equal(back.voxels, design.voxels)
    assert [o.type for o in back.organs] == [o.type for o in design.organs]
    for a, b in zip(mount_poses(model), mount_poses(rebuilt), strict=True):
        assert np.abs(a - b).max() < 1e-9
    assert [link.name for link in rebuilt.links] == [link.name for link in model.links]
    for a, b in zip(model.links, rebuilt.links, strict=True):
        assert b.inertial.mass == pytest.approx(a.inertial.mass, abs=1e-9)
    assert rebuilt.total_mass == pytest.approx(model.total_mass, abs=1e-9)


def test_rows_follow_the_mounting_order(tmp_path):
    design = decode(random_genome(np.random.default_rng(11)))
    design = Design(design.voxels, design.organs[::-1], (), design.voxel_size, True, "", {})
    model, plan = export(design, tmp_path)
    organs = [p for p in plan.order if p >= 0]
    assert organs != sorted(organs)  # this robot's listed order is not a mounting order
    back, rebuilt = read_blueprint(tmp_path / "blueprint.csv", tmp_path / "chassis.stl")
    assert back.organs == tuple(design.organs[k] for k in organs)
    for k, pose in zip(organs, mount_poses(rebuilt), strict=True):
        assert np.abs(mount_poses(model)[k] - pose).max() < 1e-9


def test_the_convention_head_centre_and_extrinsic_xyz(tmp_path):
    design = decode(random_genome(np.random.default_rng(3)))
    export(design, tmp_path)
    rows = parse_blueprint((tmp_path / "blueprint.csv").read_text())
    assert rows[0] == (0, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    codes = {"wheel": 1, "sensor": 2, "limb": 3, "castor": 4}
    head_centre = np.array([0.0, 0.0, 0.055])  # the 110 mm head stands on the floor
    for row, organ in zip(rows[1:], design.organs, strict=True):
        assert row[1] == codes[organ.type]
        assert np.allclose(np.array(row[2:5]) + head_centre, organ.position, atol=1e-12)
        rx, ry, rz = row[5:]
        c, s = np.cos, np.sin
        rot_x = np.array([[1, 0, 0], [0, c(rx), -s(rx)], [0, s(rx), c(rx)]])
        rot_y = np.array([[c(ry), 0, s(ry)], [0, 1, 0], [-s(ry), 0, c(ry)]])
        rot_z = np.array([[c(rz), -s(rz), 0], [s(rz), c(rz), 0], [0, 0, 1]])
        assert np.allclose(rot_z @ rot_y @ rot_x, organ.rotation, atol=1e-12)
    assert (tmp_path / "blueprint.csv").read_text().count("\n") == len(design.organs) + 1


def test_a_custom_catalogue_round_trips(tmp_path):
    catalogue = hook_catalogue()
    model, _ = export(hook_design(), tmp_path, catalogue)
    _, rebuilt = read_blueprint(tmp_path / "blueprint.csv", tmp_path / "chassis.stl",
                                catalogue=catalogue)
    assert rebuilt.total_mass == pytest.approx(model.total_mass, abs=1e-9)


@pytest.mark.parametrize(("text", "problem"), [
    ("", "no rows"),
    ("0,0,0,0,0,0,0\n", "expected 8 fields"),
    ("0,0,0,0,0,0,0,0\n0,7,0,0,0,0,0,0\n", "unknown type 7"),
    ("0,1,0,0,0,0,0,0\n", r"line \d: the head \(type 0\) must be the first row"),
    ("0,0,0,0,0,0,0,0\n0,0,0,0,0,0,0,0\n", r"line \d: the head \(type 0\) must be the first row"),
    ("0,0,0,0,0,0,0,0\n0,1,nan,0,0,0,0,0\n", "finite"),
    ("0,0,0,0,0,0,0,0\n0,1,x,0,0,0,0,0\n", "fields must be numbers"),
    ("1,0,0,0,0,0,0,0\n", "first field must be 0"),
])
def test_bad_rows_name_the_line(text, problem):
    with pytest.raises(ValueError, match=problem):
        parse_blueprint(text, source="bp.csv")


def test_an_organ_off_the_grid_or_a_wrong_voxel_size_is_refused(tmp_path):
    design = decode(random_genome(np.random.default_rng(3)))
    export(design, tmp_path)
    lines = (tmp_path / "blueprint.csv").read_text().splitlines()
    fields = lines[1].split(",")
    fields[2] = repr(float(fields[2]) + 0.001)
    (tmp_path / "moved.csv").write_text("\n".join([lines[0], ",".join(fields), *lines[2:]]))
    with pytest.raises(ValueError, match=r"moved.csv: line 2: the organ is not on a voxel"):
        read_blueprint(tmp_path / "moved.csv", tmp_path / "chassis.stl")
    with pytest.raises(ValueError, match="voxel"):
        read_blueprint(tmp_path / "blueprint.csv", tmp_path / "chassis.stl", voxel_size=0.021)
