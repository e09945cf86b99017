"""Check an existing design against your printer and read the printability report.

    python examples/02_check_printability.py [ROBOT.json] [--printer mk4] [-o DIR]

ROBOT.json is a genome or a design file: one from `are random` or `are design -o`, or
the genome.json / design.json of any export bundle. Without one, the example first
writes the design of a random genome (seed 3) to DIR/design.json and checks that.

The report builds the printed chassis and checks it: one body, watertight, fits the
printer (in the best of six orientations), no overhang, no support, walls thick enough,
contact with the bed, mass and filament, assembly corridors. It is written to
DIR/report.md and DIR/report.json. Then the same design is checked against every
shipped printer profile (left out with --quick).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from are_design import (
    FormatError,
    check_design,
    decode,
    load_profiles,
    load_robot,
    random_genome,
)
from exports.files import write_text_atomic


def main(argv: list[str] | None = None) -> int:
    profiles = load_profiles()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot", nargs="?", type=Path,
                        help="a genome or design JSON file (default: write one first)")
    parser.add_argument("--printer", choices=sorted(profiles.printers), default="mk4",
                        help="your printer (default mk4, the smallest shipped bed)")
    parser.add_argument("-o", "--output", type=Path, default=Path("02_check_printability"),
                        help="output directory (default ./02_check_printability)")
    parser.add_argument("--quick", action="store_true",
                        help="check only --printer, not every shipped profile")
    args = parser.parse_args(argv)

    robot = args.robot
    if robot is None:
        robot = write_text_atomic(args.output / "design.json",
                                  decode(random_genome(np.random.default_rng(3))).to_json())
        print(f"wrote {robot} (no ROBOT.json given: a random genome's design)")
    try:
        design, _ = load_robot(robot)  # a design file, or a genome decoded
    except (OSError, FormatError) as exc:
        print(f"{robot}: {exc}", file=sys.stderr)
        return 2

    _, verdict = check_design(design, printer=profiles.printer(args.printer))
    print(verdict.summary())
    for check in verdict.checks:  # each check is data: value, limit, unit, passed, detail
        if not check.passed:
            print(f"-> {check.name} fails: {check.value:.4g} {check.unit}, needs "
                  f"{check.relation} {check.limit:.4g} {check.unit}"
                  + (f" ({check.detail})" if check.detail else ""))
    print(f"chassis on the bed, {verdict.orientation}: {verdict.check('fits printer').detail}")
    report_md = write_text_atomic(args.output / "report.md", verdict.to_markdown())
    report_json = write_text_atomic(args.output / "report.json", verdict.to_json())
    print(f"wrote {report_md} and {report_json}")

    if not args.quick:
        print("every shipped printer:")
        for key, printer in profiles.printers.items():
            _, other = check_design(design, printer=printer)
            failed = ", ".join(c.name for c in other.checks if not c.passed) or "-"
            print(f"  {key:<5} {printer.name:<16} "
                  f"{'printable' if other.printable else 'NOT printable':<14} "
                  f"{other.orientation:<6} failed: {failed}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
