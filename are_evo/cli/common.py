"""What every command group of ``are`` shares: the bad-input error, reading input files,
the options that several commands take, and small formatting helpers.

Bad input ends a command with one line on stderr (``are: FILE: problem``) and exit status
:data:`EXIT_BAD_INPUT`: a command raises :class:`InputError` with that line, and
:func:`are_evo.cli.main` prints it.
"""

from __future__ import annotations

import argparse
import json
import signal
from collections.abc import Callable
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from are_design import Catalogue, Design, FormatError, Genome, robot_from_json
from are_design.grid import DEFAULT_VOXEL_SIZE
from are_evo.executors import EXECUTORS
from exports.files import atomic_write

EXIT_BAD_INPUT = 2


class InputError(Exception):
    """Bad user input: the message is the whole line to print."""


def default_of(config: type, name: str) -> Any:
    """The default of field ``name`` of a configuration dataclass, for a help text."""
    (field,) = (f for f in fields(config) if f.name == name)
    return field.default


def check_kept(given: dict[str, Any], stored: object, flags: dict[str, str], what: str, *,
               continued: str = "resumed", shown: dict[str, Any] | None = None) -> None:
    """Refuse options that differ from a stored configuration: a continued run, training
    or campaign keeps its own.

    Args:
        given: the options given, by field name.
        stored: the stored configuration (its attributes are the fields).
        flags: field name -> its option, for the message.
        what: what was started (``run``, ``training``, ``campaign``).
        continued: how the message says it goes on (``resumed``, ``continued``).
        shown: field name -> the value to show for it (default: the value given).

    Raises:
        InputError: naming the first option that differs.
    """
    for name, value in given.items():
        if value != getattr(stored, name):
            value = (shown or {}).get(name, value)
            raise InputError(f"{flags[name]} {value}: the {what} was started with "
                             f"{getattr(stored, name)}, and a {continued} {what} keeps its "
                             "configuration")


# -- input files ------------------------------------------------------------------------


def read_text(path: str) -> str:
    """A file's text, or InputError naming the file and the problem."""
    try:
        return Path(path).read_text()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, expected a file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read ({exc})") from None


def load(path: str, parse: Callable[[str], Any]) -> Any:
    """``parse`` of a file's text; a FormatError becomes InputError naming the file."""
    try:
        return parse(read_text(path))
    except FormatError as exc:
        raise InputError(f"{path}: {exc}") from None


def load_genome(path: str) -> Genome:
    """Read a genome file, or raise InputError naming the file and the problem."""
    return load(path, Genome.from_json)


def load_robot(path: str, args: argparse.Namespace) -> tuple[Design, Genome | None]:
    """Read a genome (decoded with the options of :func:`add_decode_options`) or a design
    file: the design, and the genome if any (:func:`are_design.robot_from_json`)."""
    text = read_text(path)
    try:
        return robot_from_json(text, voxel_size=args.voxel_size, catalogue=catalogue(args))
    except FormatError as exc:
        raise InputError(f"{path}: {exc}") from None
    except ValueError as exc:
        raise InputError(f"--voxel-size: {exc}") from None


def decode_genome(genome: Genome, args: argparse.Namespace) -> Design:
    """A genome decoded with the options of :func:`add_decode_options`."""
    from are_design import decode

    try:
        return decode(genome, voxel_size=args.voxel_size, catalogue=catalogue(args))
    except ValueError as exc:
        raise InputError(f"--voxel-size: {exc}") from None


def catalogue(args: argparse.Namespace) -> Catalogue | None:
    """The ``--catalogue`` file's catalogue (None: the shipped one)."""
    return load(args.catalogue, Catalogue.from_json) if args.catalogue else None


def printer(args: argparse.Namespace):
    """The ``--printer`` profile (:class:`are_design.Printer`)."""
    from are_design.profiles import load_profiles

    try:
        return load_profiles().printer(args.printer)
    except ValueError as exc:
        raise InputError(f"--printer: {exc}") from None


