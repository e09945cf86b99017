"""The ``are`` command line: a thin shell over the library, one module per command group
(:mod:`~are_evo.cli.design`, :mod:`~are_evo.cli.simulation`, :mod:`~are_evo.cli.evolution`,
:mod:`~are_evo.cli.downstream`; :mod:`~are_evo.cli.common`: what they share).

Every command checks its inputs before it writes anything; bad input ends with one line
on stderr (``are: FILE: problem``) and exit status 2. :func:`main` builds in full only the
parser of the command it runs (:data:`~are_evo.cli.common.COMMANDS`), so that ``are
--help`` and ``are runs`` import neither the simulator, the mesh libraries nor matplotlib.
"""

from __future__ import annotations

import argparse
import importlib
import io
import os
import sqlite3
import sys
from collections.abc import Collection, Sequence

from are_evo.cli.common import COMMANDS, EXIT_BAD_INPUT, InputError, Parser, add_command
from are_evo.cli.config_file import parse_args
from are_evo.progress import configure_logging
from are_evo.run_log import terminal_safe
from are_evo.sqlite_store import DatabaseError
from are_evo.write_faults import write_failure

__all__ = ["EXIT_BAD_INPUT", "InputError", "build_parser", "configure_logging", "main"]


class _Version(argparse.Action):
    """``--version``: the toolkit's version (and commit), worked out only when asked."""

    def __init__(self, option_strings, dest, **kwargs) -> None:
        super().__init__(option_strings, dest, nargs=0, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        from are_evo.version import version_line

        print(version_line())
        parser.exit(0)


def build_parser(*, full: Collection[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser of ``are`` and its commands.

    Args:
        full: the commands whose parsers are built in full, with their options (their
            modules imported); the others' are placeholders with only their one-line
            help, which is all ``are --help`` and an unknown command's error show. None:
            every command in full (the CLI reference, ``docs/cli.md``).
    """
    parser = Parser(
        prog="are", description="ARE toolkit: evolve manufacturable voxel robots.")
    parser.add_argument("--version", action=_Version,
                        help="print the toolkit's version (and git commit) and exit")
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="say more: -v MuJoCo's warnings and each failed evaluation, "
                             "-vv everything logged")
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="say only what went wrong (errors), and of evolve and export "
                             "their last line alone")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, command in COMMANDS.items():
        if full is None or name in full:
            module = importlib.import_module(f"are_evo.cli.{command.module}")
            getattr(module, f"add_{name}")(sub)
        else:
            add_command(sub, name)
    return parser


def command_named(argv: Sequence[str]) -> str | None:
    """The command a command line names: its first argument that is not an option, since
    none of ``are``'s own options (``-v``, ``-q``, ``--version``) takes a value; None
    where there is none."""
    return next((arg for arg in argv if not arg.startswith("-")), None)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``are`` command line; returns the exit status (2 for bad input, with one
    line on stderr; 0 after ``--help``)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if isinstance(sys.stdout, io.TextIOWrapper):  # a file name that is not UTF-8: its bytes
        sys.stdout.reconfigure(errors="surrogateescape")
    command = command_named(argv)
    try:
        args = parse_args(build_parser(full=() if command is None else (command,)), argv)
    except SystemExit as exc:  # --help, --version, or the parser's one-line error
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    except InputError as exc:  # a --config file refused
        return _failed(str(exc))
    from are_evo.executors import signals_as_interrupts

    configure_logging(verbose=args.verbose, quiet=args.quiet)
    received: list[int] = []
    with signals_as_interrupts(received):  # they stop a command as Ctrl-C does
        return _run(args, received)


def _run(args: argparse.Namespace, received: list[int]) -> int:
    """The command's exit status, every failure as one line on stderr."""
    try:
        status = args.func(args)
    except KeyboardInterrupt:  # a command that does not save anything stops here
        print("are: interrupted", file=sys.stderr)
        status = 130
    except (InputError, DatabaseError) as exc:  # a database read after the checks, too
        return _failed(str(exc))
    except BrokenPipeError:  # the reader of stdout left (`are runs RUN | head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except (OSError, sqlite3.Error) as exc:  # a write the checks could not foresee: a full
        # disk, a folder made read-only since; named by its file, or what the command writes
        where = getattr(exc, "filename", None) or next(
            (v for k in _WRITES if isinstance(v := getattr(args, k, None), str)), "")
        reason = write_failure(exc, os.fsdecode(where) or ".") \
            if isinstance(exc, sqlite3.Error) else getattr(exc, "strerror", None) or exc
        return _failed(f"{os.fsdecode(where) + ': ' if where else ''}{reason}")
    return 128 + received[0] if received and status == 130 else status


#: What a command writes, by its argument: the first given names a failed write that
#: names no file (sqlite's, or a full disk's in a library that writes a stream).
_WRITES = ("output", "scene_out", "controls_out", "video", "trajectory_out", "csv", "json",
           "record", "plot", "run_dir", "directory", "source")


def _failed(problem: str) -> int:
    """Print ``are: PROBLEM`` on stderr as one line (control characters and undecodable
    file-name bytes escaped: :func:`are_evo.run_log.terminal_safe`); EXIT_BAD_INPUT."""
    print(f"are: {terminal_safe(problem)}", file=sys.stderr)
    return EXIT_BAD_INPUT
