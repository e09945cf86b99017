"""The printability report: every check a value, a limit and pass/fail.

The checks are those of docs/method/fabrication.md ("Printability report").

Computed from the printed chassis solid of a ``RobotModel`` (and the design for the
assembly check). Lengths in the report are millimetres, areas mm^2, volumes mm^3, mass
grams, filament metres: the units a maker reads. The report also states what the robot
stands on and its ground clearance (:mod:`are_design.ground`): a robot that would drag on
a real floor is named so, though it can be printed.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from itertools import permutations

import numpy as np
import trimesh

from are_design.build import build
from are_design.catalogue import Catalogue, default_catalogue
from are_design.design import Design
from are_design.ground import GroundContact, ground_contact
from are_design.organs import printed_cells
from are_design.overlap import VoxelQuery, shapes_meet_boxes
from are_design.print_profiles import Material, Printer, load_profiles
from are_design.robot_model import RobotModel

MIN_WALL = 0.0012  # metres
ORIENTATIONS = {
    "+z up": np.eye(3),
    "-z up": np.diag([1.0, -1.0, -1.0]),
    "+x up": np.array([[0.0, 0, -1], [0, 1, 0], [1, 0, 0]]),
    "-x up": np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]]),
    "+y up": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
    "-y up": np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]]),
}
"""Rotations that bring the named robot axis to +z (the printer's up)."""


def blocked_corridors(design: Design, *, catalogue: Catalogue) -> list[int]:
    """Organs (indices) whose assembly corridor crosses the printed chassis (support
    material included) or an organ mounted before them, in the design's order."""
    eps = catalogue.intersection_tolerance
    query = VoxelQuery(printed_cells(design.voxels), design.voxel_size, eps)
    placed = [catalogue.placed(o.type, o.normal).shifted(np.array(o.position))
              for o in design.organs]
    blocked = []
    for i, shapes in enumerate(placed):
        lo, hi = shapes.corridor()
        if query.count(lo, hi).any() or any(shapes_meet_boxes(p, lo, hi, eps)
                                            for p in placed[:i]):
            blocked.append(i)
    return blocked


@dataclass(frozen=True)
class Check:
    """One line of the report: ``passed`` is whether ``value relation limit`` holds."""

    name: str
    value: float
    limit: float
    unit: str
    passed: bool
    detail: str = ""
    relation: str = "<="

    def __post_init__(self) -> None:  # plain Python numbers, so the report is JSON
        object.__setattr__(self, "value", float(self.value))
        object.__setattr__(self, "limit", float(self.limit))
        object.__setattr__(self, "passed", bool(self.passed))


@dataclass(frozen=True)
class PrintabilityReport:
    """Every check for one chassis on one printer, in the orientation named, and how the
    robot stands on a floor (``ground``: it does not decide :attr:`printable`)."""

    printer: str
    material: str
    orientation: str
    checks: tuple[Check, ...]
    ground: GroundContact

    @property
    def printable(self) -> bool:
        """True when every check passes."""
        return all(c.passed for c in self.checks)

    def check(self, name: str) -> Check:
        """The check called ``name``."""
        return next(c for c in self.checks if c.name == name)

    def to_dict(self) -> dict:
        ground = self.ground
        return {"printer": self.printer, "material": self.material,
                "orientation": self.orientation, "printable": self.printable,
                "checks": [asdict(c) for c in self.checks],
                "ground": {"clearance_mm": ground.clearance * 1000,
                           "least_mm": ground.least * 1000, "drags": ground.drags,
                           "tilt_deg": float(np.degrees(ground.tilt)),
                           "touching": list(ground.touching), "lowest": ground.lowest}}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1) + "\n"

    def to_markdown(self) -> str:
        """A readable table of the checks."""
        verdict = "printable" if self.printable else "NOT printable"
        lines = [f"# Printability: {verdict}", "",
                 f"Printer {self.printer}, material {self.material}, orientation "
                 f"{self.orientation}.", "",
                 "| check | value | limit | result | detail |", "|---|---|---|---|---|"]
        for c in self.checks:
            lines.append(f"| {c.name} | {c.value:.4g} {c.unit} | {c.relation} {c.limit:.4g} "
                         f"{c.unit} | {'pass' if c.passed else 'FAIL'} | {c.detail} |")
        lines += ["", f"Ground clearance: {self.ground.describe()}."]
        return "\n".join(lines) + "\n"

    def summary(self) -> str:
        """One line per check, for the terminal."""
        head = f"{'printable' if self.printable else 'NOT printable'} on {self.printer} " \
               f"({self.orientation}, {self.material})"
        rows = [f"  {'ok  ' if c.passed else 'FAIL'} {c.name:<16} {c.value:>10.4g} {c.unit:<6}"
                f" limit {c.relation} {c.limit:.4g}{'  ' + c.detail if c.detail else ''}"
                for c in self.checks]
        ground = f"  {'DRAG' if self.ground.drags else 'ok  '} {'ground clearance':<16} " \
                 f"{self.ground.clearance * 1000:>10.4g} mm     {self.ground.describe()}"
        return "\n".join([head, *rows, ground])


