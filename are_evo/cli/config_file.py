"""``--config FILE.toml``: a command's options read from a TOML file, and a configuration
written back as one.

A file holds one key per option of the command, named as the option's destination: its
long name with underscores, which is also the field of the configuration dataclass
(``novelty_step = 0.1`` for ``--novelty-step 0.1``, ``output`` for ``-o``), and the
configuration fields that have no flag (``tournament`` of ``are evolve``). Each value is
checked by the flag's own validator: a TOML number (or the flag's text) for a number
option; a string for any other, or an array of strings for a comma-separated list, or a
table for ``METHOD=VALUE`` pairs; ``true`` or ``false`` for a switch. A flag given on the
command line wins over the file: the file's values become the command's defaults and the
command line is parsed again (:func:`parse_args`).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from are_evo.cli.common import InputError, read_text

_NUMBERS = ("count", "number")
"""The names :func:`~are_evo.cli.common.count` and :func:`~are_evo.cli.common.real` give
their validators: options that take a TOML number."""
_TOML_TYPES = {bool: "true/false", int: "an integer", float: "a float", str: "a string",
               list: "an array", dict: "a table"}


@dataclass(frozen=True)
class ConfigKeys:
    """What a command's ``--config`` file may hold (see the module docstring).

    Attributes:
        parser: the command's parser: every option but ``--help`` and ``--config`` is a
            key.
        extra: the keys without a flag, each with the validator of its value.
    """

    parser: argparse.ArgumentParser
    extra: Mapping[str, Callable[[str], Any]]

    def options(self) -> dict[str, argparse.Action]:
        """The command's options by key (destination name)."""
        return {action.dest: action for action in self.parser._actions
                if action.option_strings and action.dest not in ("help", "config")}

    def read(self, path: str) -> dict[str, Any]:
        """The values of a configuration file, each checked as its flag's would be.

        Args:
            path: the TOML file.

        Returns:
            key -> value, as the parser would make it from the flag.

        Raises:
            InputError: an unreadable file, TOML that does not parse (with its line), an
                unknown key (with the closest valid one), a value of the wrong type or
                that the flag's validator refuses.
        """
        import difflib
        import tomllib

        try:
            doc = tomllib.loads(read_text(path))
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"{path}: not valid TOML: {exc}") from None
        except RecursionError:  # arrays or tables nested thousands deep
            raise InputError(f"{path}: not valid TOML: nested too deeply") from None
        options = self.options()
        keys = sorted({*options, *self.extra})
        values = {}
        for key, raw in doc.items():
            if key in self.extra:
                values[key] = _value(path, key, raw, self.extra[key], None)
            elif key in options:
                action = options[key]
                if action.nargs == 0:  # a switch (--resume)
                    if not isinstance(raw, bool):
                        raise InputError(f"{path}: {key}: expected true or false, got "
                                         f"{_toml_type(raw)} {raw!r}")
                    values[key] = action.const if raw else action.default
                else:
                    parse = action.type if callable(action.type) else None
                    values[key] = _value(path, key, raw, parse, action.choices)
            else:
                close = difflib.get_close_matches(key, keys, n=1)
                hint = f"did you mean {close[0]}?" if close else f"valid keys: {', '.join(keys)}"
                raise InputError(f"{path}: unknown key {key!r}; {hint}")
        return values


def _toml_type(raw: Any) -> str:
    """What a TOML value is, for a message (``an integer``)."""
    return next((name for kind, name in _TOML_TYPES.items() if isinstance(raw, kind)),
                "a date or time")


def _value(path: str, key: str, raw: Any, parse: Callable[[str], Any] | None,
           choices: Iterable[Any] | None) -> Any:
    """A file's value for an option that takes one, given to the flag's validator as the
    text the flag would have; InputError naming the file and key if it is refused."""
    number = getattr(parse, "__name__", None) in _NUMBERS
    scalar = (str, int, float)
    if isinstance(raw, str):  # the flag's own text (also a number option's "off")
        text = raw
    elif number and isinstance(raw, int | float) and not isinstance(raw, bool):
        text = str(raw)
    elif not number and isinstance(raw, list) and all(isinstance(v, str) for v in raw):
        text = ",".join(raw)
    elif not number and isinstance(raw, dict) and all(
            isinstance(v, scalar) and not isinstance(v, bool) for v in raw.values()):
        text = ",".join(f"{k}={v}" for k, v in raw.items())
    else:
        raise InputError(f"{path}: {key}: expected {'a number' if number else 'a string'}, "
                         f"got {_toml_type(raw)} {raw!r}")
    try:
        value = parse(text) if parse else text
    except (argparse.ArgumentTypeError, ValueError, TypeError) as exc:
        raise InputError(f"{path}: {key}: {exc}") from None
    if choices is not None and value not in choices:
        raise InputError(f"{path}: {key}: expected one of {', '.join(map(str, choices))}, "
                         f"got {text!r}")
    return value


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
    parser.set_defaults(**dict.fromkeys(extra),
                        config_keys=ConfigKeys(parser, {k: v for k, (v, _) in extra.items()}))


def parse_args(parser: argparse.ArgumentParser, argv: Sequence[str] | None
               ) -> argparse.Namespace:
    """Parse the command line; with ``--config FILE``, parse it again with the file's
    values as the command's defaults, so that the flags given override them.

    Args:
        parser: the top-level parser.
        argv: the arguments (None: ``sys.argv[1:]``).

    Raises:
        InputError: a configuration file refused (see :meth:`ConfigKeys.read`).
        SystemExit: as :meth:`argparse.ArgumentParser.parse_args`.
    """
    args = parser.parse_args(argv)
    keys: ConfigKeys | None = getattr(args, "config_keys", None)
    if keys is None or args.config is None:
        return args
    keys.parser.set_defaults(**keys.read(args.config))
    return parser.parse_args(argv)


def config_toml(config: Mapping[str, Any], *, comment: str) -> str:
    """A configuration as a TOML document, after a ``# comment`` line.

    Args:
        config: key -> a TOML value (numbers, strings, booleans, arrays, tables).
        comment: the first line, without its ``#``.
    """
    import tomli_w

    return f"# {comment}\n" + tomli_w.dumps(dict(config))
