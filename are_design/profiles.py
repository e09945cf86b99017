"""Printer and material profiles, kept as data (``data/profiles.json``)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources

from are_design.errors import FormatError


@dataclass(frozen=True)
class Material:
    """A printing material: solid density (kg/m^3), the fill fraction of a printed part
    (its effective density is ``density * fill_fraction``) and the filament diameter (m)."""

    name: str
    density: float
    fill_fraction: float
    filament_diameter: float

    @property
    def effective_density(self) -> float:
        """Mass per volume of the printed solid, kg/m^3."""
        return self.density * self.fill_fraction


@dataclass(frozen=True)
class Printer:
    """A printer: build volume (m), nozzle and layer height (m), the steepest overhang it
    prints without support (degrees from vertical) and a typical extrusion speed (m/s)."""

    key: str
    name: str
    build_volume: tuple[float, float, float]
    nozzle: float
    layer_height: float
    overhang_angle: float
    speed: float


@dataclass(frozen=True)
class Profiles:
    """All shipped profiles and the defaults."""

    materials: dict[str, Material]
    printers: dict[str, Printer]
    default_printer: str
    default_material: str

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
    doc = json.loads(resources.files("are_design").joinpath("data/profiles.json").read_text())
    if doc.get("format") != "are-profiles" or doc.get("version") != 1:
        raise FormatError("data/profiles.json is not an are-profiles version 1 document")
    materials = {k: Material(k, float(v["density"]), float(v["fill_fraction"]),
                             float(v["filament_diameter"])) for k, v in doc["materials"].items()}
    printers = {k: Printer(k, v["name"], tuple(float(x) for x in v["build_volume"]),
                           float(v["nozzle"]), float(v["layer_height"]),
                           float(v["overhang_angle"]), float(v["speed"]))
                for k, v in doc["printers"].items()}
    return Profiles(materials, printers, doc["default_printer"], doc["default_material"])
