"""Printer, material and print-settings profiles, kept as data (``data/profiles.json``).

The print settings say how the chassis is printed, as a slicer is told: walls, top and
bottom skins and the infill between them. The plastic they lay down
(:meth:`PrintSettings.extruded_volume`) is what the chassis weighs, in the robot model,
the exports, the simulation and the bill of materials alike, and what a slicer told the
same settings lays (``benchmarks/bench_mass.py``: within 10 %, docs/fabrication.md).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from importlib import resources
from typing import TYPE_CHECKING

import numpy as np

from are_design.errors import FormatError
from are_design.jsonio import load_json
from are_design.tuples import float3

if TYPE_CHECKING:
    import trimesh

CURRENCY = re.compile(r"[A-Z]{3}")
"""A currency: three capital letters, as ISO 4217 (``EUR``, ``GBP``, ``USD``)."""


@dataclass(frozen=True)
class Material:
    """A printing material: its solid density (kg/m^3) and filament diameter (m); where
    the profile gives them, the nozzle and bed temperatures a slicer is told (degrees C)
    and the filament's price per kg (``price_per_kg`` in ``currency``, a 3-letter code),
    which prices the printed chassis in the bill of materials (None: unknown)."""

    name: str
    density: float
    filament_diameter: float
    nozzle_temperature: float | None = None
    bed_temperature: float | None = None
    price_per_kg: float | None = None
    currency: str = ""


@dataclass(frozen=True)
class PrintSettings:
    """How a part is printed, as thicknesses and a share, whatever the printer: the walls
    (m, ``perimeters x line width``), the solid skins of the faces that look up (``top``)
    and down (``bottom``, m, ``layers x layer height``), and the share of the space inside
    them that the infill fills (``infill``, 0 to 1; ``infill_pattern`` is the slicers'
    name of its pattern)."""

    walls: float
    top: float
    bottom: float
    infill: float
    infill_pattern: str

    def shell_volume(self, mesh: trimesh.Trimesh) -> float:
        """The walls' and skins' plastic (m^3): each face's area times the thickness laid
        under it, the walls' where it stands upright, a skin's where it lies flat, mixed
        by the face's slope: ``area * (walls * sin(t) + skin * |cos(t)|)`` for a face at
        angle ``t`` from horizontal. (Edges are counted twice and thin sections would be
        solid; on voxel chassis, of walls 19.8 mm apart, this stays within a few per cent
        of a slicer's shells plus the infill that overlaps them.)"""
        nz = mesh.face_normals[:, 2]
        skin = np.where(nz > 0, self.top, self.bottom)
        thickness = self.walls * np.sqrt(np.clip(1.0 - nz**2, 0.0, 1.0)) + skin * np.abs(nz)
        return float(mesh.area_faces @ thickness)

    def extruded_volume(self, mesh: trimesh.Trimesh) -> float:
        """The plastic (m^3) a slicer lays for a closed solid: its shells
        (:meth:`shell_volume`) and the infill's share of the rest, at most the solid."""
        volume = float(mesh.volume)
        shells = min(self.shell_volume(mesh), volume)
        return shells + self.infill * (volume - shells)

    def mass(self, mesh: trimesh.Trimesh, material: Material) -> float:
        """What a part printed so weighs, kg: :meth:`extruded_volume` of ``material``."""
        return material.density * self.extruded_volume(mesh)

    def layers(self, printer: Printer) -> tuple[int, int, int]:
        """These settings in a printer's units: (perimeters, top layers, bottom layers),
        the nearest whole numbers of its lines and layers (at least one each)."""
        return (max(1, round(self.walls / printer.line_width)),
                max(1, math.ceil(self.top / printer.layer_height - 1e-6)),
                max(1, math.ceil(self.bottom / printer.layer_height - 1e-6)))


@dataclass(frozen=True)
class Printer:
    """A printer: build volume (m), nozzle, layer height and line width (m), the steepest
    overhang it prints without support (degrees from vertical), a typical extrusion speed
    (m/s), and
    for the print-time model (:meth:`print_time`) the most molten plastic its hot end
    delivers (``max_flow``, m^3/s), the time of each layer change (s) and of the start
    (heating, levelling; s)."""

    key: str
    name: str
    build_volume: tuple[float, float, float]
    nozzle: float
    layer_height: float
    line_width: float
    overhang_angle: float
    speed: float
    max_flow: float
    layer_time: float
    start_time: float

    @property
    def flow(self) -> float:
        """Extrusion rate (m^3/s): lines of :attr:`line_width` one layer high at
        ``speed``, capped by ``max_flow``."""
        return min(self.line_width * self.layer_height * self.speed, self.max_flow)

    def print_time(self, extruded_volume: float, height: float) -> float:
        """Estimated print time (s) of a part: start, one layer change per layer, and the
        extruded plastic at :attr:`flow`. Acceleration and travel moves inside a layer
        are not modelled (a slicer's estimate is usually longer).

        Args:
            extruded_volume: plastic laid down, m^3 (:meth:`PrintSettings.extruded_volume`).
            height: the part's height on the bed, m.

        Raises:
            ValueError: a negative volume or height.
        """
        if extruded_volume < 0 or height < 0:
            raise ValueError(f"volume and height must be >= 0, got {extruded_volume}, {height}")
        layers = math.ceil(height / self.layer_height - 1e-9)
        return self.start_time + layers * self.layer_time + extruded_volume / self.flow


@dataclass(frozen=True)
class Profiles:
    """All shipped profiles and the defaults; ``print`` the print settings every chassis
    is printed (and weighed) with."""

    materials: dict[str, Material]
    printers: dict[str, Printer]
    default_printer: str
    default_material: str
    print: PrintSettings

    def printer(self, key: str | None = None) -> Printer:
        """A printer by key (``taz6``, ``mk4``, ``x1c``); the default when None.

        Raises:
            ValueError: unknown key (the message lists the known ones).
        """
        key = key or self.default_printer
        if key not in self.printers:
            raise ValueError(f"unknown printer {key!r}; use one of {', '.join(self.printers)}")
        return self.printers[key]

    def material(self, key: str | None = None) -> Material:
        """A material by name; the default when None."""
        key = key or self.default_material
        if key not in self.materials:
            raise ValueError(f"unknown material {key!r}; use one of {', '.join(self.materials)}")
        return self.materials[key]


def load_profiles() -> Profiles:
    """The profiles shipped with the toolkit."""
    doc = load_json(resources.files("are_design").joinpath("data/profiles.json").read_text())
    if doc.get("format") != "are-profiles" or doc.get("version") != 1:
        raise FormatError("data/profiles.json is not an are-profiles version 1 document")
    materials = {k: _material(k, v) for k, v in doc["materials"].items()}
    printers = {k: Printer(k, v["name"], float3(v["build_volume"]),
                           float(v["nozzle"]), float(v["layer_height"]),
                           float(v["line_width"]), float(v["overhang_angle"]),
                           float(v["speed"]), float(v["max_flow"]), float(v["layer_time"]),
                           float(v["start_time"]))
                for k, v in doc["printers"].items()}
    settings = doc["print"]
    return Profiles(materials, printers, doc["default_printer"], doc["default_material"],
                    PrintSettings(float(settings["walls"]), float(settings["top"]),
                                  float(settings["bottom"]), float(settings["infill"]),
                                  str(settings["infill_pattern"])))


def _optional_number(raw: dict, key: str, where: str) -> float | None:
    """``raw[key]`` as a finite number >= 0, or None where absent or null."""
    value = raw.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) \
            or not math.isfinite(value) or value < 0:
        raise FormatError(f"{where}.{key}: {value!r} is not a finite number >= 0")
    return float(value)


def _material(key: str, raw: dict) -> Material:
    """One material of ``profiles.json``; its optional temperatures and price checked."""
    where = f"materials.{key}"
    price = _optional_number(raw, "price_per_kg", where)
    currency = raw.get("currency") or ""
    if price is not None and not (isinstance(currency, str) and CURRENCY.fullmatch(currency)):
        raise FormatError(f"{where}.currency: {currency!r}; a price_per_kg needs a currency, "
                          "three capital letters (ISO 4217, e.g. EUR)")
    return Material(key, float(raw["density"]), float(raw["filament_diameter"]),
                    _optional_number(raw, "nozzle_temperature", where),
                    _optional_number(raw, "bed_temperature", where), price,
                    currency if price is not None else "")
