"""Optional print-time and filament estimates from an installed slicer (``--slice``).

PrusaSlicer (``prusa-slicer`` or ``PrusaSlicer`` on PATH) is preferred, CuraEngine
(``CuraEngine``, with its ``fdmprinter.def.json`` found on ``CURA_ENGINE_SEARCH_PATH``)
otherwise. The chassis is sliced as exported (+z up, no support) for the printer
profile's machine (its bed, maximum print height, nozzle, layer height and line width)
with the toolkit's print settings in that printer's lines and layers (walls, top and
bottom skins, infill: :class:`are_design.print_profiles.PrintSettings`, whose plastic is what
the robot model's chassis weighs; :func:`slicer_command`); the slicer's own time and
filament figures are read from the G-code it writes.

The same PrusaSlicer settings (:func:`prusa_settings`, one source) go into an export
bundle's ``print.ini`` (:func:`prusa_config`), so that :func:`slicing_command`,
``prusa-slicer --load print.ini --export-gcode chassis.stl``, run in the bundle, slices
the chassis as ``--slice`` does.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from are_design.print_profiles import Material, Printer, PrintSettings, load_profiles

PRUSA = ("prusa-slicer", "PrusaSlicer")
CURA = ("CuraEngine",)
TIMEOUT_S = 600.0
CURA_PATTERNS = {"rectilinear": "lines"}
"""CuraEngine's names of the infill patterns whose names differ from PrusaSlicer's."""
CONFIG = "print.ini"
"""The bundle's PrusaSlicer config (:func:`prusa_config`), for :func:`slicing_command`."""


class SlicerError(ValueError):
    """No slicer is installed, or it failed (the message says which and why)."""


@dataclass(frozen=True)
class SlicerEstimate:
    """What a slicer reports for one part: time (s), filament length (m), its name."""

    time: float
    filament_length: float
    slicer: str


def find_slicer() -> tuple[str, str]:
    """The slicer to use: ("prusa" or "cura", executable path).

    Raises:
        SlicerError: neither PrusaSlicer nor CuraEngine is on PATH.
    """
    for kind, names in (("prusa", PRUSA), ("cura", CURA)):
        for name in names:
            found = shutil.which(name)
            if found:
                return kind, found
    raise SlicerError("no slicer found on PATH (install PrusaSlicer as prusa-slicer, or "
                      "CuraEngine); pass use_slicer=False for the built-in estimate")


def slice_estimate(stl: str | Path, printer: Printer, material: Material) -> SlicerEstimate:
    """Slice an STL with the installed slicer and read its time and filament estimate.

    Args:
        stl: the part, in millimetres, in print orientation.
        printer: the machine to slice for (bed, height, nozzle, layer height).
        material: the filament's diameter.

    Returns:
        the slicer's estimate.

    Raises:
        SlicerError: no slicer, the slicer failed, or its G-code carries no estimate.
    """
    kind, exe = find_slicer()
    with tempfile.TemporaryDirectory(prefix="are-slice-") as tmp:
        gcode = Path(tmp) / "part.gcode"
        cmd = slicer_command(kind, exe, stl, gcode, printer=printer, material=material)
        try:
            done = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S,
                                  check=False)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise SlicerError(f"{Path(exe).name} did not run: {exc}") from None
        if done.returncode != 0 or not gcode.is_file():
            last = (done.stderr or done.stdout).strip().splitlines()[-1:] or ["no output"]
            raise SlicerError(f"{Path(exe).name} failed (exit {done.returncode}): "
                              f"{last[0].strip()}")
        text = gcode.read_text(errors="replace")
    return parse_gcode_estimate(text, Path(exe).name)


