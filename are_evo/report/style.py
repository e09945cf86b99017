"""What every figure of the report shares: the methods' order, colours and names, text
that matplotlib draws as it is, numbers and times for captions, and :class:`ReportFigure`.

A "method" here is the label of a group of runs (:mod:`are_evo.report.groups`): the
method's name, or, where the runs of a method differ in their setting, the name and the
differing keys (``mehk (duration 30 s)``), which takes the method's place, colour and
order (the first group of a method has the method's colour, the others their own).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from are_evo.report.data import RunData
from are_evo.report.groups import natural_key

_COLOURS = {"mehk": "#1f77b4", "mefc": "#ff7f0e", "mefc-are": "#d62728"}
_OTHER_COLOURS = ("#2ca02c", "#9467bd", "#8c564b", "#e377c2")


def base_method(label: str) -> str:
    """The method of a group's label (``mehk`` of ``mehk (duration 30 s)``)."""
    return label.split(" (", 1)[0]


def methods_of(runs: Sequence[RunData]) -> list[str]:
    """The methods (group labels) of ``runs``: those of ``mehk``, ``mefc``, ``mefc-are``
    first, then any other, sorted (the groups of one method by their settings' values)."""
    present = {r.method for r in runs}
    known = ("mehk", "mefc", "mefc-are")

    def order(label: str) -> tuple[int, str, list[object]]:
        base = base_method(label)
        return (known.index(base) if base in known else len(known), base, natural_key(label))

    return sorted(present, key=order)


def method_colour(method: str, methods: Sequence[str]) -> str:
    """The colour of a method (a group's label) in every figure: the method's own for
    its first group in ``methods``, another for each further group."""
    fixed: dict[str, str] = {}
    for m in methods:
        if base_method(m) in _COLOURS:
            fixed.setdefault(base_method(m), m)
    base = base_method(method)
    if base in _COLOURS and fixed.get(base, method) == method:
        return _COLOURS[base]
    others = [m for m in methods if fixed.get(base_method(m)) != m]
    return _OTHER_COLOURS[others.index(method) % len(_OTHER_COLOURS)
                          if method in others else 0]


def method_label(method: str) -> str:
    """A method as the figures name it: ``MEHK``, ``MEHK (duration 30 s)`` for a group."""
    base = base_method(method)
    return base.upper() + method[len(base):]


def plain_text(text: object) -> str:
    """Text that matplotlib draws as it is: every ``$`` escaped, so that a name from the
    data (a run directory such as ``run$1$``, a method, a pick) never starts mathtext,
    which would misdraw it or fail on its syntax. For the figures' texts only (captions
    are HTML)."""
    return str(text).replace("$", r"\$")


def method_tick(method: str) -> str:
    """A method's (group's) tick label: a group's setting on lines of its own."""
    return plain_text(method_label(method)).replace(" (", "\n(").replace(", ", ",\n")


def strip_offsets(n: int, width: float = 0.24) -> np.ndarray:
    """Horizontal offsets of a strip of ``n`` points (deterministic, no jitter)."""
    return np.linspace(-width / 2, width / 2, n) if n > 1 else np.zeros(n)


def strip_box(ax: Any, groups: Sequence[np.ndarray], methods: Sequence[str],
               all_methods: Sequence[str]) -> None:
    """Draw on ``ax`` a box per method (group) with its points beside it: ``groups[i]``
    the values of ``methods[i]``, coloured as in ``all_methods``."""
    positions = np.arange(len(groups), dtype=float)
    kept = [(p, g) for p, g in zip(positions, groups, strict=True) if len(g)]
    if kept:
        ax.boxplot([g for _, g in kept], positions=[p for p, _ in kept], widths=0.5,
                   showfliers=False, manage_ticks=False,
                   medianprops={"color": "black"})
    for p, g, m in zip(positions, groups, methods, strict=True):
        ax.scatter(p + strip_offsets(len(g)), np.sort(g), s=18, zorder=3, alpha=0.8,
                   color=method_colour(m, all_methods), edgecolors="white", linewidths=0.5)
    ax.set_xticks(positions, [method_tick(m) for m in methods])
    ax.set_xlim(-0.6, len(groups) - 0.4)


def finite_median(values: Iterable[float | None]) -> float | None:
    """The median of the finite values (None without any)."""
    kept = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.median(kept)) if kept else None


def format_number(value: float | None, digits: int = 3) -> str:
    """A number for a caption or a table cell: ``digits`` significant digits, ``-`` for
    None."""
    return "-" if value is None else f"{value:.{digits}g}"


def time_unit(seconds: float | None) -> tuple[str, float]:
    """The unit that shows a time of this size: seconds below 2 minutes, minutes below 2
    hours, hours beyond; (its symbol, its length in seconds)."""
    if seconds is None or not math.isfinite(seconds) or abs(seconds) < 120:
        return "s", 1.0
    return ("min", 60.0) if abs(seconds) < 7200 else ("h", 3600.0)


def format_duration(seconds: float | None, digits: int = 3) -> str:
    """A time for a caption or a table cell in the unit of its size (:func:`time_unit`):
    ``8 s``, ``12.5 min``, ``40.2 h``; ``-`` for None."""
    if seconds is None:
        return "-"
    unit, length = time_unit(seconds)
    return f"{format_number(seconds / length, digits)} {unit}"


@dataclass(frozen=True, eq=False)
class ReportFigure:
    """One figure of the report.

    Attributes:
        name: the file stem (``NAME.png``, ``NAME.svg``).
        title: the heading.
        caption: what it shows and the numbers behind it; when ``figure`` is None, why it
            was left out.
        figure: the matplotlib figure, or None when there is no data for it.
    """

    name: str
    title: str
    caption: str
    figure: Figure | None
