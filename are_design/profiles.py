"""Printer and material profiles, kept as data (``data/profiles.json``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources

from are_design.errors import FormatError
from are_design.jsonio import load_json
from are_design.tuples import float3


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
    prints without support (degrees from vertical), a typical extrusion speed (m/s), and
    for the print-time model (:meth:`print_time`) the most molten plastic its hot end
    delivers (``max_flow``, m^3/s), the time of each layer change (s) and of the start
    (heating, levelling; s)."""

    key: str
    name: str
    build_volume: tuple[float, float, float]
    nozzle: float
    layer_height: float
    overhang_angle: float
    speed: float
    max_flow: float
    layer_time: float
    start_time: float

    @property
    def flow(self) -> float:
        """Extrusion rate (m^3/s): lines one nozzle wide and one layer high at ``speed``,
        capped by ``max_flow``."""
        return min(self.nozzle * self.layer_height * self.speed, self.max_flow)

    def print_time(self, extruded_volume: float, height: float) -> float:
        """Estimated print time (s) of a part: start, one layer change per layer, and the
        extruded plastic at :attr:`flow`. Acceleration and travel moves inside a layer
        are not modelled (a slicer's estimate is usually longer).

        Args:
            extruded_volume: plastic laid down, m^3 (solid volume times fill fraction).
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
    doc = load_json(resources.files("are_design").joinpath("data/profiles.json").read_text())
    if doc.get("format") != "are-profiles" or doc.get("version") != 1:
        raise FormatError("data/profiles.json is not an are-profiles version 1 document")
    materials = {k: Material(k, float(v["density"]), float(v["fill_fraction"]),
                             float(v["filament_diameter"])) for k, v in doc["materials"].items()}
    printers = {k: Printer(k, v["name"], float3(v["build_volume"]),
                           float(v["nozzle"]), float(v["layer_height"]),
                           float(v["overhang_angle"]), float(v["speed"]),
                           float(v["max_flow"]), float(v["layer_time"]),
                           float(v["start_time"]))
                for k, v in doc["printers"].items()}
    return Profiles(materials, printers, doc["default_printer"], doc["default_material"])
