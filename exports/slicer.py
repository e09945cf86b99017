"""Optional print-time and filament estimates from an installed slicer (``--slice``).

PrusaSlicer (``prusa-slicer`` or ``PrusaSlicer`` on PATH) is preferred, CuraEngine
(``CuraEngine``, with its ``fdmprinter.def.json`` found on ``CURA_ENGINE_SEARCH_PATH``)
otherwise. The chassis is sliced as exported (+z up, no support) for the printer
profile's machine (its bed, maximum print height, nozzle, layer height and line width)
with the toolkit's print settings in that printer's lines and layers (walls, top and
bottom skins, infill: :class:`are_design.print_profiles.PrintSettings`, whose plastic is what
the robot model's chassis weighs; :func:`slicer_command`); the slicer's own time and
filament figures are read from the G-code it writes.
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


def slicer_command(kind: str, exe: str, stl: str | Path, gcode: str | Path, *,
                   printer: Printer, material: Material,
                   settings: PrintSettings | None = None) -> list[str]:
    """The command line that slices ``stl`` into ``gcode`` for ``printer``.

    The printer profile's bed (``build_volume`` x and y, a rectangle from the origin) and
    maximum print height (its z) are passed with its nozzle, layer height and line width,
    and to PrusaSlicer the most plastic its hot end melts (``--max-volumetric-speed``, the
    profile's ``max_flow``) (PrusaSlicer: ``--bed-shape``, ``--max-print-height``;
    CuraEngine: ``machine_width``,
    ``machine_depth``, ``machine_height``), so the slicer slices for that machine and
    not its default one; the material's filament diameter; the print settings as that
    printer's perimeters, top and bottom layers (:meth:`PrintSettings.layers`), infill
    density and pattern; no support.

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
    width, depth, height = (f"{1000 * x:g}" for x in printer.build_volume)
    nozzle, layer = f"{printer.nozzle * 1000:g}", f"{printer.layer_height * 1000:g}"
    line = f"{printer.line_width * 1000:g}"
    filament = f"{material.filament_diameter * 1000:g}"
    infill = f"{100 * settings.infill:g}"
    perimeters, top, bottom = settings.layers(printer)
    if kind == "prusa":
        return [exe, "--export-gcode", "--support-material=0",
                f"--bed-shape=0x0,{width}x0,{width}x{depth},0x{depth}",
                f"--max-print-height={height}", f"--nozzle-diameter={nozzle}",
                f"--layer-height={layer}", f"--first-layer-height={layer}",
                f"--extrusion-width={line}", f"--perimeters={perimeters}",
                f"--max-volumetric-speed={printer.max_flow * 1e9:g}",
                f"--top-solid-layers={top}", f"--bottom-solid-layers={bottom}",
                f"--filament-diameter={filament}", f"--fill-density={infill}%",
                f"--fill-pattern={settings.infill_pattern}",
                "--output", str(gcode), str(stl)]
    if kind == "cura":
        options = {"machine_width": width, "machine_depth": depth, "machine_height": height,
                   "machine_nozzle_size": nozzle, "layer_height": layer,
                   "layer_height_0": layer, "line_width": line,
                   "wall_line_count": perimeters, "top_layers": top, "bottom_layers": bottom,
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


__all__ = ["SlicerError", "SlicerEstimate", "find_slicer", "parse_gcode_estimate",
           "slice_estimate", "slicer_command"]
