"""What the command groups of ``are`` share: the table of commands (:data:`COMMANDS`), the
bad-input error (:class:`InputError`, printed by :func:`are_evo.cli.main` as one line with
exit status :data:`EXIT_BAD_INPUT`), reading input files, the shared options. Importing it
loads no numerical library (``are --help`` does): each helper imports what it uses.
"""

from __future__ import annotations

import argparse
import contextlib
import re
import signal
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from are_design.errors import FormatError
from are_evo.options import FIELD_OPTIONS, count, field_flags, field_help, metres, name, timestep

if TYPE_CHECKING:
    from are_design import Catalogue, Design, Genome

EXIT_BAD_INPUT = 2


class InputError(Exception):
    """Bad user input: the message is the whole line to print."""


#: The arguments the library's words tell you to pass, and the options of ``are`` that
#: pass them: (pattern of the library's words, the command line's).
ARGUMENT_OPTIONS = (
    # a switch's argument (overwrite=True): the switch (--overwrite)
    (re.compile(r"\b(overwrite|resume|trust_task)=True\b"),
     lambda match: "--" + match[1].replace("_", "-")),
    (re.compile(r"\bpass use_slicer=False\b"), "leave out --slice"),
    (re.compile(r"\bpass evaluation_id=N\b"), "pass --id N"),  # recorded_episode's (are sim's)
    (re.compile(r"\bpass task='([^']*)' again in the configuration\b"), r"pass --task \1 again"),
    # are_evo.downstream.plan_training's (are train's)
    (re.compile(r"^argument out(=|: )"), "-o "),
    (re.compile(r"\bpass out=None\b"), "leave -o out"),
    (re.compile(r"\bneeds out=DIR\b"), "needs -o DIR"),
    (re.compile(r"^argument tasks="), "--task "),
    (re.compile(r"^argument tasks:"), "--task:"),
    # are_evo.run_status.check_outputs's (are runs's)
    (re.compile(r"\bargument (csv|json|record|plot)(=|: )"), r"--\1 "),
)


def cli_words(text: str) -> str:
    """The library's words (a refusal, a status) as the command line says them: the
    arguments they name (``pass overwrite=True``) become the options that pass them
    (:data:`ARGUMENT_OPTIONS`)."""
    for pattern, option in ARGUMENT_OPTIONS:
        text = pattern.sub(option, text)
    return text


def library_error(error: BaseException | str, *, command: str | None = None) -> InputError:
    """A refusal of the library (or a line that quotes one) as the command line's
    one-line error (:func:`cli_words`); with ``command``, a refusal of the configuration
    (``argument config: ...``) as the command's (``train: ...``)."""
    text = cli_words(str(error))
    return InputError(re.sub(r"^argument config: ", f"{command}: ", text) if command
                      else text)


@contextlib.contextmanager
def refused(*errors: type[Exception], prefix: str = "", command: str | None = None,
            words: bool = True, kept: Mapping[str, str] | None = None,
            args: argparse.Namespace | None = None) -> Iterator[None]:
    """A context in which the library's refusals become the command line's one-line error
    (``with refused(prefix="--task: "): task = get_task(name)``).

    Args:
        errors: the exceptions that are refusals (default ValueError); any other passes.
        prefix: what the line says before the refusal (an option or a file, and ``: ``).
        command: as :func:`library_error`'s (which says the refusal, not the prefix).
        words: say the refusal in the command line's words (:func:`library_error`);
            False: as the library said it.
        kept: the configuration's fields and their options (field -> flag): with it, a
            value differing from a stored configuration
            (:class:`~are_evo.evolution.KeptConfigError`) is said with its field's option
            and the value as given in ``args`` (default the value the library was given).
        args: the parsed command line. Values its configuration file gave
            (:func:`config_keys`) are said of the file: a kept field as ``FILE: FIELD
            VALUE``, a refusal of the configuration as a whole as ``FILE: ...`` (not
            ``command``'s) when the file gave every field of ``kept`` that has a value.
    """
    caught = errors or (ValueError,)
    try:
        yield
    except caught as exc:
        from_file, file = config_keys(args), getattr(args, "config", None)
        if kept is not None:
            from are_evo.evolution import KeptConfigError

            if isinstance(exc, KeptConfigError):
                value = getattr(args, exc.field, exc.value)
                where = f"{file}: {exc.field}" if exc.field in from_file else kept[exc.field]
                raise InputError(f"{where} {value}: {exc.reason}") from None
            given = [k for k in kept if getattr(args, k, None) is not None]
            if command is not None and given and from_file.issuperset(given):
                command = file
        text = str(library_error(exc, command=command)) if words else str(exc)
        raise InputError(prefix + text) from None


