"""The ``are`` command line: a thin shell over the library.

One module per command group, each adding its commands to the parser and turning bad
input into :class:`~are_evo.cli.common.InputError`:

* :mod:`~are_evo.cli.design`: ``random``, ``mutate``, ``design``, ``check``, ``export``,
  ``bom`` (design and fabrication);
* :mod:`~are_evo.cli.simulation`: ``sim``, ``view``;
* :mod:`~are_evo.cli.evolution`: ``quickstart``, ``evolve``, ``runs``, ``best``;
* :mod:`~are_evo.cli.downstream`: ``select``, ``train``, ``campaign``, ``report``;
* :mod:`~are_evo.cli.common`: input loading, the shared options, formatting.

Every command reads its inputs fully and checks them before it writes anything; bad input
ends with one line on stderr (``are: FILE: problem``) and exit status 2.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from collections.abc import Sequence

from are_evo.cli import design, downstream, evolution, simulation
from are_evo.cli.common import EXIT_BAD_INPUT, InputError, Parser
from are_evo.sqlite_store import DatabaseError

__all__ = ["EXIT_BAD_INPUT", "InputError", "build_parser", "main"]

#: Every command's ``add_*(sub)`` function, in the order ``are --help`` lists them.
COMMANDS = (evolution.add_quickstart, design.add_random, design.add_mutate, design.add_design,
            design.add_check, design.add_export, simulation.add_sim, evolution.add_best,
            simulation.add_view, evolution.add_evolve, evolution.add_runs,
            downstream.add_report, downstream.add_select, downstream.add_train,
            downstream.add_campaign, design.add_bom)


class _Version(argparse.Action):
    """``--version``: the toolkit's version (and commit), worked out only when asked."""

    def __init__(self, option_strings, dest, **kwargs) -> None:
        super().__init__(option_strings, dest, nargs=0, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        from are_evo.version import version_line

        print(version_line())
        parser.exit(0)


def configure_logging(*, verbose: int = 0, quiet: bool = False) -> None:
    """Show the toolkit's log on stderr: warnings by default, INFO with ``-v`` (MuJoCo's
    warnings, logger ``are_sim.mujoco``; failed evaluations, ``are_evo``), DEBUG with
    ``-vv``, errors only with ``-q``."""
    if quiet:
        level = logging.ERROR
    else:
        level = (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("are: %(levelname)s: %(name)s: %(message)s"))
    for name in ("are_design", "are_sim", "exports", "are_evo"):
        logger = logging.getLogger(name)
        logger.handlers = [handler]
        logger.setLevel(level)
        logger.propagate = False


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``are`` and its commands."""
    parser = Parser(
        prog="are", description="ARE toolkit: evolve manufacturable voxel robots.")
    parser.add_argument("--version", action=_Version,
                        help="print the toolkit's version (and git commit) and exit")
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="say more: -v MuJoCo's warnings and each failed evaluation, "
                             "-vv everything logged")
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="say only what went wrong (errors)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in COMMANDS:
        add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``are`` command line; returns the exit status (2 for bad input, with one
    line on stderr; 0 after ``--help``)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help, --version, or the parser's one-line error
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    configure_logging(verbose=args.verbose, quiet=args.quiet)
    try:
        return args.func(args)
    except (InputError, DatabaseError) as exc:  # a database read after the checks, too
        print(f"are: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # the reader of stdout left (`are runs RUN | head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as exc:  # a write the checks before the work could not foresee
        where = exc.filename or "are"
        print(f"are: {where}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
