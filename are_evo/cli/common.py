"""What the command groups of ``are`` share: the table of commands (:data:`COMMANDS`), the
bad-input error (:class:`InputError`, printed by :func:`are_evo.cli.main` as one line with
exit status :data:`EXIT_BAD_INPUT`), reading input files, the shared options. Importing it
loads no numerical library (``are --help`` does): each helper imports what it uses.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import re
import signal
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

from are_design.errors import FormatError

if TYPE_CHECKING:
    from are_design import Catalogue, Design, Genome

EXIT_BAD_INPUT = 2
MAX_SEED = 2**63 - 1
"""The largest seed: seeds are stored as SQLite integers (signed 64 bits)."""
MAX_DURATION_S = 86400.0
"""The longest episode an option accepts, simulated seconds (a day; the paper's: 1200)."""
MAX_COUNT = 10**9
"""The largest count an option accepts (budgets, populations, workers, designs)."""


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
    # are_evo.campaign.CampaignConfig.parse_flat's (are campaign's)
    (re.compile(r"^argument thresholds="), "--thresholds "),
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
            shown: Mapping[str, Any] | None = None) -> Iterator[None]:
    """A context in which the library's refusals become the command line's one-line error
    (``with refused(prefix="--task: "): task = get_task(name)``).

    Args:
        errors: the exceptions that are refusals (default ValueError); any other passes.
        prefix: what the line says before the refusal (an option or a file, and ``: ``).
        command: as :func:`library_error`'s (which says the refusal, not the prefix).
        words: say the refusal in the command line's words (:func:`library_error`);
            False: as the library said it.
        kept: with it, a value differing from a stored configuration
            (:class:`~are_evo.evolution.KeptConfigError`) is said with its field's option
            (by field: ``kept``) and the value as given (``shown``, by field; default the
            value the library was given).
    """
    caught = errors or (ValueError,)
    try:
        yield
    except caught as exc:
        if kept is not None:
            from are_evo.evolution import KeptConfigError

            if isinstance(exc, KeptConfigError):
                value = (shown or {}).get(exc.field, exc.value)
                raise InputError(f"{kept[exc.field]} {value}: {exc.reason}") from None
        text = str(library_error(exc, command=command)) if words else str(exc)
        raise InputError(prefix + text) from None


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
    "runs": Command("evolution", "print a run's status, timings and best designs"),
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
        problem = message.removeprefix("argument ")
        self.exit(EXIT_BAD_INPUT,
                  f"{self.prog.split()[0]}: {problem} (see '{self.prog} --help')\n")


# -- number options: one set of validators, given to add_argument as type= ---------------


def count(low: int = 1, high: int = MAX_COUNT) -> Callable[[str], int]:
    """A whole number in [low, high], for counts (budgets, populations, designs)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"expected a whole number from {low} to {high}, got {text!r}")
        return value

    parse.__name__ = "count"  # argparse names the type in some messages
    return parse


seed = count(0, MAX_SEED)
"""A seed: a whole number from 0 to :data:`MAX_SEED`."""


def real(low: float, high: float, *, low_open: bool = False, what: str = "a number"
         ) -> Callable[[str], float]:
    """A finite number in [low, high] (or (low, high] with ``low_open``)."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        inside = (value > low if low_open else value >= low) and value <= high
        if not (math.isfinite(value) and inside):
            bounds = f"{'above' if low_open else 'from'} {low:g} {'up ' if low_open else ''}to "\
                     f"{high:g}"
            raise argparse.ArgumentTypeError(f"expected {what} {bounds}, got {text!r}")
        return value

    parse.__name__ = "number"
    return parse


seconds = real(0.0, MAX_DURATION_S, low_open=True, what="simulated seconds")
"""A positive, finite duration up to :data:`MAX_DURATION_S` seconds."""
fraction = real(0.0, 1.0, what="a number")
"""A finite number in [0, 1]."""
metres = real(0.0, 1.0, low_open=True, what="metres")
"""A positive, finite length up to 1 m (the decoder checks the voxel sizes it can make)."""
step = real(0.0, 1.0, what="a weight step")
"""A finite weight step in [0, 1]."""


def timestep(text: str) -> float:
    """A physics step, s: a finite positive number that divides the control period
    (:func:`are_design.physics.control_substeps`)."""
    from are_design.physics import control_substeps

    try:
        value = float(text)
        control_substeps(value)
    except ValueError as exc:
        problem = str(exc) if "got" in str(exc) else f"expected seconds, got {text!r}"
        raise argparse.ArgumentTypeError(problem) from None
    return value


