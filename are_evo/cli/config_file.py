"""``--config FILE.toml``: a command's options read from a TOML file
(:mod:`are_evo.config_file`), one key per option named as its destination (``novelty_step
= 0.1`` for ``--novelty-step 0.1``, ``output`` for ``-o``), plus the configuration fields
without a flag (``tournament`` of ``are evolve``), each checked by the flag's validator.
The file's values become the command's defaults and the command line is parsed again, so
a flag given wins (:func:`parse_args`).
"""

from __future__ import annotations

import argparse
import functools
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from are_evo.cli.common import read_text, refused
from are_evo.config_file import option_keys, read_config


def _load(parser: argparse.ArgumentParser, extra: Mapping[str, Callable[[str], Any]],
          path: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """Make a command's configuration file's values its defaults
    (:func:`are_evo.config_file.option_keys` of ``parser`` and ``extra``); the values and
    the defaults they replace, by destination."""
    with refused(words=False):
        values = read_config(read_text(path), option_keys(parser, extra), source=path)
    replaced = {k: parser.get_default(k) for k in values}
    parser.set_defaults(**values)
    return values, replaced


def add_config_option(parser: argparse.ArgumentParser, *,
                      extra: Mapping[str, tuple[Callable[[str], Any], str]] | None = None
                      ) -> None:
    """Add ``--config FILE.toml`` to a command's parser, after its other options (read by
    :func:`parse_args`).

    Args:
        parser: the command's parser.
        extra: the keys without a flag: key -> (validator, what it is, for the help);
            the command finds each in its parsed arguments (None when not given).
    """
    extra = dict(extra or {})
    flag, key = next((a.option_strings[-1], a.dest) for a in parser._actions
                     if "_" in a.dest and a.option_strings)
    also = "".join(f"; also {name}: {text}" for name, (_, text) in extra.items())
    parser.add_argument("--config", metavar="FILE.toml",
                        help="read the options from this TOML file: one key per option, "
                             f"its name with underscores (budget = 200; {key} for {flag})"
                             f"{also}; options given on the command line override the file")
    parser.set_defaults(**dict.fromkeys(extra), load_config=functools.partial(
        _load, parser, {k: v for k, (v, _) in extra.items()}))


def parse_args(parser: argparse.ArgumentParser, argv: Sequence[str] | None
               ) -> argparse.Namespace:
    """Parse the command line; with ``--config FILE``, parse it again with the file's
    values as the command's defaults, so that the flags given override them, and keep
    the destinations whose values are the file's as ``config_keys``
    (:func:`are_evo.cli.common.config_keys`): those the file's value changed between the
    two parses, and those whose value is both the file's and the default (a flag given
    with that value too is then taken for the file's).

    Args:
        parser: the top-level parser.
        argv: the arguments (None: ``sys.argv[1:]``).

    Raises:
        InputError: a configuration file refused (:func:`are_evo.config_file.read_config`).
        SystemExit: as :meth:`argparse.ArgumentParser.parse_args`.
    """
    args = parser.parse_args(argv)
    if getattr(args, "load_config", None) is None or args.config is None:
        return args
    first = args
    values, replaced = args.load_config(args.config)
    args = parser.parse_args(argv)
    args.config_keys = frozenset(
        k for k, v in values.items()
        if getattr(args, k) == v and (getattr(first, k) != v or getattr(first, k) == replaced[k]))
    return args
