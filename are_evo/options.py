"""The options of the configurations, as the command line and the configuration files take
them: the validators of an option's text (:func:`count`, :func:`real` and the values made
of them, :func:`timestep`, :func:`name`, :func:`or_off`, :func:`read_by`), each field's validator
(:data:`FIELD_OPTIONS`) and help sentence (:func:`field_help`, from the field's metadata)
and option (:func:`field_flags`). A validator raises :class:`argparse.ArgumentTypeError`
(which :func:`are_evo.config_file.read_config` reads as a refusal too) and is named
``count`` or ``number`` where it takes a number
(:data:`are_evo.config_file.NUMBER_VALIDATORS`). It imports nothing heavy: ``are CMD
--help`` builds its options from it.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence
from dataclasses import fields
from typing import Any

MAX_SEED = 2**63 - 1
"""The largest seed: seeds are stored as SQLite integers (signed 64 bits)."""
MAX_DURATION_S = 86400.0
"""The longest episode an option accepts, simulated seconds (a day; the paper's: 1200)."""
MAX_COUNT = 10**9
"""The largest count an option accepts (budgets, populations, workers, designs)."""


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


def name(text: str) -> str:
    """A non-empty name (e.g. a printer profile's key)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a name, got an empty one")
    return text


def read_by(parse: Callable[[str], Any]) -> Callable[[str], str]:
    """The validator of an option whose text a library function reads (a list of names:
    :func:`are_evo.campaign.parse_names`): the text as given, once ``parse`` takes it.

    Args:
        parse: reads the text, raising ValueError ``WHAT: PROBLEM`` to refuse it (the
            option's refusal says PROBLEM, the text after the last ``: ``).

    Returns:
        the validator: the text, unchanged (the option's value stays the text a stored
        configuration is compared with).
    """
    def check(text: str) -> str:
        try:
            parse(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(
                f"{str(exc).rsplit(': ', 1)[-1]}, got {text!r}") from None
        return text

    return check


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
    "first_seed": {"type": seed}, "rescore_top": {"type": count()},
    "rescore_seeds": {"type": count()}, "rescore": {"metavar": "CONTROLLERS"},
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
