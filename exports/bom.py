"""The bill of materials of one robot (``bom.csv``, a table in ``report.md``, ``are bom``).

Masses come from the ``RobotModel`` (the chassis from its solid's volume and the material
profile, every bought part from its links), so the total is the model's mass. The chassis
line also gives its volume, filament and print time: the printer profile's model
(:meth:`are_design.print_profiles.Printer.print_time`) or, with ``slice=True``, an installed
slicer's own estimate (:mod:`exports.slicer`). Fasteners are listed per organ mount; they
are not in the model, and carry no mass here.
"""

from __future__ import annotations

import csv
import io
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

from are_design.build import build
from are_design.catalogue import Catalogue
from are_design.design import Design
from are_design.mount_holes import MountHoles
from are_design.print_profiles import Material, Printer, load_profiles
from are_design.robot_model import RobotModel
from exports.files import spreadsheet_cell
from exports.mounting import MountingPlan, mounting_plan
from exports.slicer import SlicerEstimate, find_slicer, slice_estimate
from exports.stl import write_stl

_HOLES = MountHoles()
FASTENERS = (
    ("M3 heat-set insert", 2, f"5.7 mm long, in the {_HOLES.diameter * 1000:.1f} mm x "
     f"{_HOLES.depth * 1000:g} mm holes of the face"),
    ("M3 screw", 2, "socket head (ISO 4762), connector foot + 5 mm long"),
)
"""What each organ's mount takes: (fastener, count per mount, specification)."""
COLUMNS = ("part", "kind", "count", "unit_mass_g", "mass_g", "volume_cm3", "filament_m",
           "print_time_h", "note")


@dataclass(frozen=True)
class BomLine:
    """One line: ``count`` of a part (kind ``printed``, ``bought`` or ``fastener``), each of
    ``unit_mass`` kg (None: not modelled)."""

    part: str
    kind: str
    count: int
    unit_mass: float | None
    note: str = ""

    @property
    def mass(self) -> float | None:
        """Mass of the line, kg (None for fasteners)."""
        return None if self.unit_mass is None else self.unit_mass * self.count


@dataclass(frozen=True)
class PrintEstimate:
    """The printed chassis: solid volume (m^3), filament length (m) and mass (kg), height on
    the bed (m), print time (s), and where the time came from."""

    volume: float
    filament_length: float
    filament_mass: float
    height: float
    time: float
    source: str


