"""The slicer call: the printer profile's bed and height on each slicer's command line,
the same settings in the bundle's print.ini, and (where PrusaSlicer is installed, as in
CI) one bundle sliced for real, by --slice and by the README's command."""

from __future__ import annotations

import csv
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from are_design import decode, random_genome
from are_design.print_profiles import load_profiles
from are_evo.cli import main
from exports.bom import design_bill_of_materials
from exports.bundle import export_bundle, foreign_entry
from exports.slicer import CONFIG, prusa_config, prusa_settings, slicer_command, slicing_command

README = Path(__file__).resolve().parents[2] / "README.md"

PROFILES = load_profiles()
PRINTERS = ["taz6", "mk4", "x1c"]
TIME_FACTOR = 1.5
"""PrusaSlicer's print time over the model's, for the default printer (TAZ 6), lies within
[1 / TIME_FACTOR, TIME_FACTOR]: measured with Debian's prusa-slicer 2.5.0 at 1.01, 1.01
and 1.00 for seeds 3, 7 and 11 once it is told the hot end's flow (docs/fabrication.md)."""


def _mm(printer_key: str) -> np.ndarray:
    return np.array(PROFILES.printer(printer_key).build_volume) * 1000


def _command(kind: str, key: str) -> list[str]:
    return slicer_command(kind, "slicer", "part.stl", "part.gcode",
                          printer=PROFILES.printer(key), material=PROFILES.material())


@pytest.mark.parametrize("key", PRINTERS)
def test_prusaslicer_is_told_the_printers_bed_and_height(key: str) -> None:
    cmd = _command("prusa", key)
    options = dict(arg[2:].split("=", 1) for arg in cmd if arg.startswith("--") and "=" in arg)
    corners = np.array([p.split("x") for p in options["bed-shape"].split(",")], dtype=float)
    width, depth, height = _mm(key)
    assert corners == pytest.approx(np.array([[0, 0], [width, 0], [width, depth], [0, depth]]))
    assert float(options["max-print-height"]) == pytest.approx(height)
    printer = PROFILES.printer(key)
    assert float(options["nozzle-diameter"]) == pytest.approx(printer.nozzle * 1000)
    assert float(options["layer-height"]) == pytest.approx(printer.layer_height * 1000)
    assert cmd[0] == "slicer" and cmd[-3:] == ["--output", "part.gcode", "part.stl"]


@pytest.mark.parametrize("key", PRINTERS)
def test_curaengine_is_told_the_printers_machine_size(key: str) -> None:
    cmd = _command("cura", key)
    settings = dict(cmd[i + 1].split("=", 1) for i, arg in enumerate(cmd) if arg == "-s")
    width, depth, height = _mm(key)
    assert float(settings["machine_width"]) == pytest.approx(width)
    assert float(settings["machine_depth"]) == pytest.approx(depth)
    assert float(settings["machine_height"]) == pytest.approx(height)
    assert settings["support_enable"] == "false"
    assert cmd[cmd.index("-l") + 1] == "part.stl" and cmd[cmd.index("-o") + 1] == "part.gcode"


@pytest.mark.parametrize("key", PRINTERS)
def test_print_ini_holds_what_prusaslicer_is_told(key: str) -> None:
    printer, material = PROFILES.printer(key), PROFILES.material()
    text = prusa_config(printer, material)
    assert slicing_command() in text and printer.name in text
    ini = dict(line.split(" = ", 1) for line in text.splitlines() if not line.startswith("#"))
    assert ini == prusa_settings(printer, material)
    options = {arg[2:].split("=", 1)[0].replace("-", "_"): arg.split("=", 1)[1]
               for arg in _command("prusa", key) if arg.startswith("--") and "=" in arg}
    assert options == ini  # one source: the command line and print.ini say the same
    assert ini["support_material"] == "0" and ini["fill_density"] == "20%"
    assert ini["temperature"] == f"{material.nozzle_temperature:g}"


