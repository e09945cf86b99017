"""Which runs the report pools: the runs of one method at one setting.

A run's *setting* is its stored configuration but for its method and its seed: what
decides what the run measures (the episode duration, the budget, the population, the
tournament, the task, the controller profile, the physics step, and any key a later
configuration adds). Replicates differ in their seed only, so the report pools the runs
of a method only where they share their setting. Where the runs of one method differ,
each setting is a group of its own, labelled by the method and the keys that differ among
that method's runs (``mehk (duration 30 s, population 10)``); where they all share it,
the group is the method, labelled by its name alone (:func:`group_labels`).

:func:`grouped` gives the runs as the figures and the summary count them: each run's
``method`` (and its training jobs') replaced by its group's label. :func:`paired_groups`
pairs the MEHK groups with the MEFC and MEFC-as-ARE groups at one setting (the only ones a
test compares);
:func:`paper_difference` says where the runs' setting is not the paper's
(:data:`PAPER_SETTING`).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

from are_evo.report.data import RunData

REPLICATE_KEYS = ("method", "seed")
"""The configuration keys that do not change what a run measures: the method (the report's
first grouping) and the seed (what tells replicates apart)."""

PAPER_SETTING: dict[str, Any] = {"duration": 1200.0, "budget": 10000, "population": 100,
                                 "tournament": 4, "task": "explore"}
"""The paper's setting: 1200 s episodes, 10000 counted evaluations, a population of 100,
tournaments of 4, the exploration task."""

_ORDER = ("duration", "population", "budget", "tournament", "task", "profile", "timestep")
_UNITS = {"duration": "s", "timestep": "s"}


def setting_of(run: RunData) -> dict[str, Any]:
    """A run's setting: its stored configuration but for :data:`REPLICATE_KEYS`."""
    return {key: value for key, value in run.config.items() if key not in REPLICATE_KEYS}


def _base(run: RunData) -> str:
    """A run's method: :attr:`RunData.method`, but the configuration's method where
    ``method`` is already the label of one of its groups (``mehk (duration 30 s)``)."""
    method = run.config.get("method")
    if isinstance(method, str) and run.method.startswith(f"{method} ("):
        return method
    return run.method


def _canonical(value: Any) -> str:
    """A configuration value as the grouping compares it (30 and 30.0 are one)."""
    if isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value):
        value = float(value)
    return json.dumps(value, sort_keys=True)


def _key_order(keys: Any) -> list[str]:
    keys = set(keys)
    return [k for k in _ORDER if k in keys] + sorted(keys - set(_ORDER))


def value_text(key: str, value: Any) -> str:
    """A configuration value as the report writes it: ``30 s`` for a duration, ``10`` for
    a population, ``unrecorded`` for a key a run's configuration lacks."""
    if value is None:
        return "unrecorded"
    if isinstance(value, float):
        text = f"{value:g}" if float(f"{value:g}") == value else repr(value)
    elif isinstance(value, str | int):
        text = str(value)
    else:
        text = json.dumps(value, sort_keys=True)
    unit = _UNITS.get(key)
    return f"{text} {unit}" if unit else text


def describe(key: str, value: Any) -> str:
    """One key of a setting, as a group's label names it: ``duration 30 s``."""
    return f"{key} {value_text(key, value)}"


def differing_keys(runs: Sequence[RunData]) -> list[str]:
    """The setting keys whose values are not the same in every run (a key that some runs'
    configurations lack counts as differing), in the report's order."""
    settings = [setting_of(r) for r in runs]
    keys = {k for s in settings for k in s}
    return _key_order(k for k in keys if len({_canonical(s.get(k)) for s in settings}) > 1)


def group_labels(runs: Sequence[RunData]) -> list[str]:
    """Each run's group label, in the order of ``runs``: its method where every run of
    the method shares its setting, else the method and the differing keys' values
    (``mehk (duration 30 s, population 10)``)."""
    by_method: dict[str, list[RunData]] = {}
    for run in runs:
        by_method.setdefault(_base(run), []).append(run)
    differing = {m: differing_keys(mine) for m, mine in by_method.items()}
    labels = []
    for run in runs:
        keys, setting = differing[_base(run)], setting_of(run)
        labels.append(f"{_base(run)} ({', '.join(describe(k, setting.get(k)) for k in keys)})"
                      if keys else _base(run))
    return labels