def _overhang(mesh: trimesh.Trimesh, angle_deg: float, rotation: np.ndarray
              ) -> tuple[float, np.ndarray]:
    """Area (m^2) of faces facing down steeper than ``angle_deg`` from vertical, off the bed,
    and the mask of those faces, with the solid turned by ``rotation``.

    Args:
        mesh: the solid.
        angle_deg: the printer's overhang angle.
        rotation: one of :data:`ORIENTATIONS`. Its up axis is a signed coordinate axis, so
            the turned solid's heights and normals are the mesh's own numbers, negated or
            not: no turned copy is needed.
    """
    up = rotation[2]
    axis = int(np.argmax(np.abs(up)))
    sign = up[axis]
    down = -sign * mesh.face_normals[:, axis]
    steep = down > np.cos(np.radians(angle_deg)) + 1e-9
    heights = sign * mesh.vertices[:, axis]
    on_bed = np.all(np.abs(heights[mesh.faces] - heights.min()) < 1e-7, axis=1)
    mask = steep & ~on_bed
    return float(mesh.area_faces[mask].sum()), mask


def _support_volume(mesh: trimesh.Trimesh, mask: np.ndarray) -> float:
    """Empty volume (m^3) under the overhanging faces, down to the solid or the bed."""
    if not mask.any():
        return 0.0
    centres = mesh.triangles_center[mask] - np.array([0.0, 0.0, 1e-7])
    heights = centres[:, 2] - mesh.bounds[0, 2]
    locations, rays, _ = mesh.ray.intersects_location(
        centres, np.tile([0.0, 0.0, -1.0], (len(centres), 1)), multiple_hits=False)
    heights[rays] = np.minimum(heights[rays], centres[rays, 2] - locations[:, 2])
    projected = mesh.area_faces[mask] * (-mesh.face_normals[mask, 2])
    return float((projected * heights).sum())


def minimum_wall(mesh: trimesh.Trimesh) -> float:
    """The thinnest wall (m): from each face centre, the distance to the solid's far side
    along the inward normal; the smallest over all faces."""
    origins = mesh.triangles_center - mesh.face_normals * 1e-7
    locations, rays, _ = mesh.ray.intersects_location(origins, -mesh.face_normals,
                                                      multiple_hits=False)
    if len(rays) == 0:
        return float("inf")
    return float(np.linalg.norm(locations - origins[rays], axis=1).min())


def _fits(extents: np.ndarray, volume: tuple[float, float, float]) -> bool:
    """Whether a box of ``extents`` (x, y up-z) fits, turning it about the vertical."""
    bed = np.array(volume)
    return extents[2] <= bed[2] and any(np.all(extents[list(p)] <= bed[:2])
                                        for p in permutations((0, 1)))