def test_a_bundle_with_the_print_files_carries_print_ini(tmp_path: Path) -> None:
    design = decode(random_genome(np.random.default_rng(3)))
    bundle = export_bundle(design, tmp_path / "my robot", formats=["stl"])
    assert CONFIG in bundle.files and foreign_entry(bundle.directory) is None
    assert (bundle.directory / CONFIG).read_text() == prusa_config(PROFILES.printer(),
                                                                    PROFILES.material())
    assert bundle.slicing_command == f"cd '{tmp_path}/my robot' && {slicing_command()}"
    assert f"`{slicing_command()}`" in (bundle.directory / "report.md").read_text()
    bare = export_bundle(design, tmp_path / "bare", formats=["bom"])
    assert CONFIG not in bare.files and bare.slicing_command is None
    assert "# Slicing" not in (bare.directory / "report.md").read_text()


def test_the_readme_gives_the_bundles_slicing_command() -> None:
    assert f"`{slicing_command()}`" in README.read_text()


def test_an_unknown_slicer_kind_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown slicer kind 'slic3r'"):
        _command("slic3r", "taz6")


@pytest.mark.skipif(shutil.which("prusa-slicer") is None and not os.environ.get("CI"),
                    reason="no prusa-slicer on PATH (.ci/run installs Debian's prusa-slicer; "
                    "under CI this test runs, and fails without it)")
def test_prusaslicer_slices_a_bundle_near_the_print_time_model(tmp_path: Path, capsys) -> None:
    genome = random_genome(np.random.default_rng(11))
    (tmp_path / "genome.json").write_text(genome.to_json())
    out = tmp_path / "robot"
    assert main(["export", str(tmp_path / "genome.json"), "-o", str(out), "--slice"]) == 0
    assert capsys.readouterr().out.endswith(f"slice it: cd {out} && {slicing_command()}\n")
    # the README's command, as written, in the bundle (not on PrusaSlicer's default
    # printer, whose bed the chassis does not fit: "Objects could not fit on the bed")
    done = subprocess.run(slicing_command().split(), cwd=out, capture_output=True, text=True,
                          timeout=120, check=False)
    assert done.returncode == 0, done.stderr[-500:]
    assert "; estimated printing time" in (out / "chassis.gcode").read_text()
    assert "prusa-slicer's estimate" in (out / "report.md").read_text()
    with (out / "bom.csv").open() as f:
        chassis = next(row for row in csv.DictReader(f) if row["part"] == "chassis")
    sliced_h = float(chassis["print_time_h"])
    model_h = design_bill_of_materials(decode(genome)).chassis.time / 3600
    assert 1 / TIME_FACTOR <= sliced_h / model_h <= TIME_FACTOR, (sliced_h, model_h)
    # the plastic PrusaSlicer lays, told the print settings, is what the model's chassis
    # weighs (benchmarks/bench_mass.py: within 10 % on 20 designs per printer)
    material = PROFILES.material()
    laid = float(chassis["filament_m"]) * np.pi * (material.filament_diameter / 2) ** 2 \
        * material.density
    assert float(chassis["mass_g"]) / 1000 == pytest.approx(laid, rel=0.10)
    # PrusaSlicer reads chassis.3mf as the same solid as chassis.stl, in millimetres
    info = {}
    for name in ("chassis.stl", "chassis.3mf"):
        text = subprocess.run(["prusa-slicer", "--info", str(out / name)], capture_output=True,
                              text=True, check=True, timeout=120).stdout
        info[name] = {k: float(v) for k, v in re.findall(r"^(size_[xyz]|volume) = ([\d.]+)",
                                                         text, re.M)}
    assert info["chassis.3mf"].keys() == {"size_x", "size_y", "size_z", "volume"}
    for key, value in info["chassis.stl"].items():
        assert info["chassis.3mf"][key] == pytest.approx(value, rel=1e-5), key
