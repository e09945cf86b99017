"""The bill of materials of one robot (``bom.csv``, a table in ``report.md``, ``are bom``).

Masses come from the ``RobotModel`` (the chassis from its solid's volume and the material
profile, every bought part from its links), so the total is the model's mass. The chassis
line also gives its volume, filament and print time: the printer profile's model
(:meth:`are_design.print_profiles.Printer.print_time`) or, with ``slice=True``, an installed
slicer's own estimate (:mod:`exports.slicer`). Fasteners are listed per organ mount; they
are not in the model, and carry no mass here.

Each bought line carries its sourcing from the catalogue (supplier, part number, unit
cost: :class:`are_design.catalogue.Sourcing`), the chassis its filament at the material
profile's price per kg; the total cost adds the known ones and says how many lines have
none (:class:`CostTotal`). The shipped catalogue and profiles know no price: the columns
are there, empty, for a catalogue of one's own.
"""

from __future__ import annotations

import csv
import io
import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from are_design.build import build
from are_design.catalogue import Catalogue, Sourcing, default_catalogue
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
           "print_time_h", "supplier", "part_number", "unit_cost", "cost", "currency", "note")
"""bom.csv's columns: ``unit_cost`` and ``cost`` (count x unit cost) in ``currency``, empty
where the catalogue (or, for the chassis, the material profile) gives no price."""


@dataclass(frozen=True)
class BomLine:
    """One line: ``count`` of a part (kind ``printed``, ``bought`` or ``fastener``), each of
    ``unit_mass`` kg (None: not modelled), and where it comes from (``sourcing``: the
    catalogue's supplier, part number and unit cost; for the printed chassis its filament
    at the material's price per kg; unknown by default)."""

    part: str
    kind: str
    count: int
    unit_mass: float | None
    note: str = ""
    sourcing: Sourcing = field(default_factory=Sourcing)

    @property
    def mass(self) -> float | None:
        """Mass of the line, kg (None for fasteners)."""
        return None if self.unit_mass is None else self.unit_mass * self.count

    @property
    def cost(self) -> float | None:
        """Cost of the line, ``count`` times the unit cost, in ``sourcing.currency``
        (None: no unit cost known)."""
        unit = self.sourcing.unit_cost
        return None if unit is None else unit * self.count


@dataclass(frozen=True)
class CostTotal:
    """The cost of the lines whose unit cost is known: ``total`` in ``currency`` (None when
    no line has a cost, or they are in more than one currency: ``currencies`` lists them),
    over ``priced`` of the ``lines``; ``unpriced_parts`` counts the parts of the others."""

    total: float | None
    currency: str
    currencies: tuple[str, ...]
    priced: int
    lines: int
    unpriced_parts: int

    def describe(self) -> str:
        """One phrase: the total and how many lines (and parts) have no unit cost."""
        if len(self.currencies) > 1:
            head = f"costs in {', '.join(self.currencies)}, not added"
        elif self.total is None:
            return f"no unit cost known for any of the {self.lines} lines"
        else:
            head = f"{self.total:.2f} {self.currency}"
        if self.priced == self.lines:
            return f"{head}, over all {self.lines} lines"
        return (f"{head}, over the {self.priced} of {self.lines} lines with a unit cost; "
                f"{self.lines - self.priced} lines ({self.unpriced_parts} parts) have none")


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