timestep.__name__ = "number"  # a TOML number in --config files (NUMBER_VALIDATORS)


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


def name(text: str) -> str:
    """A non-empty name (e.g. a printer profile's key)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a name, got an empty one")
    return text


#: What ``--target`` and ``--collapse-std`` take to turn their rule off (None in the
#: configuration), and ``--ipop`` its two values.
OFF, ON = "off", "on"


def or_off(parse: Callable[[str], Any]) -> Callable[[str], Any]:
    """A number option's validator that also takes ``off``."""
    def parse_or_off(text: str):
        if text == OFF:
            return OFF
        try:
            return parse(text)
        except argparse.ArgumentTypeError as exc:
            raise argparse.ArgumentTypeError(str(exc).replace(", got", " or off, got", 1)) \
                from None

    parse_or_off.__name__ = parse.__name__
    return parse_or_off


#: The validator (and metavar, or choices) of the option of each field of the
#: configurations (:class:`~are_evo.evolution.RunConfig`,
#: :class:`~are_evo.downstream.TrainConfig`, :class:`~are_evo.campaign.CampaignConfig`),
#: whichever command takes it;
#: a field not here takes text. The help sentences are the fields' own (:func:`field_help`).
FIELD_OPTIONS: dict[str, dict[str, Any]] = {
    "budget": {"type": count()}, "population": {"type": count()},
    "tournament": {"type": count()}, "replicates": {"type": count()},
    "duration": {"type": seconds}, "seed": {"type": seed}, "novelty_step": {"type": step},
    "target": {"type": or_off(fraction), "metavar": "SCORE"},
    "stagnation_generations": {"type": count(0), "metavar": "N"},
    "stagnation_tolerance": {"type": real(0.0, 1.0), "metavar": "T"},
    "stagnation_of": {"choices": ("best", "mean")},
    "collapse_std": {"type": or_off(real(0.0, 1.0)), "metavar": "S"},
    "ipop": {"choices": (ON, OFF)},
    "max_population": {"type": count(2), "metavar": "N"},
}


def _shown(value: Any) -> str:
    """A default as a help text shows it: on/off (None: off), names comma-separated, a
    number ``%g``."""
    if value is None or isinstance(value, bool):
        return ON if value else OFF
    if isinstance(value, tuple):
        return ",".join(value)
    return value if isinstance(value, str) else format(value, "g")


def field_help(config: type, name: str, *, default: Any = None, help: str | None = None,
               choices: Sequence[str] = (), **values: Any) -> str:
    """The help of the option of field ``name`` of a configuration dataclass: the field's
    help sentence (its metadata; or ``help``, a command's own) with ``{default}`` filled
    in as ``default VALUE``, ``{value}`` as the value, ``{choices}`` as ``choices``
    comma-separated, and any other placeholder from ``values``.

    Args:
        default: the default shown (None: the field's).
    """
    (spec,) = (f for f in fields(config) if f.name == name)
    value = spec.default if default is None else default
    return (help or spec.metadata["help"]).format(
        default=f"default {_shown(value)}", value=value, choices=", ".join(choices), **values)


def field_flags(*names: str, **flags: str) -> dict[str, str]:
    """Configuration fields and the options that set them: ``--NAME`` (underscores as
    dashes), or the one ``flags`` gives a field, in the order of ``names``."""
    return {name: flags.get(name, "--" + name.replace("_", "-")) for name in names}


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


def check_output_file(path: str | Path, option: str) -> Path:
    """:func:`exports.files.check_output_file`, its refusal an InputError after ``option``
    (``-o``, ``--video``...)."""
    from exports.files import check_output_file as check

    with refused(prefix=f"{option} "):
        return check(path)


def check_output_dir(path: str | Path, option: str, *, overwrite: bool = False,
                     replaces: bool = True) -> Path:
    """:func:`exports.files.check_output_dir`, its refusal an InputError after ``option``."""
    from exports.files import check_output_dir as check

    with refused(prefix=f"{option} "):
        return check(path, overwrite=overwrite, replaces=replaces)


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
        InputError: ``--workers`` above 1 with the serial executor.
    """
    # Ctrl-C must stop the work cleanly even when the shell that started it ignores SIGINT
    # (background jobs of non-interactive shells do, and Python then installs no handler)
    signal.signal(signal.SIGINT, signal.default_int_handler)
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

    with refused(prefix=f"--executor {args.executor}: ", words=False):
        return make_executor(args.executor, args.workers, args.address)