@dataclass(frozen=True)
class BillOfMaterials:
    """Every part of one robot, the chassis print and whether it can be assembled."""

    printer: str
    material: str
    lines: tuple[BomLine, ...]
    chassis: PrintEstimate
    assembly: str
    assemblable: bool

    @property
    def total_mass(self) -> float:
        """Mass of every modelled part, kg: the RobotModel's total mass."""
        return sum(line.mass for line in self.lines if line.mass is not None)

    def _rows(self) -> list[list[str]]:
        rows = []
        for line in self.lines:
            printed = line.kind == "printed"
            rows.append([
                line.part, line.kind, str(line.count),
                "" if line.unit_mass is None else f"{line.unit_mass * 1000:.1f}",
                "" if line.mass is None else f"{line.mass * 1000:.1f}",
                f"{self.chassis.volume * 1e6:.1f}" if printed else "",
                f"{self.chassis.filament_length:.1f}" if printed else "",
                f"{self.chassis.time / 3600:.2f}" if printed else "", line.note])
        rows.append(["total", "", str(sum(line.count for line in self.lines)), "",
                     f"{self.total_mass * 1000:.1f}", "", "",
                     f"{self.chassis.time / 3600:.2f}", "all modelled parts; fasteners "
                     "not weighed"])
        return rows

    def to_csv(self) -> str:
        """``bom.csv``: a header, one row per line, a total row and an assembly row."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(COLUMNS)
        writer.writerows([spreadsheet_cell(cell) for cell in row] for row in self._rows())
        writer.writerow(["assembly", "check", "", "", "", "", "", "",
                         spreadsheet_cell(self.assembly)])
        return buffer.getvalue()

    def to_markdown(self) -> str:
        """A section for ``report.md``: the table, the print estimate, the assembly verdict."""
        lines = ["# Bill of materials", "",
                 f"Printer {self.printer}, material {self.material}. Chassis: "
                 f"{_print_line(self.chassis)}.", "",
                 "| part | kind | count | unit mass (g) | mass (g) | volume (cm3) | "
                 "filament (m) | print time (h) | note |",
                 "|---|---|---|---|---|---|---|---|---|"]
        lines += ["| " + " | ".join(row) + " |" for row in self._rows()]
        lines += ["", f"**Assembly**: {self.assembly}."]
        return "\n".join(lines) + "\n"

    def to_text(self) -> str:
        """An aligned table for the terminal."""
        head = ["part", "kind", "count", "unit g", "mass g", "note"]
        body = [[r[0], r[1], r[2], r[3], r[4], r[8]] for r in self._rows()]
        widths = [max(len(row[i]) for row in [head, *body]) for i in range(5)]
        out = [f"Bill of materials on {self.printer} ({self.material})"]
        for row in [head, *body]:
            cells = [row[i].ljust(widths[i]) if i < 2 else row[i].rjust(widths[i])
                     for i in range(5)]
            out.append("  " + "  ".join(cells) + ("  " + row[5] if row[5] else ""))
        out += [f"chassis: {_print_line(self.chassis)}", f"assembly: {self.assembly}"]
        return "\n".join(out)


def _print_line(est: PrintEstimate) -> str:
    hours, minutes = divmod(round(est.time / 60), 60)
    return (f"{est.volume * 1e6:.1f} cm3 solid, {est.filament_length:.1f} m of filament "
            f"({est.filament_mass * 1000:.0f} g), {est.height * 1000:.1f} mm high, about "
            f"{hours} h {minutes:02d} min ({est.source})")


def print_estimate(model: RobotModel, *, printer: Printer, material: Material,
                   sliced: SlicerEstimate | None = None) -> PrintEstimate:
    """The chassis' volume, filament, height and print time.

    Args:
        model: the robot; its ``chassis`` visual is the printed part, printed as exported
            (+z up).
        printer: the printer profile (its print-time model).
        material: the material (density, filament diameter).
        sliced: a slicer's estimate; when given, its time and filament length are used.

    Returns:
        the estimate, saying where the time comes from.
    """
    mesh = model.chassis
    volume = float(mesh.volume)
    extruded = load_profiles().print.extruded_volume(mesh)
    height = float(mesh.extents[2])
    area = math.pi * (material.filament_diameter / 2) ** 2
    if sliced is not None:
        length, time, source = sliced.filament_length, sliced.time, f"{sliced.slicer}'s estimate"
    else:
        length, time = extruded / area, printer.print_time(extruded, height)
        source = (f"model: {printer.flow * 1e9:.1f} mm3/s, {printer.layer_time:g} s per "
                  f"layer, {printer.start_time / 60:g} min start")
    return PrintEstimate(volume, length, length * area * material.density, height, time, source)


def bill_of_materials(model: RobotModel, *, plan: MountingPlan, printer: Printer | None = None,
                      sliced: SlicerEstimate | None = None) -> BillOfMaterials:
    """The bill of materials of a robot.

    Args:
        model: the robot (masses from its links; the chassis in the model's material).
        plan: its mounting plan (the assembly verdict).
        printer: the printer profile (default: the shipped default).
        sliced: a slicer's estimate for the chassis, if one was run.

    Returns:
        the bill: chassis, head, one line per organ type and mass, fasteners.
    """
    profiles = load_profiles()
    printer = printer or profiles.printer()
    material = profiles.material(model.material)
    chassis = print_estimate(model, printer=printer, material=material, sliced=sliced)
    head = next(v.mesh for v in model.base.visuals if v.name == "head")
    chassis_mass = profiles.print.mass(model.chassis, material)  # as the model's base has it
    size = " x ".join(f"{v * 1000:g}" for v in head.extents)
    lines = [BomLine("chassis", "printed", 1, chassis_mass,
                     f"{material.name}; print as exported (+z up), no support"),
             BomLine("head", "bought", 1, model.base.inertial.mass - chassis_mass,
                     f"computer, battery and PCBs; box {size} mm")]
    masses = {link.name: link.inertial.mass for link in model.links}
    groups: dict[tuple[str, float], list] = {}
    for organ in model.organs:
        mass = sum(masses[name] for name in organ.links)
        groups.setdefault((organ.type, mass), []).append(organ)
    for (kind, mass), organs in groups.items():
        parts = ", ".join(name.split("_", 1)[1] for name in organs[0].links)
        numbers = " ".join(str(o.index) for o in organs)
        lines.append(BomLine(f"{kind} organ", "bought", len(organs), mass,
                             f"connector included; links {parts}; organs {numbers}"))
    for fastener, per_mount, spec in FASTENERS:
        if model.organs:
            lines.append(BomLine(fastener, "fastener", per_mount * len(model.organs), None,
                                 f"{spec}; {per_mount} per organ mount"))
    return BillOfMaterials(printer.name, material.name, tuple(lines), chassis,
                           plan.verdict(), plan.assemblable)


def design_bill_of_materials(design: Design, *, catalogue: Catalogue | None = None,
                             printer: Printer | None = None, use_slicer: bool = False
                             ) -> BillOfMaterials:
    """Build a design's robot and its bill of materials (what ``are bom`` prints).

    Args:
        design: the design.
        catalogue: the component catalogue (default: shipped).
        printer: the printer profile (default: the shipped default).
        use_slicer: take the chassis' print time and filament from an installed slicer.

    Returns:
        the bill of materials.

    Raises:
        SlicerError: ``use_slicer`` and no slicer is installed, or it failed.
    """
    if use_slicer:
        find_slicer()  # before any work
    catalogue = catalogue or Catalogue.default()
    model = build(design, catalogue=catalogue)
    printer = printer or load_profiles().printer()
    sliced = None
    if use_slicer:
        with tempfile.TemporaryDirectory(prefix="are-bom-") as tmp:
            stl = write_stl(model.chassis, Path(tmp) / "chassis.stl")
            sliced = slice_estimate(stl, printer, load_profiles().material(model.material))
    return bill_of_materials(model, plan=mounting_plan(design, catalogue=catalogue),
                             printer=printer, sliced=sliced)


__all__ = ["COLUMNS", "FASTENERS", "BillOfMaterials", "BomLine", "PrintEstimate",
           "bill_of_materials", "design_bill_of_materials", "print_estimate"]
