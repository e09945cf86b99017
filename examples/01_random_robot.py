"""Make a random robot, look at it and export it for printing.

    python examples/01_random_robot.py [--seed 7] [--printer taz6] [-o DIR]

Draws random CPPN genomes until one decodes into a viable design (one with a wheel or a
limb), prints what the repress rules made of it, and writes its export bundle into
DIR/robot/: chassis.stl (the part to print), robot.urdf, robot.usda and robot.xml (the
same robot for simulators), report.md (the printability report) and preview.png (open
it to look at the robot). The same seed gives the same robot.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from are_design import decode, load_profiles, random_genome
from exports import export_bundle


def main(argv: list[str] | None = None) -> int:
    printers = load_profiles().printers
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=7, help="random seed (default 7)")
    parser.add_argument("--printer", choices=sorted(printers), default="taz6",
                        help="printer profile of the report (default taz6)")
    parser.add_argument("-o", "--output", type=Path, default=Path("01_random_robot"),
                        help="output directory (default ./01_random_robot)")
    parser.add_argument("--quick", action="store_true",
                        help="accepted by every example; this one takes seconds anyway")
    args = parser.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    for attempt in range(1, 101):  # about 4 in 5 random genomes give a viable design
        genome = random_genome(rng)
        design = decode(genome)
        if design.viable:
            print(f"genome {attempt} of seed {args.seed}: {len(genome.hidden)} hidden "
                  f"neurons, {len(genome.links)} links")
            break
    else:
        print("no viable design in 100 random genomes; try another --seed", file=sys.stderr)
        return 1

    traits = design.traits
    size = " x ".join(f"{v * 1000:.0f}" for v in traits.extents)
    organs = ", ".join(f"{n} {kind}" for kind, n in traits.organ_counts.items() if n)
    print(f"design: {traits.voxel_count} voxels, {size} mm, organs: {organs}; "
          f"{len(design.rejected)} organ candidates rejected by the repress rules")

    bundle = export_bundle(design, args.output / "robot", genome=genome,
                           printer=printers[args.printer], overwrite=True)
    print(bundle.report.summary())
    print(f"wrote {len(bundle.files)} files to {bundle.directory}/, among them:")
    for name, what in [("preview.png", "look at the robot"),
                       ("chassis.stl", "print this (mm, already +z up, no support)"),
                       ("robot.urdf", "ROS and other simulators"),
                       ("robot.xml", "MuJoCo"),
                       ("report.md", "the printability report")]:
        print(f"  {bundle.directory / name}  ({what})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
