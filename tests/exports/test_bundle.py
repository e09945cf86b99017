"""The export bundle on real robots: files, cross-format agreement, atomicity."""

import json
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pxr import Usd, UsdPhysics
from staging_cases import killed_staging

import exports.bundle as bundle_module
from are_design import decode, random_genome
from exports.bundle import ExportError, export_bundle, mesh_files
from exports.stl import check_stl
from exports.urdf import load_urdf_mujoco

SEEDS = [3, 7, 11]


@pytest.fixture(scope="module", params=SEEDS)
def bundle(request, tmp_path_factory):
    genome = random_genome(np.random.default_rng(request.param))
    design = decode(genome)
    out = tmp_path_factory.mktemp("bundle") / "robot"
    return export_bundle(design, out, genome=genome)


def test_bundle_holds_every_file(bundle):
    d = bundle.directory
    for name in ("chassis.stl", "chassis.3mf", "robot.urdf", "robot.usda", "robot.xml",
                 "scene.xml", "design.json", "genome.json", "report.json", "report.md",
                 "preview.png", "bom.csv", "blueprint.csv", "assembly.html", "assembly.pdf",
                 "assembly/views.png"):
        assert (d / name).is_file(), name
    assert sorted(p.name for p in (d / "parts").glob("*.stl"))
    assert json.loads((d / "report.json").read_text())["printable"] == bundle.report.printable


def test_the_scene_stands_the_robot_on_a_floor(bundle):
    """scene.xml (Menagerie's layout) includes robot.xml over a floor touching its lowest
    collision geom, with a light: simulated for a second, the robot neither falls through
    nor jumps."""
    import mujoco

    from are_design.mjspec import lowest_point

    d = bundle.directory
    assert '<include file="robot.xml"/>' in (d / "scene.xml").read_text()
    scene = mujoco.MjModel.from_xml_path(str(d / "scene.xml"))
    robot = mujoco.MjModel.from_xml_path(str(d / "robot.xml"))
    floor = scene.geom("floor")
    assert floor.pos[2] == pytest.approx(lowest_point(robot)) and scene.nlight == 1
    data = mujoco.MjData(scene)
    start = data.qpos[2]
    mujoco.mj_step(scene, data, nstep=round(1.0 / scene.opt.timestep))
    assert abs(data.qpos[2] - start) < 0.02


def test_stl_reads_back_as_the_chassis(bundle):
    chassis = next(v.mesh for v in bundle.model.base.visuals if v.name == "chassis")
    printed = trimesh.load(bundle.directory / "chassis.stl")
    assert printed.is_watertight and printed.body_count == 1
    assert printed.volume == pytest.approx(chassis.volume * 1e9, rel=1e-6)  # millimetres


def test_each_part_file_holds_its_own_solid(bundle):
    """Parts of one organ type are written once and copied: every file still checks out
    against its own link's solid."""
    for link in bundle.model.links:
        for visual in link.visuals:
            check_stl(bundle.directory / mesh_files(bundle.model)[visual.name],
                      visual.mesh.volume * 1e9)
            printed = trimesh.load(bundle.directory / mesh_files(bundle.model)[visual.name])
            assert np.allclose(printed.bounds, visual.mesh.bounds * 1000, atol=1e-3)


def test_3mf_is_the_stl_solid_in_millimetres(bundle):
    stl = trimesh.load(bundle.directory / "chassis.stl")
    scene = trimesh.load(bundle.directory / "chassis.3mf")  # read back by trimesh's reader
    assert scene.units == "millimeter"
    printed = scene.to_geometry()
    assert printed.is_watertight and printed.body_count == 1
    assert printed.volume == pytest.approx(stl.volume, rel=1e-6)  # STL: float32 corners
    assert np.allclose(printed.bounds, stl.bounds, atol=1e-4)
    assert len(printed.faces) == len(stl.faces)
    size = (bundle.directory / "chassis.3mf").stat().st_size
    assert size < (bundle.directory / "chassis.stl").stat().st_size / 3


def test_urdf_usd_mjcf_describe_the_same_robot(bundle):
    assert_same_robot(bundle)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow,
          HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**32 - 1))