def prusa_settings(printer: Printer, material: Material,
                   settings: PrintSettings | None = None) -> dict[str, str]:
    """PrusaSlicer's settings for slicing the chassis on ``printer``, by config key.

    The one source of what PrusaSlicer is told: :func:`slicer_command` passes them on the
    command line (``--bed-shape=...``, the key's ``_`` as ``-``) and :func:`prusa_config`
    writes them into the bundle's ``print.ini`` (``bed_shape = ...``). They are the
    printer profile's bed (``build_volume`` x and y, a rectangle from the origin) and
    maximum print height (its z), its nozzle, layer height (the first layer too) and line
    width, the most plastic its hot end melts (``max_volumetric_speed``, the profile's
    ``max_flow``); the print settings as that printer's perimeters, top and bottom layers
    (:meth:`PrintSettings.layers`), infill density and pattern; no support; the material's
    filament diameter and, where its profile gives them, its nozzle and bed temperatures.

    Args:
        printer: the printer profile.
        material: the material profile.
        settings: the print settings (default: the shipped ones, ``load_profiles().print``).

    Returns:
        PrusaSlicer config key -> value, as PrusaSlicer writes them.
    """
    settings = settings or load_profiles().print
    width, depth, height = (f"{1000 * x:g}" for x in printer.build_volume)
    layer = f"{printer.layer_height * 1000:g}"
    perimeters, top, bottom = settings.layers(printer)
    values = {
        "support_material": "0",
        "bed_shape": f"0x0,{width}x0,{width}x{depth},0x{depth}",
        "max_print_height": height,
        "nozzle_diameter": f"{printer.nozzle * 1000:g}",
        "layer_height": layer,
        "first_layer_height": layer,
        "extrusion_width": f"{printer.line_width * 1000:g}",
        "perimeters": str(perimeters),
        "max_volumetric_speed": f"{printer.max_flow * 1e9:g}",
        "top_solid_layers": str(top),
        "bottom_solid_layers": str(bottom),
        "filament_diameter": f"{material.filament_diameter * 1000:g}",
        "fill_density": f"{100 * settings.infill:g}%",
        "fill_pattern": settings.infill_pattern,
    }
    if material.nozzle_temperature is not None:
        values["temperature"] = values["first_layer_temperature"] = \
            f"{material.nozzle_temperature:g}"
    if material.bed_temperature is not None:
        values["bed_temperature"] = values["first_layer_bed_temperature"] = \
            f"{material.bed_temperature:g}"
    return values


def prusa_config(printer: Printer, material: Material,
                 settings: PrintSettings | None = None) -> str:
    """The bundle's ``print.ini``: :func:`prusa_settings` in PrusaSlicer's ``--load``
    format, after comments naming the printer and the command that uses it
    (:func:`slicing_command`).

    Args:
        printer: the printer profile.
        material: the material profile.
        settings: the print settings (default: the shipped ones).

    Returns:
        the file's text: ``# ...`` comment lines, then one ``key = value`` line per setting.
    """
    head = [f"# PrusaSlicer settings for the chassis on the {printer.name} ({printer.key}) in "
            f"{material.name}, written by the ARE toolkit",
            f"# from this folder: {slicing_command()}",
            "# (writes chassis.gcode; the start and end G-code are PrusaSlicer's generic ones)"]
    body = [f"{key} = {value}" for key, value in prusa_settings(printer, material,
                                                                 settings).items()]
    return "\n".join(head + body) + "\n"


def slicing_command(stl: str = "chassis.stl", config: str = CONFIG) -> str:
    """The command that slices a bundle's chassis with its ``print.ini``, run in the bundle.

    Args:
        stl: the part (default the bundle's ``chassis.stl``).
        config: the PrusaSlicer config (default the bundle's :data:`CONFIG`).

    Returns:
        ``prusa-slicer --load print.ini --export-gcode chassis.stl`` (PrusaSlicer writes
        ``chassis.gcode`` beside the STL).
    """
    return f"prusa-slicer --load {config} --export-gcode {stl}"


def slicing_markdown(printer: Printer) -> str:
    """A "Slicing" section for a bundle's ``report.md``: the command, run in the bundle.

    Args:
        printer: the printer profile ``print.ini`` was written for.

    Returns:
        the Markdown section.
    """
    return (f"# Slicing\n\nFrom inside this folder, `{slicing_command()}` slices the chassis "
            f"for the {printer.name} into `chassis.gcode`: `{CONFIG}` holds its bed, print "
            "height, nozzle, layers, the print settings and no support (PrusaSlicer's "
            "generic start and end G-code: check them for your machine).\n")


def write_prusa_config(path: str | Path, printer: Printer, material: Material,
                       settings: PrintSettings | None = None) -> Path:
    """Write :func:`prusa_config` to ``path``.

    Args:
        path: the file to write (a bundle's :data:`CONFIG`).
        printer: the printer profile.
        material: the material profile.
        settings: the print settings (default: the shipped ones).

    Returns:
        ``path``.

    Raises:
        OSError: the file cannot be written.
    """
    path = Path(path)
    path.write_text(prusa_config(printer, material, settings))
    return path