def report(model: RobotModel, *, printer: Printer | None = None,
           material: Material | None = None, blocked_corridors: int = 0,
           ground_clearance: float | None = None) -> PrintabilityReport:
    """The printability report of a robot's printed chassis.

    Args:
        model: the robot; its base's ``chassis`` visual is the printed part.
        printer: the printer profile (default: the shipped default, LulzBot TAZ 6).
        material: the material profile (default: the model's material).
        blocked_corridors: organs whose assembly corridor is blocked (from the design).
        ground_clearance: the least ground clearance (m) of a robot that does not drag
            (default: the shipped catalogue's).

    Returns:
        the report, in the best orientation: the one that fits with the least overhang,
        preferring the designed one (+z up) on ties.
    """
    profiles = load_profiles()
    printer = printer or profiles.printer()
    material = material or profiles.material(model.material)
    chassis = model.chassis

    candidates: list[tuple[bool, float, int, str, np.ndarray]] = []
    for name, rotation in ORIENTATIONS.items():  # judged on the chassis, turned once chosen
        fits = _fits(np.abs(rotation) @ chassis.extents, printer.build_volume)
        area, mask = _overhang(chassis, printer.overhang_angle, rotation)
        candidates.append((not fits, area, len(candidates), name, mask))
    unfit, area, _, orientation, mask = min(candidates, key=lambda c: c[:3])
    fits = not unfit
    turned = chassis.copy()
    turned.apply_transform(_homogeneous(ORIENTATIONS[orientation]))

    volume = chassis.volume
    extruded = profiles.print.extruded_volume(chassis)  # printed as exported, +z up
    mass = extruded * material.density
    filament = extruded / (np.pi * (material.filament_diameter / 2) ** 2)
    wall = minimum_wall(chassis)
    bed_faces = np.isclose(turned.face_normals[:, 2], -1.0, atol=1e-9) & np.all(
        np.abs(turned.vertices[turned.faces][:, :, 2] - turned.bounds[0, 2]) < 1e-7, axis=1)
    bed_area = float(turned.area_faces[bed_faces].sum())
    support = _support_volume(turned, mask)
    ext = " x ".join(f"{v * 1000:.1f}" for v in turned.extents)
    bv = " x ".join(f"{v * 1000:.0f}" for v in printer.build_volume)
    checks = (
        Check("single body", float(chassis.body_count), 1, "bodies", chassis.body_count == 1,
              relation="=="),
        Check("watertight", float(chassis.is_watertight and chassis.is_winding_consistent), 1,
              "", bool(chassis.is_watertight and chassis.is_winding_consistent),
              f"euler number {chassis.euler_number}", relation="=="),
        Check("fits printer", float(max(turned.extents) * 1000), float(max(
            printer.build_volume) * 1000), "mm", fits, f"{ext} mm in {bv} mm"),
        Check("overhang area", area * 1e6, 0.0, "mm2", area <= 1e-9,
              f"faces steeper than {printer.overhang_angle:g} deg, off the bed"),
        Check("support volume", support * 1e9, 0.0, "mm3", support <= 1e-12),
        Check("minimum wall", wall * 1000, MIN_WALL * 1000, "mm", wall >= MIN_WALL - 1e-9,
              relation=">="),
        Check("bed contact", bed_area * 1e6, 0.0, "mm2", bed_area > 0, relation=">"),
        Check("mass", mass * 1000, 0.0, "g", mass > 0,
              f"{volume * 1e6:.1f} cm3 solid, {extruded * 1e6:.1f} cm3 printed, {filament:.1f} m "
              f"of {material.filament_diameter * 1000:g} mm {material.name}", relation=">"),
        Check("assembly", float(blocked_corridors), 0, "organs", blocked_corridors == 0,
              "organs whose assembly corridor is blocked"),
    )
    least = default_catalogue().ground_clearance if ground_clearance is None \
        else ground_clearance
    return PrintabilityReport(printer.name, material.name, orientation, checks,
                              ground_contact(model, least))


def check_design(design: Design, *, catalogue: Catalogue | None = None,
                 printer: Printer | None = None) -> tuple[RobotModel, PrintabilityReport]:
    """Build a design's robot and report on its printability (assembly check included).

    Returns:
        the robot model and its report.
    """
    catalogue = catalogue or Catalogue.default()
    model = build(design, catalogue=catalogue)
    blocked = len(blocked_corridors(design, catalogue=catalogue))
    return model, report(model, printer=printer, blocked_corridors=blocked,
                         ground_clearance=catalogue.ground_clearance)


def _homogeneous(rotation: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rotation
    return out
