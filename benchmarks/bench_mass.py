"""Mass benchmark (docs/fabrication.md, "The printed mass"): does the simulated chassis weigh
what a slicer lays?

Run: ``python benchmarks/bench_mass.py [--designs 20] [--printers taz6 mk4 x1c]``. For
each printer profile, random viable designs (decoded from genomes of ``default_rng(seed)``)
whose chassis fits that printer's bed as exported (the others, and those PrusaSlicer says
do not fit with its skirt, are drawn again) are sliced by the installed PrusaSlicer with
the toolkit's print settings in that printer's lines and layers
(:func:`exports.slicer.slice_estimate`),
and the plastic it lays (its filament length times the filament's section and the
material's density) is set beside the robot model's chassis mass
(:meth:`are_design.print_profiles.PrintSettings.mass`). It prints each design's two masses and
their ratio, then per printer the median and the extreme ratios and how many designs
agree within 10 %.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np

from are_design import build, decode, load_profiles, random_genome
from are_evo.cli.common import Parser, count
from exports.slicer import SlicerError, slice_estimate
from exports.stl import write_stl

TOLERANCE = 0.10
"""The agreement asked: the model's mass within 10 % of the slicer's."""


def main() -> None:
    parser = Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=count(1, 1000), default=20,
                        help="designs per printer")
    parser.add_argument("--seed", type=count(0, 2**32 - 1), default=0)
    parser.add_argument("--printers", nargs="+", default=["taz6", "mk4", "x1c"])
    args = parser.parse_args()
    profiles = load_profiles()
    material = profiles.material()
    section = math.pi * (material.filament_diameter / 2) ** 2
    print(f"print settings: walls {profiles.print.walls * 1000:g} mm, top "
          f"{profiles.print.top * 1000:g} mm, bottom {profiles.print.bottom * 1000:g} mm, "
          f"infill {profiles.print.infill:.0%} {profiles.print.infill_pattern}; "
          f"{material.name} {material.density:g} kg/m3")
    for key in args.printers:
        printer = profiles.printer(key)
        perimeters, top, bottom = profiles.print.layers(printer)
        print(f"{key}: {printer.name}, {perimeters} perimeters of {printer.line_width * 1000:g}"
              f" mm, {top} top and {bottom} bottom layers of {printer.layer_height * 1000:g} mm",
              flush=True)
        rng, ratios, started = np.random.default_rng(args.seed), [], time.perf_counter()
        skipped = 0
        while len(ratios) < args.designs:
            design = decode(random_genome(rng))
            if not design.viable:
                continue
            chassis = build(design).chassis
            if np.any(chassis.extents > printer.build_volume):  # sliced as exported
                skipped += 1
                continue
            model = profiles.print.mass(chassis, material)
            with tempfile.TemporaryDirectory(prefix="are-mass-") as tmp:
                stl = Path(tmp) / "chassis.stl"
                write_stl(chassis, stl)
                try:
                    sliced = slice_estimate(stl, printer, material)
                except SlicerError as exc:
                    if "could not fit" not in str(exc):
                        raise
                    skipped += 1
                    continue
            laid = sliced.filament_length * section * material.density
            ratios.append(model / laid)
            print(f"  design {len(ratios):2d}: {chassis.volume * 1e6:7.1f} cm3 solid, model "
                  f"{model * 1000:7.1f} g, slicer {laid * 1000:7.1f} g, ratio "
                  f"{ratios[-1]:.3f}", flush=True)
        r = np.array(ratios)
        within = int(np.sum(np.abs(r - 1) <= TOLERANCE))
        print(f"{key}: model / slicer median {np.median(r):.3f}, min {r.min():.3f}, max "
              f"{r.max():.3f}; within {TOLERANCE:.0%}: {within} of {len(r)} "
              f"({skipped} designs too large for the bed drawn again; "
              f"{time.perf_counter() - started:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