def slicer_command(kind: str, exe: str, stl: str | Path, gcode: str | Path, *,
                   printer: Printer, material: Material,
                   settings: PrintSettings | None = None) -> list[str]:
    """The command line that slices ``stl`` into ``gcode`` for ``printer``.

    To PrusaSlicer, :func:`prusa_settings` as options (``--bed-shape=...``: the printer's
    bed, height, nozzle, layers, flow, the print settings, the filament, no support), the
    same settings the bundle's ``print.ini`` holds. To CuraEngine the same machine and
    settings (``machine_width``, ``machine_depth``, ``machine_height``, ...), so the
    slicer slices for that machine and not its default one.

    Args:
        kind: ``"prusa"`` or ``"cura"`` (:func:`find_slicer`).
        exe: the slicer's executable.
        stl: the part, in millimetres, in print orientation.
        gcode: the G-code file to write.
        printer: the printer profile.
        material: the material profile.
        settings: the print settings (default: the shipped ones, ``load_profiles().print``).

    Returns:
        the argument list for :func:`subprocess.run`.

    Raises:
        ValueError: an unknown ``kind``.
    """
    settings = settings or load_profiles().print
    if kind == "prusa":
        options = prusa_settings(printer, material, settings)
        return [exe, "--export-gcode",
                *(f"--{key.replace('_', '-')}={value}" for key, value in options.items()),
                "--output", str(gcode), str(stl)]
    width, depth, height = (f"{1000 * x:g}" for x in printer.build_volume)
    nozzle, layer = f"{printer.nozzle * 1000:g}", f"{printer.layer_height * 1000:g}"
    line = f"{printer.line_width * 1000:g}"
    filament = f"{material.filament_diameter * 1000:g}"
    infill = f"{100 * settings.infill:g}"
    perimeters, top, bottom = settings.layers(printer)
    if kind == "cura":
        options = {"machine_width": width, "machine_depth": depth, "machine_height": height,
                   "machine_nozzle_size": nozzle, "layer_height": layer,
                   "layer_height_0": layer, "line_width": line,
                   "wall_line_count": str(perimeters), "top_layers": str(top),
                   "bottom_layers": str(bottom),
                   "material_diameter": filament, "infill_sparse_density": infill,
                   "infill_pattern": CURA_PATTERNS.get(settings.infill_pattern,
                                                       settings.infill_pattern),
                   "support_enable": "false"}
        return [exe, "slice", "-j", "fdmprinter.def.json",
                *(arg for key, value in options.items() for arg in ("-s", f"{key}={value}")),
                "-l", str(stl), "-o", str(gcode)]
    raise ValueError(f"unknown slicer kind {kind!r}; use 'prusa' or 'cura'")


def parse_gcode_estimate(text: str, slicer: str) -> SlicerEstimate:
    """Read a slicer's time and filament estimate from G-code comments.

    PrusaSlicer writes ``; estimated printing time (normal mode) = 1d 2h 3m 4s`` and
    ``; filament used [mm] = 1234.5``; CuraEngine writes ``;TIME:12345`` and
    ``;Filament used: 1.2345m``.

    Raises:
        SlicerError: the G-code carries no time or no filament figure.
    """
    time: float | None = None
    length: float | None = None
    prusa = re.search(r"^; estimated printing time \(normal mode\) = (.+)$", text, re.M)
    if prusa:
        units = {"d": 86400, "h": 3600, "m": 60, "s": 1}
        time = sum(int(n) * units[u] for n, u in re.findall(r"(\d+)([dhms])", prusa.group(1)))
    cura = re.search(r"^;TIME:(\d+(?:\.\d+)?)\s*$", text, re.M)
    if cura:
        time = float(cura.group(1))
    mm = re.search(r"^; filament used \[mm\] = ([\d.]+)", text, re.M)
    if mm:
        length = float(mm.group(1)) / 1000
    metres = re.search(r"^;Filament used: ([\d.]+)m", text, re.M)
    if metres:
        length = float(metres.group(1))
    if time is None or length is None:
        raise SlicerError(f"{slicer} wrote no print-time or filament estimate in its G-code")
    return SlicerEstimate(float(time), length, slicer)


__all__ = ["CONFIG", "SlicerError", "SlicerEstimate", "find_slicer", "parse_gcode_estimate",
           "prusa_config", "prusa_settings", "slice_estimate", "slicer_command",
           "slicing_command", "slicing_markdown", "write_prusa_config"]
