"""Diversity, measured: per run, how varied the bodies of its final population are and
how spread its selection's Pareto front is; per method, those numbers side by side
(the paper says MEHK is the more diverse in components, MEFC in chassis).

The final population is the steady state's: the ``population`` fittest counted
evaluations, the newer of equals (the loop's rule, :mod:`are_evo.evolution`).
"""

from __future__ import annotations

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
    method_label,
    methods_of,
    strip_box,
)


@dataclass(frozen=True)
class RunDiversity:
    """The diversity measures of one run.

    Attributes:
        organ_entropy: the Shannon entropy (bits) of the organ combinations (counts of
            wheels, limbs, sensors, castors) in the final population; 0 when all are one.
        combinations: how many distinct organ combinations the final population has
            (None where no member's organs are known).
        front_sparsity: the sparsity of each design on the selection's Pareto front, in
            front order (empty without a selection).
        voxel_median: the final population's median voxel count.
        voxel_iqr: its interquartile range (75th minus 25th percentile) of voxel counts.
        extents_mean: its mean chassis extents x, y, z, m.
    """

    organ_entropy: float
    combinations: int | None
    front_sparsity: tuple[float, ...]
    voxel_median: float
    voxel_iqr: float
    extents_mean: tuple[float, float, float]


def final_population(evaluations: Evaluations, population: int) -> np.ndarray:
    """The positions (into ``evaluations``) of the final steady-state population: the
    ``population`` fittest, the newer of equals."""
    return np.lexsort((evaluations.ids, evaluations.fitness))[-population:]


def run_diversity(run: RunData) -> RunDiversity:
    """The diversity measures of a run (its final population and its selection).

    Args:
        run: the run, with its configuration's ``population``.

    Returns:
        the measures (NaN where the run has no evaluation with known organs or chassis).
    """
    ev = run.evaluations
    final = final_population(ev, int(run.config["population"]))
    combos = np.stack([ev.organs[key][final] for key in sorted(ev.organs)], axis=1) \
        if ev.organs else np.empty((0, 0))
    combos = combos[np.isfinite(combos).all(axis=1)]
    _, counts = np.unique(combos, axis=0, return_counts=True)
    shares = counts / max(int(counts.sum()), 1)
    entropy = float(-(shares * np.log2(shares)).sum()) + 0.0 if len(combos) else float("nan")
    selection = run.selection
    front = () if selection is None else tuple(
        float(selection.sparsity[k]) for k in selection.front_positions)
    voxels = ev.voxel_count[final]
    voxels = voxels[np.isfinite(voxels)]
    q1, median, q3 = np.percentile(voxels, [25, 50, 75]) if len(voxels) else [np.nan] * 3
    extents = ev.extents[final]
    extents = extents[np.isfinite(extents).all(axis=1)]
    mean = extents.mean(axis=0) if len(extents) else np.full(3, np.nan)
    return RunDiversity(organ_entropy=entropy,
                        combinations=len(counts) if len(combos) else None,
                        front_sparsity=front, voxel_median=float(median),
                        voxel_iqr=float(q3 - q1), extents_mean=(float(mean[0]),
                                                                 float(mean[1]),
                                                                 float(mean[2])))


def figure_diversity(runs: Sequence[RunData]) -> ReportFigure:
    """Diversity per method: the organ-combination entropy of each run's final
    population, the sparsity of the Pareto fronts' designs, and the interquartile range of
    each final population's voxel counts.

    Args:
        runs: the runs.

    Returns:
        the figure (left out when no run has a counted evaluation).
    """
    name, title = "diversity", "Diversity of components and chassis"
    runs = [r for r in grouped(runs) if len(r.evaluations)]
    if not runs:
        return ReportFigure(name, title, "Left out: no run has a counted evaluation yet.",
                            None)
    methods = methods_of(runs)
    measured = [(r.method, run_diversity(r)) for r in runs]

    def per_method(value) -> list[np.ndarray]:
        return [np.array([v for m, d in measured if m == method
                          for v in np.atleast_1d(value(d)) if np.isfinite(v)])
                for method in methods]

    entropy = per_method(lambda d: d.organ_entropy)
    sparsity = per_method(lambda d: d.front_sparsity)
    spread = per_method(lambda d: d.voxel_iqr)
    fig = Figure(figsize=(12, 4), dpi=100, layout="constrained")
    axes = fig.subplots(1, 3)
    for ax, groups, label, panel in zip(
            axes, (entropy, sparsity, spread),
            ("entropy (bits)", "sparsity", "voxel count IQR"),
            ("organ combinations, final population", "Pareto front designs",
             "chassis size spread, final population"), strict=True):
        strip_box(ax, groups, methods, methods)
        ax.set_ylabel(label)
        ax.set_title(panel)
    parts = []
    for k, method in enumerate(methods):
        mine = [d for m, d in measured if m == method]
        parts.append(
            f"{method_label(method)}: {len(mine)} run(s), median entropy "
            f"{format_number(finite_median(entropy[k].tolist()))} bits (median "
            f"{format_number(finite_median([d.combinations for d in mine]))} "
            f"combinations), {len(sparsity[k])} front designs of median sparsity "
            f"{format_number(finite_median(sparsity[k].tolist()))}, median voxel count "
            f"{format_number(finite_median([d.voxel_median for d in mine]))} (median IQR "
            f"{format_number(finite_median(spread[k].tolist()))})")
    caption = ("Left: the Shannon entropy of the organ combinations (counts of wheels, "
               "limbs, sensors and castors) in each run's final population; middle: the "
               "sparsity of each design on each run's Pareto front; right: the "
               "interquartile range of each final population's voxel counts. "
               + "; ".join(parts) + ".")
    return ReportFigure(name, title, caption, fig)
