"""Design and fabrication commands: ``are random``, ``mutate``, ``design``, ``check``,
``export`` and ``bom``. They need nothing from evolution."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from are_design.genome import Genome
from are_design.variation import mutate, random_genome
from are_evo.cli.common import (
    InputError,
    add_command,
    add_decode_options,
    add_printer_option,
    catalogue,
    check_output,
    load,
    load_robot,
    printer,
    refused,
)
from are_evo.options import seed
from exports.files import write_text_atomic


def cmd_genome(args: argparse.Namespace) -> int:
    """``are random`` and ``are mutate``: write a random genome or a mutated child."""
    parent = load(args.genome, Genome.from_json) if args.genome else None
    check_output(args.output, "-o")
    rng = np.random.default_rng(args.seed)
    genome = mutate(parent, rng) if parent else random_genome(rng)
    write_text_atomic(args.output, genome.to_json())
    print(f"wrote {args.output}: {len(genome.hidden)} hidden neurons, {len(genome.links)} links")
    return 0


def cmd_design(args: argparse.Namespace) -> int:
    from are_design import decode
    from are_design.summary import design_summary

    genome = load(args.genome, Genome.from_json)
    if args.output:
        check_output(args.output, "-o")
    with refused(prefix="--voxel-size: ", words=False):
        design = decode(genome, voxel_size=args.voxel_size, catalogue=catalogue(args))
    if args.output:
        write_text_atomic(args.output, design.to_json())
    if args.json:
        sys.stdout.write(design.to_json())
    else:
        print(design_summary(design))
        if args.output:
            print(f"wrote {args.output}")
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    from are_design.printability import check_design

    design, _ = load_robot(args.robot, args)
    _, verdict = check_design(design, catalogue=catalogue(args), printer=printer(args))
    print(verdict.to_json() if args.json else verdict.summary(), end="\n" * (not args.json))
    return 0 if verdict.printable else 1


def cmd_export(args: argparse.Namespace) -> int:
    from exports.bundle import ExportError, export_bundle
    from exports.slicer import SlicerError

    design, genome = load_robot(args.robot, args)
    if not design.viable and not args.force:
        raise InputError(f"{args.robot}: the design is not viable ({design.reason}); "
                         "pass --force to export it anyway")
    formats = [f.strip() for f in args.formats.split(",") if f.strip()]
    check_output(args.output, "-o", folder=True, overwrite=args.overwrite)
    with refused(SlicerError, prefix="--slice: "), refused(ExportError):
        bundle = export_bundle(design, args.output, genome=genome, catalogue=catalogue(args),
                               printer=printer(args), formats=formats,
                               overwrite=args.overwrite, use_slicer=args.slice,
                               mesh_uri=args.mesh_uri)
    print(bundle.summary(files=not args.quiet))  # are -q export: its first line alone
    return 0


def cmd_bom(args: argparse.Namespace) -> int:
    """Print the bill of materials (a table, or CSV with ``--csv``)."""
    from exports.bom import design_bill_of_materials
    from exports.slicer import SlicerError

    design, _ = load_robot(args.robot, args)
    with refused(SlicerError, prefix="--slice: "):
        bom = design_bill_of_materials(design, catalogue=catalogue(args),
                                       printer=printer(args), use_slicer=args.slice)
    print(bom.to_csv() if args.csv else bom.to_text(), end="" if args.csv else "\n")
    return 0


# -- the parsers --------------------------------------------------------------------------


def mesh_uri(text: str) -> str:
    """The ``--mesh-uri`` option (:func:`exports.urdf.check_mesh_uri`)."""
    from exports.urdf import check_mesh_uri

    try:
        return check_mesh_uri(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _add_genome_command(sub: argparse._SubParsersAction, name: str, description: str,
                        output: str, *, parent: bool) -> None:
    """``are random`` (``parent`` False) or ``are mutate``: a seed and the file to write."""
    p = add_command(sub, name, cmd_genome, *["genome"] * parent, description=description)
    p.add_argument("--seed", type=seed, required=True, help="random seed")
    p.add_argument("-o", "--output", required=True, metavar=output,
                   help="the genome file to write")
    p.set_defaults(genome=None)


def add_random(sub: argparse._SubParsersAction) -> None:
    _add_genome_command(sub, "random", "Write a random CPPN genome (JSON).", "GENOME.json",
                        parent=False)


def add_mutate(sub: argparse._SubParsersAction) -> None:
    _add_genome_command(sub, "mutate", "Mutate a genome (parameters and structure) into a "
                        "child.", "CHILD.json", parent=True)


def add_design(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "design", cmd_design, "genome",
                    description="Decode a genome through the repress rules into a design.")
    p.add_argument("-o", "--output", metavar="DESIGN.json", help="write the design JSON")
    p.add_argument("--json", action="store_true", help="print the design JSON on stdout")
    add_decode_options(p)


def add_check(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "check", cmd_check, "robot",
                    description="Build the printed chassis and check it for printing. "
                                "Exit status 0: printable, 1: not printable, 2: bad input.")
    add_printer_option(p)
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    add_decode_options(p)


def add_export(sub: argparse._SubParsersAction) -> None:
    from exports.formats import FORMAT_NAMES as FORMATS

    p = add_command(sub, "export", cmd_export, "robot",
                    description="Write chassis.stl, chassis.3mf, print.ini, parts/, robot.urdf, "
                                "robot.usda, robot.xml, scene.xml, robot.glb, design.json, "
                                "report.json, report.md, preview.png, bom.csv, blueprint.csv "
                                "and the assembly sheet (assembly.html, assembly.pdf, "
                                "assembly/) into a directory.")
    p.add_argument("-o", "--output", required=True, metavar="DIR",
                   help="the bundle directory to write (created)")
    add_printer_option(p)
    p.add_argument("--formats", default=",".join(FORMATS),
                   help=f"comma-separated subset of {','.join(FORMATS)} (default: all)")
    p.add_argument("--slice", action="store_true",
                   help="the bill of materials takes print time and filament from an "
                        "installed slicer (PrusaSlicer or CuraEngine)")
    p.add_argument("--mesh-uri", type=mesh_uri, default="", metavar="URI",
                   help="how robot.urdf names its mesh files, for ROS: package://NAME/ (the "
                        "bundle directory is the ROS package NAME) or file:// (absolute "
                        "file URIs of the bundle directory); default: relative paths")
    p.add_argument("--force", action="store_true", help="export a non-viable design too")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing, non-empty output directory")
    add_decode_options(p)


def add_bom(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "bom", cmd_bom, "robot",
                    description="Build the robot and print every part with count and "
                                "mass, the chassis' volume, filament and print time on "
                                "the printer, the fasteners, the totals and whether it "
                                "can be assembled.")
    add_printer_option(p)
    p.add_argument("--csv", action="store_true", help="print bom.csv instead of a table")
    p.add_argument("--slice", action="store_true",
                   help="print time and filament from an installed slicer (PrusaSlicer or "
                        "CuraEngine) instead of the built-in model")
    add_decode_options(p)