def _money(value: float | None) -> str:
    return "" if value is None else f"{value:.2f}"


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

    @property
    def total_cost(self) -> CostTotal:
        """The cost of the lines with a known unit cost, and how many have none."""
        priced = [line for line in self.lines if line.cost is not None]
        currencies = tuple(sorted({line.sourcing.currency for line in priced}))
        total = (sum(line.cost for line in priced if line.cost is not None)
                 if len(currencies) == 1 else None)
        return CostTotal(total, currencies[0] if len(currencies) == 1 else "", currencies,
                         len(priced), len(self.lines),
                         sum(line.count for line in self.lines if line.cost is None))

    def _rows(self) -> list[list[str]]:
        """The table's rows, one cell per :data:`COLUMNS`: the lines and the total."""
        rows = []
        for line in self.lines:
            printed = line.kind == "printed"
            source = line.sourcing
            rows.append([
                line.part, line.kind, str(line.count),
                "" if line.unit_mass is None else f"{line.unit_mass * 1000:.1f}",
                "" if line.mass is None else f"{line.mass * 1000:.1f}",
                f"{self.chassis.volume * 1e6:.1f}" if printed else "",
                f"{self.chassis.filament_length:.1f}" if printed else "",
                f"{self.chassis.time / 3600:.2f}" if printed else "",
                source.supplier, source.part_number, _money(source.unit_cost),
                _money(line.cost), source.currency if line.cost is not None else "",
                line.note])
        cost = self.total_cost
        rows.append(["total", "", str(sum(line.count for line in self.lines)), "",
                     f"{self.total_mass * 1000:.1f}", "", "",
                     f"{self.chassis.time / 3600:.2f}", "", "", "", _money(cost.total),
                     cost.currency, "all modelled parts; fasteners not weighed; cost: "
                     + cost.describe()])
        return rows

    def to_csv(self) -> str:
        """``bom.csv``: a header (:data:`COLUMNS`), one row per line, a total row and an
        assembly row; every text cell through :func:`exports.files.spreadsheet_cell`."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(COLUMNS)
        writer.writerows([spreadsheet_cell(cell) for cell in row] for row in self._rows())
        writer.writerow(["assembly", "check", *[""] * (len(COLUMNS) - 3),
                         spreadsheet_cell(self.assembly)])
        return buffer.getvalue()

    def to_markdown(self) -> str:
        """A section for ``report.md``: the table, the print estimate, the cost, the
        assembly verdict."""
        head = ["part", "kind", "count", "unit mass (g)", "mass (g)", "volume (cm3)",
                "filament (m)", "print time (h)", "supplier", "part number", "unit cost",
                "cost", "currency", "note"]
        lines = ["# Bill of materials", "",
                 f"Printer {self.printer}, material {self.material}. Chassis: "
                 f"{_print_line(self.chassis)}.", "",
                 "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        lines += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |"
                  for row in self._rows()]
        lines += ["", f"**Cost**: {self.total_cost.describe()} (unit costs from the "
                  "catalogue's sourcing, the chassis' from the material's price per kg).",
                  "", f"**Assembly**: {self.assembly}."]
        return "\n".join(lines) + "\n"

    def to_text(self) -> str:
        """An aligned table for the terminal."""
        head = ["part", "kind", "count", "unit g", "mass g", "cost"]
        pick = [COLUMNS.index(c) for c in ("part", "kind", "count", "unit_mass_g", "mass_g")]
        cost_at, currency_at = COLUMNS.index("cost"), COLUMNS.index("currency")
        body = [[*(r[i] for i in pick), f"{r[cost_at]} {r[currency_at]}".strip(), r[-1]]
                for r in self._rows()]
        widths = [max(len(row[i]) for row in [head, *body]) for i in range(6)]
        out = [f"Bill of materials on {self.printer} ({self.material})"]
        for row in [[*head, ""], *body]:
            cells = [row[i].ljust(widths[i]) if i < 2 else row[i].rjust(widths[i])
                     for i in range(6)]
            out.append("  " + "  ".join(cells) + ("  " + row[6] if row[6] else ""))
        out += [f"chassis: {_print_line(self.chassis)}",
                f"cost: {self.total_cost.describe()}", f"assembly: {self.assembly}"]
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
                      sliced: SlicerEstimate | None = None, catalogue: Catalogue | None = None,
                      material: Material | None = None) -> BillOfMaterials:
    """The bill of materials of a robot.

    Args:
        model: the robot (masses from its links; the chassis in the model's material).
        plan: its mounting plan (the assembly verdict).
        printer: the printer profile (default: the shipped default).
        sliced: a slicer's estimate for the chassis, if one was run.
        catalogue: where the head's and organs' sourcing comes from (supplier, part
            number, unit cost; default: the shipped catalogue, which knows none); the one
            the model was built with.
        material: the chassis' material profile (default: the shipped profile of the
            model's material); its ``price_per_kg``, when given, prices the chassis'
            filament (:attr:`PrintEstimate.filament_mass`).

    Returns:
        the bill: chassis, head, one line per organ type and mass, fasteners.
    """
    profiles = load_profiles()
    printer = printer or profiles.printer()
    material = material or profiles.material(model.material)
    catalogue = catalogue or default_catalogue()
    chassis = print_estimate(model, printer=printer, material=material, sliced=sliced)
    filament = Sourcing() if material.price_per_kg is None else Sourcing(
        unit_cost=chassis.filament_mass * material.price_per_kg, currency=material.currency)
    price = ("" if material.price_per_kg is None else
             f"; filament at {material.price_per_kg:g} {material.currency}/kg")
    head = next(v.mesh for v in model.base.visuals if v.name == "head")
    chassis_mass = profiles.print.mass(model.chassis, material)  # as the model's base has it
    size = " x ".join(f"{v * 1000:g}" for v in head.extents)
    lines = [BomLine("chassis", "printed", 1, chassis_mass,
                     f"{material.name}; print as exported (+z up), no support{price}",
                     filament),
             BomLine("head", "bought", 1, model.base.inertial.mass - chassis_mass,
                     f"computer, battery and PCBs; box {size} mm", catalogue.head_sourcing)]
    masses = {link.name: link.inertial.mass for link in model.links}
    groups: dict[tuple[str, float], list] = {}
    for organ in model.organs:
        mass = sum(masses[name] for name in organ.links)
        groups.setdefault((organ.type, mass), []).append(organ)
    for (kind, mass), organs in groups.items():
        parts = ", ".join(name.split("_", 1)[1] for name in organs[0].links)
        numbers = " ".join(str(o.index) for o in organs)
        lines.append(BomLine(f"{kind} organ", "bought", len(organs), mass,
                             f"connector included; links {parts}; organs {numbers}",
                             catalogue.components[kind].sourcing))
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
                             printer=printer, sliced=sliced, catalogue=catalogue)


__all__ = ["COLUMNS", "FASTENERS", "BillOfMaterials", "BomLine", "CostTotal", "PrintEstimate",
           "bill_of_materials", "design_bill_of_materials", "print_estimate"]
