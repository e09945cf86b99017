"""The bill of materials: masses equal the RobotModel's, the print-time model, --slice."""

import csv
import io
import math
import os
import stat

import numpy as np
import pytest

from are_design import Genome, build, decode, load_profiles, random_genome
from are_evo.cli import main
from exports.bom import bill_of_materials, design_bill_of_materials
from exports.mounting import mounting_plan
from exports.slicer import SlicerError, find_slicer, parse_gcode_estimate

SEEDS = [3, 7, 11]


@pytest.fixture(scope="module", params=SEEDS)
def robot(request):
    design = decode(random_genome(np.random.default_rng(request.param)))
    return design, build(design)


def test_totals_equal_the_model(robot):
    design, model = robot
    bom = bill_of_materials(model, plan=mounting_plan(design))
    assert bom.total_mass == pytest.approx(model.total_mass, abs=1e-12)
    lines = {line.part: line for line in bom.lines}
    chassis = next(v.mesh for v in model.base.visuals if v.name == "chassis")
    profiles = load_profiles()
    assert lines["chassis"].mass == pytest.approx(profiles.print.mass(chassis,
                                                                      profiles.material("PLA")))
    assert lines["head"].mass == pytest.approx(0.503)
    for kind in {o.type for o in design.organs}:
        organs = [o for o in model.organs if o.type == kind]
        mass = sum(model.link(name).inertial.mass for o in organs for name in o.links)
        assert lines[f"{kind} organ"].count == len(organs)
        assert lines[f"{kind} organ"].mass == pytest.approx(mass, abs=1e-12)
    assert lines["M3 heat-set insert"].count == 2 * len(design.organs)
    assert lines["M3 screw"].count == 2 * len(design.organs)


def test_the_csv_has_every_line_and_the_total(robot):
    design, model = robot
    bom = bill_of_materials(model, plan=mounting_plan(design))
    rows = list(csv.DictReader(io.StringIO(bom.to_csv())))
    assert [r["part"] for r in rows[:-2]] == [line.part for line in bom.lines]
    total = next(r for r in rows if r["part"] == "total")
    assert float(total["mass_g"]) == pytest.approx(model.total_mass * 1000, abs=0.05)
    assert sum(float(r["mass_g"]) for r in rows[:-2] if r["mass_g"]) == pytest.approx(
        model.total_mass * 1000, abs=0.05 * len(rows))
    assert rows[-1]["part"] == "assembly" and rows[-1]["note"].startswith("assemblable")
    chassis = rows[0]
    assert float(chassis["volume_cm3"]) == pytest.approx(bom.chassis.volume * 1e6, abs=0.05)
    assert "| total |" in bom.to_markdown()


def test_print_time_model():
    taz6 = load_profiles().printer("taz6")
    # 1.2 mm x 0.9 mm lines at 40 mm/s would be 43.2 mm3/s: the hot end's 15 mm3/s rules
    assert taz6.flow == pytest.approx(15e-9)
    time = taz6.print_time(300e-6, 0.1386)
    assert time == pytest.approx(600 + math.ceil(0.1386 / 0.0009) * 2.0 + 300e-6 / 15e-9)
    mk4 = load_profiles().printer("mk4")
    assert mk4.flow == pytest.approx(0.00045 * 0.0002 * 0.150)  # under its 15 mm3/s
    with pytest.raises(ValueError, match=">= 0"):
        mk4.print_time(-1.0, 0.1)


def test_the_estimate_says_where_it_comes_from(robot):
    design, model = robot
    for key in ("taz6", "mk4", "x1c"):
        printer = load_profiles().printer(key)
        bom = bill_of_materials(model, plan=mounting_plan(design), printer=printer)
        assert bom.chassis.source.startswith("model:")
        assert 1 < bom.chassis.time / 3600 < 60  # hours: up to 2.5 kg of plastic
        assert bom.chassis.filament_mass == pytest.approx(bom.lines[0].mass)


def fake_slicer(directory, seconds=12345):
    """A stand-in prusa-slicer that writes G-code with PrusaSlicer's estimate comments."""
    script = directory / "prusa-slicer"
    script.write_text("#!/bin/sh\nwhile [ $# -gt 1 ]; do\n  if [ \"$1\" = --output ]; then "
                      "out=$2; fi\n  shift\ndone\n"
                      f"printf '; filament used [mm] = 98765.4\\n; estimated printing time "
                      f"(normal mode) = {seconds // 3600}h {seconds % 3600 // 60}m "
                      f"{seconds % 60}s\\n' > \"$out\"\n")
    script.chmod(script.stat().st_mode | stat.S_IXUSR)
    return script


def test_slice_uses_the_slicers_estimate(tmp_path, monkeypatch):
    fake_slicer(tmp_path)
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    design = decode(random_genome(np.random.default_rng(3)))
    bom = design_bill_of_materials(design, use_slicer=True)
    assert bom.chassis.time == 12345
    assert bom.chassis.filament_length == pytest.approx(98.7654)
    assert bom.chassis.source == "prusa-slicer's estimate"
    assert "prusa-slicer's estimate" in bom.to_markdown()


def test_gcode_estimates_of_both_slicers():
    cura = parse_gcode_estimate(";FLAVOR:Marlin\n;TIME:3600\n;Filament used: 12.5m\n", "x")
    assert (cura.time, cura.filament_length) == (3600.0, 12.5)
    prusa = parse_gcode_estimate("; filament used [mm] = 1500.0\n; estimated printing time "
                                 "(normal mode) = 1d 2h 3m 4s\n", "y")
    assert (prusa.time, prusa.filament_length) == (93784.0, 1.5)
    with pytest.raises(SlicerError, match="no print-time or filament"):
        parse_gcode_estimate("G1 X0\n", "z")


@pytest.fixture
def no_slicer(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    with pytest.raises(SlicerError):
        find_slicer()


def test_slice_without_a_slicer_is_one_line_and_exit_2(no_slicer, tmp_path, capsys):
    genome = tmp_path / "g.json"
    genome.write_text(random_genome(np.random.default_rng(3)).to_json())
    assert main(["bom", str(genome), "--slice"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("are: --slice: no slicer found on PATH")
    assert main(["export", str(genome), "-o", str(tmp_path / "robot"), "--slice"]) == 2
    assert "no slicer found" in capsys.readouterr().err
    assert not (tmp_path / "robot").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.json"]


def test_are_bom_prints_the_table_and_the_csv(tmp_path, capsys):
    genome = tmp_path / "g.json"
    genome.write_text(random_genome(np.random.default_rng(3)).to_json())
    model = build(decode(Genome.from_json(genome.read_text())))
    assert main(["bom", str(genome), "--printer", "x1c"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Bill of materials on Bambu Lab X1C (PLA)")
    assert f"{model.total_mass * 1000:.1f}" in out and "assembly: assemblable" in out
    assert main(["bom", str(genome), "--csv"]) == 0
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert float(next(r for r in rows if r["part"] == "total")["mass_g"]) == pytest.approx(
        model.total_mass * 1000, abs=0.05)


@pytest.mark.parametrize(("make", "args", "problem"), [
    (None, [], "no such file"),
    ("{not json", [], "not JSON"),
    ("ok", ["--printer", "ender3"], "--printer: unknown printer 'ender3'"),
])
def test_are_bom_bad_input_exits_2(make, args, problem, tmp_path, capsys):
    path = tmp_path / "robot.json"
    if make == "ok":
        path.write_text(random_genome(np.random.default_rng(3)).to_json())
    elif make:
        path.write_text(make)
    assert main(["bom", str(path), *args]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1
    assert problem in captured.err and captured.err.startswith("are: ")