def config_keys(args: argparse.Namespace | None) -> frozenset[str]:
    """The options whose values came from the command's configuration file.

    Args:
        args: the parsed command line (:func:`are_evo.cli.config_file.parse_args`), or
            None.

    Returns:
        their destinations (none without ``--config FILE``).
    """
    return getattr(args, "config_keys", frozenset())


@dataclass(frozen=True)
class Command:
    """A command of ``are``: its group's module ``are_evo.cli.<module>``, whose
    ``add_<command>(sub)`` adds its parser (:func:`add_command`), and its one-line help."""

    module: str
    help: str


#: Every command of ``are`` by name, in the order ``are --help`` lists them.
COMMANDS = {
    "quickstart": Command("evolution", "a small MEHK run, then export its best robot"),
    "random": Command("design", "write a random genome"),
    "mutate": Command("design", "write a mutated copy of a genome"),
    "design": Command("design", "decode a genome and summarise the design"),
    "check": Command("design", "print the printability report of a robot"),
    "export": Command("design", "write the export bundle of a robot"),
    "sim": Command("simulation", "simulate one episode of a robot on a task"),
    "rescore": Command("evolution", "re-evaluate a run's best designs on fresh seeds"),
    "best": Command("evolution", "export the best designs of a run as bundles"),
    "view": Command("simulation", "watch an episode live in MuJoCo's viewer"),
    "evolve": Command("evolution", "run (or resume) an evolution: MEHK or MEFC"),
    "runs": Command("evolution", "print a run's status, timings and best designs (or a "
                                 "folder of runs' progress)"),
    "report": Command("downstream", "draw the figures and the HTML report of runs or "
                                    "campaigns"),
    "select": Command("downstream", "pick fit and diverse designs of a run (Pareto front)"),
    "train": Command("downstream", "train Elman controllers with NCMA-ES on the downstream "
                                   "tasks"),
    "campaign": Command("downstream", "the paper's protocol: evolve, select and train every "
                                      "replicate"),
    "bom": Command("design", "print the bill of materials of a robot"),
}


#: The positional arguments that several commands take, by name: their metavars and help.
POSITIONALS = {"robot": ("GENOME_OR_DESIGN.json", "the robot: a genome or a design file"),
               "run_dir": ("RUN_DIR", "the run directory (its run.db)"),
               "genome": ("GENOME.json", "the genome file")}