def test_random_robots_export_consistently(seed, tmp_path):
    genome = random_genome(np.random.default_rng(seed))
    design = decode(genome)
    assert_same_robot(export_bundle(design, tmp_path / f"r{seed}", genome=genome))


def assert_same_robot(bundle):
    """URDF, MJCF (and MuJoCo loading both) and USD: same links, masses, limits."""
    model = bundle.model
    masses = {link.name: link.inertial.mass for link in model.links}
    urdf = ET.parse(bundle.directory / "robot.urdf").getroot()
    urdf_masses = {link.get("name"): float(link.find("inertial/mass").get("value"))
                   for link in urdf.findall("link")}
    assert urdf_masses.keys() == masses.keys()
    for name, mass in masses.items():
        assert urdf_masses[name] == pytest.approx(mass, abs=1e-9)
    urdf_limits = {j.get("name"): (float(j.find("limit").get("lower")),
                                   float(j.find("limit").get("upper")))
                   for j in urdf.findall("joint") if j.get("type") == "revolute"}
    urdf_axes = {j.get("name"): np.array(j.find("axis").get("xyz").split(), dtype=float)
                 for j in urdf.findall("joint") if j.get("type") in ("revolute", "continuous")}
    assert urdf_axes.keys() == {j.name for j in model.joints if j.kind != "fixed"}

    mj_xml = mujoco.MjModel.from_xml_path(str(bundle.directory / "robot.xml"))
    mj_urdf = load_urdf_mujoco(bundle.directory / "robot.urdf")
    for mj in (mj_xml, mj_urdf):
        assert mj.body_mass.sum() == pytest.approx(model.total_mass, abs=1e-9)
        assert mj.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
        for name, mass in masses.items():
            assert mj.body(name).mass[0] == pytest.approx(mass, abs=1e-9)
        for name, (lo, hi) in urdf_limits.items():
            assert mj.joint(name).range == pytest.approx([lo, hi], abs=1e-9)
        for name, axis in urdf_axes.items():  # both in the child link's frame
            assert mj.joint(name).axis == pytest.approx(axis, abs=1e-9)

    stage = Usd.Stage.Open(str(bundle.directory / "robot.usda"))
    usd_masses = {}
    for prim in stage.Traverse():
        if prim.HasAPI(UsdPhysics.MassAPI) and prim.HasAPI(UsdPhysics.RigidBodyAPI):
            usd_masses[prim.GetName()] = UsdPhysics.MassAPI(prim).GetMassAttr().Get()
    assert usd_masses.keys() == masses.keys()
    for name, mass in masses.items():
        assert usd_masses[name] == pytest.approx(mass, rel=1e-6)  # USD stores float32
    for prim in stage.Traverse():
        if prim.IsA(UsdPhysics.RevoluteJoint) and prim.GetName() in urdf_limits:
            joint = UsdPhysics.RevoluteJoint(prim)
            lo, hi = urdf_limits[prim.GetName()]
            assert joint.GetLowerLimitAttr().Get() == pytest.approx(np.degrees(lo), abs=1e-4)
            assert joint.GetUpperLimitAttr().Get() == pytest.approx(np.degrees(hi), abs=1e-4)


def test_a_non_empty_directory_is_refused(tmp_path):
    design = decode(random_genome(np.random.default_rng(3)))
    (tmp_path / "keep.txt").write_text("mine")
    with pytest.raises(ExportError, match="not empty"):
        export_bundle(design, tmp_path)
    assert (tmp_path / "keep.txt").read_text() == "mine"


def test_a_failed_export_leaves_nothing_behind(tmp_path, monkeypatch):
    design = decode(random_genome(np.random.default_rng(3)))

    def broken(*args, **kwargs):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(bundle_module, "write_usd", broken)
    with pytest.raises(RuntimeError, match="disk on fire"):
        export_bundle(design, tmp_path / "robot")
    assert list(tmp_path.iterdir()) == []


def test_overwrite_replaces(tmp_path):
    design = decode(random_genome(np.random.default_rng(3)))
    target = tmp_path / "robot"
    export_bundle(design, target, formats=["stl"])
    assert not (target / "robot.urdf").exists()
    export_bundle(design, target, overwrite=True)
    assert (target / "robot.urdf").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["robot"]


