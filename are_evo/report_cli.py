"""``are report``: the figures and the HTML page of runs and campaigns."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from are_evo.cli import InputError


def cmd_report(args: argparse.Namespace) -> int:
    from are_evo.report import ReportError, load_runs, method_summary, write_report

    if args.gallery < 0:
        raise InputError(f"--gallery: must be at least 0 (0 leaves it out), got {args.gallery}")
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: is a file, expected an output directory")
    try:
        runs = load_runs(args.dirs)
    except ReportError as exc:
        raise InputError(str(exc)) from None
    methods = ", ".join(f"{row['replicates']} {row['method']}" for row in method_summary(runs))
    print(f"read {len(runs)} run(s): {methods}", flush=True)
    write_report(runs, out, gallery=args.gallery, rng=np.random.default_rng(args.seed),
                 on_write=lambda path: print(f"wrote {path}", flush=True))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``are report`` to the ``are`` command line."""
    p = sub.add_parser(
        "report", help="draw the figures and the HTML report of runs or campaigns",
        description="Draw the paper's figures (PNG and SVG) from run databases, with "
                    "selection.json and train.db where present, and an index.html that "
                    "shows them all. Each argument is a run directory (with run.db) or a "
                    "campaign directory (its subdirectories with run.db are its runs).")
    p.add_argument("dirs", nargs="+", metavar="DIR_OR_RUNS",
                   help="run or campaign directories")
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="the output directory (created; files of the same name replaced)")
    p.add_argument("--gallery", type=int, default=12, metavar="N",
                   help="the most robots in the gallery: each run's best, then the "
                        "picks (default 12; 0 leaves it out)")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the random subsample of each density estimate (default 0)")
    p.set_defaults(func=cmd_report)