def parameter_vector(text: str) -> np.ndarray:
    """An Elman parameter file: a JSON list of finite numbers (or ``{"params": [...]}``).

    Raises:
        FormatError: anything else.
    """
    try:
        values = json.loads(text)
    except json.JSONDecodeError as exc:
        raise FormatError(f"not JSON ({exc.msg} at line {exc.lineno})") from None
    if isinstance(values, dict):
        values = values.get("params")
    vector = np.asarray(values, dtype=float) if isinstance(values, list) else None
    if vector is None or vector.ndim != 1 or not np.all(np.isfinite(vector)):
        raise FormatError("expected a JSON list of finite numbers (or {\"params\": [...]})")
    return vector


def save_npy(path: str, array: np.ndarray) -> None:
    """Write ``array`` as a ``.npy`` file atomically (creating the folder)."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda temp: np.save(temp, array), lambda temp: None)


# -- shared options ---------------------------------------------------------------------


def add_decode_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--voxel-size`` and ``--catalogue`` (read by :func:`load_robot`)."""
    parser.add_argument("--voxel-size", type=float, default=DEFAULT_VOXEL_SIZE,
                        help="voxel edge in metres (default %(default)s)")
    parser.add_argument("--catalogue", metavar="FILE",
                        help="component catalogue JSON (default: the shipped one)")


def add_printer_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--printer`` (read by :func:`printer`)."""
    from are_design.profiles import load_profiles

    profiles = load_profiles()
    names = ", ".join(k + " (default)" * (k == profiles.default_printer)
                      for k in profiles.printers)
    parser.add_argument("--printer", help=f"printer profile: {names}")


_EXECUTOR_HELP = {"process": "a pool of worker processes", "serial": "in process",
                  "ray": "a Ray cluster (pip install 'are-toolkit[ray]')"}
assert set(_EXECUTOR_HELP) == set(EXECUTORS)


def add_executor_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--executor``, ``--workers`` and ``--address`` (read by :func:`open_executor`)."""
    parser.add_argument("--executor", choices=list(EXECUTORS), default="process",
                        help=", ".join(f"{name}: {text}" + " (default)" * (name == "process")
                                       for name, text in _EXECUTOR_HELP.items()))
    parser.add_argument("--workers", type=int,
                        help="evaluations at once (default: one per core; ray: the "
                             "cluster's CPUs)")
    parser.add_argument("--address", metavar="ADDR",
                        help="the Ray cluster to join, e.g. auto or HEAD:6379 (default: "
                             "start a local Ray)")


def check_executor_options(args: argparse.Namespace) -> None:
    """Check the options of :func:`add_executor_options`, and let Ctrl-C stop the work.

    Raises:
        InputError: ``--workers`` below 1, or above 1 with the serial executor.
    """
    # Ctrl-C must stop the work cleanly even when the shell that started it ignores SIGINT
    # (background jobs of non-interactive shells do, and Python then installs no handler)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers: must be at least 1, got {args.workers}")
    if args.executor == "serial" and args.workers not in (None, 1):
        raise InputError(f"--workers {args.workers}: the serial executor runs one "
                         "evaluation at a time")


def open_executor(args: argparse.Namespace):
    """The executor that the options of :func:`add_executor_options` name, started (a Ray
    may start: call it after every other check).

    Returns:
        an :class:`are_evo.executors.Executor` (close it, or use it as a context manager).

    Raises:
        InputError: the executor cannot start (e.g. Ray is not installed).
    """
    from are_evo.executors import make_executor

    try:
        return make_executor(args.executor, args.workers, args.address)
    except ValueError as exc:
        raise InputError(f"--executor {args.executor}: {exc}") from None


# -- formatting -------------------------------------------------------------------------


def format_duration(seconds: float) -> str:
    """Seconds as ``42 s``, ``3 min 05 s`` or ``2 h 07 min``."""
    seconds = round(seconds)
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"
