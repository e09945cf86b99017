"""Configuration files: a TOML document read into checked values, key by key, and a
configuration written back as one.

A key takes a value as the command line's option of the same name would take its text: a
number key a TOML number (or the text of one); another key a string, or an array of
strings (read as their comma-separated text), or a table (read as ``KEY=VALUE`` pairs,
comma-separated); a switch ``true`` or ``false``. Each key's own parser then checks the
text (``are``'s ``--config FILE.toml`` gives each key its option's validator).
"""

from __future__ import annotations

from argparse import ArgumentParser, ArgumentTypeError
from collections.abc import Callable, Collection, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

_TOML_TYPES = {bool: "true/false", int: "an integer", float: "a float", str: "a string",
               list: "an array", dict: "a table"}


@dataclass(frozen=True)
class ConfigKey:
    """How a key of a configuration file takes its value (see the module docstring).

    Attributes:
        parse: the value's text -> the value, raising ValueError (or TypeError, or
            :class:`argparse.ArgumentTypeError`: an option's validator) to refuse it; None:
            the text itself.
        number: whether the key takes a TOML number (else a string, array or table).
        choices: the values allowed (None: any that ``parse`` accepts).
        switch: for a key that takes ``true`` or ``false``: the values they stand for.
    """

    parse: Callable[[str], Any] | None = None
    number: bool = False
    choices: Collection[Any] | None = None
    switch: tuple[Any, Any] | None = None


NUMBER_VALIDATORS = ("count", "number")
"""The names (``__name__``) of the option validators whose keys take a TOML number: what
``are``'s whole-number and real-number validators are named (:mod:`are_evo.cli.common`)."""


def option_keys(parser: ArgumentParser,
                extra: Mapping[str, Callable[[str], Any]] | None = None) -> dict[str, ConfigKey]:
    """The keys of a command's configuration file: one per option of ``parser`` but
    ``--help`` and ``--config``, named as its destination (``novelty_step`` for
    ``--novelty-step``, ``output`` for ``-o``), taking its value as the option its text
    (its validator and choices; a switch ``true`` or ``false``), and the keys without an
    option, ``extra``.

    Args:
        parser: the command's argument parser.
        extra: key -> its validator, for the keys without an option.

    Returns:
        key -> how it takes its value.
    """
    keys = {name: _key(parse) for name, parse in (extra or {}).items()}
    for action in parser._actions:
        if action.option_strings and action.dest not in ("help", "config", *keys):
            keys[action.dest] = ConfigKey(switch=(action.const, action.default)) \
                if action.nargs == 0 else \
                _key(action.type if callable(action.type) else None, action.choices)
    return keys


def _key(parse: Callable[[str], Any] | None, choices: Iterable[Any] | None = None
         ) -> ConfigKey:
    """The key of an option's validator (whose refusals the key's reader takes)."""
    return ConfigKey(parse, choices=None if choices is None else tuple(choices),
                     number=getattr(parse, "__name__", None) in NUMBER_VALIDATORS)


def toml_type(raw: Any) -> str:
    """What a TOML value is, for a message (``an integer``)."""
    return next((name for kind, name in _TOML_TYPES.items() if isinstance(raw, kind)),
                "a date or time")


def read_config(text: str, keys: Mapping[str, ConfigKey], *, source: str = "config"
                ) -> dict[str, Any]:
    """The values of a TOML configuration document, each checked by its key.

    Args:
        text: the document.
        keys: every key it may hold.
        source: what the messages name the document by (its file).

    Returns:
        key -> its value, for each key the document holds.

    Raises:
        ValueError: beginning ``SOURCE:``: TOML that does not parse (with its line), an
            unknown key (with the closest valid one), a value of the wrong type or one
            that its key refuses.
    """
    import difflib
    import tomllib

    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source}: not valid TOML: {exc}") from None
    except RecursionError:  # arrays or tables nested thousands deep
        raise ValueError(f"{source}: not valid TOML: nested too deeply") from None
    values = {}
    for name, raw in doc.items():
        key = keys.get(name)
        if key is None:
            close = difflib.get_close_matches(name, sorted(keys), n=1)
            hint = f"did you mean {close[0]}?" if close else \
                f"valid keys: {', '.join(sorted(keys))}"
            raise ValueError(f"{source}: unknown key {name!r}; {hint}")
        if key.switch is not None:
            if not isinstance(raw, bool):
                raise ValueError(f"{source}: {name}: expected true or false, got "
                                 f"{toml_type(raw)} {raw!r}")
            values[name] = key.switch[0] if raw else key.switch[1]
        else:
            values[name] = _value(f"{source}: {name}", raw, key)
    return values


def _value(where: str, raw: Any, key: ConfigKey) -> Any:
    """A TOML value given to its key's parser as the text an option would have."""
    scalar = (str, int, float)
    if isinstance(raw, str):  # the option's own text (also a number key's "off")
        text = raw
    elif key.number and isinstance(raw, int | float) and not isinstance(raw, bool):
        text = str(raw)
    elif not key.number and isinstance(raw, list) and all(isinstance(v, str) for v in raw):
        text = ",".join(raw)
    elif not key.number and isinstance(raw, dict) and all(
            isinstance(v, scalar) and not isinstance(v, bool) for v in raw.values()):
        text = ",".join(f"{k}={v}" for k, v in raw.items())
    else:
        raise ValueError(f"{where}: expected {'a number' if key.number else 'a string'}, "
                         f"got {toml_type(raw)} {raw!r}")
    try:
        value = key.parse(text) if key.parse else text
    except (ValueError, TypeError, ArgumentTypeError) as exc:
        raise ValueError(f"{where}: {exc}") from None
    if key.choices is not None and value not in key.choices:
        raise ValueError(f"{where}: expected one of {', '.join(map(str, key.choices))}, "
                         f"got {text!r}")
    return value


def config_toml(config: Mapping[str, Any], *, comment: str) -> str:
    """A configuration as a TOML document, after a ``# comment`` line.

    Args:
        config: key -> a TOML value (numbers, strings, booleans, arrays, tables).
        comment: the first line, without its ``#``.
    """
    import tomli_w

    return f"# {comment}\n" + tomli_w.dumps(dict(config))
