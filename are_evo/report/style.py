"""What every figure of the report shares: the methods' order, colours and names, text
that matplotlib draws as it is, numbers for captions, and :class:`ReportFigure`."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from are_evo.report.data import RunData

_COLOURS = {"mehk": "#1f77b4", "mefc": "#ff7f0e", "mefc-are": "#d62728"}
_OTHER_COLOURS = ("#2ca02c", "#9467bd", "#8c564b", "#e377c2")


def methods_of(runs: Sequence[RunData]) -> list[str]:
    """The methods of ``runs``: ``mehk``, ``mefc``, ``mefc-are`` first, then any other,
    sorted."""
    present = {r.method for r in runs}
    known = ("mehk", "mefc", "mefc-are")
    return [m for m in known if m in present] + sorted(present - set(known))


def method_colour(method: str, methods: Sequence[str]) -> str:
    """The colour of a method in every figure."""
    if method in _COLOURS:
        return _COLOURS[method]
    others = [m for m in methods if m not in _COLOURS]
    return _OTHER_COLOURS[others.index(method) % len(_OTHER_COLOURS)]


def method_label(method: str) -> str:
    """A method as the figures name it (``MEHK``)."""
    return method.upper()


def plain_text(text: object) -> str:
    """Text that matplotlib draws as it is: every ``$`` escaped, so that a name from the
    data (a run directory such as ``run$1$``, a method, a pick) never starts mathtext,
    which would misdraw it or fail on its syntax. For the figures' texts only (captions
    are HTML)."""
    return str(text).replace("$", r"\$")


def finite_median(values: Iterable[float | None]) -> float | None:
    """The median of the finite values (None without any)."""
    kept = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.median(kept)) if kept else None


def format_number(value: float | None, digits: int = 3) -> str:
    """A number for a caption or a table cell: ``digits`` significant digits, ``-`` for
    None."""
    return "-" if value is None else f"{value:.{digits}g}"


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