def add_command(sub: argparse._SubParsersAction, name: str,
                func: Callable[[argparse.Namespace], int] | None = None, *positionals: str,
                **kwargs: Any) -> argparse.ArgumentParser:
    """Add the parser of command ``name`` with its one-line help from :data:`COMMANDS`,
    running ``func``, with the arguments ``positionals`` (names of :data:`POSITIONALS`;
    ``kwargs``: the parser's other arguments), and return it."""
    parser = sub.add_parser(name, help=COMMANDS[name].help, **kwargs)
    parser.set_defaults(func=func)
    for positional in positionals:
        metavar, text = POSITIONALS[positional]
        parser.add_argument(positional, metavar=metavar, help=text)
    return parser


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr, as every bad input's
    (``are: --OPTION: problem (see 'are CMD --help')``), with exit status
    :data:`EXIT_BAD_INPUT`; its sub-commands' parsers are of this class too. The line
    begins with the program's name (``are``, or a benchmark script's)."""

    def error(self, message: str):
        from are_evo.run_log import terminal_safe

        problem = terminal_safe(message.removeprefix("argument "))
        self.exit(EXIT_BAD_INPUT,
                  f"{self.prog.split()[0]}: {problem} (see '{self.prog} --help')\n")


def add_timestep_option(parser: argparse.ArgumentParser, *, kept: str = "") -> None:
    """``--timestep S``: the physics step (:data:`are_design.physics.TIMESTEP_HELP`).
    Without ``kept`` its default is the toolkit's (:data:`are_design.physics.TIMESTEP`);
    with it (the configuration a resumed run or training keeps, named by ``kept``) the
    default is None: the configuration's own."""
    from are_design.physics import TIMESTEP, TIMESTEP_HELP

    parser.add_argument("--timestep", type=timestep, metavar="S",
                        default=None if kept else TIMESTEP,
                        help=TIMESTEP_HELP.format(
                            default=f"default {TIMESTEP:g}" + (f"; {kept}" if kept else "")))


def add_field_option(parser: argparse.ArgumentParser, config: type, name: str, *,
                     flag: str | None = None, default: Any = None, help: str | None = None,
                     values: Mapping[str, Any] | None = None, **kwargs: Any) -> None:
    """Add the option of field ``name`` of a configuration dataclass: ``--NAME`` (or
    ``flag``), its validator from :data:`FIELD_OPTIONS`, its help from
    :func:`field_help`.

    Args:
        default: the option's default (None: not given, the configuration's own).
        help: the command's own help sentence for the field (the field's by default).
        values: the help sentence's other placeholders.
        **kwargs: more of ``add_argument``'s arguments (``dest``, ``choices``).
    """
    options = {**FIELD_OPTIONS.get(name, {}), **kwargs}
    parser.add_argument(flag or field_flags(name)[name], default=default, **options,
                        help=field_help(config, name, default=default, help=help,
                                        choices=options.get("choices", ()), **(values or {})))


# -- input files ------------------------------------------------------------------------


def read_text(path: str) -> str:
    """:func:`are_design.jsonio.read_text`, its refusal an InputError."""
    from are_design.jsonio import read_text as read

    with refused(FormatError, words=False):
        return read(path)


def load(path: str, parse: Callable[[str], Any]) -> Any:
    """``parse`` of a file's text; a FormatError becomes InputError naming the file."""
    with refused(FormatError, prefix=f"{path}: ", words=False):
        return parse(read_text(path))


def load_robot(path: str, args: argparse.Namespace) -> tuple[Design, Genome | None]:
    """Read a genome (decoded with the options of :func:`add_decode_options`) or a design
    file: the design, and the genome if any (:func:`are_design.robot_from_json`)."""
    from are_design import robot_from_json

    text = read_text(path)
    with (refused(prefix="--voxel-size: ", words=False),
          refused(FormatError, prefix=f"{path}: ", words=False)):
        return robot_from_json(text, voxel_size=args.voxel_size, catalogue=catalogue(args))


def catalogue(args: argparse.Namespace) -> Catalogue | None:
    """The ``--catalogue`` file's catalogue (None: the shipped one)."""
    from are_design import Catalogue

    return load(args.catalogue, Catalogue.from_json) if args.catalogue else None


def printer(args: argparse.Namespace):
    """The ``--printer`` profile (:class:`are_design.Printer`)."""
    from are_design.print_profiles import load_profiles

    with refused(prefix="--printer: ", words=False):
        return load_profiles().printer(args.printer)


# -- output paths: checked before the work starts ----------------------------------------


