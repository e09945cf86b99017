"""Use your own component catalogue (bigger wheels) and your own printer profile.

    python examples/07_custom_catalogue_and_printer.py [--wheel-radius 0.040] [-o DIR]

The catalogue holds the bought parts (wheel, sensor, limb, castor), their shapes,
masses and joints, and the head; the repress rules accept an organ only where its
shapes fit, so other parts give other robots from the same genomes. This example copies
the shipped catalogue with a larger wheel radius into DIR/big_wheels.json (a file you can
also give to `are design/check/export/sim --catalogue`), decodes the same random genomes
with both catalogues and compares them, then exports one robot with the big wheels for
a printer of your own (a Creality Ender-3: 220 x 220 x 250 mm) and drives it under
homeokinesis. The same catalogue must be passed to every step after decoding.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import sys
from importlib import resources
from pathlib import Path

import numpy as np

from are_design import Catalogue, build, decode, load_profiles, random_genome
from are_sim import get_task, run_episode
from exports import export_bundle
from exports.files import write_text_atomic


def big_wheel_catalogue(radius: float) -> dict:
    """The shipped catalogue document with every wheel shape of radius ``radius`` (m)."""
    shipped = resources.files("are_design").joinpath("data/components.json").read_text()
    doc = copy.deepcopy(json.loads(shipped))
    doc["name"] = f"ARE, wheels of {radius * 1000:g} mm radius"
    for link in doc["components"]["wheel"]["links"]:
        for shape in link["shapes"]:
            if shape["kind"] == "cylinder":
                shape["radius"] = radius
    return doc


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wheel-radius", type=float, default=0.040,
                        help="wheel radius in metres (default 0.040; shipped 0.030)")
    parser.add_argument("--genomes", type=int, default=50,
                        help="random genomes to compare the catalogues on (default 50)")
    parser.add_argument("-o", "--output", type=Path,
                        default=Path("07_custom_catalogue_and_printer"),
                        help="output directory (default ./07_custom_catalogue_and_printer)")
    parser.add_argument("--quick", action="store_true",
                        help="compare on 5 genomes, a 3 s episode")
    args = parser.parse_args(argv)
    n_genomes, duration = (5, 3.0) if args.quick else (args.genomes, 60.0)

    path = write_text_atomic(args.output / "big_wheels.json",
                             json.dumps(big_wheel_catalogue(args.wheel_radius), indent=1))
    big = Catalogue.load(path)  # validated: a malformed file raises FormatError
    shipped = Catalogue.default()
    print(f"wrote {path}: {big.name}")

    rng = np.random.default_rng(0)
    genomes = [random_genome(rng) for _ in range(n_genomes)]
    wheels = {}
    for name, catalogue in (("shipped", shipped), ("big wheels", big)):
        designs = [decode(g, catalogue=catalogue) for g in genomes]
        wheels[name] = [d.traits.organ_counts["wheel"] for d in designs]
        print(f"{name:>10}: {sum(d.viable for d in designs)}/{n_genomes} viable, "
              f"{np.mean(wheels[name]):.2f} wheels per design")
    # the robot that keeps the most wheels with the big ones
    genome = genomes[int(np.argmax(wheels["big wheels"]))]
    design = decode(genome, catalogue=big)

    # A printer of your own: start from a shipped profile and change what differs.
    # (`are --printer` knows only the shipped ones; in Python any Printer will do.)
    ender = dataclasses.replace(load_profiles().printer("mk4"), key="ender3",
                                name="Creality Ender-3", build_volume=(0.220, 0.220, 0.250),
                                speed=0.060)
    bundle = export_bundle(design, args.output / "robot", genome=genome, catalogue=big,
                           printer=ender, overwrite=True)
    print(bundle.report.summary())
    print(f"wrote {len(bundle.files)} files to {bundle.directory}/ (chassis.stl, robot.urdf, "
          f"robot.xml, report.md, preview.png, ...)")

    result = run_episode(build(design, catalogue=big), get_task("explore"), "hk",
                         duration, seed=0)
    print(f"exploration under homeokinesis with the big wheels: score {result.score:.4f} "
          f"({result.status}), {result.summary['cells_visited']} of 64 cells in "
          f"{duration:g} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
