"""``are select``: the fit and diverse designs of a run, for downstream training."""

from __future__ import annotations

import argparse
import re
import shutil
from pathlib import Path

from are_evo.cli import InputError, _decode, _decode_options, _printer, _printer_option

# the folders this command writes: DIR/<pick>_id<evaluation id>
_PICK_FOLDER = re.compile(r"(fittest|middle|sparsest)_id[0-9]+")


def cmd_select(args: argparse.Namespace) -> int:
    """Select a run's designs (print, write ``selection.json``, export the picks)."""
    from are_evo.database import FILENAME, DatabaseError, RunDatabase
    from are_evo.selection import SELECTION_FILENAME, select_run, write_selection
    from exports.bundle import ExportError, export_bundle

    if args.threshold is not None and not 0.0 <= args.threshold <= 1.0:
        raise InputError(f"--threshold: must be in [0, 1], got {args.threshold:g}")
    if args.k < 1:
        raise InputError(f"-k: must be at least 1, got {args.k}")
    target = Path(args.output) if args.output else None
    if target is not None and target.exists():
        if not target.is_dir():
            raise InputError(f"{target}: exists and is not a directory")
        if any(target.iterdir()) and not args.overwrite:
            raise InputError(f"{target}: exists and is not empty; pass --overwrite to "
                             "replace its bundles")
    printer = _printer(args)
    try:
        selection = select_run(args.run_dir, threshold=args.threshold, k=args.k)
    except (DatabaseError, ValueError) as exc:
        raise InputError(str(exc)) from None
    designs = {}
    if target is not None:  # decoded before anything is written: bad options stop here
        with RunDatabase.open(Path(args.run_dir) / FILENAME, readonly=True) as database:
            genomes = database.genomes(set(selection.picks.values()))
        designs = {i: (_decode(genome, args), genome) for i, genome in genomes.items()}
    by_id = dict(zip(selection.ids, zip(selection.fitness, selection.sparsity, strict=True),
                     strict=True))
    print(f"threshold: fitness above {selection.threshold:g} ({selection.method}); "
          f"{len(selection.ids)} design(s) passed; sparsity over k = {selection.k} "
          "neighbours among all evaluated designs")
    print(f"front ({len(selection.front)}, fittest end first):")
    print(f"  {'id':>6} {'fitness':>8} {'sparsity':>8}")
    for i in selection.front:
        print(f"  {i:>6} {by_id[i][0]:>8.4f} {by_id[i][1]:>8.4f}")
    print("picks:")
    for name, i in selection.picks.items():
        print(f"  {name:<8} evaluation {i}: fitness {by_id[i][0]:.4f}, "
              f"sparsity {by_id[i][1]:.4f}")
    try:
        path = write_selection(args.run_dir, selection)
    except OSError as exc:
        raise InputError(f"{Path(args.run_dir) / SELECTION_FILENAME}: cannot write ({exc})") \
            from None
    print(f"wrote {path}")
    if target is None:
        return 0
    for name, i in selection.picks.items():
        design, genome = designs[i]
        folder = target / f"{name}_id{i}"
        try:
            bundle = export_bundle(design, folder, genome=genome,
                                   printer=printer, overwrite=args.overwrite)
        except ExportError as exc:
            raise InputError(str(exc)) from None
        verdict = "printable" if bundle.report.printable else "NOT printable"
        print(f"{name}: evaluation {i} -> {folder}/ ({verdict})")
    current = {f"{name}_id{i}" for name, i in selection.picks.items()}
    for stale in sorted(target.iterdir()):  # picks of an earlier selection (--overwrite)
        if stale.is_dir() and _PICK_FOLDER.fullmatch(stale.name) and stale.name not in current:
            shutil.rmtree(stale)
            print(f"removed {stale}/ (a pick of an earlier selection)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``are select`` to the command line's sub-parsers."""
    p = sub.add_parser(
        "select", help="pick fit and diverse designs of a run (Pareto front)",
        description="Keep a run's designs whose fitness is above a threshold, score each "
                    "one's sparsity (mean distance of its morphological descriptor to its "
                    "K nearest among all evaluated designs), take the Pareto front of "
                    "(fitness, sparsity) and pick its fittest end, its middle and its "
                    "sparsest end. Writes RUN_DIR/selection.json; with -o, exports each "
                    "pick as a bundle DIR/<pick>_id<id>/. Works while the run goes on.")
    p.add_argument("run_dir", metavar="RUN_DIR")
    p.add_argument("-o", "--output", metavar="DIR", help="export the three picks here")
    p.add_argument("--threshold", type=float, metavar="T",
                   help="fitness to exceed, in [0, 1] (default: 0.4 for mehk, 0.2 for mefc)")
    p.add_argument("-k", type=int, default=15, metavar="K",
                   help="neighbours averaged in the sparsity (default 15)")
    _printer_option(p)
    p.add_argument("--overwrite", action="store_true",
                   help="replace existing bundles (and remove the pick folders of an "
                        "earlier selection)")
    _decode_options(p)
    p.set_defaults(func=cmd_select)