def grouped(runs: Sequence[RunData]) -> list[RunData]:
    """The runs as the report's figures and summary group them: each run's ``method``, and
    that of its training jobs of the run's method, replaced by its group's label
    (:func:`group_labels`); a run whose method has one setting keeps its method. Grouping
    grouped runs changes nothing."""
    out = []
    for run, label in zip(runs, group_labels(runs), strict=True):
        if label == run.method:
            out.append(run)
            continue
        jobs = tuple(replace(j, method=label) if j.method in (run.method, _base(run)) else j
                     for j in run.jobs)
        out.append(replace(run, method=label, jobs=jobs))
    return out


def group_settings(runs: Sequence[RunData]) -> dict[str, dict[str, Any]]:
    """Group label -> its setting, for grouped runs (:func:`grouped`): the setting of the
    group's first run (every run of a group of a split method shares it; a method of one
    setting shares it too)."""
    settings: dict[str, dict[str, Any]] = {}
    for run in runs:
        settings.setdefault(run.method, setting_of(run))
    return settings


def _same(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    keys = set(a) | set(b)
    return all(_canonical(a.get(k)) == _canonical(b.get(k)) for k in keys)


BASELINES = ("mefc", "mefc-are")
"""The fixed-controller methods MEHK is tested against: MEFC as the paper's text, and as
ARE's code runs it."""


def paired_groups(runs: Sequence[RunData], first: str = "mehk",
                  seconds: Sequence[str] = BASELINES
                  ) -> tuple[list[tuple[str, str]], str | None]:
    """The pairs of a ``first`` group and a group of each of ``seconds`` at one setting,
    the only ones a test compares.

    Args:
        runs: grouped runs (:func:`grouped`).
        first: the first method.
        seconds: the methods each compared with ``first``.

    Returns:
        the pairs of group labels (first's, second's), those of ``seconds[0]`` first,
        each method's ordered by their settings' values (``duration 15 s`` before
        ``duration 120 s``), and, for each second method whose runs share no setting with
        a group of the first, why they are not compared (``MEHK and MEFC were run at
        different settings: duration 30 s against 15 s``, one such sentence per method,
        joined by ``; ``); None where no such method is.
    """
    settings = group_settings(runs)
    firsts = sorted((g for g in settings if _base_of(g, runs) == first), key=natural_key)
    pairs, why = [], []
    for second in seconds:
        theirs = sorted((g for g in settings if _base_of(g, runs) == second), key=natural_key)
        these = [(a, b) for a in firsts for b in theirs if _same(settings[a], settings[b])]
        pairs += these
        if these or not firsts or not theirs:
            continue
        against = []
        for key in differing_keys([r for r in runs if _base(r) in (first, second)]):
            shown = [", ".join(sorted({value_text(key, settings[g].get(key)) for g in groups},
                                      key=natural_key)) for groups in (firsts, theirs)]
            if shown[0] != shown[1]:
                against.append(f"{key} {shown[0]} against {shown[1]}")
        why.append(f"{first.upper()} and {second.upper()} were run at different settings"
                   + (f": {'; '.join(against)}" if against else ""))
    return pairs, "; ".join(why) or None


def _base_of(label: str, runs: Sequence[RunData]) -> str:
    return next(_base(r) for r in runs if r.method == label)


def paper_difference(runs: Sequence[RunData]) -> str:
    """Where the runs' setting is not the paper's (:data:`PAPER_SETTING`): each key on
    which a run differs, with the runs' values that differ (``duration 15 s, 30 s;
    population 10``), or ``""`` where every run has the paper's setting."""
    parts = []
    for key, paper in PAPER_SETTING.items():
        values = {_canonical(r.config.get(key)): r.config.get(key) for r in runs}
        other = [v for c, v in values.items() if c != _canonical(paper)]
        if other:
            texts = sorted({value_text(key, v) for v in other}, key=natural_key)
            parts.append(f"{key} {', '.join(texts)}")
    return "; ".join(parts)


def natural_key(text: str) -> list[Any]:
    """A sort key that orders the numbers in a text by value (``duration 15 s`` before
    ``duration 120 s``)."""
    return [(0, float(part), "") if k % 2 else (1, 0.0, part)
            for k, part in enumerate(re.split(r"(\d+(?:\.\d+)?)", text))]
