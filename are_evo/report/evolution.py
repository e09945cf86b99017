"""The evolution curve: a run's best-so-far and population-median fitness against
counted evaluations, replayed from its evaluations (:func:`evolution_curve`), and the
report's figure of it (:func:`figure_evolution`), also drawn by ``are runs --plot``."""

from __future__ import annotations

import bisect
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from are_evo.evolution import Evaluations
from are_evo.report.data import RunData
from are_evo.report.groups import grouped
from are_evo.report.style import (
    ReportFigure,
    finite_median,
    format_number,
    method_colour,
    method_label,
    methods_of,
    plain_text,
)

#: At most this many counted-evaluation counts on the evolution curve's common grid.
CURVE_POINTS = 400


@dataclass(frozen=True, eq=False)
class EvolutionCurve:
    """A run's fitness against counted evaluations (see :func:`evolution_curve`).

    Attributes:
        evaluations: counted evaluations 1..n, (n,) int64.
        best: the best fitness of an ``ok`` episode so far, (n,) (NaN before the first).
        median: the median fitness of the population after each result, (n,).
    """

    evaluations: np.ndarray
    best: np.ndarray
    median: np.ndarray


def evolution_curve(evaluations: Evaluations, population: int) -> EvolutionCurve:
    """Best-so-far and population-median fitness after each counted evaluation.

    The steady-state population of :class:`are_evo.evolution.AME` is replayed: every counted
    result (``ok``, ``unstable`` or ``failed``, with its recorded fitness) joins, and
    beyond ``population`` members the one with the lowest fitness leaves (the oldest,
    lowest id, of equals). Results are replayed in id order, the order of
    :class:`~are_evo.evolution.Evaluations` (the order they were told in for a serial
    run; with parallel workers, results may have come back in another order). Best so
    far counts only ``ok`` episodes, as :attr:`RunData.best_score` does.

    Args:
        evaluations: a run's counted evaluations with a score.
        population: the population's size once full (``config["population"]``).

    Returns:
        the curves, one value per counted evaluation.

    Raises:
        ValueError: a population below 1.
    """
    if population < 1:
        raise ValueError(f"population must be at least 1, got {population}")
    fitness = np.asarray(evaluations.fitness, dtype=float)
    ok = np.asarray(evaluations.ok, dtype=bool)
    ids = np.asarray(evaluations.ids)
    best = np.maximum.accumulate(np.where(ok, fitness, -np.inf))
    best[np.isneginf(best)] = np.nan
    median = np.empty(len(fitness))
    members: list[tuple[float, int]] = []  # the population, sorted by (fitness, id)
    for k, (f, i) in enumerate(zip(fitness.tolist(), ids.tolist(), strict=True)):
        bisect.insort(members, (f, i))
        if len(members) > population:
            del members[0]  # the lowest fitness, the oldest of equals
        m = len(members)
        median[k] = members[m // 2][0] if m % 2 else (members[m // 2 - 1][0]
                                                      + members[m // 2][0]) / 2
    return EvolutionCurve(np.arange(1, len(fitness) + 1, dtype=np.int64), best, median)


def _curve_grid(n: int) -> np.ndarray:
    """At most :data:`CURVE_POINTS` counts from 1 to n, both ends included."""
    return np.unique(np.linspace(1, n, min(n, CURVE_POINTS)).round().astype(np.int64))


def _across_runs(curves: Sequence[np.ndarray], grid: np.ndarray) -> np.ndarray:
    """(3, len(grid)) 25th, 50th and 75th percentiles across runs at each count of
    ``grid`` (over the runs that reached it; NaN where none has a value)."""
    table = np.full((len(curves), len(grid)), np.nan)
    for row, curve in zip(table, curves, strict=True):
        reached = grid <= len(curve)
        row[reached] = curve[grid[reached] - 1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns
        return np.nanpercentile(table, [25, 50, 75], axis=0)


def figure_evolution(runs: Sequence[RunData]) -> ReportFigure:
    """Figure 8: the evolution curve, best-so-far and population-median fitness against
    counted evaluations (:func:`evolution_curve`); a method (a group, where the runs of a
    method differ in their setting: :mod:`are_evo.report.groups`) with several runs is
    drawn as the median across its runs, with the interquartile band of best so far.

    Args:
        runs: the runs.

    Returns:
        the figure (left out without counted evaluations).
    """
    name, title = "evolution", "Evolution curve: best and median fitness"
    with_data = [r for r in grouped(runs) if len(r.evaluations)]
    if not with_data:
        return ReportFigure(name, title, "Left out: no counted evaluation in any run.", None)
    methods = methods_of(with_data)
    fig = Figure(figsize=(7.5, 4.5), dpi=100, layout="constrained")
    ax = fig.subplots()
    parts = []
    for m in methods:
        mine = [r for r in with_data if r.method == m]
        curves = [evolution_curve(r.evaluations, int(r.config.get("population", 100)))
                  for r in mine]
        colour = method_colour(m, methods)
        finals = [float(c.best[-1]) if math.isfinite(c.best[-1]) else None for c in curves]
        counts = [len(c.evaluations) for c in curves]
        if len(mine) == 1:
            (curve,), (run,) = curves, mine
            ax.plot(curve.evaluations, curve.best, color=colour, lw=1.6, drawstyle="steps-post",
                    label=plain_text(f"{method_label(m)} best so far ({run.name})"))
            ax.plot(curve.evaluations, curve.median, color=colour, lw=1.2, ls="--",
                    label=plain_text(f"{method_label(m)} population median"))
            parts.append(f"{method_label(m)}: 1 run ({run.name}), {counts[0]} counted evaluations, "
                         f"final best {format_number(finals[0])}, final population median "
                         f"{format_number(float(curve.median[-1]))}")
            continue
        grid = _curve_grid(max(counts))
        q_best = _across_runs([c.best for c in curves], grid)
        q_median = _across_runs([c.median for c in curves], grid)
        ax.fill_between(grid, q_best[0], q_best[2], color=colour, alpha=0.25, lw=0, step="post",
                        label=plain_text(f"{method_label(m)} best so far, 25-75 %"))
        ax.plot(grid, q_best[1], color=colour, lw=1.6, drawstyle="steps-post",
                label=plain_text(f"{method_label(m)} best so far, median of {len(mine)} runs"))
        ax.plot(grid, q_median[1], color=colour, lw=1.2, ls="--",
                label=plain_text(f"{method_label(m)} population median, median of runs"))
        kept = [f for f in finals if f is not None]
        spread = (f" (IQR {format_number(float(np.percentile(kept, 25)))}-"
                  f"{format_number(float(np.percentile(kept, 75)))})" if kept else "")
        counted = (f"{counts[0]} counted evaluations each" if min(counts) == max(counts)
                   else f"{min(counts)}-{max(counts)} counted evaluations")
        parts.append(f"{method_label(m)}: {len(mine)} runs, {counted}, median final best "
                     f"{format_number(finite_median(finals))}{spread}")
    ax.set_xlabel("counted evaluations")
    ax.set_ylabel("fitness (exploration score)")
    ax.legend(fontsize=8)
    caption = ("Solid: the best fitness of an ok episode so far; dashed: the median fitness "
               "of the steady-state population (replayed from the run database: each "
               "counted result joins, beyond the population size the lowest fitness "
               "leaves). For a method with several runs, lines are medians across its "
               "runs at each count (over the runs that reached it) and the band is the "
               "interquartile range of best so far. " + "; ".join(parts) + ".")
    return ReportFigure(name, title, caption, fig)