def test_an_export_is_the_same_bytes_every_time(tmp_path):
    genome = random_genome(np.random.default_rng(7))
    design = decode(genome)
    first = export_bundle(design, tmp_path / "first", genome=genome)
    second = export_bundle(design, tmp_path / "second", genome=genome)
    assert first.files == second.files
    differ = [name for name in first.files if (first.directory / name).read_bytes()
              != (second.directory / name).read_bytes()]
    assert differ == []


def test_the_registry_is_what_formats_offers():
    from are_evo.cli import build_parser

    assert bundle_module.FORMATS == tuple(bundle_module.REGISTRY)
    args = build_parser(full=["export"]).parse_args(["export", "robot.json", "-o", "out"])
    assert args.formats == ",".join(bundle_module.REGISTRY)


def test_an_unknown_format_is_refused_naming_the_known_ones(tmp_path):
    design = decode(random_genome(np.random.default_rng(3)))
    with pytest.raises(ValueError, match="unknown formats \\['gltf'\\]") as refused:
        export_bundle(design, tmp_path / "robot", formats=["stl", "gltf"])
    assert all(name in str(refused.value) for name in bundle_module.REGISTRY)
    assert not (tmp_path / "robot").exists()


# -- writes that cannot destroy or race -----------------------------------------------------


@pytest.fixture(scope="module")
def small():
    return decode(random_genome(np.random.default_rng(3)))


QUICK = ["bom"]  # the files every bundle has and bom.csv: a fraction of a second


def during_the_export(monkeypatch, action):
    """Run ``action(job)`` once the bundle is staged, before the swap."""
    write_all = bundle_module._write_all

    def staged(job, *args):
        files = write_all(job, *args)
        action(job)
        return files

    monkeypatch.setattr(bundle_module, "_write_all", staged)


def assert_no_staging(folder):
    assert not [p for p in folder.iterdir() if p.name.startswith(".are-")]


def test_a_target_filled_during_the_export_is_left_alone(tmp_path, monkeypatch, small):
    target = tmp_path / "robot"

    def user_fills(job):
        target.mkdir()
        (target / "notes.txt").write_text("mine")

    during_the_export(monkeypatch, user_fills)
    with pytest.raises(ExportError) as refused:
        export_bundle(small, target, formats=QUICK)
    assert str(refused.value) == (f"{target}: exists and is not empty; pass overwrite=True "
                                  "to replace it")
    assert [p.name for p in target.iterdir()] == ["notes.txt"]
    assert (target / "notes.txt").read_text() == "mine"
    assert [p.name for p in tmp_path.iterdir()] == ["robot"]


def test_overwrite_refuses_a_folder_the_toolkit_did_not_write(tmp_path, monkeypatch, small):
    target = tmp_path / "robot"
    target.mkdir()
    (target / "notes.txt").write_text("mine")
    with pytest.raises(ExportError, match=r"robot: is not an export bundle \(notes.txt\)"):
        export_bundle(small, target, formats=QUICK, overwrite=True)
    export_bundle(small, tmp_path / "other", formats=QUICK)
    (tmp_path / "other" / "design.json").unlink()  # a bundle the user took a file from
    with pytest.raises(ExportError, match=r"\(design.json \(missing\)\)"):
        export_bundle(small, tmp_path / "other", formats=QUICK, overwrite=True)
    (target / "notes.txt").unlink()  # appears while the export works: left alone
    during_the_export(monkeypatch, lambda job: (target / "notes.txt").write_text("mine"))
    with pytest.raises(ExportError, match=r"robot: is not an export bundle \(notes.txt\)"):
        export_bundle(small, target, formats=QUICK, overwrite=True)
    assert [p.name for p in target.iterdir()] == ["notes.txt"]
    assert_no_staging(tmp_path)


def test_overwrite_puts_back_a_bundle_that_changed_at_the_swap(tmp_path, monkeypatch, small):
    """A file added to the old bundle between the last check and its move aside: the
    moved folder is checked again, put back whole, and the export refused."""
    target = tmp_path / "robot"
    export_bundle(small, target, formats=QUICK)
    before = {p.name: p.read_bytes() for p in target.iterdir()}
    refuse = bundle_module._refuse_foreign
    calls = []

    def then_the_user_writes(place, shown):
        refuse(place, shown)
        calls.append(place)
        if len(calls) == 2:  # the check at the swap has passed
            (place / "notes.txt").write_text("mine")

    monkeypatch.setattr(bundle_module, "_refuse_foreign", then_the_user_writes)
    with pytest.raises(ExportError, match=r"robot: is not an export bundle \(notes.txt\)"):
        export_bundle(small, target, formats=["bom", "blueprint"], overwrite=True)
    assert {p.name: p.read_bytes() for p in target.iterdir()} == {**before,
                                                                  "notes.txt": b"mine"}
    assert_no_staging(tmp_path)