def check_output(path: str | Path, option: str, *, folder: bool = False, **kwargs: Any) -> Path:
    """:func:`exports.files.check_output_file` (``folder``: ``check_output_dir``, with
    ``kwargs``), its refusal an InputError after ``option`` (``-o``, ``--video``...)."""
    from exports import files

    with refused(prefix=f"{option} "):
        return (files.check_output_dir if folder else files.check_output_file)(path, **kwargs)


# -- shared options ---------------------------------------------------------------------


def add_decode_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--voxel-size`` and ``--catalogue`` (read by :func:`load_robot`)."""
    from are_design.grid import DEFAULT_VOXEL_SIZE

    parser.add_argument("--voxel-size", type=metres, default=DEFAULT_VOXEL_SIZE,
                        help="voxel edge in metres (default %(default)s)")
    parser.add_argument("--catalogue", metavar="FILE",
                        help="component catalogue JSON (default: the shipped one)")


def add_printer_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--printer`` (read by :func:`printer`)."""
    from are_design.print_profiles import load_profiles

    profiles = load_profiles()
    names = ", ".join(k + " (default)" * (k == profiles.default_printer)
                      for k in profiles.printers)
    parser.add_argument("--printer", type=name, help=f"printer profile: {names}")


def add_executor_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--executor``, ``--workers`` and ``--address`` (read by :func:`open_executor`)."""
    from are_evo.executors import EXECUTOR_TEXTS, EXECUTORS

    parser.add_argument("--executor", choices=list(EXECUTORS), default="process",
                        help=", ".join(f"{name}: {text}" + " (default)" * (name == "process")
                                       for name, text in EXECUTOR_TEXTS.items()))
    parser.add_argument("--workers", type=count(),
                        help="evaluations at once (default: one per core; ray: the "
                             "cluster's CPUs)")
    parser.add_argument("--address", metavar="ADDR",
                        help="the Ray cluster to join, e.g. auto or HEAD:6379 (default: "
                             "start a local Ray)")


def check_executor_options(args: argparse.Namespace) -> None:
    """Check the options of :func:`add_executor_options`, and let Ctrl-C stop the work.

    Raises:
        InputError: ``--workers`` above 1 with the serial executor (said of the
            configuration file where it gave both).
    """
    # Ctrl-C must stop the work cleanly even when the shell that started it ignores SIGINT
    # (background jobs of non-interactive shells do, and Python then installs no handler)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    if args.executor == "serial" and args.workers not in (None, 1):
        workers, serial = (k in config_keys(args) for k in ("workers", "executor"))
        where = {(True, True): f"{args.config}: workers {args.workers}: ",
                 (True, False): f"--executor serial: {args.config} gives workers "
                                f"{args.workers}; ",
                 (False, True): f"--workers {args.workers}: {args.config} gives executor "
                                "serial; ",
                 (False, False): f"--workers {args.workers}: "}[workers, serial]
        raise InputError(f"{where}the serial executor runs one evaluation at a time")


def dry_run(config: Any, args: argparse.Namespace) -> int:
    """``--dry-run``: print :func:`are_evo.campaign_estimate.estimate` of a run's or a
    campaign's ``config``, designs timed on the executor the options name; status 0."""
    from are_evo.campaign_estimate import estimate

    with open_executor(args) as executor, refused():
        lines = estimate(config, executor=executor).lines()
    print("\n".join(lines))
    return 0


def open_executor(args: argparse.Namespace):
    """The executor that the options of :func:`add_executor_options` name, started (a Ray
    may start: call it after every other check).

    Returns:
        an :class:`are_evo.executors.Executor` (close it, or use it as a context manager).

    Raises:
        InputError: the executor cannot start (e.g. Ray is not installed).
    """
    from are_evo.executors import make_executor

    with refused(prefix=f"--executor {args.executor}: ", words=False):
        return make_executor(args.executor, args.workers, args.address)
