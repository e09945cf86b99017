"""``are bom``: print the bill of materials of a robot (see :mod:`exports.bom`)."""

from __future__ import annotations

import argparse

from are_evo.cli import (
    InputError,
    _catalogue,
    _decode_options,
    _printer,
    _printer_option,
    load_robot,
)


def cmd_bom(args: argparse.Namespace) -> int:
    """Print the bill of materials (a table, or CSV with ``--csv``)."""
    from exports.bom import design_bill_of_materials
    from exports.slicer import SlicerError

    design, _ = load_robot(args.robot, args)
    catalogue, printer = _catalogue(args), _printer(args)
    try:
        bom = design_bill_of_materials(design, catalogue=catalogue, printer=printer,
                                       use_slicer=args.slice)
    except SlicerError as exc:
        raise InputError(f"--slice: {exc}") from None
    print(bom.to_csv() if args.csv else bom.to_text(), end="" if args.csv else "\n")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``are bom`` to the command line."""
    p = sub.add_parser("bom", help="print the bill of materials of a robot",
                       description="Build the robot and print every part with count and "
                                   "mass, the chassis' volume, filament and print time on "
                                   "the printer, the fasteners, the totals and whether it "
                                   "can be assembled.")
    p.add_argument("robot", metavar="GENOME_OR_DESIGN.json")
    _printer_option(p)
    p.add_argument("--csv", action="store_true", help="print bom.csv instead of a table")
    p.add_argument("--slice", action="store_true",
                   help="print time and filament from an installed slicer (PrusaSlicer or "
                        "CuraEngine) instead of the built-in model")
    _decode_options(p)
    p.set_defaults(func=cmd_bom)
