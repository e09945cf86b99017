"""The figures of the report: one function per figure of evolution, their helpers, and
every figure in order.

Each ``figure_*`` function turns the runs (:class:`are_evo.report.data.RunData`) into a
:class:`ReportFigure`: a matplotlib figure and a caption with the numbers behind it, or
no figure and the reason why. :func:`report_figures` yields all eleven in order: these,
the diversity of :mod:`are_evo.report.diversity`, the downstream ones of
:mod:`are_evo.report.training`, the gallery and the evolution curve
of :func:`figure_evolution`, whose curves :func:`evolution_curve` computes;
:func:`method_summary` gives the numbers of the page's summary table; :func:`brunner_munzel`
is the test the captions quote. In the SVG files, axes, lines and text are vectors;
hexbins, large point clouds and the rendered robots are rasterized.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from textwrap import fill
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from scipy import stats

from are_evo.downstream._selection import SELECTION_FILENAME
from are_evo.evolution import Evaluations
from are_evo.report.data import RunData
from are_evo.report.diversity import figure_diversity
from are_evo.report.evolution import figure_evolution
from are_evo.report.gallery import GALLERY_DEFAULT, figure_gallery
from are_evo.report.groups import (
    BASELINES,
    PAPER_SETTING,
    grouped,
    paired_groups,
    paper_difference,
    value_text,
)
from are_evo.report.rescored import figure_cross_evaluation
from are_evo.report.statistics import brunner_munzel
from are_evo.report.style import (
    ReportFigure,
    finite_median,
    format_duration,
    format_number,
    method_colour,
    method_label,
    methods_of,
    plain_text,
    strip_box,
    time_unit,
)
from are_evo.report.training import (
    figure_components,
    figure_downstream,
    figure_exploration_downstream,
    figure_learning,
)

#: The organ counts of figure 2, with their ``evaluation`` columns.
ORGANS = (("sensors", "sensors"), ("wheels", "wheels"), ("limbs", "limbs"))
#: The chassis quantities of figure 3: label, unit scale.
CHASSIS = (("width x (cm)", 100.0), ("depth y (cm)", 100.0), ("height z (cm)", 100.0),
           ("voxel count", 1.0))
#: At most this many points enter a kernel density estimate (a random subsample).
KDE_POINTS = 2000
#: Point clouds larger than this are rasterized inside the SVG files.
_VECTOR_POINTS = 500
#: How the report measures a run's computation time (words of a caption and of the page).
TIME_MEASURE = ("computation time = last recorded evaluation minus the run's start "
                "(wall clock, pauses between sessions included)")
#: The colour maps of the chassis hexbins, by the group's colour.
_CMAPS = {"#1f77b4": "Blues", "#ff7f0e": "Oranges", "#d62728": "Reds", "#2ca02c": "Greens",
          "#9467bd": "Purples", "#8c564b": "YlOrBr", "#e377c2": "RdPu"}


# -- helpers of the figures -----------------------------------------------------------


def _pooled(runs: Sequence[RunData], method: str) -> Evaluations:
    return Evaluations.concatenate([r.evaluations for r in runs if r.method == method])


# -- the figures ----------------------------------------------------------------------


def figure_time_and_score(runs: Sequence[RunData]) -> ReportFigure:
    """Figure 1: computation time and best exploration score per replicate, per method.

    Args:
        runs: the runs.

    Returns:
        the figure (left out when no run has an evaluation yet).
    """
    name, title = "time_and_score", "Computation time and best exploration score"
    scored = [r for r in grouped(runs) if r.best_score is not None]
    if not scored:
        return ReportFigure(name, title, "Left out: no run has a scored evaluation yet.", None)
    methods = methods_of(scored)
    seconds = [np.array([math.nan if r.hours is None else r.hours * 3600 for r in scored
                         if r.method == m]) for m in methods]
    unit, length = time_unit(max((float(np.nanmax(g)) for g in seconds
                                  if np.isfinite(g).any()), default=None))
    best = [np.array([r.best_score for r in scored if r.method == m]) for m in methods]
    fig = Figure(figsize=(9, 4), dpi=100, layout="constrained")
    ax_time, ax_best = fig.subplots(1, 2)
    strip_box(ax_time, [g / length for g in seconds], methods, methods)
    ax_time.set_ylabel({"s": "seconds", "min": "minutes", "h": "hours"}[unit]
                       + " (last result - start)")
    ax_time.set_title("computation time per replicate")
    strip_box(ax_best, best, methods, methods)
    ax_best.set_ylabel("best exploration score")
    ax_best.set_title("best exploration score per replicate")
    parts = [f"{method_label(m)}: n = {len(b)} replicates, median best score "
             f"{format_number(finite_median(b))}, median time "
             f"{format_duration(finite_median(h))}"
             for m, h, b in zip(methods, seconds, best, strict=True)]
    pairs, unpaired = paired_groups(scored)
    tests = []
    for a, b in pairs:
        _, text = brunner_munzel(best[methods.index(a)], best[methods.index(b)])
        tests.append((f"{method_label(a)} vs {method_label(b)}", text))
    test = "".join(f" Best score, {which}, Brunner-Munzel: {text}." for which, text in tests)
    if unpaired:
        test += f" Best score: no Brunner-Munzel test; {unpaired}."
    if tests and all(label in (*BASELINES, "mehk") for pair in pairs for label in pair):
        ax_best.set_title(plain_text("best exploration score per replicate\n" + "\n".join(
            fill(f"{which}, Brunner-Munzel {text}", 50) for which, text in tests)), fontsize=9)
    elif tests:  # the groups' names are in the caption
        ax_best.set_title(plain_text("best exploration score per replicate\nMEHK vs "
                                     "MEFC groups at one setting, Brunner-Munzel:\n"
                                     + ", ".join(t for _, t in tests)), fontsize=9)
    differs = paper_difference(scored)
    paper = " The paper: median 0.8 (MEHK) vs 0.45 (MEFC), about 40 h per run"
    if differs:
        at = ", ".join(f"{k} {value_text(k, v)}" for k, v in PAPER_SETTING.items())
        paper += (f", at its setting ({at}); these runs' setting differs: {differs}. "
                  "Their numbers are not the paper's to compare with")
    caption = (f"Each point is one replicate; boxes show quartiles. Left: {TIME_MEASURE}. "
               f"Right: the best exploration score of the run. " + "; ".join(parts) + "."
               + test + paper + ".")
    return ReportFigure(name, title, caption, fig)


def figure_organs(runs: Sequence[RunData]) -> ReportFigure:
    """Figure 2: share of robots and exploration score by number of sensors, wheels and
    limbs, per method (all counted evaluations of each method's runs, pooled).

    Args:
        runs: the runs.

    Returns:
        the figure (left out without counted evaluations).
    """
    name, title = "organs", "Share of robots and score by number of sensors, wheels, limbs"
    with_data = [r for r in grouped(runs) if len(r.evaluations)]
    if not with_data:
        return ReportFigure(name, title, "Left out: no counted evaluation in any run.", None)
    methods = methods_of(with_data)
    pooled = {m: _pooled(with_data, m) for m in methods}
    fig = Figure(figsize=(13, 7), dpi=100, layout="constrained")
    axes = fig.subplots(2, len(ORGANS), squeeze=False)
    width = 0.8 / len(methods)
    modes = []
    for col, (key, label) in enumerate(ORGANS):
        top, bottom = axes[0, col], axes[1, col]
        counts = {m: pooled[m].organs[key] for m in methods}
        known = np.concatenate([c[np.isfinite(c)] for c in counts.values()])
        values = np.arange(int(known.max()) + 1 if len(known) else 1)
        for k, m in enumerate(methods):
            c, fit = counts[m], pooled[m].fitness
            finite = np.isfinite(c)
            c, fit = c[finite].astype(int), fit[finite]
            offset = (k - (len(methods) - 1) / 2) * width
            colour = method_colour(m, methods)
            share = np.bincount(c, minlength=len(values))[:len(values)] / max(len(c), 1)
            top.bar(values + offset, share, width=width, color=colour,
                    label=plain_text(method_label(m)))
            groups = [(v + offset, fit[c == v]) for v in values if (c == v).any()]
            if groups:
                box = bottom.boxplot([g for _, g in groups], positions=[p for p, _ in groups],
                                     widths=width * 0.9, showfliers=False, manage_ticks=False,
                                     patch_artist=True, medianprops={"color": "black"})
                for patch in box["boxes"]:
                    patch.set_facecolor(colour)
                    patch.set_alpha(0.7)
            if len(c):
                modes.append(f"{method_label(m)} most often {int(np.bincount(c).argmax())} {label}")
        for ax in (top, bottom):
            ax.set_xticks(values)
            ax.set_xlabel(f"number of {label}")
        top.set_ylabel("share of robots")
        bottom.set_ylabel("exploration score")
    axes[0, 0].legend()
    sizes = ", ".join(f"{method_label(m)} {len(pooled[m])} robots from "
                      f"{sum(r.method == m for r in with_data)} runs" for m in methods)
    caption = (f"Top: the share of evaluated robots (counted evaluations, replicates pooled) "
               f"with each number of organs; bottom: their exploration scores (boxes: "
               f"quartiles, whiskers 1.5 IQR). n: {sizes}. " + "; ".join(modes) + ".")
    return ReportFigure(name, title, caption, fig)


def _kde_contours(ax: Any, x: np.ndarray, y: np.ndarray, extent: tuple[float, ...],
                  rng: np.random.Generator) -> bool:
    """Draw the contours of a 2-D Gaussian KDE of (x, y); False when it is degenerate."""
    if len(x) < 3:
        return False
    if len(x) > KDE_POINTS:
        keep = rng.choice(len(x), size=KDE_POINTS, replace=False)
        x, y = x[keep], y[keep]
    try:
        kde = stats.gaussian_kde(np.vstack([x, y]))
    except (np.linalg.LinAlgError, ValueError):
        return False
    gx, gy = np.meshgrid(np.linspace(extent[0], extent[1], 50),
                         np.linspace(extent[2], extent[3], 50))
    density = kde(np.vstack([gx.ravel(), gy.ravel()])).reshape(gx.shape)
    if not np.isfinite(density).all() or np.ptp(density) == 0:
        return False
    ax.contour(gx, gy, density, levels=5, colors="black", linewidths=0.8)
    return True


def figure_chassis(runs: Sequence[RunData], *, rng: np.random.Generator) -> ReportFigure:
    """Figure 3: exploration score against chassis width, depth, height and voxel count,
    as hexbin counts with the contours of a 2-D kernel density estimate, per method.

    Args:
        runs: the runs.
        rng: draws the subsample of at most :data:`KDE_POINTS` points for each KDE.

    Returns:
        the figure (left out without counted evaluations that have chassis traits).
    """
    name, title = "chassis", "Exploration score against chassis size"
    with_data = [r for r in grouped(runs) if np.isfinite(r.evaluations.voxel_count).any()]
    if not with_data:
        return ReportFigure(name, title, "Left out: no counted evaluation with chassis "
                            "traits in any run.", None)
    methods = methods_of(with_data)
    pooled = {m: _pooled(with_data, m) for m in methods}

    def quantities(ev: Evaluations) -> list[np.ndarray]:
        return [ev.extents[:, k] * CHASSIS[k][1] for k in range(3)] + [ev.voxel_count]

    per_method = {m: quantities(pooled[m]) for m in methods}
    fig = Figure(figsize=(14, 3.3 * len(methods)), dpi=100, layout="constrained")
    axes = fig.subplots(len(methods), len(CHASSIS), squeeze=False)
    notes, degenerate = [], []
    for col, (label, _) in enumerate(CHASSIS):
        xs = np.concatenate([per_method[m][col] for m in methods])
        xs = xs[np.isfinite(xs)]
        lo, hi = float(xs.min()), float(xs.max())
        pad = 0.05 * (hi - lo) or max(abs(lo) * 0.05, 0.5)
        extent = (lo - pad, hi + pad, -0.05, 1.05)
        for row, m in enumerate(methods):
            ax = axes[row, col]
            x, y = per_method[m][col], pooled[m].fitness
            finite = np.isfinite(x) & np.isfinite(y)
            x, y = x[finite], y[finite]
            if len(x):
                cmap = _CMAPS.get(method_colour(m, methods), "Greens")
                ax.hexbin(x, y, gridsize=18, extent=extent, mincnt=1, vmin=0, cmap=cmap,
                          rasterized=True)
            if not _kde_contours(ax, x, y, extent, rng):
                degenerate.append(f"{method_label(m)} {label}")
            ax.set_xlim(extent[0], extent[1])
            ax.set_ylim(extent[2], extent[3])
            ax.set_xlabel(label)
            ax.set_ylabel(plain_text(f"{method_label(m)}: exploration score"))
            if len(x) > 2 and np.ptp(x) > 0 and np.ptp(y) > 0:
                rho = float(stats.spearmanr(x, y).statistic)
                ax.set_title(f"Spearman rho {rho:+.2f} (n = {len(x)})", fontsize=9)
                notes.append(f"{method_label(m)} {label} rho {rho:+.2f}")
    sizes = ", ".join(f"{method_label(m)} n = {len(pooled[m])}" for m in methods)
    caption = (f"Hexagons count the counted evaluations (replicates pooled; {sizes}); black "
               f"lines are contours of a Gaussian kernel density estimate (scipy "
               f"gaussian_kde on at most {KDE_POINTS} points drawn at random). Spearman rank "
               f"correlations with the score: " + ("; ".join(notes) or "none (no spread)")
               + "." + (f" No KDE where the data are degenerate: {', '.join(degenerate)}."
                        if degenerate else ""))
    return ReportFigure(name, title, caption, fig)


def figure_pareto(runs: Sequence[RunData]) -> ReportFigure:
    """Figure 4: each run's fitness-sparsity Pareto front and its three picks.

    Args:
        runs: the runs (those with a selection are drawn).

    Returns:
        the figure (left out when no run has a selection).
    """
    name, title = "pareto", "Fitness-sparsity Pareto fronts and the picks"
    runs = grouped(runs)
    chosen = [r for r in runs if r.selection is not None]
    if not chosen:
        return ReportFigure(name, title, f"Left out: no run has a {SELECTION_FILENAME} (written "
                            "by 'are select' or 'are train') or a design above its method's "
                            "fitness threshold to select from.", None)
    methods = methods_of(runs)
    cols = min(4, len(chosen))
    rows = math.ceil(len(chosen) / cols)
    fig = Figure(figsize=(3.6 * cols, 3.2 * rows), dpi=100, layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    parts = []
    for ax, run in zip(axes, chosen, strict=False):
        sel = run.selection
        assert sel is not None
        colour = method_colour(run.method, methods)
        ax.scatter(sel.fitness, sel.sparsity, s=8, color="0.7", label="above threshold",
                   rasterized=len(sel.ids) > _VECTOR_POINTS)
        where, front = sel.positions, sel.front_positions
        ax.plot(sel.fitness[front], sel.sparsity[front], "o-", color=colour, ms=4,
                label="front")
        for pick, i in sel.picks.items():
            if i in where:
                k = where[i]
                ax.scatter(sel.fitness[k], sel.sparsity[k], s=90, marker="*", color="black",
                           zorder=4)
                ax.annotate(plain_text(pick), (sel.fitness[k], sel.sparsity[k]), fontsize=8,
                            xytext=(4, 4), textcoords="offset points")
        ax.set_title(plain_text(f"{run.name} ({method_label(run.method)})"), fontsize=9)
        ax.set_xlabel("fitness (exploration score)")
        ax.set_ylabel("sparsity")
        picks = ", ".join(f"{p} #{i}" for p, i in sel.picks.items())
        parts.append(f"{run.name}: {len(sel.ids)} designs above {sel.threshold:g}, front of "
                     f"{len(sel.front)}; {picks} ({sel.source})")
    for ax in axes[len(chosen):]:
        ax.set_visible(False)
    axes[0].legend(fontsize=7)
    caption = ("Grey: the designs above the method's fitness threshold; line: the Pareto "
               "front of (fitness, sparsity = mean distance to the 15 nearest descriptors); "
               "stars: the three picks. " + "; ".join(parts) + ".")
    return ReportFigure(name, title, caption, fig)


# -- every figure, and the summary table ------------------------------------------------


def report_figures(runs: Sequence[RunData], *, gallery: int = GALLERY_DEFAULT,
                   rng: np.random.Generator) -> Iterator[ReportFigure]:
    """Every figure of the report, in order, each drawn when asked for (a figure without
    data has no drawing).

    Args:
        runs: the runs.
        gallery: the most robots in the gallery (0: none).
        rng: the random source of the KDE subsamples.

    Yields:
        the twelve figures: exploration time and score, the re-scored designs under
        each controller (the cross-evaluation), organs, chassis, the Pareto front,
        diversity, the downstream scores (the paper's Figure 5), against the number of
        components (its Figure 6), the learning curves, the downstream scores against
        the exploration score, the gallery, the evolution curve.
    """
    yield figure_time_and_score(runs)
    yield figure_cross_evaluation(runs)
    yield figure_organs(runs)
    yield figure_chassis(runs, rng=rng)
    yield figure_pareto(runs)
    yield figure_diversity(runs)
    yield figure_downstream(runs)
    yield figure_components(runs)
    yield figure_learning(runs)
    yield figure_exploration_downstream(runs)
    yield figure_gallery(runs, n=gallery)
    yield figure_evolution(runs)


def method_summary(runs: Sequence[RunData]) -> list[dict[str, Any]]:
    """One row per method, or per group where the runs of a method differ in their
    setting (:mod:`are_evo.report.groups`): replicates, evaluations, median best score,
    median time.

    Args:
        runs: the runs.

    Returns:
        dicts with ``method`` (the group's label: the method, with the keys that set its
        group apart where the method's runs differ), ``replicates``, ``evaluated``,
        ``counted`` (with a score), ``median_best``, ``median_hours`` (wall clock) and
        ``median_cpu_hours``.
    """
    runs = grouped(runs)
    rows = []
    for m in methods_of(runs):
        mine = [r for r in runs if r.method == m]
        rows.append({"method": m, "replicates": len(mine),
                     "evaluated": sum(r.evaluated for r in mine),
                     "counted": sum(len(r.evaluations) for r in mine),
                     "median_best": finite_median(r.best_score for r in mine),
                     "median_hours": finite_median(r.hours for r in mine),
                     "median_cpu_hours": finite_median(r.cpu_hours for r in mine)})
    return rows