def test_two_writers_into_one_new_target_one_wins(tmp_path, monkeypatch, small):
    import threading

    target = tmp_path / "robot"
    both_staged = threading.Barrier(2, timeout=30)
    during_the_export(monkeypatch, lambda job: both_staged.wait())
    outcomes: dict[str, object] = {}

    def export(formats):
        try:
            outcomes[formats[-1]] = export_bundle(small, target, formats=formats)
        except ExportError as exc:
            outcomes[formats[-1]] = exc

    writers = [threading.Thread(target=export, args=(formats,))
               for formats in (["bom"], ["bom", "blueprint"])]
    for writer in writers:
        writer.start()
    for writer in writers:
        writer.join()
    won = [name for name, what in outcomes.items() if not isinstance(what, Exception)]
    lost = [what for what in outcomes.values() if isinstance(what, Exception)]
    assert len(won) == 1 and len(lost) == 1
    assert str(lost[0]) == (f"{target}: exists and is not empty; pass overwrite=True to "
                            "replace it")
    assert sorted(str(p.relative_to(target)) for p in target.rglob("*")) == list(
        outcomes[won[0]].files)  # the winner's bundle, whole
    assert [p.name for p in tmp_path.iterdir()] == ["robot"]


def test_a_symlinked_target_is_written_through(tmp_path, small):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to("real")
    bundle = export_bundle(small, link, formats=QUICK)
    assert bundle.directory == link and link.is_symlink()
    assert (real / "design.json").is_file()
    export_bundle(small, link, formats=["bom", "blueprint"], overwrite=True)
    assert link.is_symlink() and (real / "blueprint.csv").is_file()
    (real / "notes.txt").write_text("mine")
    with pytest.raises(ExportError, match=r"^.*link: is not an export bundle"):
        export_bundle(small, link, formats=QUICK, overwrite=True)
    assert link.is_symlink() and (real / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "real"]


def test_a_250_byte_target_name_works(tmp_path, small):
    target = tmp_path / ("r" * 250)
    export_bundle(small, target, formats=QUICK)
    export_bundle(small, target, formats=["bom", "blueprint"], overwrite=True)
    assert (target / "blueprint.csv").is_file()
    assert export_bundle(small, tmp_path / ("s" * 255), formats=QUICK).files
    assert sorted(len(p.name) for p in tmp_path.iterdir()) == [250, 255]


def test_a_killed_exports_staging_is_swept_by_the_next(tmp_path, small):
    killed_staging(tmp_path)
    (tmp_path / ".are-0123abcd").mkdir()  # not ours: kept
    export_bundle(small, tmp_path / "robot", formats=QUICK)
    assert sorted(p.name for p in tmp_path.iterdir()) == [".are-0123abcd", "robot"]


def test_errors_name_the_target_not_the_staging_folder(tmp_path, monkeypatch, small):
    import errno

    target = tmp_path / "robot"

    def full(model, path, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(bundle_module, "write_preview", full)
    with pytest.raises(OSError) as failed:
        export_bundle(small, target, formats=QUICK)
    assert failed.value.filename == str(target / "preview.png")

    def unreadable(model, path, **kwargs):
        raise bundle_module.ModelError(f"{path}: does not read back")

    monkeypatch.setattr(bundle_module, "write_preview", unreadable)
    with pytest.raises(bundle_module.ModelError) as failed:
        export_bundle(small, target, formats=QUICK)
    assert str(failed.value) == f"{target / 'preview.png'}: does not read back"
    assert list(tmp_path.iterdir()) == []


def test_the_light_format_names_are_the_registry():
    from exports.bundle import FORMATS, REGISTRY
    from exports.formats import FORMAT_NAMES

    assert FORMAT_NAMES == FORMATS == tuple(REGISTRY)
